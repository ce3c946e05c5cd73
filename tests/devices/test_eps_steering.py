"""The host's side of the EPS: the machine's limits and sensor calibration, and the safe state
(hold or release) whenever the command, the board or its sensor cannot be trusted."""

from __future__ import annotations

import math

import pytest
from eps_rig import eps_rig

from paddy.devices.emulators.eps_board import EpsBoardConfig
from paddy.devices.eps.protocol import EpsFault, EpsState, Reject
from paddy.devices.eps.steering import EpsConfig, SafeState, SteeringRequest
from paddy.errors import ConfigError

LEFT_10 = SteeringRequest(angle_rad=math.radians(10.0))


@pytest.fixture
def rig():
    yield from eps_rig()


@pytest.fixture
def releasing_rig():
    yield from eps_rig(EpsConfig(safe_state=SafeState.RELEASE))


def started(rig, request=LEFT_10, seconds=0.1):
    """Run until the board's status flows and the first command is taken."""
    rig.run(request, seconds)
    return rig


# -- the wheel-angle sensor ------------------------------------------------------------------


@pytest.mark.parametrize(("volts", "angle_deg"), [
    (0.0, 100.0), (2.5, 0.0),  # SPEC: 0 V = 100 deg, 2.5 V = 0 deg
    (2.25, 10.0),              # 100 - 40 deg/V x 2.25 V
    (3.0, -20.0),
])
def test_the_machine_calibration_maps_sensor_volts_to_the_wheel_angle(rig, volts, angle_deg):
    assert math.degrees(rig.machine.wheel_angle_sensor.angle_rad(volts)) == pytest.approx(
        angle_deg)


def test_the_wheel_angle_is_read_from_the_sensor_voltage(rig):
    started(rig).run(LEFT_10, 1.0)
    volts = rig.steering.status.sensor_volts
    assert volts == pytest.approx(2.25, abs=0.00125)
    assert math.degrees(rig.steering.wheel_angle_rad(rig.now_s)) == pytest.approx(10.0, abs=0.06)


@pytest.mark.parametrize(("volts", "fault"), [
    (0.05, "sensor voltage below 0.1 V"), (4.95, "sensor voltage above 4.9 V"),
])
def test_a_sensor_voltage_out_of_range_yields_no_angle_and_is_a_fault(rig, volts, fault):
    started(rig)
    rig.board.inject(sensor_volts=volts)
    rig.run(LEFT_10, 0.1)
    assert rig.steering.wheel_angle_rad(rig.now_s) is None
    assert fault in rig.steering.faults(LEFT_10, rig.now_s)


# -- commands and limits ---------------------------------------------------------------------


def test_no_command_is_sent_enabled_before_the_board_reports(rig):
    assert rig.steering.command(LEFT_10, 0.0).enable is False


def test_targets_are_clamped_to_the_steering_limit_and_sent_at_the_machines_rate(rig):
    started(rig)
    command = rig.steering.command(SteeringRequest(angle_rad=2.0), rig.now_s)
    assert command.enable
    assert command.angle_rad == pytest.approx(rig.machine.tractor.max_steer_rad)
    assert command.max_rate_rad_s == rig.machine.eps.steer_rate_rad_s


def test_nan_holds_the_last_target(rig):
    started(rig)
    command = rig.steering.command(SteeringRequest(angle_rad=math.nan), rig.now_s)
    assert (command.enable, command.angle_rad) == (True, pytest.approx(math.radians(10.0)))


def test_nan_before_any_target_leaves_the_eps_disabled(rig):
    started(rig, SteeringRequest(angle_rad=math.nan))
    assert rig.steering.command(SteeringRequest(angle_rad=math.nan), rig.now_s).enable is False


# -- the safe state --------------------------------------------------------------------------


@pytest.mark.parametrize("request_", [None, SteeringRequest(angle_rad=-0.3, safe_stop=True)])
def test_hold_keeps_steering_to_the_last_target(rig, request_):
    started(rig)
    command = rig.steering.command(request_, rig.now_s)
    assert (command.enable, command.angle_rad) == (True, pytest.approx(math.radians(10.0)))


@pytest.mark.parametrize("request_", [None, SteeringRequest(angle_rad=-0.3, safe_stop=True)])
def test_release_disables_the_eps(releasing_rig, request_):
    started(releasing_rig)
    assert releasing_rig.steering.command(request_, releasing_rig.now_s).enable is False


def test_board_silence_is_reported_after_three_periods_and_releases(releasing_rig):
    rig = started(releasing_rig)
    rig.board.inject(silent=True)
    rig.run(LEFT_10, 0.06)  # 3 periods of 20 ms: not yet stale
    assert rig.steering.faults(LEFT_10, rig.now_s) == []
    rig.run(LEFT_10, 0.04)
    assert rig.steering.status_stale(rig.now_s)
    assert rig.steering.faults(LEFT_10, rig.now_s) == ["board status stale (none for 60 ms)"]
    assert rig.steering.command(LEFT_10, rig.now_s).enable is False


def test_a_board_fault_is_a_reason_for_the_safe_state(rig):
    started(rig)
    rig.board.inject(faults=EpsFault.OVER_CURRENT)
    rig.run(LEFT_10, 0.05)
    assert rig.steering.status.state is EpsState.FAULT
    assert "board fault: over_current" in rig.steering.faults(LEFT_10, rig.now_s)


def test_in_the_safe_state_new_angles_are_not_followed(rig):
    started(rig)
    rig.board.inject(silent=True)
    rig.run(LEFT_10, 0.2)
    command = rig.steering.command(SteeringRequest(angle_rad=-0.3), rig.now_s)
    assert command.angle_rad == pytest.approx(math.radians(10.0))


# -- received frames -------------------------------------------------------------------------


def test_rejected_status_frames_are_counted_by_reason_and_keep_the_last_status(rig):
    started(rig)
    good = rig.steering.status
    frame = rig.board.protocol.encode_status(good)
    frame.data[0] ^= 0x01
    assert rig.steering.receive(frame, rig.now_s) is None
    assert rig.steering.rejected[Reject.CHECKSUM] == 1
    assert rig.steering.status is good


def test_frames_on_other_ids_are_ignored(rig):
    started(rig)
    frame = rig.steering.command_frame(LEFT_10, rig.now_s)
    assert rig.steering.receive(frame, rig.now_s) is None
    assert rig.steering.ignored == 1
    assert sum(rig.steering.rejected.values()) == 0


def test_a_faster_board_needs_its_rate_configured():
    rig = next(eps_rig(EpsConfig(status_rate_hz=100.0), EpsBoardConfig(status_rate_hz=100.0)))
    rig.run(LEFT_10, 0.2, dt_s=0.005)
    rig.board.inject(silent=True)
    rig.run(LEFT_10, 0.035, dt_s=0.005)
    assert rig.steering.status_stale(rig.now_s)  # 3 periods of 10 ms
    rig.close()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"sensor_min_v": 4.0, "sensor_max_v": 1.0}, "must lie below"),
    ({"command_id": 0x300, "status_id": 0x300}, "both 0x300"),
    ({"status_id": 0x800}, "status_id must be an 11-bit id"),
    ({"status_rate_hz": 0.0}, "status_rate_hz must be a positive number"),
])
def test_impossible_settings_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        EpsConfig(**kwargs)
