"""The QPs through PIQP: rows hold when solved, limits always, the relaxed fallback when infeasible."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim import barriers, qp
from cosim.barriers import Circle
from cosim.config import Gains, Limits, VehicleParams
from cosim.controller import DESIGNS, Controller, max_margin_steer
from cosim.reference import ReferencePath
from cosim.tracking import ClfRow, Tracker
from cosim.tyres import Tyres
from cosim.vehicle import Rates, State, VariableSpeed, coefficients, lateral_accel, rates, rk4_step

P = VehicleParams()
V = 10.0
C = coefficients(P, V)
DT = 0.01
PATH = ReferencePath(np.array([[0.0, 0.0], [300.0, 0.0]]))


def controller(kind: str = "hoclf-hocbf", limits: Limits | None = None, **gains) -> Controller:
    return Controller(DESIGNS[kind], Gains(**gains), limits or Limits(), DT)


def track(s: State, v: float = V, accel: bool = False, kind: str = "sliding") -> ClfRow:
    rt = rates(s, coefficients(P, v), v, P, False)
    return Tracker(PATH, kind, 5.0, None, Gains())(s, v, rt, accel).row


def terms(s: State, v: float, rt, obstacles: list[Circle], accel: bool = False) -> list[barriers.Terms]:
    return [barriers.circle_rates(s, v, rt, accel, o, o.radius) for o in obstacles]


def test_solution_meets_every_row():
    g, lim = Gains(), Limits()
    ctl = controller()
    s = State(0.0, 0.0, 0.0, 0.2, 0.02)
    rt = rates(s, C, V, P, False)
    obs = [Circle(25.0, 1.0, 0.0, 0.0, 0.0, 0.0, 3.5), Circle(30.0, -3.0, -2, 0, 0, 0, 3.0)]
    hs = terms(s, V, rt, obs)
    row = track(s)
    cmd = ctl.step(V, rt, row, hs, [])
    assert cmd.status == "solved" and not cmd.relaxed and not cmd.fallback
    assert abs(cmd.steer_rad) <= lim.steer_rate_max_radps * DT + 1e-12  # from 0, one tick of rate
    assert row.gd * cmd.steer_rad <= row.b + cmd.slack + 1e-5
    for h in hs:
        assert h.lf2 + h.lglf * cmd.steer_rad + g.cbf_a3 * h.d1 + g.cbf_a4 * h.value >= -1e-5
    assert cmd.solve_us > 0


def test_tracking_only_steers_back_towards_the_path():
    ctl = controller("hoclf")
    s = State(0.0, 0.0, 0.0, 1.0, 0.0)  # 1 m left of the x-axis path
    cmd = ctl.step(V, rates(s, C, V, P, False), track(s), [], [])
    assert cmd.status == "solved" and cmd.steer_rad < 0  # steer right, towards the path


@pytest.mark.parametrize("kind", ["hoclf", "hoclf-hocbf", "hoclf-hocbf-brake"])
def test_steer_angle_rate_and_lateral_acceleration_limits_hold(kind):
    lim = Limits(steer_max_rad=0.3, steer_rate_max_radps=0.5, friction_mu=0.4)
    ctl = controller(kind, lim)
    s, v = State(0.0, 0.0, 0.0, 4.0, 0.0), 15.0  # far off the path: the HOCLF asks for a lot
    c = coefficients(P, v)
    prev = 0.0
    for _ in range(300):
        rt = rates(s, c, v, P, False)
        cmd = ctl.step(v, rt, track(s, v, ctl.accel_input), [], [], v)
        assert abs(cmd.steer_rad) <= lim.steer_max_rad
        assert abs(cmd.steer_rad - prev) <= lim.steer_rate_max_radps * DT + 1e-12
        assert abs(lateral_accel(rt, v, cmd.steer_rad, cmd.accel_mps2)) <= lim.lat_accel_max_mps2 + 1e-4
        prev = cmd.steer_rad
        if ctl.accel_input:
            s, v, _ = VariableSpeed(P, 3.0, Tyres(P, 0.9)).step(s, v, cmd.steer_rad, cmd.accel_mps2, DT)
            c = coefficients(P, v)
        else:
            s = rk4_step(s, cmd.steer_rad, c, v, DT)
    assert abs(s.y) < 4.0  # and it still made progress back to the path


def test_acceleration_limits_and_no_reversing():
    lim = Limits(accel_max_mps2=1.5, decel_max_mps2=6.0)
    ctl = controller("hoclf-hocbf-brake", lim)
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    rt = rates(s, C, V, P, False)
    # desired speed far above: accelerate at most 1.5
    assert ctl.step(V, rt, track(s, V, True), [], [], 30.0).accel_mps2 == pytest.approx(1.5, abs=1e-6)
    # an obstacle just ahead: brake, at most 6
    hs = terms(s, V, rt, [Circle(12.0, 0.0, 0, 0, 0, 0, 3.0)], True)
    cmd = ctl.step(V, rt, track(s, V, True), hs, [], V)
    assert -6.0 - 1e-9 <= cmd.accel_mps2 < 0.0
    # almost stopped: no deceleration beyond v / dt
    cmd = ctl.step(0.02, rates(s, C, 0.02, P, True), track(s, 0.02, True), hs, [], V)
    assert cmd.accel_mps2 >= -0.02 / DT - 1e-9


def test_infeasible_hard_qp_uses_the_relaxed_one():
    # two obstacles demanding opposite steer beyond the limit: no steer satisfies both
    ctl = controller(limits=Limits(steer_max_rad=0.1))
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    rt = rates(s, C, V, P, False)
    hs = terms(s, V, rt, [Circle(6.0, 1.2, 0, 0, 0, 0, 3.0), Circle(6.0, -1.2, 0, 0, 0, 0, 3.0)])
    cmd = ctl.step(V, rt, track(s), hs, [])
    assert cmd.relaxed and cmd.status == "relaxed" and not cmd.fallback
    assert math.isfinite(cmd.steer_rad)


def test_a_relaxed_qp_piqp_stops_on_is_solved_again_rescaled():
    """A relaxed QP of dynamic_obstacle (t = 0.57 s, the paper's controller): steer interval [0.224, 0.240]
    rad, one circle barrier whose violation shrinks as the steer grows. Its weights span 2e-2 ... 2e6 and
    PIQP stops at max_iter on it; the retry with the cost divided by 2e6 solves it. The optimum is the
    interval's upper end (each 1e-3 rad less costs 1e6 (2 xi 0.066) ~ 1e4 in the barrier slack)."""
    ctl = controller()
    v = 12.0
    ctl.steer_prev_rad = 0.2320086278239927  # the steer interval is prev +- 0.008 rad
    k, f = 24.126984126984127, -0.283463104910858  # v theta' = f + k delta; the friction rows' bounds
    rt = Rates(f / v, k / v, 0.0)
    track_row = ClfRow(34.43673114322904, 0.0, -1.5431823085437055)
    bar = barriers.Terms(0.0, 0.0, -90.44447323033262, 65.9851608149773)  # -lglf delta <= lf2
    cmd = ctl.step(v, rt, track_row, [bar], [])
    assert not cmd.fallback and cmd.relaxed
    assert cmd.steer_rad == pytest.approx(0.2400086278239927, abs=1e-6)
    # the status says which solve it was: "relaxed_retry" exactly when PIQP failed on the unscaled QP
    ws = ctl._workspace(1, 1, 0)
    first = ws.solve()
    assert cmd.status == ("relaxed" if first.status == qp.SOLVED else "relaxed_retry")
    assert first.status == qp.BUILD.PIQP_MAX_ITER_REACHED  # PIQP 0.7's plain build: the case this guards


@pytest.mark.parametrize("kind", ["hoclf", "hoclf-hocbf", "hoclf-hocbf-brake"])
def test_an_infeasible_qp_without_barrier_rows_takes_the_last_resort(kind):
    # 20 m/s^2 of drift: no steer within one tick's rate limit keeps |v theta'| within friction, and
    # there is no barrier row to relax (no slack, no retry): the last resort, and nothing raises
    ctl = controller(kind)
    cmd = ctl.step(10.0, Rates(2.0, 2.4, 0.0), ClfRow(1.0, 0.0, 0.0), [], [], 10.0)
    assert cmd.fallback and cmd.relaxed and cmd.status != "relaxed_retry"
    assert math.isfinite(cmd.steer_rad) and abs(cmd.steer_rad) <= ctl.limits.steer_rate_max_radps * DT + 1e-12


@pytest.mark.parametrize("kind", ["hoclf-hocbf", "hoclf-hocbf-brake"])
@pytest.mark.parametrize(
    "bad", ["barrier value", "barrier steer term", "heading-rate terms", "tracking row", "barrier at PIQP's infinity"]
)
def test_nonfinite_qp_data_is_never_solved(kind, bad):
    # PIQP returns a QP with a NaN bound as solved, and min/max pass a NaN over: the data is checked first.
    # A bound at 1e30 or beyond is no bound to PIQP: it would solve without the barrier row
    accel = kind.endswith("brake")
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    rt = rates(s, C, V, P, False)
    row = track(s, V, accel)
    (h,) = terms(s, V, rt, [Circle(30.0, 8.0, 0, 0, 0, 0, 2.0)], accel)
    assert controller(kind).step(V, rt, row, [h], [], V).status == "solved"  # the same tick, finite
    if bad == "barrier value":
        h = h._replace(value=math.nan)
    elif bad == "barrier steer term":
        h = h._replace(lglf=math.inf)
    elif bad == "heading-rate terms":
        rt = rt._replace(thf=math.nan)
    elif bad == "barrier at PIQP's infinity":
        h = h._replace(value=-qp.PIQP_INFINITY)
    else:
        row = row._replace(b=math.nan)
    ctl = controller(kind)
    ctl.steer_prev_rad = 0.05
    cmd = ctl.step(V, rt, row, [h], [], V)
    assert cmd.status == "nonfinite_data" and cmd.fallback and cmd.relaxed and cmd.solve_us == 0.0
    assert cmd.steer_rad == 0.05  # the last steer (within the rate limit of itself)
    assert cmd.accel_mps2 == (-ctl.limits.decel_max_mps2 if accel else 0.0)  # full braking


def test_braking_controller_brakes_hard_when_relaxed():
    lim = Limits()
    ctl = controller("hoclf-hocbf-brake", lim)
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    rt = rates(s, C, V, P, False)
    # 0.1 m outside the circle at 10 m/s: stopping in time needs 13 m/s^2, more than the limit
    hs = terms(s, V, rt, [Circle(6.0, 0.0, 0, 0, 0, 0, 5.9)], True)
    cmd = ctl.step(V, rt, track(s, V, True), hs, [], V)
    assert cmd.relaxed and cmd.accel_mps2 == pytest.approx(-lim.decel_max_mps2, abs=1e-4)


@pytest.mark.parametrize("mu", [0.9, 0.5, 0.1])
def test_braking_is_limited_by_the_road_friction(mu):
    """The hard braking of a relaxed tick asks at most ``mu g`` of the road (8 m/s^2 of the brakes on dry
    asphalt, 0.98 m/s^2 on ice at mu = 0.1): the tyres give no more, and a run on ice must show it."""
    lim = Limits(friction_mu=mu)
    ctl = controller("hoclf-hocbf-brake", lim)
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    rt = rates(s, C, V, P, False)
    hs = terms(s, V, rt, [Circle(6.0, 0.0, 0, 0, 0, 0, 5.9)], True)
    cmd = ctl.step(V, rt, track(s, V, True), hs, [], V)
    expected = min(lim.decel_max_mps2, mu * 9.81)
    assert cmd.relaxed and cmd.accel_mps2 == pytest.approx(-expected, abs=1e-3)
    assert lim.decel_limit_mps2 == pytest.approx(expected, abs=1e-3)


def test_a_relaxed_braking_tick_brakes_at_the_limit_where_braking_eases_nothing():
    """A violated barrier row that neither the steer nor the acceleration changes (lglf = lga = 0): the
    relaxed QP still brakes at the limit (its linear cost on a), never speeds up."""
    lim = Limits()
    ctl = controller("hoclf-hocbf-brake", lim)
    row = barriers.Terms(-1.0, -2.0, 0.0, 0.0, 0.0)
    cmd = ctl.step(V, Rates(0.0, 5.0, 0.0), ClfRow(0.0, 0.0, 1.0), [row], [], V)
    assert cmd.relaxed and cmd.accel_mps2 == pytest.approx(ctl.accel_interval(V)[0], abs=1e-4)


def test_the_relaxed_retry_finds_the_same_minimiser():
    """The retry solves the relaxed QP again with its whole cost (P and c) divided by its largest weight:
    the same steer and acceleration, to within PIQP's tolerance at that scale."""
    ctl = controller("hoclf-hocbf-brake")
    row = barriers.Terms(-1.0, -2.0, 0.0, 0.0, 0.0)
    assert ctl.step(V, Rates(0.0, 5.0, 0.0), ClfRow(0.0, 0.0, 1.0), [row], [], V).relaxed
    ws = ctl._workspace(1, 1, 0)
    first, retry = ws.solve(), ws.solve_retry()
    assert first.status == retry.status == qp.SOLVED
    steer, accel = ws.layout.steer_col, ws.layout.accel_col
    assert retry.x[steer] == pytest.approx(first.x[steer], abs=1e-3)  # [rad]; the rate limit is 8e-3 a tick
    assert retry.x[accel] == pytest.approx(first.x[accel], abs=1e-3)  # [m/s^2]


def test_the_last_resort_steers_for_the_widest_margin_at_its_braking():
    """The last resort brakes fully and takes the steer (within rate and friction limits) whose smallest
    barrier margin ``b - a_steer delta - a_accel accel`` is the largest, at that braking: here braking
    eases the second row by 40, so only the first (delta <= 0) is left to widen, by steering right."""
    ctl = controller("hoclf-hocbf-brake")
    rt = Rates(0.0, 1.0, 0.0)
    bars = qp.Rows([1.0, -1.0], [0.0, 5.0], [0.0, -0.5])
    accel, steer = ctl.accel_interval(V)[0], ctl.steer_interval()  # before the call moves the steer
    lo, hi = ctl._friction_interval(V, rt, accel, steer)
    cmd = ctl._last_resort(V, rt, steer, bars, "max_iter", 0.0)
    assert cmd.fallback and cmd.accel_mps2 == accel

    def margin(d: float) -> float:
        return min(b - a * d - c * accel for a, c, b in zip(bars.steer, bars.accel, bars.bound, strict=True))

    grid = [lo + (hi - lo) * i / 200 for i in range(201)]
    assert lo <= cmd.steer_rad <= hi and margin(cmd.steer_rad) >= max(map(margin, grid)) - 1e-12
    assert cmd.steer_rad == pytest.approx(lo)


def test_max_margin_steer_finds_the_crossing():
    # rows: d <= 0.2 (margin 0.2 - d) and -d <= 0.1 (margin 0.1 + d): best at d = 0.05
    assert max_margin_steer([1.0, -1.0], [0.2, 0.1], -0.5, 0.5) == pytest.approx(0.05)
    assert max_margin_steer([1.0], [0.2], -0.5, 0.5) == pytest.approx(-0.5)
    assert max_margin_steer([0.0], [-1.0], -0.5, 0.5) == pytest.approx(0.5)  # ties go left


def test_tracker_kinds():
    s = State(0.0, 0.0, 10.0, 0.5, 0.0)
    rt = rates(s, C, V, P, False)
    for kind, value in (("sliding", 0.25), ("cross_track", 0.25), ("lookahead", 5.0**2 + 0.5**2)):
        tk = Tracker(PATH, kind, 5.0, None, Gains())(s, V, rt, False)
        assert tk.lateral_error_m == pytest.approx(0.5) and tk.value == pytest.approx(value)
        # path tracking: the goal is the path's end, 300 m along (final_goal_distance_m of every such run)
        assert tk.goal_distance_m == pytest.approx(math.hypot(PATH.length_m - 10.0, 0.5))
    gl = Tracker(PATH, "goal", 5.0, (40.0, 0.5), Gains())(s, V, rt, False)
    assert gl.goal_distance_m == pytest.approx(30.0)
    with pytest.raises(ValueError, match="goal"):
        Tracker(PATH, "goal", 5.0, None, Gains())


def test_barrier_holds_in_closed_loop_against_a_crossing_obstacle():
    """Pure-Python loop (no SUMO): h >= 0 at every solved tick while an obstacle crosses the path."""
    ctl, tr = controller(), Tracker(PATH, "sliding", 5.0, None, Gains())
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    hmin = math.inf
    for k in range(600):
        t = k * DT
        rt = rates(s, C, V, P, False)
        ob = Circle(40.0, -8.0 + 2.0 * t, 0.0, 2.0, 0.0, 0.0, 3.5)
        tk = tr(s, V, rt, False)
        hs = terms(s, V, rt, [ob])
        cmd = ctl.step(V, rt, tk.row, hs, [])
        if cmd.status == "solved":
            hmin = min(hmin, hs[0].value)
        s = rk4_step(s, cmd.steer_rad, C, V, DT)
    assert hmin >= 0.0


def test_road_edge_barrier_keeps_the_ego_between_the_edges():
    """A goal far to the left pulls the ego towards the edge; the road barrier stops it at the edge."""
    ctl = controller("hoclf-hocbf-brake")
    tr = Tracker(PATH, "goal", 5.0, (200.0, 30.0), Gains(clf_a1=1.0, clf_a2=0.5))
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), V
    left, right = 3.0, -3.0
    ys = []
    for _ in range(1500):
        rt = rates(s, coefficients(P, max(v, 3.0)), v, P, v < 3.0)
        tk = tr(s, v, rt, True)
        rows = list(barriers.road_edges(tk.lat, left, right))
        cmd = ctl.step(v, rt, tk.row, [], rows, V)
        s, v, _ = VariableSpeed(P, 3.0, Tyres(P, 0.9)).step(s, v, cmd.steer_rad, cmd.accel_mps2, DT)
        ys.append(s.y)
    # it went to the edge, not past it (but for the discrete-time overshoot of a 0.01 s tick)
    assert left - 0.5 < max(ys) <= left + 0.01


