"""Entry-exit drivable geometry: Dubins words of radius R and their sampled rear-axle poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paddy.geometry.arcs import arc_radii
from paddy.planning.entry_exit.config import Pose2D
from paddy.planning.entry_exit.drivable import SAMPLE_STEP_M, Piece, dubins_words, sample_pieces

ORIGIN = Pose2D(0.0, 0.0, 0.0)


@pytest.mark.parametrize(("goal", "shortest_m"), [
    (Pose2D(10.0, 0.0, 0.0), 10.0),  # straight ahead: LSL / RSR with empty arcs
    (Pose2D(4.0, 4.0, math.pi / 2), 2.0 * math.pi),  # a quarter circle left: pi R / 2
    (Pose2D(0.0, -8.0, math.pi), 4.0 * math.pi),  # a U-turn right: pi R
    # an S, LSR: arcs of 30 deg and a straight s with 2R(1 - cos) + s sin = 8,
    # 2R sin + s cos = 16, so sin = 1/2 and s = 8 sqrt(3)
    (Pose2D(16.0, 8.0, 0.0), 2.0 * 4.0 * math.pi / 6.0 + 8.0 * math.sqrt(3.0)),
])
def test_dubins_words_reach_the_goal_shortest_first(goal, shortest_m):
    words = dubins_words(ORIGIN, goal, 4.0)
    lengths = [sum(piece.length_m for piece in word) for word in words]
    assert lengths == sorted(lengths)
    for word in words:
        poses, owner = sample_pieces(ORIGIN, word, 4.0)
        assert poses[-1, :2] == pytest.approx([goal.x, goal.y], abs=1e-9)
        assert math.remainder(poses[-1, 2] - goal.yaw, math.tau) == pytest.approx(0.0, abs=1e-9)
        assert np.hypot(*np.diff(poses[:, :2], axis=0).T).max() <= SAMPLE_STEP_M + 1e-9
        assert owner[0] == -1 and np.all(np.diff(owner) >= 0)
    assert lengths[0] == pytest.approx(shortest_m, rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_every_dubins_word_closes_and_keeps_its_arcs_at_radius_r(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        a = Pose2D(*rng.uniform(-15.0, 15.0, 2), rng.uniform(-math.pi, math.pi))
        b = Pose2D(*rng.uniform(-15.0, 15.0, 2), rng.uniform(-math.pi, math.pi))
        for word in dubins_words(a, b, 4.0):
            poses, owner = sample_pieces(a, word, 4.0)
            assert np.hypot(poses[-1, 0] - b.x, poses[-1, 1] - b.y) < 1e-6
            letters = np.array([piece.letter for piece in word])[owner[1:]]
            # on an arc, three consecutive samples lie on a circle of radius R
            same = (letters[:-1] == letters[1:]) & np.isin(letters[1:], ["L", "R"])
            radii = arc_radii(poses[:, :2])[same]
            assert radii == pytest.approx(np.full(len(radii), 4.0), rel=1e-6)


def test_an_arc_with_its_own_radius_is_sampled_on_that_radius():
    poses, owner = sample_pieces(ORIGIN, [Piece("L", 8.0, 40.0), Piece("R", 2.0)], 4.0)
    arc = poses[owner == 0]
    assert arc[-1] == pytest.approx([40.0 * math.sin(0.2), 40.0 * (1.0 - math.cos(0.2)), 0.2])
    assert np.hypot(arc[:, 0], arc[:, 1] - 40.0) == pytest.approx(np.full(len(arc), 40.0))
    assert poses[-1, 2] == pytest.approx(0.2 - 0.5)  # the next arc on the path's R = 4 m


def test_reverse_pieces_drive_backward_along_the_yaw():
    poses, _ = sample_pieces(ORIGIN, [Piece("B", 1.0), Piece("A", 0.5)], 4.0)
    assert poses[:, 0] == pytest.approx([0.0, -0.25, -0.5, -0.75, -1.0, -0.75, -0.5])
    assert poses[:, 2] == pytest.approx(np.zeros(7))
