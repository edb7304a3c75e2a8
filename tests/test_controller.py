"""The QP of eq. (25) through PIQP: constraints hold when solved, the fallback when not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import barriers
from cosim.controller import Controller, Gains, Obstacle, Tracker, max_margin_steer
from cosim.reference import ReferencePath
from cosim.vehicle import State, VehicleParams, coefficients, rk4_step

P = VehicleParams()
V = 10.0
C = coefficients(P, V)


def controller(kind: str = "hoclf-hocbf", **gains) -> Controller:
    return Controller(kind, Gains(**gains), C, V)


def test_unknown_controller_is_rejected():
    with pytest.raises(ValueError, match="unknown controller"):
        controller("pid")


def test_solution_meets_every_row():
    g = Gains()
    ctl = controller()
    s = State(0.0, 0.0, 0.0, 0.2, 0.02)
    track = barriers.cross_track(s, C, V, 0.2, 0.0, 0.0)
    hs = ctl.barrier_terms(s, [Obstacle(25.0, 1.0, 0.0, 0.0, 0.0, 0.0, 3.5), Obstacle(30.0, -3.0, -2, 0, 0, 0, 3.0)])
    cmd = ctl.step(s, track, hs)
    assert cmd.status == "solved" and not cmd.fallback
    assert abs(cmd.steer_rad) <= g.steer_max_rad
    clf = track.lf2 + track.lglf * cmd.steer_rad + g.clf_a1 * track.d1 + g.clf_a2 * track.value
    assert clf <= cmd.slack + 1e-5
    for h in hs:
        assert h.lf2 + h.lglf * cmd.steer_rad + g.cbf_a3 * h.d1 + g.cbf_a4 * h.value >= -1e-5
    assert cmd.solve_us > 0


def test_tracking_only_ignores_obstacles_and_steers_back():
    ctl = controller("hoclf")
    assert not ctl.use_barriers
    s = State(0.0, 0.0, 0.0, 1.0, 0.0)  # 1 m left of the x-axis path
    cmd = ctl.step(s, barriers.cross_track(s, C, V, 1.0, 0.0, 0.0), [])
    assert cmd.status == "solved" and cmd.steer_rad < 0  # steer right, towards the path


def test_infeasible_barriers_use_the_max_margin_fallback():
    # two obstacles demanding opposite steer beyond the limit: no steer satisfies both
    ctl = controller(steer_max_rad=0.1)
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    track = barriers.cross_track(s, C, V, 0.0, 0.0, 0.0)
    hs = ctl.barrier_terms(s, [Obstacle(6.0, 1.2, 0, 0, 0, 0, 3.0), Obstacle(6.0, -1.2, 0, 0, 0, 0, 3.0)])
    cmd = ctl.step(s, track, hs)
    assert cmd.fallback and cmd.status == "infeasible" and math.isnan(cmd.slack)
    a = [-h.lglf for h in hs]
    b = [h.lf2 + 3.0 * h.d1 + 2.25 * h.value for h in hs]
    best = max(min(bi - ai * d for ai, bi in zip(a, b, strict=True)) for d in np.linspace(-0.1, 0.1, 2001))
    assert min(bi - ai * cmd.steer_rad for ai, bi in zip(a, b, strict=True)) >= best - 1e-9


def test_max_margin_steer_finds_the_crossing():
    # rows: d <= 0.2 (margin 0.2 - d) and -d <= 0.1 (margin 0.1 + d): best at d = 0.05
    assert max_margin_steer([1.0, -1.0], [0.2, 0.1], 0.5) == pytest.approx(0.05)
    assert max_margin_steer([1.0], [0.2], 0.5) == pytest.approx(-0.5)
    assert max_margin_steer([0.0], [-1.0], 0.5) == pytest.approx(0.5)  # ties go left


def test_tracker_kinds():
    path = ReferencePath(np.array([[0.0, 0.0], [100.0, 0.0]]))
    s = State(0.0, 0.0, 10.0, 0.5, 0.0)
    ct = Tracker(path, "cross_track", 5.0, None)(s, C, V, -1)
    assert ct.lateral_error_m == pytest.approx(0.5) and ct.terms.value == pytest.approx(0.25)
    la = Tracker(path, "lookahead", 5.0, None)(s, C, V, -1)
    assert la.terms.value == pytest.approx(5.0**2 + 0.5**2)
    gl = Tracker(path, "goal", 5.0, (40.0, 0.5))(s, C, V, -1)
    assert gl.goal_distance_m == pytest.approx(30.0)
    with pytest.raises(ValueError, match="goal"):
        Tracker(path, "goal", 5.0, None)


def test_barrier_holds_in_closed_loop_against_a_crossing_obstacle():
    """Pure-Python loop (no SUMO): h >= 0 at every solved tick while an obstacle crosses the path."""
    path = ReferencePath(np.array([[0.0, 0.0], [300.0, 0.0]]))
    ctl, tr = controller(), Tracker(path, "cross_track", 5.0, None)
    s, hint = State(0.0, 0.0, 0.0, 0.0, 0.0), -1
    hmin = math.inf
    for k in range(600):
        t = k * 0.01
        ob = Obstacle(40.0, -8.0 + 2.0 * t, 0.0, 2.0, 0.0, 0.0, 3.5)
        tk = tr(s, C, V, hint)
        hint = tk.hint
        hs = ctl.barrier_terms(s, [ob])
        cmd = ctl.step(s, tk.terms, hs)
        if cmd.status == "solved":
            hmin = min(hmin, hs[0].value)
        s = rk4_step(s, cmd.steer_rad, C, V, 0.01)
    assert hmin >= 0.0