def test_qp_layout_names_every_block():
    from cosim import qp

    lay = qp.controller_layout(True, 3, 3)
    assert [lay.col[n] for n in ("steer", "accel", "track_slack", "speed_slack", "relax")] == [
        slice(0, 1), slice(1, 2), slice(2, 3), slice(3, 4), slice(4, 7)
    ]  # fmt: skip
    assert lay.row["barriers"] == slice(8, 11) and lay.row["relax_nonneg"] == slice(11, 14)
    assert (lay.n_rows, lay.n_cols) == (14, 7)
    steer_only = qp.controller_layout(False, 2, 0)
    assert steer_only.rows("accel") == 0 and steer_only.row["barriers"] == slice(5, 7)
    # the braking controller's workspace: every slack sits where the layout says
    ctl = controller("hoclf-hocbf-brake")
    ws = ctl._workspace(3, 3, 1)
    G, lay = ws.G, ws.layout
    assert G[lay.row["tracking"], lay.col["track_slack"]] == -1.0
    assert G[lay.row["speed_clf"], lay.col["speed_slack"]] == -1.0
    assert (G[lay.row["barriers"], lay.col["relax"]] == -1.0 * np.eye(3)).all()
    assert ws.P[6, 6] == pytest.approx(1000 * ws.P[4, 4])  # the last relaxed row is a road edge


