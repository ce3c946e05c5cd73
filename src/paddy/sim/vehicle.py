"""The simulated tractor: an extended kinematic bicycle with sideslip from cornering stiffness.

Motion of the rear-axle centre (eq. 5.1 in the map frame; Lenain et al. 2007):
    dx/dt = v cos(psi + beta_r),  dy/dt = v sin(psi + beta_r),
    dpsi/dt = v cos(beta_r) (tan(delta + beta_f) - tan(beta_r)) / L,
with v the signed ground speed along the body, delta the front-wheel angle (positive left)
and beta_f, beta_r the angles between each axle's velocity and its wheels' heading (negative
to the right). The sideslip follows a steady-state lateral force balance on a linear tyre:
the lateral acceleration v * dpsi/dt needs F_f = m a l_r / L at the front and
F_r = m a l_f / L at the rear (l_f, l_r: centre of mass to front and rear axle), so
beta = -F / C per axle (C_f 6800, C_r 7500 N/rad, scaled by the soil), reached through a
first-order tyre relaxation; the soil adds a constant drift (e.g. an uneven hardpan pushing
the tractor sideways) and a Gauss-Markov slip noise. Longitudinal slip makes the ground speed
(1 - s) times the wheel speed. Actuators: steering with a first-order lag, a rate limit and
the +-35 deg stop; the hand throttle as a first-order speed response with an acceleration
limit; hitch and wings change state a fixed delay after their command. The tractor, its
steering rate limit and the hitch and wings delays are the `Machine`'s.

Fixed-step integration (default 100 Hz), scalar `math` in the inner loop (faster than numpy
for one vehicle), noise drawn in blocks from a seeded numpy Generator.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from paddy.errors import ConfigError, require_numbers
from paddy.machine import ROTARY, Implement, Machine, default_machine
from paddy.signals import VehicleCommand


class Soil(enum.Enum):
    DRY = "dry"
    WET = "wet"
    FLOODED = "flooded"


@dataclass(frozen=True, kw_only=True)
class SoilCondition:
    """How the ground changes the tyres' grip (dimensionless factors, angles in rad)."""

    name: str
    stiffness_factor: float = field(metadata={"range": (0.05, 1.5)})
    """Multiplies both cornering stiffnesses (1 on dry ground)."""
    longitudinal_slip: float = field(metadata={"range": (0.0, 0.9)})
    """Fraction s in [0, 1): ground speed = (1 - s) wheel speed."""
    drift_rad: float = field(default=0.0, metadata={"range": (-0.2, 0.2)})
    """Constant extra sideslip of both axles (positive left), e.g. from an uneven hardpan."""
    slip_noise_rad: float = field(default=0.0, metadata={"range": (0.0, 0.2)})
    """Standard deviation of the Gauss-Markov sideslip noise added to both axles."""
    slip_noise_tau_s: float = field(default=2.0, metadata={"range": (0.05, 60.0)})
    """Correlation time of that noise, s."""

    def __post_init__(self) -> None:
        if not 0.0 < self.stiffness_factor <= 1.5:
            raise ConfigError(
                f"soil stiffness_factor must lie in (0, 1.5], got {self.stiffness_factor!r}"
            )
        if not 0.0 <= self.longitudinal_slip < 1.0:
            raise ConfigError(
                f"soil longitudinal_slip must lie in [0, 1), got {self.longitudinal_slip!r}"
            )
        if self.slip_noise_rad < 0.0 or self.slip_noise_tau_s <= 0.0:
            raise ConfigError(
                f"soil slip noise {self.slip_noise_rad!r} rad must be >= 0 and its correlation "
                f"time {self.slip_noise_tau_s!r} s positive"
            )


