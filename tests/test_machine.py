"""The machine description: one file, loaded and checked, named by its digest."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from paddy.errors import ConfigError
from paddy.machine import (
    DEFAULT_MACHINE_FILE,
    HARROW,
    ROTARY,
    Implement,
    Ins,
    Machine,
    Throttle,
    Tractor,
    default_machine,
    load_machine,
)

ROOT = Path(__file__).resolve().parents[1]


def test_the_default_machine_is_the_dissertations_tx853():
    m = load_machine()
    assert m is default_machine() is load_machine("")  # read once
    t = m.tractor
    assert (t.wheelbase_m, t.min_turn_radius_m, t.mass_kg) == (2.2, 4.0, 3421.0)
    assert t.max_steer_rad == pytest.approx(math.radians(35.0))
    rotary, harrow = m.implement(ROTARY), m.implement(HARROW)
    assert (rotary.width_m, rotary.wings_width_m) == (2.2, None)
    assert (harrow.width_m, harrow.wings_width_m) == (2.4, 5.64)
    assert m.eps.can_bitrate_bps == 500_000


def test_the_wheel_angle_sensor_maps_0_v_to_100_deg_and_2_5_v_to_0_deg():
    sensor = default_machine().wheel_angle_sensor
    assert math.degrees(sensor.angle_rad(0.0)) == pytest.approx(100.0)
    assert math.degrees(sensor.angle_rad(2.5)) == pytest.approx(0.0)
    assert math.degrees(sensor.angle_rad(1.25)) == pytest.approx(50.0)
    assert sensor.volts_at(math.radians(35.0)) == pytest.approx(1.625)


def test_the_throttle_maps_0_to_idle_and_1_to_full_and_clamps_between():
    throttle = default_machine().throttle
    assert throttle.position_rad(0.0) == throttle.idle_rad
    assert throttle.position_rad(1.0) == pytest.approx(throttle.full_rad)
    assert throttle.position_rad(-0.5) == throttle.idle_rad
    assert throttle.position_rad(2.0) == pytest.approx(throttle.full_rad)
    for value in (0.0, 0.25, 0.5, 1.0):
        assert throttle.throttle_at(throttle.position_rad(value)) == pytest.approx(value)


def test_the_classes_carry_no_numbers_of_their_own():
    # the file is the one place the machine's numbers are written
    for cls in (Machine, Tractor, Implement, Throttle, Ins):
        with_defaults = [
            f.name for f in dataclasses.fields(cls)
            if f.default is not dataclasses.MISSING and f.default is not None
        ]
        assert with_defaults == [], cls.__name__


def test_the_bringup_machine_file_is_the_cores():
    bringup = ROOT / "paddy_bringup" / "config" / "machine.yaml"
    assert bringup.is_symlink() and not Path(bringup.readlink()).is_absolute()
    assert bringup.read_bytes() == DEFAULT_MACHINE_FILE.read_bytes()


def test_the_digest_names_the_values_not_the_way_the_file_is_written(tmp_path):
    plain = tmp_path / "plain.yaml"
    data = yaml.safe_load(DEFAULT_MACHINE_FILE.read_text())
    plain.write_text(yaml.safe_dump(data, sort_keys=True))  # no comments, another order
    machine = load_machine(plain)
    assert machine == default_machine()
    assert machine.digest == default_machine().digest
    assert len(machine.digest) == 64 and machine.short_digest == machine.digest[:12]


def test_any_changed_value_changes_the_digest(machine_file):
    other = load_machine(machine_file({"implements.harrow.offset_m": 1.71}))
    assert other.digest != default_machine().digest


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"tractor.wheelbase_m": None}, "missing tractor.wheelbase_m"),
        ({"tractor.wheelbase_m": "long"}, "tractor.wheelbase_m must be a number, got 'long'"),
        ({"tractor.wheelbase_m": True}, "tractor.wheelbase_m must be a number, got True"),
        ({"tractor.wheel_base": 2.2}, "unknown tractor.wheel_base"),
        ({"implements.rotary.colour": "red"}, "unknown implements.rotary.colour"),
        ({"implements.rotary": 2.2}, "implements.rotary must be a mapping, got 2.2"),
        ({"implements": {}}, "machine needs implements with distinct names, got []"),
        ({"tractor.max_steer_deg": 10.0}, "below what the steering allows"),
        ({"eps.can_bitrate_bps": 5e5}, "eps.can_bitrate_bps must be an integer, got 500000.0"),
        ({"wheel_angle_sensor.volts": [0.0]}, "wheel_angle_sensor.volts must be 2 numbers"),
        ({"wheel_angle_sensor.volts": [1.0, 1.0]}, "two distinct calibration points"),
        ({"name": ""}, "name must be a non-empty string"),
        ({"hitch_delay_s": -1.0}, "machine hitch_delay_s must be >= 0, got -1.0"),
        ({"throttle.full_deg": 90.0}, "throttle positions must be distinct and within 0..360"),
        ({"throttle.idle_deg": 400.0}, "throttle positions must be distinct and within 0..360"),
        ({"ins.lever_arm_m": [0.3, 0.0]}, "ins.lever_arm_m must be 3 numbers"),
    ],
)
def test_a_bad_machine_file_is_refused_with_one_line_naming_the_file(machine_file, changes,
                                                                     message):
    path = machine_file(changes)
    with pytest.raises(ConfigError) as error:
        load_machine(path)
    text = str(error.value)
    assert text.startswith(f"machine file {path}: ") and message in text
    assert "\n" not in text


@pytest.mark.parametrize(
    ("content", "message"), [(None, "cannot read it"), ("a: [", "not YAML"),
                             ("- 1\n- 2\n", "the file must be a mapping")],
)
def test_an_unreadable_file_is_refused_with_one_line(tmp_path, content, message):
    path = tmp_path / "machine.yaml"
    if content is not None:
        path.write_text(content)
    with pytest.raises(ConfigError, match=message) as error:
        load_machine(path)
    assert "\n" not in str(error.value)


def test_an_implement_the_machine_lacks_is_refused_naming_those_it_has():
    with pytest.raises(ConfigError, match="has no implement 'plank'; it has harrow, rotary"):
        default_machine().implement("plank")
