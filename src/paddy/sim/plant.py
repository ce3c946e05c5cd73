"""The plant: the simulated tractor on its soil and its GNSS/INS, stepped by a command.

One sensor period (20 Hz) in the order the real loop has it:
1. `sense()`: the GNSS/INS measures the true pose at t; the latency passes under the command
   in force; the sample reaches whoever drives the tractor at t + latency;
2. `act(command)`: the command that answers the sample takes effect at t + latency, and the
   rest of the period is integrated under it.
`simulate` (the in-process loop) and the simulator node (the graph) both step this class, so
the two draw the same noise from the same seed and integrate the same steps: what differs
between them is only what the graph adds (the watchdog, DDS delivery).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from paddy.errors import ConfigError
from paddy.signals import PoseSample, VehicleCommand
from paddy.sim.sensors import GnssIns, GnssInsConfig
from paddy.sim.vehicle import Vehicle, VehicleConfig, VehicleState


def period_steps(vehicle: VehicleConfig, sensors: GnssInsConfig) -> tuple[int, int]:
    """(integration steps per sensor period, of which the latency) for this vehicle and
    sensor; ConfigError unless the period is a whole number of steps and the latency below it."""
    ratio = sensors.period_s / vehicle.step_s
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ConfigError(
            f"sensor period {sensors.period_s} s must be a whole number of integration steps "
            f"({vehicle.step_s} s)"
        )
    if sensors.latency_s >= sensors.period_s:
        raise ConfigError(
            f"sensor latency {sensors.latency_s} s must be below its period {sensors.period_s} s"
        )
    per_period = round(ratio)
    return per_period, min(round(sensors.latency_s / vehicle.step_s), per_period - 1)


class Sensed(NamedTuple):
    """What one sensor period's first half gives."""

    truth: VehicleState
    """The true state at the measurement instant t (a copy)."""
    sample: PoseSample | None
    """The GNSS/INS sample measured at t, delivered now (t + latency); None in a dropout."""


class Plant:
    """Vehicle (its config carries the soil) and GNSS/INS, one noise generator from `seed`."""

    def __init__(
        self, vehicle: VehicleConfig, sensors: GnssInsConfig, start: VehicleState, *, seed: int
    ) -> None:
        self.vehicle_config = vehicle
        self.sensor_config = sensors
        self._per_period, self._latency = period_steps(vehicle, sensors)
        self._seed = seed
        self._open = False
        self.place(start)

    @property
    def state(self) -> VehicleState:
        """The true state now (read it; `place` and the commands change it)."""
        return self._vehicle.state

    @property
    def now_s(self) -> float:
        """Simulated time, s."""
        return self._vehicle.state.t

    def place(self, start: VehicleState) -> None:
        """Start afresh from `start` (e.g. a new route): actuators as `start` has them, the
        noise drawn from the seed's beginning as a new `simulate` run draws it, any period
        in progress dropped; the sensor keeps its faults."""
        rng = np.random.default_rng(self._seed)
        self._vehicle = Vehicle(self.vehicle_config, dataclasses.replace(start), rng=rng)
        self._sensor = GnssIns(self.sensor_config, rng=rng)
        self._open = False

    def sense(self) -> Sensed:
        """First half of a period: measure at t, integrate the latency (see the module)."""
        if self._open:
            raise RuntimeError("sense() again before act() closed the period")
        s = self._vehicle.state
        truth = dataclasses.replace(s)
        sample = self._sensor.measure(s.t, s.x, s.y, s.heading, s.speed)
        if self._latency:
            self._vehicle.advance(self._latency)
        self._open = True
        return Sensed(truth, sample)

    def act(self, command: VehicleCommand | None = None) -> None:
        """Second half: take `command` now (None: keep the one in force), integrate the rest
        of the period."""
        if not self._open:
            raise RuntimeError("act() without a period opened by sense()")
        if command is not None:
            self.apply(command)
        self._vehicle.advance(self._per_period - self._latency)
        self._open = False

    def apply(self, command: VehicleCommand) -> None:
        """Take a command at once (one that arrives between periods acts from the next
        integration step). A NaN steering angle holds the wheels where they are."""
        if math.isnan(command.steering_rad):
            command = dataclasses.replace(command, steering_rad=self._vehicle.state.steer)
        self._vehicle.apply(command)

    def implement_centre(self, state: VehicleState) -> tuple[float, float]:
        """The implement centre (m, map) of a state of this plant's tractor."""
        return self.vehicle_config.implement.centre_from_rear_axle(
            state.x, state.y, state.heading
        )

    def set_rtk_fixed(self, fixed: bool) -> None:
        """From now on the GNSS/INS has (True) or has lost (False) its RTK fix."""
        outages = () if fixed else ((self.now_s, math.inf),)
        self._set_sensor(rtk_outages=outages)

    def set_dropout(self, dropped: bool) -> None:
        """From now on the GNSS/INS gives no output (True), or gives it again (False)."""
        self._set_sensor(dropouts=((self.now_s, math.inf),) if dropped else ())

    def _set_sensor(self, **changes: object) -> None:
        self.sensor_config = dataclasses.replace(self.sensor_config, **changes)
        self._sensor.config = self.sensor_config