SOILS: dict[Soil, SoilCondition] = {
    Soil.DRY: SoilCondition(name="dry", stiffness_factor=1.0, longitudinal_slip=0.03),
    Soil.WET: SoilCondition(
        name="wet",
        stiffness_factor=0.7,
        longitudinal_slip=0.10,
        drift_rad=math.radians(0.5),
        slip_noise_rad=math.radians(0.3),
    ),
    Soil.FLOODED: SoilCondition(
        name="flooded",
        stiffness_factor=0.5,
        longitudinal_slip=0.18,
        drift_rad=math.radians(1.0),
        slip_noise_rad=math.radians(0.6),
    ),
}
"""Reference soil conditions: dry ground, a wet paddy, a flooded (puddled) paddy."""


@dataclass(frozen=True, kw_only=True)
class VehicleConfig:
    """Parameters of the simulated tractor (SI units)."""

    machine: Machine = field(default_factory=default_machine)
    """Tractor, steering rate, hitch and wings delays."""
    implement: Implement = field(default_factory=lambda: default_machine().implement(ROTARY))
    """The implement on the hitch, whose centre the trajectory records."""
    soil: SoilCondition = SOILS[Soil.DRY]
    cornering_front_n_per_rad: float = 6800.0
    """C_f, front axle (chapter 3 simulator)."""
    cornering_rear_n_per_rad: float = 7500.0
    """C_r, rear axle."""
    rear_to_mass_centre_m: float = 0.9
    """l_r: rear axle to centre of mass (about 60 % of the weight on the rear axle)."""
    tyre_relaxation_s: float = 0.2
    steer_lag_s: float = 0.15
    """First-order time constant of the steering actuator (EPS)."""
    speed_lag_s: float = 0.6
    """First-order time constant of the hand-throttle speed response."""
    max_accel_mps2: float = 0.6
    step_s: float = 0.01

    def __post_init__(self) -> None:
        require_numbers(self, "vehicle", positive=(
            "cornering_front_n_per_rad",
            "cornering_rear_n_per_rad",
            "tyre_relaxation_s",
            "steer_lag_s",
            "speed_lag_s",
            "max_accel_mps2",
            "step_s",
        ))
        wheelbase_m = self.machine.tractor.wheelbase_m
        if not 0.0 < self.rear_to_mass_centre_m < wheelbase_m:
            raise ConfigError(
                f"rear_to_mass_centre_m {self.rear_to_mass_centre_m!r} must lie inside the "
                f"wheelbase (0, {wheelbase_m})"
            )
        if self.step_s > 0.05:
            raise ConfigError(f"integration step {self.step_s} s is too coarse; use <= 0.05 s")


def steady_sideslip(
    speed: float,
    yaw_rate: float,
    *,
    mass_kg: float,
    wheelbase_m: float,
    rear_to_mass_m: float,
    cornering_front: float,
    cornering_rear: float,
) -> tuple[float, float]:
    """(beta_f, beta_r), rad, that carry the lateral acceleration speed * yaw_rate (linear tyre)."""
    lateral_force = mass_kg * abs(speed) * yaw_rate
    front = lateral_force * rear_to_mass_m / wheelbase_m
    rear = lateral_force * (wheelbase_m - rear_to_mass_m) / wheelbase_m
    return -front / cornering_front, -rear / cornering_rear


@dataclass
class VehicleState:
    """True state of the simulated tractor, rear-axle centre in the map frame."""

    t: float = 0.0
    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    speed: float = 0.0
    """Signed ground speed along the body, m/s."""
    wheel_speed: float = 0.0
    """Signed wheel (throttle) speed, m/s."""
    steer: float = 0.0
    sideslip_front: float = 0.0
    sideslip_rear: float = 0.0
    yaw_rate: float = 0.0
    hitch: bool = False
    wings: bool = False