def test_traced_qps_solve_again_to_the_same_input():
    """``cosim bench`` times PIQP on its own by solving a run's traced QPs again: they must be the same QPs."""
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)
    rt = rates(s, C, V, P, False)
    for kind, accel in (("hoclf-hocbf", False), ("hoclf-hocbf-brake", True)):
        ctl = controller(kind, limits=Limits(steer_max_rad=0.1))
        trace: list[list] = []
        ctl.trace_qps(trace)
        easy = terms(s, V, rt, [Circle(25.0, 3.0, 0, 0, 0, 0, 2.0)], accel)
        hard = terms(s, V, rt, [Circle(6.0, 1.2, 0, 0, 0, 0, 3.0), Circle(6.0, -1.2, 0, 0, 0, 0, 3.0)], accel)
        cmds = [ctl.step(V, rt, track(s, V, accel), hs, [], V) for hs in (easy, hard)]
        assert [c.relaxed for c in cmds] == [False, True]
        assert [len(qps) for qps in trace] == [1, 2 if accel else 1]  # steer-only: the empty interval needs no QP
        ctl.trace_qps(None)
        for cmd, qps in zip(cmds, trace, strict=True):
            traced = qps[-1]  # the QP whose solution the tick applied
            sol = traced.solve_again()
            assert sol.x[traced.workspace.layout.steer_col] == pytest.approx(cmd.steer_rad, abs=1e-12)
            assert sol.status == traced.status == qp.SOLVED


