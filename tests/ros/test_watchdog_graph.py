"""The command watchdog, as a process: fresh commands pass, stale ones become the safe state."""

from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Time as TimeMsg
from paddy_msgs.msg import VehicleCommand
from rosgraph_msgs.msg import Clock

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


def test_in_lockstep_with_the_clock_each_command_is_passed_on_once(client, start_graph):
    # As in the simulated graph: /clock advances one period, then the answer comes. The
    # watchdog's tick meets the last command exactly one period old: fed, so not repeated.
    start_graph(node_action("paddy_drivers", "cmd_watchdog",
                            params={"use_sim_time": True, "rate_hz": 20.0}))
    received: list[VehicleCommand] = []
    client.create_subscription(VehicleCommand, "cmd_safe", received.append, 100)
    clock = client.create_publisher(Clock, "/clock", 10)
    publisher = client.create_publisher(VehicleCommand, "cmd", 100)
    assert spin_until(client, lambda: publisher.get_subscription_count() > 0
                      and clock.get_subscription_count() > 0)
    periods = 12
    for k in range(1, periods + 1):
        clock.publish(Clock(clock=TimeMsg(sec=1, nanosec=k * 50_000_000)))
        spin_until(client, lambda: False, timeout_s=0.1)  # the clock goes first
        publisher.publish(VehicleCommand(speed=float(k), direction=VehicleCommand.FORWARD))
        assert spin_until(client, lambda k=k: any(m.speed == k for m in received))
    spin_until(client, lambda: False, timeout_s=0.2)
    passed = [m.speed for m in received if not m.safe_stop]
    assert passed == [float(k) for k in range(1, periods + 1)]
