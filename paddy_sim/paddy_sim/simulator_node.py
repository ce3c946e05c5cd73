"""simulator: the kinematic-slip tractor and its Ellipse-D GNSS/INS, in place of the hardware.

Subscribes
  cmd              paddy_msgs/VehicleCommand  (remapped to the watchdog's cmd_safe in bringup)
  route            paddy_msgs/Route (transient local; its georeference gives lat/lon, and
                   with `start_at_route` the tractor is placed at the route's first waypoint)
Publishes (as the Ellipse driver does, so the tracker cannot tell them apart)
  ins/odometry     nav_msgs/Odometry     rear-axle centre in `map`, child `base_link`
  ins/nav_sat_fix  sensor_msgs/NavSatFix STATUS_GBAS_FIX while RTK is fixed
  ins/imu          sensor_msgs/Imu
and, from the simulator only,
  sim/ground_truth nav_msgs/Odometry     the true pose
  sim/joint_states sensor_msgs/JointState front_wheel_steer (rad), hitch and wings (0/1),
                   true; also on joint_states, as the drivers would, but with `devices`
  /clock           rosgraph_msgs/Clock   when `publish_clock` (run with use_sim_time)
  /diagnostics     diagnostic_msgs/DiagnosticArray (1 Hz): the machine simulated
Parameters
  `SimulatorNodeConfig`'s, `GnssInsConfig`'s under gnss., and machine_file (read only; the
  tractor with the rotary cultivator; `paddy_bridge.node.NodeMachine`)
Services
  ~/set_rtk_fixed  std_srvs/SetBool  (false: an RTK outage from now on)
  ~/set_dropout    std_srvs/SetBool  (true: no GNSS/INS output from now on)

With `devices` (hardware in the loop, `paddy.sim.hil`) the GNSS/INS goes out as an emulated
Ellipse-D's bytes on a pseudo-terminal, not as ins/*, and the steering and the throttle the
plant acts on are what the eps and throttle drivers wrote to the emulated EPS board and
servo; `cmd` then gives only what no driver carries (direction, hitch, wings), and in
lockstep a period is answered when the command has come and both devices were written.

Simulated time advances one sensor period per tick; the ticks run at most `rate_factor`
times faster than real time. In lockstep the command answering a period's sample starts the
next period at once, and the timer only paces and notices a missing answer. A topic nobody
subscribes to is not published (a lockstep tick costs its messages).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from geometry_msgs.msg import Vector3
from nav_msgs.msg import Odometry
from paddy_bridge.convert import set_yaw
from paddy_bridge.node import LATCHED, RECORDED, ConfigParameters, NodeMachine, NodeMain
from paddy_msgs.msg import Route as RouteMsg
from paddy_msgs.msg import VehicleCommand
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, NavSatFix, NavSatStatus
from std_msgs.msg import Header
from std_srvs.srv import SetBool

from paddy.cdr import CdrError, OdometryWriter, covariance_bytes, vehicle_command
from paddy.errors import ConfigError, PaddyError, require_numbers
from paddy.geo import Georeference
from paddy.machine import ROTARY
from paddy.messages import route_from_msg
from paddy.signals import PoseSample
from paddy.signals import VehicleCommand as PlantCommand
from paddy.sim.hil import HilConfig, HilDevices
from paddy.sim.plant import Plant
from paddy.sim.scenario import SimConfig, start_state
from paddy.sim.sensors import GnssInsConfig
from paddy.sim.vehicle import SOILS, Soil, VehicleState

JOINTS = ["front_wheel_steer", "hitch", "wings"]
"""`joint_states` names: front-wheel angle (rad), hitch and wings (0/1)."""
HIL_SWITCH_INTERVAL_S = 0.0005
"""With `devices`, the interpreter's thread switch interval (Python's default is 5 ms)."""
DEVICE_POLL_S = 0.0005
"""With `devices`, how often (wall clock) the emulated devices are checked for the drivers'
writes that answer a period."""
ZERO_COVARIANCE = covariance_bytes([0.0] * 36)
"""An unknown covariance, as `OdometryWriter` takes it (the ground truth's, the twists')."""
LOCKSTEP_TIMER_S = 0.01
"""In lockstep, the timer's period at most this short (answers, not the timer, drive the
ticks; a timer as fast as `rate_factor` would keep a core busy)."""


@dataclass(frozen=True, kw_only=True)
class SimulatorNodeConfig:
    """How the node runs the simulation (the simulated world is `paddy.sim`'s)."""

    rate_factor: float = 1.0
    """Simulated seconds per wall-clock second."""
    publish_clock: bool = False
    """Publish /clock with the simulated time (the other nodes then use_sim_time)."""
    soil: Soil = Soil.WET
    """Soil condition: dry, wet or flooded."""
    seed: int = 0
    """Seed of the noise generators."""
    start_at_route: bool = True
    """Place the tractor at the first waypoint of each new route, and there again, with the
    noise started afresh from `seed`, when the first command to drive it arrives (so that a
    run and `paddy.sim.scenario.simulate` with the same seed draw the same noise)."""
    initial_x: float = 0.0
    """Initial rear-axle x in map, m."""
    initial_y: float = 0.0
    """Initial rear-axle y in map, m."""
    initial_yaw: float = 0.0
    """Initial body yaw, rad, ENU."""
    frame_id: str = "map"
    """Frame of the published poses."""
    lockstep: bool = False
    """Wait for the command answering each pose before simulating on (faster-than-real-time
    runs that agree with the in-process simulation)."""
    answer_timeout_s: float = 0.5
    """In lockstep, wall-clock seconds to wait for that command before simulating on."""
    devices: bool = field(default=False, metadata={"read_only": True})
    """Hardware in the loop: the GNSS/INS, steering and throttle through emulated devices
    (`hil.*` parameters) that the drivers talk to (`paddy.sim.hil`)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_factor) and 0.0 < self.rate_factor <= 1000.0):
            raise ConfigError(f"rate_factor must lie in (0, 1000], got {self.rate_factor!r}")
        require_numbers(self, "", positive=("answer_timeout_s",))


class SimulatorNode(Node):
    """Steps a `paddy.sim.plant.Plant` once per sensor period and publishes what it gives."""

    def __init__(self, **kwargs: Any) -> None:
        """`kwargs`: rclpy `Node`'s (e.g. cli_args, use_global_arguments)."""
        super().__init__("simulator", **kwargs)
        self._machine = NodeMachine(self)
        machine = self._machine.machine
        p = ConfigParameters(self, SimulatorNodeConfig).config
        sensors = ConfigParameters(self, GnssInsConfig, prefix="gnss.").config
        base = SimConfig()
        self._config = dataclasses.replace(
            base, vehicle=dataclasses.replace(
                base.vehicle, soil=SOILS[p.soil], machine=machine,
                implement=self._machine.implement(ROTARY),
            ),
            sensors=sensors,
        )
        self._publish_clock = p.publish_clock
        self._start_at_route = p.start_at_route
        start = VehicleState(x=p.initial_x, y=p.initial_y, heading=p.initial_yaw)
        self._plant = Plant(self._config.vehicle, sensors, start, seed=p.seed)
        self._hil: HilDevices | None = None
        if p.devices:
            hil = ConfigParameters(self, HilConfig, prefix="hil.").config
            self._hil = HilDevices(machine, hil, start)
            # the emulators answer the drivers from this process's threads: within their
            # reply timeouts only if the executor's thread hands the interpreter over soon
            sys.setswitchinterval(HIL_SWITCH_INTERVAL_S)
            self.get_logger().info(
                f"devices emulated: Ellipse-D at {hil.ellipse_port}, servo at {hil.servo_port}, "
                f"EPS board on {hil.can.interface} {hil.can.channel}")
        self._received: tuple[PlantCommand, float, float] | None = None
        """With devices: (command received, its stamp, wall time) awaiting the devices."""
        self._georef: Georeference | None = None
        self._covariance = {fixed: self._covariances(fixed) for fixed in (True, False)}
        self._lockstep, self._answer_timeout_s = p.lockstep, p.answer_timeout_s
        self._awaiting: tuple[float, float] | None = None
        """(stamp of the sample awaiting its command, wall time it was sent)."""
        self._route_start: VehicleState | None = None
        """The start of the route placed last, until the drive along it begins."""
        self._wall_period_s = sensors.period_s / p.rate_factor
        self._next_tick_wall = 0.0
        timer_s = max(self._wall_period_s, LOCKSTEP_TIMER_S) if p.lockstep else self._wall_period_s

        # one message of each kind, refilled every period (publishing copies it out); the
        # poses serialized by paddy.cdr (published as bytes, no conversion of 13 objects)
        self._odometry_writer = OdometryWriter(p.frame_id, "base_link")
        self._fix_msg = NavSatFix(
            header=Header(frame_id="gnss"),
            status=NavSatStatus(service=NavSatStatus.SERVICE_GPS | NavSatStatus.SERVICE_GLONASS),
            position_covariance_type=NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN,
        )
        self._joint_msg = JointState(header=Header(frame_id=p.frame_id), name=JOINTS)
        self._imu_msg = Imu(header=Header(frame_id="base_link"),
                            linear_acceleration=Vector3(z=9.80665))
        self._clock_msg = Clock()
        self._odometry = self.create_publisher(Odometry, "ins/odometry", qos_profile_sensor_data)
        self._fix = self.create_publisher(NavSatFix, "ins/nav_sat_fix", qos_profile_sensor_data)
        self._imu = self.create_publisher(Imu, "ins/imu", qos_profile_sensor_data)
        self._truth = self.create_publisher(Odometry, "sim/ground_truth", RECORDED)
        self._joints = [self.create_publisher(JointState, "sim/joint_states", RECORDED)]
        if self._hil is None:
            self._joints.append(self.create_publisher(JointState, "joint_states", 10))
        self._clock_pub = (
            self.create_publisher(Clock, "/clock", 10) if self._publish_clock else None
        )
        self.create_subscription(VehicleCommand, "cmd", self._on_command, 10, raw=True)
        self.create_subscription(RouteMsg, "route", self._on_route, LATCHED)
        self.create_service(SetBool, "~/set_rtk_fixed", self._on_set_rtk)
        self.create_service(SetBool, "~/set_dropout", self._on_set_dropout)
        self.create_timer(timer_s, self._tick)
        self._device_poll = self.create_timer(DEVICE_POLL_S, self._answer_from_devices)
        self._device_poll.cancel()
        self.get_logger().info(
            f"simulating a {p.soil.value} paddy at {p.rate_factor:g}x real time, "
            f"GNSS/INS at {sensors.rate_hz:g} Hz"
        )

    # --- inputs --------------------------------------------------------------------------

    def _on_command(self, data: bytes) -> None:
        """A command, serialized (read by `paddy.cdr.vehicle_command`)."""
        try:
            stamp_s, command = vehicle_command(data)
        except CdrError as exc:
            self.get_logger().error(f"cmd ignored: {exc}", throttle_duration_sec=5.0)
            return
        if self._hil is None:
            self._take(command, stamp_s)
            return
        self._received = (command, stamp_s, time.monotonic())
        self._answer_from_devices()

    def _answer_from_devices(self) -> None:
        """With devices: take the command received once the drivers have written both
        devices for this period (or after `answer_timeout_s`), as the devices have it."""
        if self._received is None or self._hil is None:
            self._device_poll.cancel()
            return
        command, stamp, since = self._received
        if (self._answers(stamp) and not self._hil.answered()
                and time.monotonic() - since < self._answer_timeout_s):
            if self._device_poll.is_canceled():
                self._device_poll.reset()
            return
        self._device_poll.cancel()
        self._received = None
        self._take(self._hil.command(command), stamp)

    def _answers(self, stamp_s: float) -> bool:
        """Whether a command stamped `stamp_s` answers the sample awaiting its command."""
        return self._awaiting is not None and stamp_s >= self._awaiting[0] - 1e-6

    def _take(self, command: PlantCommand, stamp_s: float) -> None:
        """A command for the plant, answering the period's sample if its stamp is that one's."""
        awaiting = self._awaiting
        answer = self._answers(stamp_s)
        if self._route_start is not None and not command.safe_stop:
            # the drive begins: the plant starts afresh here, as `simulate` starts it with
            # the tracker, so the two draw the same noise from the seed (this period dropped)
            self._plant.place(dataclasses.replace(self._route_start, t=self._plant.now_s))
            self._route_start, answer = None, awaiting is not None
        elif answer:  # it acts from t + latency on, and the next period starts now
            self._plant.act(command)
        else:
            self._plant.apply(command)
        if answer:
            self._awaiting = None
            early = self._next_tick_wall - time.monotonic()
            if early > 0.0:  # never faster than rate_factor (at most one wall period)
                time.sleep(early)
            self._tick()

    def _on_route(self, msg: RouteMsg) -> None:
        self._georef = (
            Georeference(msg.origin_easting, msg.origin_northing, msg.crs) if msg.crs else None
        )
        if self._hil is not None and self._georef is not None:
            self._hil.set_georeference(self._georef)
        if not self._start_at_route:
            return
        try:
            route = route_from_msg(msg)
        except PaddyError as exc:
            self.get_logger().error(f"route ignored: {exc}")
            return
        start = start_state(route, self._config)
        self._plant.place(dataclasses.replace(start, t=self._plant.now_s))
        self._route_start, self._awaiting = start, None
        self.get_logger().info(f"tractor placed at the route start ({start.x:.2f}, {start.y:.2f})")

    def _on_set_rtk(self, request: SetBool.Request, response: SetBool.Response):
        self._plant.set_rtk_fixed(request.data)
        response.success, response.message = True, "RTK fixed" if request.data else "RTK lost"
        self.get_logger().warning(f"GNSS/INS: {response.message}")
        return response

    def _on_set_dropout(self, request: SetBool.Request, response: SetBool.Response):
        self._plant.set_dropout(request.data)
        response.success = True
        response.message = "output stopped" if request.data else "output restored"
        self.get_logger().warning(f"GNSS/INS: {response.message}")
        return response

    # --- the tick ------------------------------------------------------------------------

    def _stamp_ns(self, t: float) -> int:
        """The stamp of simulated time t: t itself (with /clock) or the wall clock's now, ns."""
        return int(t * 1e9) if self._publish_clock else self.get_clock().now().nanoseconds

    def _stamp(self, header: Header, t: float) -> None:
        """Stamp `header` with `_stamp_ns(t)`."""
        header.stamp.sec, header.stamp.nanosec = divmod(self._stamp_ns(t), 1_000_000_000)

    def _tick(self) -> None:
        """One sensor period of the plant (`Plant.sense`, then `Plant.act`).

        In lockstep `act` waits (up to `answer_timeout_s` of wall time) for the command that
        answers this period's sample, so a graph slower than `rate_factor` slows the
        simulated time instead of falling behind it; otherwise the commands act as they come.
        What the tracker needs goes out first (clock, fix, odometry), the simulator's own
        topics after it.
        """
        now = time.monotonic()
        if now < self._next_tick_wall:  # never faster than rate_factor
            return
        if self._awaiting is not None:
            if now - self._awaiting[1] < self._answer_timeout_s:
                return
            missing = ""
            if self._hil is not None and self._received is not None:
                missing = f" (not written: {', '.join(self._hil.unanswered())})"
            self.get_logger().warning(
                f"no command answered the pose of t = {self._awaiting[0]:.2f} s within "
                f"{self._answer_timeout_s} s{missing}; simulating on", throttle_duration_sec=5.0,
            )
            self._awaiting = None
            self._plant.act()
        truth, sample = self._plant.sense()
        if self._clock_pub is not None:
            self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = divmod(
                int(self._plant.now_s * 1e9), 1_000_000_000)
            self._clock_pub.publish(self._clock_msg)
        if self._hil is not None:
            self._hil.sense(truth, sample, self._plant.sensor_config.period_s)
        elif sample is not None:
            self._publish_sample(sample)
        if self._truth.get_subscription_count():
            self._publish_odometry(self._truth, truth.t, truth.x, truth.y, truth.heading,
                                   truth.speed, ZERO_COVARIANCE)
        joints = [p for p in self._joints if p.get_subscription_count()]
        if joints:
            self._stamp(self._joint_msg.header, truth.t)
            self._joint_msg.position = [truth.steer, float(truth.hitch), float(truth.wings)]
            for publisher in joints:
                publisher.publish(self._joint_msg)
        # Pace at rate_factor on average; a late tick may catch up by one period.
        self._next_tick_wall = max(self._next_tick_wall + self._wall_period_s,
                                   now - self._wall_period_s)
        if self._lockstep and sample is not None:
            self._awaiting = (sample.stamp_s, now)
        else:
            self._plant.act()

    def _publish_sample(self, sample: PoseSample) -> None:
        # the fix first: the tracker takes the RTK state of its pose from the latest fix
        fix = self._fix_msg
        self._stamp(fix.header, sample.stamp_s)
        fix.status.status = (NavSatStatus.STATUS_GBAS_FIX if sample.rtk_fixed
                             else NavSatStatus.STATUS_FIX)
        if self._georef is not None:
            fix.longitude, fix.latitude = self._georef.point_to_lonlat(sample.x, sample.y)
        else:
            fix.latitude = fix.longitude = math.nan
        fix.position_covariance = self._covariance[sample.rtk_fixed][1]
        self._fix.publish(fix)
        self._publish_odometry(self._odometry, sample.stamp_s, sample.x, sample.y, sample.yaw,
                               sample.speed, self._covariance[sample.rtk_fixed][0])
        if self._imu.get_subscription_count():
            s, imu = self._plant.state, self._imu_msg
            imu.header.stamp = fix.header.stamp
            set_yaw(imu.orientation, sample.yaw)
            imu.angular_velocity.z = s.yaw_rate
            imu.linear_acceleration.y = s.speed * s.yaw_rate
            self._imu.publish(imu)

    def _publish_odometry(self, publisher, t: float, x: float, y: float, yaw: float,
                          speed: float, pose_covariance: bytes) -> None:
        """Publish the rear-axle pose in the map frame and the body twist (`OdometryWriter`)."""
        sec, nanosec = divmod(self._stamp_ns(t), 1_000_000_000)
        publisher.publish(self._odometry_writer.write(
            sec, nanosec, x, y, yaw, pose_covariance, speed, self._plant.state.yaw_rate,
            ZERO_COVARIANCE))

    def destroy_node(self) -> None:
        if self._hil is not None:
            self._hil.close()  # the emulated devices unplugged
        super().destroy_node()

    def _covariances(self, rtk_fixed: bool) -> tuple[bytes, np.ndarray]:
        """(Odometry pose covariance 6x6 as `covariance_bytes`, NavSatFix position covariance
        3x3 flattened)."""
        config = self._plant.sensor_config
        variance = (config.position_noise_m if rtk_fixed else config.float_noise_m) ** 2
        heading = config.heading_noise_rad**2
        pose = np.diag([variance, variance, 4.0 * variance, 1e-4, 1e-4, heading]).ravel()
        return covariance_bytes(pose), np.diag([variance, variance, 4.0 * variance]).ravel()


main = NodeMain(SimulatorNode)
"""The `simulator` executable."""


if __name__ == "__main__":
    sys.exit(main())
