"""The driver nodes measured against their emulated devices, for `paddy bench drivers`.

Each figure runs the driver as its own process (the executable `ros2 run` finds) and the
emulated device in this one, so that the bytes cross a real pseudo-terminal:
- `ellipse_latency`: from the last byte of an epoch's frames (its EKF_NAV, output last)
  written to the pseudo-terminal to its `ins/odometry` arriving here (p50/p99, ms);
- `throttle_watchdog`: from the last `cmd_safe` to the servo's goal at idle (ms), the
  driver's own watchdog (`watchdog.timeout_s`, then one period of `watchdog.rate_hz`);
- `ellipse_reconnect`: from the pseudo-terminal coming back (after it vanished) to the next
  `ins/odometry` (s), the driver reopening it every `retry_s`.
Times are on the monotonic clock, which the processes share.
"""

from __future__ import annotations

import contextlib
import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import rclpy
from nav_msgs.msg import Odometry
from paddy_bringup.launcher import Graph, LaunchDescription, NodeAction
from paddy_msgs.msg import VehicleCommand
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_srvs.srv import Trigger

from paddy.devices.dynamixel.control_table import RAD_PER_TICK
from paddy.devices.dynamixel.packet import Protocol
from paddy.devices.emulators.ellipse import Arc, EllipseEmulator, PtyEllipse
from paddy.devices.emulators.mx106 import Mx106, Mx106Emulator
from paddy.devices.watchdog import WatchdogConfig
from paddy.errors import PaddyError
from paddy.geo import Georeference
from paddy.machine import default_machine
from paddy_drivers.ellipse_node import EllipseNodeConfig

BENCH_FRAME = Georeference(200_000.0, 600_000.0, "EPSG:5186")
"""The map frame of the Ellipse figures."""
EPOCH_S = 0.05
"""The Ellipse's navigation period (20 Hz)."""
TRAJECTORY = Arc(x=5.0, y=5.0, yaw=0.3, speed=1.1, yaw_rate=0.05)
"""What the emulated Ellipse measures: a slow turn, in `BENCH_FRAME`."""


class _Bench:
    """One driver process and a client node of this process, in a ROS domain."""

    def __init__(self, action: NodeAction, domain_id: int, logs: Path) -> None:
        self.graph = Graph(LaunchDescription([action]), env={"ROS_DOMAIN_ID": str(domain_id)},
                           log_dir=logs)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node("driver_bench", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, condition: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.001)
        return condition()

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.graph.stop()


@contextlib.contextmanager
def _driver(executable: str, domain_id: int, **params: object) -> Iterator[_Bench]:
    with tempfile.TemporaryDirectory(prefix=f"paddy-bench-{executable}-") as logs:
        ros_args = ["-r", f"__node:={executable}"]
        for name, value in params.items():
            ros_args += ["-p", f"{name}:={value}"]
        bench = _Bench(NodeAction("paddy_drivers", executable, executable, tuple(ros_args)),
                       domain_id, Path(logs))
        try:
            yield bench
        except PaddyError as exc:
            bench.close()
            log = "".join(p.read_text() for p in Path(logs).glob("*.log"))
            raise PaddyError(f"{exc}; the driver's log:\n{log}") from None
        bench.close()


def _ellipse_params(port: Path) -> dict[str, object]:
    return {"port": str(port), "crs": BENCH_FRAME.crs, "origin_easting": BENCH_FRAME.origin_e,
            "origin_northing": BENCH_FRAME.origin_n}


@contextlib.contextmanager
def _ellipse(domain_id: int) -> Iterator[tuple[PtyEllipse, _Bench, list[float]]]:
    """The emulated Ellipse on a pseudo-terminal, the ellipse driver reading it, and the
    arrival times (monotonic) of its odometry here."""
    machine = default_machine()
    with tempfile.TemporaryDirectory(prefix="paddy-bench-pty-") as ports:
        path = Path(ports) / "ellipse"
        device = PtyEllipse(EllipseEmulator(BENCH_FRAME, machine.ins.lever_arm_m), path)
        arrivals: list[float] = []
        try:
            with _driver("ellipse", domain_id, **_ellipse_params(path)) as bench:
                bench.node.create_subscription(Odometry, "ins/odometry",
                                               lambda _: arrivals.append(time.monotonic()),
                                               qos_profile_sensor_data)
                yield device, bench, arrivals
        finally:
            device.unplug()


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(int(q * len(ordered)), len(ordered) - 1)]


