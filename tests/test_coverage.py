"""Traffic-intensity raster: areas, distinct passes, no pin-holes, outside sweeps."""

import math

import numpy as np
import pytest
from builders import rectangle

from paddy.coverage import CoverageRaster, travel_directions
from paddy.errors import ConfigError
from paddy.field import Field
from paddy.machine import HARROW, default_machine
from paddy.route import Route, SegmentKind, Waypoint

CELL = 0.05


@pytest.fixture
def field() -> Field:
    return rectangle(60.0, 40.0)


def straight(start, heading, length, *, steps=1):
    """Samples of a straight pass from `start` along `heading`."""
    direction = np.array([math.cos(heading), math.sin(heading)])
    return np.asarray(start, dtype=float) + np.linspace(0.0, length, steps + 1)[:, None] * direction


def cell_centres(raster: CoverageRaster) -> np.ndarray:
    cols = raster.x0 + (np.arange(raster.n_cols) + 0.5) * raster.cell_m
    rows = raster.y0 + (np.arange(raster.n_rows) + 0.5) * raster.cell_m
    gx, gy = np.meshgrid(cols, rows)
    return np.stack([gx, gy], axis=-1)


# --- areas ---------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("width", "length", "heading_deg"),
    [
        (2.2, 40.0, 0.0),  # along the rows
        (2.2, 30.0, 90.0),  # along the columns
        (2.4, 25.0, 30.0),  # oblique
        (5.64, 20.0, 137.0),  # harrow with wings unfolded, another quadrant
    ],
)
def test_straight_pass_covers_width_times_length_within_one_cell_row(
    field, width, length, heading_deg
):
    raster = CoverageRaster(field)
    heading = math.radians(heading_deg)
    start = np.array([30.0, 20.0]) - 0.5 * length * np.array([math.cos(heading), math.sin(heading)])
    raster.sweep(straight(start, heading, length), heading, width, True)
    report = raster.report()
    # one cell row along each side of the w x L rectangle: (L + w) * cell
    assert report.covered_m2 == pytest.approx(width * length, abs=(length + width) * CELL)
    assert report.max_intensity == 1
    assert report.outside_m2 == 0.0
    assert report.covered_m2 + report.skipped_m2 == pytest.approx(field.area_m2, abs=1e-6)


def test_arc_pass_covers_its_annulus_sector_once(field):
    raster = CoverageRaster(field)
    radius, width, sweep_angle = 8.0, 2.2, math.pi / 2
    angles = np.linspace(-math.pi / 2, -math.pi / 2 + sweep_angle, 40)
    centre = np.array([30.0, 20.0])
    xy = centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])
    raster.sweep(xy, angles + math.pi / 2, width, True)
    report = raster.report()
    # sector of the annulus R +- w/2: sweep_angle * R * w
    assert report.covered_m2 == pytest.approx(sweep_angle * radius * width, rel=0.01)
    assert report.max_intensity == 1


# --- distinct passes -----------------------------------------------------------------------

def test_two_overlapping_passes_give_intensity_two_on_the_overlap(field):
    raster = CoverageRaster(field)
    raster.sweep(straight((10.0, 10.0), 0.0, 40.0), 0.0, 2.2, True)
    raster.sweep(straight((50.0, 11.0), math.pi, 40.0), math.pi, 2.2, True)
    report = raster.report()
    # the strips y in [8.9, 11.1] and [9.9, 12.1] overlap over 1.2 m
    assert report.overlapped_m2 == pytest.approx(1.2 * 40.0, abs=2 * 40.0 * CELL)
    assert report.histogram[2] == pytest.approx(report.overlapped_m2)
    assert report.max_intensity == 2


@pytest.mark.parametrize("steps", [1, 7, 400, 4000])  # 4000 steps of 1 cm: below a cell
def test_one_pass_swept_with_many_small_steps_counts_once(field, steps):
    reference = CoverageRaster(field)
    reference.sweep(straight((10.0, 10.0), 0.3, 40.0), 0.3, 2.2, True)
    raster = CoverageRaster(field)
    raster.sweep(straight((10.0, 10.0), 0.3, 40.0, steps=steps), 0.3, 2.2, True)
    assert raster.report().max_intensity == 1
    assert np.array_equal(raster.intensity, reference.intensity)