class Vehicle:
    """Integrates `VehicleState` under the latest `VehicleCommand`."""

    def __init__(self, config: VehicleConfig, state: VehicleState, *, rng: np.random.Generator):
        self.config = config
        self.state = state
        self._rng = rng
        self._command = VehicleCommand(hitch=state.hitch, wings=state.wings)
        self._hitch_change: tuple[float, bool] | None = None
        self._wings_change: tuple[float, bool] | None = None
        self._noise = 0.0

    def apply(self, command: VehicleCommand) -> None:
        """Take a new command now; hitch and wings move `delay` seconds after a change."""
        s, c = self.state, self.config
        if command.hitch != self._command.hitch:
            self._hitch_change = (s.t + c.machine.hitch_delay_s, command.hitch)
        if command.wings != self._command.wings:
            self._wings_change = (s.t + c.machine.wings_delay_s, command.wings)
        self._command = command

    def advance(self, steps: int) -> None:
        """Integrate `steps` fixed steps (midpoint rule for the heading)."""
        c, s, cmd = self.config, self.state, self._command
        tractor, soil = c.machine.tractor, c.soil
        dt, length = c.step_s, tractor.wheelbase_m
        stiff_f = c.cornering_front_n_per_rad * soil.stiffness_factor
        stiff_r = c.cornering_rear_n_per_rad * soil.stiffness_factor
        limit = tractor.max_steer_rad
        target_steer = min(max(cmd.steering_rad, -limit), limit)
        target_speed = 0.0 if cmd.safe_stop else cmd.direction * cmd.speed_mps
        rate_step = c.machine.eps.steer_rate_rad_s * dt
        accel_step = c.max_accel_mps2 * dt
        steer_blend, speed_blend = dt / (c.steer_lag_s + dt), dt / (c.speed_lag_s + dt)
        relax = dt / (c.tyre_relaxation_s + dt)
        noise_decay = math.exp(-dt / soil.slip_noise_tau_s)
        shocks = self._rng.standard_normal(steps) * (
            soil.slip_noise_rad * math.sqrt(1.0 - noise_decay * noise_decay)
        )
        grip = 1.0 - soil.longitudinal_slip
        mass, rear_to_mass = tractor.mass_kg, c.rear_to_mass_centre_m
        x, y, psi, steer, wheel = s.x, s.y, s.heading, s.steer, s.wheel_speed
        beta_f, beta_r, yaw_rate, noise = s.sideslip_front, s.sideslip_rear, s.yaw_rate, self._noise
        for k in range(steps):
            steer += min(max((target_steer - steer) * steer_blend, -rate_step), rate_step)
            wheel += min(max((target_speed - wheel) * speed_blend, -accel_step), accel_step)
            v = wheel * grip
            noise = noise * noise_decay + shocks[k]
            slip_f, slip_r = steady_sideslip(
                v,
                yaw_rate,
                mass_kg=mass,
                wheelbase_m=length,
                rear_to_mass_m=rear_to_mass,
                cornering_front=stiff_f,
                cornering_rear=stiff_r,
            )
            beta_f += (soil.drift_rad + noise + slip_f - beta_f) * relax
            beta_r += (soil.drift_rad + noise + slip_r - beta_r) * relax
            yaw_rate = v * math.cos(beta_r) * (math.tan(steer + beta_f) - math.tan(beta_r)) / length
            course = psi + 0.5 * yaw_rate * dt + beta_r
            x += v * math.cos(course) * dt
            y += v * math.sin(course) * dt
            psi += yaw_rate * dt
        s.t += steps * dt
        s.x, s.y, s.heading = x, y, math.remainder(psi, 2.0 * math.pi)
        s.steer, s.wheel_speed, s.speed = steer, wheel, wheel * grip
        s.sideslip_front, s.sideslip_rear, s.yaw_rate, self._noise = beta_f, beta_r, yaw_rate, noise
        if self._hitch_change is not None and s.t >= self._hitch_change[0] - 1e-9:
            s.hitch, self._hitch_change = self._hitch_change[1], None
        if self._wings_change is not None and s.t >= self._wings_change[0] - 1e-9:
            s.wings, self._wings_change = self._wings_change[1], None
