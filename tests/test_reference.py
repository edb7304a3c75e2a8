"""Reference path: projection, heading, curvature, lane-change blend."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.reference import ReferencePath, blend, resample


def test_projection_on_a_straight_path():
    path = ReferencePath(np.array([[0.0, 0.0], [50.0, 0.0]]))
    pr = path.project(20.0, 1.5)
    assert pr.s_m == pytest.approx(20.0) and pr.e_y_m == pytest.approx(1.5)
    assert pr.psi_rad == pytest.approx(0.0) and pr.kappa_per_m == pytest.approx(0.0)
    assert path.project(20.0, -2.0, hint=pr.index).e_y_m == pytest.approx(-2.0)  # right is negative


def test_projection_on_a_circle_gives_heading_and_curvature():
    r = 30.0
    ang = np.linspace(0, math.pi / 2, 200)
    path = ReferencePath(np.column_stack([r * np.cos(ang), r * np.sin(ang)]))
    a = math.pi / 4
    pr = path.project((r - 1.0) * math.cos(a), (r - 1.0) * math.sin(a))  # 1 m inside: left of the path
    assert pr.e_y_m == pytest.approx(1.0, abs=2e-3)  # chord sagitta of 0.5 m segments: 1 mm
    assert pr.psi_rad == pytest.approx(a + math.pi / 2, abs=1e-3)
    assert pr.kappa_per_m == pytest.approx(1.0 / r, rel=1e-2)
    assert pr.s_m == pytest.approx(r * a, rel=1e-3)


def test_hinted_search_walks_to_the_nearest_segment():
    path = ReferencePath(np.array([[0.0, 0.0], [100.0, 0.0]]))
    full = path.project(73.2, 0.4)
    walked = path.project(73.2, 0.4, hint=0)
    assert walked.index == full.index and walked.s_m == pytest.approx(full.s_m)


def test_lane_change_blend_starts_and_ends_on_the_lanes():
    a = np.array([[0.0, 0.0], [200.0, 0.0]])
    b = np.array([[0.0, 3.2], [200.0, 3.2]])
    pts = blend(a, b, 50.0, 40.0)
    y = np.interp([10.0, 50.0, 70.0, 90.0, 150.0], pts[:, 0], pts[:, 1])
    assert y == pytest.approx([0.0, 0.0, 1.6, 3.2, 3.2], abs=1e-9)


def test_resample_spacing():
    pts = resample(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]), 0.5)
    d = np.hypot(*np.diff(pts, axis=0).T)
    assert d.max() <= 0.5 + 1e-9 and len(pts) == 41


def test_a_right_turn_has_the_curvature_of_a_left_turn():
    """A quarter circle of radius 10 m driven clockwise (a right turn) and anticlockwise: both have a
    largest curvature of 1/10 per metre (the magnitude: the turn-speed check of a route uses it, and a
    signed one made every right turn straight to it)."""
    th = np.linspace(math.pi / 2, 0.0, 400)
    right = ReferencePath(np.c_[10.0 * np.cos(th), 10.0 * np.sin(th)])
    left = ReferencePath(np.c_[10.0 * np.cos(th[::-1]), 10.0 * np.sin(th[::-1])])
    assert right.max_curvature(5.0) == pytest.approx(0.1, rel=1e-3)
    assert left.max_curvature(5.0) == pytest.approx(0.1, rel=1e-3)


def test_a_blend_between_lanes_of_different_lengths_ends_on_the_second():
    """From a 100 m lane to a parallel 105 m one 3.2 m to the left, changing between 20 and 40 m: the
    path ends at the second lane's end, (105, 3.2), and follows it after the change."""
    a = np.array([(0.0, 0.0), (100.0, 0.0)])
    b = np.array([(0.0, 3.2), (105.0, 3.2)])
    pts = blend(a, b, 20.0, 40.0)
    assert pts[-1] == pytest.approx((105.0, 3.2))
    after = pts[pts[:, 0] > 65.0]
    assert np.allclose(after[:, 1], 3.2)