def test_jittering_samples_within_one_pass_still_count_once(field):
    rng = np.random.default_rng(4242)
    xy = straight((10.0, 20.0), 0.0, 30.0, steps=600)  # 5 cm steps
    xy += rng.normal(0.0, 0.01, xy.shape)  # 1 cm noise: samples step back and sideways
    headings = rng.normal(0.0, math.radians(0.5), len(xy))
    raster = CoverageRaster(field)
    raster.sweep(xy, headings, 2.2, True)
    assert raster.report().max_intensity == 1


def test_position_jitter_at_a_standstill_does_not_start_a_new_pass(field):
    rng = np.random.default_rng(7)
    # stopped on a column of cell centres (x = 25.025), 5 mm position noise
    stop = np.full((300, 2), [25.025, 20.0]) + rng.normal(0.0, 0.005, (300, 2))
    xy = np.concatenate([straight((10.0, 20.0), 0.0, 15.025, steps=300), stop,
                         straight((25.025, 20.0), 0.0, 15.0, steps=300)])
    raster = CoverageRaster(field)
    raster.sweep(xy, 0.0, 2.2, True)
    assert raster.report().max_intensity == 1


@pytest.mark.parametrize(
    ("along", "expected"),
    [
        ([0.05, 0.05, -0.01, 0.05], [1, 1, 1, 1]),  # a 1 cm step back: jitter
        ([0.05, 0.05, -0.04, -0.04, -0.04], [1, 1, 1, -1, -1]),  # flips 5 cm behind the turn
        ([0.0, -0.01, -0.05, 0.02], [-1, -1, -1, -1]),  # starts in reverse
        ([0.0, 0.0], [1, 1]),  # never moves: forward
    ],
)
def test_travel_direction_flips_only_after_coming_back_one_cell(along, expected):
    assert travel_directions(np.array(along), CELL).tolist() == expected


def test_reversing_over_the_ground_just_covered_is_a_second_pass(field):
    forward = straight((10.0, 20.0), 0.0, 20.0)
    back = straight((30.0, 20.0), math.pi, 10.0)[1:]  # heading stays 0: driving in reverse
    raster = CoverageRaster(field)
    raster.sweep(np.concatenate([forward, back]), 0.0, 2.2, True)
    report = raster.report()
    assert report.max_intensity == 2
    assert report.histogram[2] == pytest.approx(10.0 * 2.2, abs=(10.0 + 2.2) * CELL)


def test_hitch_up_sweeps_nothing(field):
    raster = CoverageRaster(field)
    raster.sweep(straight((10.0, 10.0), 0.0, 40.0, steps=10), 0.0, 2.2, False)
    report = raster.report()
    assert report.covered_m2 == 0.0
    assert report.skipped_pct == pytest.approx(100.0)
    assert report.histogram == {0: pytest.approx(report.skipped_m2)}


def test_down_flag_applies_to_the_step_ending_at_its_sample(field):
    xy = straight((10.0, 10.0), 0.0, 30.0, steps=3)  # three 10 m steps
    raster = CoverageRaster(field)
    raster.sweep(xy, 0.0, 2.0, np.array([False, False, True, False]))  # only the middle step
    assert raster.report().covered_m2 == pytest.approx(10.0 * 2.0, abs=12.0 * CELL)


# --- outside the levee ---------------------------------------------------------------------

@pytest.mark.parametrize(
    ("start_x", "outside_length"),
    [
        (-2.0, 2.0),  # inside the raster's margin
        (-12.0, 12.0),  # beyond the margin: kept in the sparse set
    ],
)
def test_sweeping_outside_the_field_reports_outside_area(field, start_x, outside_length):
    raster = CoverageRaster(field)
    raster.sweep(straight((start_x, 20.0), 0.0, outside_length + 10.0), 0.0, 2.0, True)
    report = raster.report()
    assert report.outside_m2 == pytest.approx(outside_length * 2.0, abs=3 * 2.0 * CELL + 0.01)
    assert report.covered_m2 == pytest.approx(10.0 * 2.0, abs=12.0 * CELL)


