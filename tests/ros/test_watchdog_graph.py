"""The command watchdog, as a process: fresh commands pass, stale ones become the safe state."""

from __future__ import annotations

import math

import pytest
from paddy_msgs.msg import VehicleCommand

from .graph import node_action, spin_until

pytestmark = pytest.mark.ros


def test_watchdog_passes_fresh_commands_and_stops_the_tractor_when_they_go_stale(
    client, start_graph
):
    graph = start_graph(node_action("paddy_drivers", "cmd_watchdog", params={"timeout_s": 0.3}))
    received: list[VehicleCommand] = []
    client.create_subscription(VehicleCommand, "cmd_safe", received.append, 10)
    publisher = client.create_publisher(VehicleCommand, "cmd", 10)

    # Before any command: the safe state, steering "hold" (NaN), nothing lowered.
    assert spin_until(client, lambda: len(received) > 0)
    first = received[-1]
    assert first.safe_stop and first.speed == 0.0 and math.isnan(first.steering_angle)
    assert not first.hitch_down

    # Fresh commands are passed through unchanged.
    command = VehicleCommand(steering_angle=0.2, speed=1.1, direction=VehicleCommand.FORWARD,
                             hitch_down=True, wings_unfolded=True)
    def fresh_seen() -> bool:
        publisher.publish(command)
        return any(not m.safe_stop and m.speed == pytest.approx(1.1) for m in received)
    assert spin_until(client, fresh_seen)

    # Silence: within the timeout (plus transport) the safe state comes, holding the last
    # steering angle and leaving hitch and wings as they were.
    received.clear()
    assert spin_until(client, lambda: bool(received) and received[-1].safe_stop, timeout_s=5.0)
    safe = received[-1]
    assert safe.speed == 0.0 and safe.direction == VehicleCommand.NEUTRAL
    assert safe.steering_angle == pytest.approx(0.2)
    assert safe.hitch_down and safe.wings_unfolded

    # And again: fresh, then stale; the node lives through every transition.
    assert spin_until(client, fresh_seen)
    received.clear()
    assert spin_until(client, lambda: bool(received) and received[-1].safe_stop, timeout_s=5.0)
    received.clear()
    assert spin_until(client, lambda: len(received) >= 5)  # still publishing
    assert not graph.failed()