def test_workspace_passes_piqp_the_matrices_in_their_places():
    """``Workspace.solve`` calls PIQP's setup positionally (faster than by keyword): the same solution as
    naming every matrix, so a PIQP that reorders setup's parameters fails here, not silently."""
    from cosim import qp

    ctl = controller("hoclf-hocbf-brake")
    s = State(0.0, 0.0, 0.0, 0.3, 0.0)
    rt = rates(s, C, V, P, False)
    cmd = ctl.step(V, rt, track(s, V, True), terms(s, V, rt, [Circle(25.0, 3.0, 0, 0, 0, 0, 2.0)], True), [], V)
    ws = ctl._workspace(1, 0, 0)
    named = qp.BUILD.DenseSolver()
    named.settings.verbose = False
    named.settings.eps_abs = named.settings.eps_rel = qp.TOLERANCE
    named.setup(P=ws.P, c=ws.c, G=ws.G, h_u=ws.h_u)
    assert named.solve() == qp.SOLVED and not cmd.relaxed
    assert named.result.x.tolist() == ws.solve().x
    assert named.result.x[ws.layout.accel_col] == pytest.approx(cmd.accel_mps2, abs=1e-12)


def test_the_steer_only_hard_interval_is_the_one_its_rows_give():
    """``hard_interval`` writes the friction and barrier rows out in one pass: it must give the interval
    of the rows ``_limit_blocks`` builds for the relaxed QP (each ``a delta <= b``), for rows of every sign."""
    import random

    ctl = controller("hoclf-hocbf")
    rng = random.Random(11)
    without_authority = 0  # draws whose interval is empty for a violated row the steer cannot change
    for _ in range(500):
        v = rng.uniform(0.5, 20.0)
        rt = rates(State(rng.uniform(-0.05, 0.05), rng.uniform(-0.4, 0.4), 0.0, 0.0, 0.0), C, v, P, False)
        rt = rt._replace(thd=rng.choice([rt.thd, 0.0, -rt.thd]))
        rows = [barriers.Terms(*(rng.uniform(-50, 50) for _ in range(4))) for _ in range(rng.randint(0, 4))]
        # a row without steer authority, half of them violated (b < 0): no steer can meet it
        rows += [barriers.Terms(rng.uniform(-1, 1), 0.0, rng.uniform(-5, 2), 0.0)] * rng.randint(0, 1)
        steer = (-0.1, 0.1)
        lo, hi = steer
        friction, bars = ctl._limit_blocks(v, rt, rows)
        empty = False
        for a, b in (*zip(friction.steer, friction.bound, strict=True), *zip(bars.steer, bars.bound, strict=True)):
            if a > 1e-12:
                hi = min(hi, b / a)
            elif a < -1e-12:
                lo = max(lo, b / a)
            elif b < 0.0:
                empty = True
        expected = None if empty or lo > hi else (lo, hi)
        assert ctl.hard_interval(v, rt, rows, steer) == expected
        without_authority += empty
    assert without_authority > 50  # the rows above leave it empty often enough to be tested