def ellipse_latency(domain_id: int, *, epochs: int = 400) -> dict[str, float]:
    """p50/p99 (ms) from an epoch's last byte to its odometry here, over `epochs`."""
    with _ellipse(domain_id) as (device, bench, arrivals):
        k = 0

        def epoch() -> float:
            nonlocal k
            pose, yaw_rate = TRAJECTORY(k * EPOCH_S)
            k += 1
            device.step(pose, yaw_rate=yaw_rate)
            return time.monotonic()

        while not arrivals:  # until the driver has opened the port and the frame is known
            epoch()
            if not bench.spin_until(lambda: bool(arrivals), EPOCH_S) and k > 400:
                raise PaddyError("the ellipse driver published no odometry in 20 s")
        latencies = []
        for _ in range(epochs):
            arrivals.clear()
            written = epoch()
            if bench.spin_until(lambda: bool(arrivals), 1.0):
                latencies.append(1e3 * (arrivals[0] - written))
            bench.spin_until(lambda: False, 0.005)  # between epochs
    if len(latencies) < epochs:
        raise PaddyError(f"{epochs - len(latencies)} of {epochs} epochs gave no odometry")
    return {"latency_p50_ms": round(statistics.median(latencies), 3),
            "latency_p99_ms": round(_percentile(latencies, 0.99), 3),
            "latency_epochs": len(latencies)}


def throttle_watchdog(domain_id: int, *, trials: int = 5) -> dict[str, float]:
    """The worst and mean time (ms) from the last `cmd_safe` to the servo's goal at idle,
    over `trials` (the driver re-enabled in between), and the limit: its timeout plus one
    period of its rate."""
    machine = default_machine()
    idle_ticks = round(machine.throttle.idle_rad / RAD_PER_TICK)
    with tempfile.TemporaryDirectory(prefix="paddy-bench-pty-") as ports:
        path = Path(ports) / "throttle"
        servo = Mx106Emulator(Mx106(Protocol.ONE, position_rad=machine.throttle.idle_rad),
                              link_path=path).start()
        params = {"bus.port": str(path), "bus.reply_timeout_ms": 50.0}
        with _driver("throttle", domain_id, **params) as bench:
            publisher = bench.node.create_publisher(VehicleCommand, "cmd_safe", 10)
            enable = bench.node.create_client(Trigger, "throttle/enable")
            command = VehicleCommand(throttle=0.5, speed=1.0, direction=VehicleCommand.FORWARD)

            def goal() -> int:
                with servo.lock:
                    return servo.servo.get("goal_position")

            def send() -> None:
                command.header.stamp = bench.node.get_clock().now().to_msg()
                publisher.publish(command)

            reactions = []
            for _ in range(trials):
                acting = False
                for k in range(200):  # commands at 20 Hz until the driver acts on them
                    send()
                    bench.spin_until(lambda: False, EPOCH_S)
                    if goal() != idle_ticks:
                        acting = True
                        break
                    if k % 10 == 9 and enable.service_is_ready():  # latched: re-enable
                        future = enable.call_async(Trigger.Request())
                        bench.spin_until(future.done, 1.0)
                if not acting:
                    raise PaddyError("the throttle driver did not act on cmd_safe in 10 s")
                send()
                last = time.monotonic()
                if not bench.spin_until(lambda: goal() == idle_ticks, 5.0):
                    raise PaddyError("the throttle did not go to idle without commands")
                reactions.append(1e3 * (time.monotonic() - last))
        servo.stop()
    limit = WatchdogConfig()  # the driver runs with its defaults here
    return {"watchdog_ms": round(max(reactions), 1),
            "watchdog_mean_ms": round(statistics.fmean(reactions), 1),
            "watchdog_limit_ms": round(1e3 * (limit.timeout_s + 1.0 / limit.rate_hz), 1)}


def ellipse_reconnect(domain_id: int, *, away_s: tuple[float, ...] = (0.3, 1.3, 2.7)
                      ) -> dict[str, float]:
    """Seconds from the pseudo-terminal coming back, after it vanished for each of `away_s`,
    to the driver's next odometry (the worst and the mean), and the driver's retry period."""
    back_s = []
    with _ellipse(domain_id) as (device, bench, arrivals):
        streamer = device.stream(TRAJECTORY)
        try:
            if not bench.spin_until(lambda: bool(arrivals), 20.0):
                raise PaddyError("the ellipse driver published no odometry in 20 s")
            for away in away_s:
                device.unplug()
                bench.spin_until(lambda: False, away)
                arrivals.clear()
                back = time.monotonic()
                device.plug()
                if not bench.spin_until(lambda: bool(arrivals), 20.0):
                    raise PaddyError("the ellipse driver did not come back in 20 s")
                back_s.append(arrivals[0] - back)
        finally:
            streamer.stop()
    return {"reconnect_s": round(max(back_s), 3),
            "reconnect_mean_s": round(statistics.fmean(back_s), 3),
            "reconnect_retry_s": EllipseNodeConfig().retry_s}