# --- no pin-holes --------------------------------------------------------------------------

@pytest.mark.parametrize("heading_deg", [30.0, 45.0, 61.6])
@pytest.mark.parametrize("steps", [1, 500])  # one long step and 8 cm steps
def test_oblique_pass_has_no_pin_holes(field, heading_deg, steps):
    heading = math.radians(heading_deg)
    length, width = 30.0, 2.2
    start = np.array([20.0, 5.0])
    raster = CoverageRaster(field)
    raster.sweep(straight(start, heading, length, steps=steps), heading, width, True)
    rel = cell_centres(raster) - start
    along = rel[..., 0] * math.cos(heading) + rel[..., 1] * math.sin(heading)
    across = -rel[..., 0] * math.sin(heading) + rel[..., 1] * math.cos(heading)
    half = width / 2
    strictly_inside = (along > CELL) & (along < length - CELL) & (np.abs(across) < half - CELL)
    clearly_outside = (along < -CELL) | (along > length + CELL) | (np.abs(across) > half + CELL)
    assert np.all(raster.intensity[strictly_inside] == 1)
    assert np.all(raster.intensity[clearly_outside] == 0)


# --- routes ---------------------------------------------------------------------------------

def test_sweep_route_uses_the_wings_width_and_the_hitch_of_each_segment(field):
    def wp(x, *, hitch, wings):
        return Waypoint(x=x, y=20.0, heading=0.0, kind=SegmentKind.INNER_TRACK, hitch=hitch,
                        wings=wings)

    route = Route((
        wp(5.0, hitch=False, wings=False),
        wp(15.0, hitch=True, wings=False),  # 10 m folded: 2.4 m
        wp(25.0, hitch=False, wings=False),  # raised
        wp(35.0, hitch=True, wings=True),  # 10 m, wings unfolding from 2.4 to 5.64 m
        wp(45.0, hitch=True, wings=True),  # 10 m unfolded: 5.64 m
    ))
    raster = CoverageRaster(field)
    raster.sweep_route(route, default_machine().implement(HARROW))
    # 10 * 2.4 + 10 * (2.4 + 5.64) / 2 + 10 * 5.64
    expected = 24.0 + 40.2 + 56.4
    assert raster.report().covered_m2 == pytest.approx(expected, abs=40.0 * CELL)


def test_full_sweep_covers_the_field_and_the_histogram_adds_up(field):
    raster = CoverageRaster(field)
    for y in np.arange(1.0, 40.0, 1.9):  # 2 m passes, 0.1 m overlap
        raster.sweep(straight((-1.0, y), 0.0, 62.0), 0.0, 2.0, True)
    report = raster.report()
    assert report.covered_pct == pytest.approx(100.0)
    assert sum(report.histogram.values()) == pytest.approx(report.covered_m2 + report.skipped_m2)
    assert report.overlapped_m2 == pytest.approx(20 * 0.1 * 60.0, rel=0.05)
    assert report.outside_m2 > 0.0  # the passes start and end 1 m beyond the levee
    assert report.as_dict()["histogram"]["1"] == pytest.approx(report.histogram[1], abs=1e-3)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"cell_m": 0.0}, "cell_m must be positive"),
        ({"margin_m": -1.0}, "margin_m must be >= 0"),
        ({"chunk_m": 0.01}, "chunk_m 0.01 must be at least two cells"),
    ],
)
def test_impossible_raster_options_are_refused(field, options, message):
    with pytest.raises(ConfigError, match=message):
        CoverageRaster(field, **options)


@pytest.mark.parametrize(
    ("headings", "widths", "message"),
    [
        (np.zeros(3), 2.2, "one value per sample \\(4\\)"),
        (np.array([0.0, np.nan, 0.0, 0.0]), 2.2, "sweep sample 1 is not finite"),
        (0.0, np.array([2.2, 2.2, 2.2, np.inf]), "sweep sample 3 is not finite"),
    ],
)
def test_malformed_sweep_samples_are_refused(field, headings, widths, message):
    raster = CoverageRaster(field)
    with pytest.raises(ConfigError, match=message):
        raster.sweep(straight((10.0, 10.0), 0.0, 30.0, steps=3), headings, widths, True)
