"""The Ellipse's logs as one navigation solution in ROS conventions (REP 103)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sbgecom_samples import FIELD_FRAME, LEVER_ARM_M

from paddy.devices.sbgecom.logs import (
    ATTITUDE_VALID,
    HEADING_VALID,
    POSITION_VALID,
    EkfEuler,
    EkfNav,
    EkfQuat,
    GnssPosType,
    GnssStatus,
    Gps1Pos,
    ImuShort,
    SolutionMode,
)
from paddy.devices.sbgecom.navigation import (
    Navigator,
    RtkState,
    euler_of_rotation,
    quaternion_of_rotation,
    reframe_attitude,
    rotation_of_euler,
    rtk_state,
    solution_valid,
)

NOMINAL = SolutionMode.NAV_POSITION | ATTITUDE_VALID | HEADING_VALID | POSITION_VALID
LAT, LON = 37.5, 127.0


@pytest.mark.parametrize(("heading_ned_deg", "yaw_enu_deg"), [
    (0.0, 90.0),     # north
    (90.0, 0.0),     # east
    (180.0, -90.0),  # south
    (270.0, 180.0),  # west (pi - 2 pi wraps to -pi = pi)
    (45.0, 45.0),    # north-east
    (300.0, 150.0),
])
def test_ned_heading_becomes_enu_yaw(heading_ned_deg, yaw_enu_deg):
    r = reframe_attitude(rotation_of_euler(0.0, 0.0, math.radians(heading_ned_deg)))
    yaw = math.degrees(euler_of_rotation(r)[2])
    assert math.remainder(yaw - yaw_enu_deg, 360.0) == pytest.approx(0.0, abs=1e-9)


def test_roll_is_kept_and_pitch_negated_going_to_enu():
    roll, pitch, yaw = 0.1, 0.05, 0.3  # NED: nose up is positive pitch
    r = reframe_attitude(rotation_of_euler(roll, pitch, yaw))
    assert euler_of_rotation(r) == pytest.approx((roll, -pitch, math.pi / 2 - yaw))
    assert np.allclose(reframe_attitude(r), rotation_of_euler(roll, pitch, yaw))  # own inverse


@pytest.mark.parametrize(("status", "pos_type", "state"), [
    (GnssStatus.SOL_COMPUTED, GnssPosType.RTK_INT, RtkState.FIXED),
    (GnssStatus.SOL_COMPUTED, GnssPosType.RTK_FLOAT, RtkState.FLOAT),
    (GnssStatus.SOL_COMPUTED, GnssPosType.SINGLE, RtkState.NONE),
    (GnssStatus.SOL_COMPUTED, GnssPosType.PPP_INT, RtkState.NONE),
    (GnssStatus.INSUFFICIENT_OBS, GnssPosType.RTK_INT, RtkState.NONE),  # status checked too
])
def test_rtk_state_comes_from_gps1_pos_status_and_type(status, pos_type, state):
    assert rtk_state(Gps1Pos(0, status | pos_type << 6, 0, LAT, LON, 0, 0, 0, 0, 0)) is state


@pytest.mark.parametrize(("status", "valid"), [
    (NOMINAL, True),
    (NOMINAL & ~POSITION_VALID, False),
    (NOMINAL & ~HEADING_VALID, False),
    (SolutionMode.AHRS | ATTITUDE_VALID | HEADING_VALID | POSITION_VALID, False),
])
def test_a_solution_is_valid_only_in_nav_position_with_everything_valid(status, valid):
    assert solution_valid(status) is valid


def _epoch(navigator, t_us, *, yaw_ned=0.0, roll=0.0, pitch=0.0, v_ned=(0.0, 0.0, 0.0),
           gyro_frd=(0.0, 0.0, 0.0), fix_type=GnssPosType.RTK_INT, lat=LAT, lon=LON,
           quat=True):
    r = rotation_of_euler(roll, pitch, yaw_ned)
    if fix_type is not None:
        navigator.update(Gps1Pos(t_us, fix_type << 6, 0, lat, lon, 30.0, 25.0, .01, .01, .02))
    navigator.update(ImuShort.of(t_us, 0x3FF, (0, 0, -9.8), gyro_frd, 30.0))
    if quat:
        navigator.update(EkfQuat(t_us, *quaternion_of_rotation(r), .001, .002, .003, NOMINAL,
                                 0, 0))
    else:
        navigator.update(EkfEuler(t_us, roll, pitch, yaw_ned, .001, .002, .003, NOMINAL, 0, 0))
    return navigator.update(EkfNav(t_us, *v_ned, .02, .03, .04, lat, lon, 30.0, 25.0, 0.011,
                                   0.012, 0.02, NOMINAL))


@pytest.mark.parametrize("quat", [True, False], ids=["EKF_QUAT", "EKF_EULER"])
def test_the_rear_axle_lies_behind_and_below_the_ins_by_the_rotated_lever_arm(quat):
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    solution = _epoch(navigator, 1_000, yaw_ned=0.0, quat=quat)  # heading north: yaw_enu pi/2
    ins = FIELD_FRAME.from_lonlat(np.array([LON]), np.array([LAT]))[0]
    assert solution.pose.x == pytest.approx(ins[0], abs=1e-6)  # lever arm x points north
    assert solution.pose.y == pytest.approx(ins[1] - 0.3, abs=1e-6)
    assert solution.pose.z == pytest.approx(30.0 - 2.71, abs=1e-6)
    assert solution.yaw == pytest.approx(math.pi / 2)
    assert solution.altitude_m == 55.0  # ellipsoid height: MSL 30 + undulation 25
    assert solution.position_std_enu_m == pytest.approx((0.012, 0.011, 0.02))  # E = lon sigma
    assert solution.attitude.std_rad == pytest.approx((0.001, 0.002, 0.003))
    assert solution.valid and solution.rtk is RtkState.FIXED


def test_a_tilted_ins_moves_the_rear_axle_sideways():
    navigator = Navigator((0.0, 0.0, 2.0), georef=FIELD_FRAME)
    level = _epoch(navigator, 1_000, yaw_ned=math.pi / 2)  # heading east
    tilted = _epoch(navigator, 2_000, yaw_ned=math.pi / 2, roll=0.1)  # right side down
    # the mast leans right (south) by 2 sin(0.1): the axle below it lies north of level
    assert tilted.pose.y - level.pose.y == pytest.approx(2.0 * math.sin(0.1), abs=1e-6)
    assert tilted.pose.z - level.pose.z == pytest.approx(2.0 - 2.0 * math.cos(0.1), abs=1e-6)


def test_speed_is_signed_along_base_link_and_taken_at_the_rear_axle():
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    # heading east at 1.5 m/s, reversing: moving west
    solution = _epoch(navigator, 1_000, yaw_ned=math.pi / 2, v_ned=(0.0, -1.5, 0.0))
    assert solution.velocity_body_mps == pytest.approx((-1.5, 0.0, 0.0), abs=1e-6)
    # turning left (ENU +z) at 0.2 rad/s: the INS 0.3 m ahead moves 0.06 m/s to the left
    turning = _epoch(navigator, 2_000, yaw_ned=math.pi / 2, v_ned=(0.06, 1.0, 0.0),
                     gyro_frd=(0.0, 0.0, -0.2))
    assert turning.angular_velocity == pytest.approx((0.0, 0.0, 0.2))
    assert turning.velocity_body_mps == pytest.approx((1.0, 0.0, 0.0), abs=1e-6)


def test_without_a_map_frame_there_is_no_map_pose_until_one_is_given():
    navigator = Navigator(LEVER_ARM_M)
    assert _epoch(navigator, 1_000).pose is None
    navigator.set_georeference(type(FIELD_FRAME)(0.0, 0.0, None))  # no CRS: still unknown
    assert _epoch(navigator, 2_000).pose is None
    navigator.set_georeference(FIELD_FRAME)
    assert _epoch(navigator, 3_000).pose is not None


def test_a_stale_gnss_fix_gives_no_rtk_and_a_stale_attitude_no_solution():
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME, timeout_s=0.5)
    assert _epoch(navigator, 1_000).rtk is RtkState.FIXED
    late = _epoch(navigator, 1_000 + 600_000, fix_type=None)  # last fix 0.6 s old
    assert late.rtk is RtkState.NONE and late.gnss_type is None
    nav = EkfNav(2_000_000, 0, 0, 0, 0, 0, 0, LAT, LON, 0, 0, 0, 0, 0, NOMINAL)
    assert navigator.update(nav) is None and navigator.without_attitude == 1


def test_the_device_clock_wrap_does_not_make_data_stale():
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    _epoch(navigator, (1 << 32) - 10_000)
    after_wrap = _epoch(navigator, 40_000, fix_type=None)  # 50 ms later, clock wrapped
    assert after_wrap is not None and after_wrap.rtk is RtkState.FIXED


def test_a_nav_epoch_is_placed_only_with_the_attitude_of_its_own_epoch():
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    assert _epoch(navigator, 1_000) is not None
    # the next epoch's EKF_QUAT was lost: the 50 ms old attitude would turn the lever arm
    nav = EkfNav(51_000, 0, 0, 0, 0, 0, 0, LAT, LON, 30.0, 25.0, 0, 0, 0, NOMINAL)
    assert navigator.update(nav) is None and navigator.without_attitude == 1


def test_an_imu_sample_waits_for_the_attitude_of_its_epoch_or_goes_without_it():
    navigator = Navigator(LEVER_ARM_M)
    quat = EkfQuat(1_000, 1.0, 0.0, 0.0, 0.0, .001, .002, .003, NOMINAL, 0, 0)
    assert navigator.update(ImuShort.of(1_000, 0x3FF, (0, 0, -9.8), (0, 0, -0.1), 30)) is None
    paired = navigator.update(quat)
    assert paired.attitude is not None and paired.angular_velocity == pytest.approx((0, 0, 0.1))
    assert paired.linear_acceleration == pytest.approx((0, 0, 9.8))  # FLU: +g up at rest
    # an IMU sample whose attitude never comes goes out without one when the next arrives
    assert navigator.update(ImuShort.of(6_000, 0x3FF, (0, 0, -9.8), (0, 0, 0), 30)) is None
    alone = navigator.update(ImuShort.of(11_000, 0x3FF, (0, 0, -9.8), (0, 0, 0), 30))
    assert alone.time_us == 6_000 and alone.attitude is None


def test_a_nav_epoch_without_a_fresh_imu_sample_is_dropped():
    navigator = Navigator(LEVER_ARM_M, georef=FIELD_FRAME)
    quat = EkfQuat(1_000, 1.0, 0.0, 0.0, 0.0, .001, .002, .003, NOMINAL, 0, 0)
    navigator.update(quat)
    nav = EkfNav(1_000, 0, 0, 0, 0, 0, 0, LAT, LON, 30.0, 25.0, 0, 0, 0, NOMINAL)
    assert navigator.update(nav) is None and navigator.without_imu == 1