@pytest.mark.parametrize("kind", ["hoclf-hocbf", "hoclf-hocbf-brake"])
def test_a_barrier_row_given_as_a_list_is_read_as_its_terms(kind):
    """The compiled controller reads barrier rows by position: a row given as a plain sequence (not a
    Terms) gives the same command as its Terms, as plain Python does."""
    rt, track = Rates(-0.2, 2.0, -0.001), ClfRow(0.5, 0.0, 0.01)
    terms = barriers.Terms(4.0, -1.0, 0.5, 0.8, -0.1)
    cmds = []
    for row in (terms, list(terms)):
        ctl = Controller(DESIGNS[kind], Gains(), Limits(), DT)
        cmds.append(ctl.step(10.0, rt, track, [row], [], 10.0)[:3])
    assert cmds[0] == cmds[1]


def test_road_edge_barriers_keep_the_cg_half_a_width_and_the_margin_inside_each_edge():
    """Edges 3 m left and right of the path, the ego on it: each row's value is 3 less the half width
    (0.805 m) and the road margin (0.3 m), 1.895 m, on the left as on the right; 1 m to the left, the left
    one is 1 m less and the right one 1 m more."""
    from cosim.barriers import Lateral
    from cosim.constraints import RoadEdgeBarriers
    from cosim.reference import Projection

    g = Gains()
    edges = RoadEdgeBarriers(([3.0, 3.0], [-3.0, -3.0]), P, g)
    assert 0.5 * P.width_m + g.road_margin_m == pytest.approx(1.105)
    pr = Projection(10.0, 0.0, 0.0, 0.0, 0)
    left, right = edges(pr, Lateral(0.0, 0.0, 0.0, 1.0, 0.0))
    assert (left.value, right.value) == pytest.approx((1.895, 1.895))
    left, right = edges(pr, Lateral(1.0, 0.2, 0.0, 1.0, 0.0))
    assert (left.value, right.value) == pytest.approx((0.895, 2.895))
    assert (left.d1, right.d1) == pytest.approx((-0.2, 0.2))  # moving left: towards the left edge
