"""The HOCLF-HOCBF quadratic program of paper eq. (25), and its braking extension, solved with PIQP.

Paper controllers, decision variables ``z = (delta, slack)`` (steer [rad], HOCLF slack), ``u_ref = 0``:

    min  delta^2 + q slack^2
    s.t. L_f^2 V + L_g L_f V delta + a1 V' + a2 V <= slack                    (eq. 19)
         L_f^2 h_i + L_g L_f h_i delta + a3 h_i' + a4 h_i >= 0   per obstacle   (eq. 24)

``hoclf-hocbf-brake`` (beyond the paper): ``z = (delta, a, slack, slack_v)`` with the acceleration ``a``
[m/s^2] as a second input and speed as a state; every barrier row gains its ``L_g`` column for ``a``;
a speed CLF ``V_v = (v - v_des)^2`` tracks the desired speed,
``2 (v - v_des) a + c_v V_v <= slack_v``; road-edge barriers keep the CG between the drivable edges.
Cost ``delta^2 + w_a a^2 + q slack^2 + q_v slack_v^2``.

Limits, rows of every controller: steer angle and steer rate, ``max(-dmax, d_prev - rate dt) <= delta <=
min(dmax, d_prev + rate dt)``; lateral acceleration ``|v theta'| <= mu g`` (linear in delta and a); for the
braking controller ``-min(decel, v/dt) <= a <= accel_max`` (it stops, it does not reverse).

PIQP's dense form is ``min 1/2 z'Pz + c'z  s.t.  G z <= h_u``: ``P`` is diagonal, ``c = 0``. Limits are
rows of ``G`` rather than variable bounds: PIQP is faster here without infinite bounds on the free
slacks (measured: 10.6 us against 15.5 us for a three-row problem).

Every solve is checked. For the steer-only controllers every hard row but the HOCLF constrains the
steer alone, so together they are one interval: an exact feasibility test, and PIQP solves the same
QP with the interval as two rows (3 rows instead of 6 or more). When the hard QP is infeasible (or
PIQP does not solve it), the *relaxed* QP runs: each barrier row gets its own slack ``xi_i >= 0`` with the large
penalty ``relaxation_penalty`` (road edges 1000 times larger), the tracking slacks weigh next to
nothing, and the braking controller brakes as hard as the limits allow (a linear cost on ``a`` drives
it to its lower limit, friction permitting). The tick is counted (``relaxed``). If PIQP fails on that
too, the last resort is full braking with the steer of the widest barrier margin within the rate and
friction limits; it is counted as ``fallback``. Nothing raises.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import piqp

from cosim import barriers
from cosim.barriers import Terms
from cosim.reference import Projection, ReferencePath
from cosim.vehicle import Limits, Rates, State

CONTROLLERS = ("hoclf", "hoclf-hocbf", "hoclf-hocbf-brake")
BARRIER_MODELS = ("moving", "static")
TRACKING = ("sliding", "cross_track", "lookahead", "goal")

_STATUS = {
    piqp.PIQP_SOLVED: "solved",
    piqp.PIQP_MAX_ITER_REACHED: "max_iter",
    piqp.PIQP_PRIMAL_INFEASIBLE: "primal_infeasible",
    piqp.PIQP_DUAL_INFEASIBLE: "dual_infeasible",
    piqp.PIQP_NUMERICS: "numerics",
    piqp.PIQP_UNSOLVED: "unsolved",
    piqp.PIQP_INVALID_SETTINGS: "invalid_settings",
}


@dataclass(frozen=True)
class Gains:
    """Controller gains and limits; every field can be set in a scenario's ``[gains]`` table.

    The class-K functions of eq. (19) and (24) are linear gains. For the barrier, ``a3 = p1 + p2`` and
    ``a4 = p1 p2`` of the cascaded form ``psi1 = h' + p1 h``; a3 = 3, a4 = 2.25 puts both roots at 1.5 1/s.
    For the cross-track HOCLF, ``V'' + a1 V' + a2 V = 2 e'^2 + 2 e (e'' + a1 e' + a2/2 e)``: a1 = 2 w and
    a2 = 2 w^2 give critically damped error dynamics of natural frequency w (here w = 2.5 rad/s).
    """

    clf_a1: float = 6.0  # [1/s]
    clf_a2: float = 4.0  # [1/s^2]
    cbf_a3: float = 3.0  # [1/s]
    cbf_a4: float = 2.25  # [1/s^2]
    slack_weight: float = 1.0e4  # q of eq. (25) [rad^2 per slack^2]
    barrier_margin_m: float = 0.5  # added to the footprint circumradii for the barrier radius
    barrier_radius_m: float = 0.0  # > 0 overrides the radius computed from the footprints
    sensing_range_m: float = 40.0  # road users farther from the ego get no barrier
    sliding_lambda: float = 1.0  # [1/s] tracking = "sliding": the error decays as exp(-lambda t) on sigma = 0
    sliding_rate: float = 2.0  # [1/s] c of V' + c V <= slack for tracking = "sliding"
    barrier_model: str = "moving"  # moving: obstacle velocity and acceleration from SUMO; static: frozen
    relaxation_penalty: float = 1.0e6  # weight of each barrier slack in the relaxed QP
    # hoclf-hocbf-brake only
    accel_weight: float = 0.01  # w_a [rad^2 per (m/s^2)^2]: 1 m/s^2 costs as much as 0.1 rad of steer
    speed_clf_gain: float = 1.0  # c_v [1/s]
    speed_slack_weight: float = 1.0  # q_v
    road_margin_m: float = 0.3  # kept between the footprint's side and the drivable edge
    kinematic_below_mps: float = 3.0  # below this speed the kinematic single-track model runs


class Obstacle(NamedTuple):
    """A barrier circle: centre [m], velocity [m/s], acceleration [m/s^2], radius [m]."""

    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float
    radius: float


class ClfRow(NamedTuple):
    """The tracking row of the QP: ``gd delta + ga a - slack <= b``."""

    gd: float
    ga: float
    b: float


class Tracking(NamedTuple):
    row: ClfRow  # the tracking constraint
    value: float  # V
    lateral_error_m: float  # cross-track error to the reference path
    goal_distance_m: float  # distance to the goal (the path's end, or the goal point)
    s_m: float  # arc length of the projection on the path
    hint: int  # path segment, for the next projection
    proj: Projection  # the projection itself
    lat: tuple[float, float, float, float] | None  # barriers.lateral at the projection (path trackers)


class Tracker:
    """The HOCLF target: cross-track error (default), a look-ahead point on the path, or a fixed goal."""

    def __init__(
        self, path: ReferencePath, kind: str, lookahead_m: float, goal_xy: tuple[float, float] | None, gains: Gains
    ):
        if kind not in TRACKING:
            raise ValueError(f"unknown tracking {kind!r}, expected one of {TRACKING}")
        if kind == "goal" and goal_xy is None:
            raise ValueError("tracking 'goal' needs a goal point")
        self.path, self.kind, self.lookahead_m, self.gains = path, kind, lookahead_m, gains
        self.goal = goal_xy if goal_xy is not None else path.point_at(path.length_m)

    def __call__(self, s: State, v: float, rt: Rates, accel_input: bool, hint: int) -> Tracking:
        pr = self.path.project(s.x, s.y, hint)
        gx, gy = self.goal
        goal_dist = math.hypot(s.x - gx, s.y - gy)
        g = self.gains
        lat = None
        if self.kind in ("sliding", "cross_track"):
            lat = barriers.lateral(s, v, rt, accel_input, pr.e_y_m, pr.psi_rad, pr.kappa_per_m)
        if self.kind == "sliding":
            val, lfv, lgd, lga, _ = barriers.sliding(
                s, v, rt, accel_input, pr.e_y_m, pr.psi_rad, pr.kappa_per_m, g.sliding_lambda, lat
            )
            row = ClfRow(lgd, lga, -(lfv + g.sliding_rate * val))  # V' + c V <= slack
        else:
            if self.kind == "cross_track":
                t = barriers.cross_track_rates(s, v, rt, accel_input, pr.e_y_m, pr.psi_rad, pr.kappa_per_m, lat)
            else:
                if self.kind == "lookahead":
                    gx, gy = self.path.point_at(pr.s_m + self.lookahead_m)
                t = barriers.circle_rates(s, v, rt, accel_input, gx, gy, 0.0)
            val = t.value
            row = ClfRow(t.lglf, t.lga, -(t.lf2 + g.clf_a1 * t.d1 + g.clf_a2 * t.value))  # eq. 19
        return Tracking(row, val, pr.e_y_m, goal_dist, pr.s_m, pr.index, pr, lat)


class Command(NamedTuple):
    steer_rad: float
    accel_mps2: float  # 0 for the constant-speed controllers
    slack: float
    status: str  # "solved", "relaxed", or PIQP's status name of a failed solve
    solve_us: float  # PIQP setup + solve wall time [us], both solves on a relaxed tick
    relaxed: bool  # the hard QP was infeasible: the input is the relaxed QP's
    fallback: bool  # PIQP failed on the relaxed QP too: the input is the max-margin steer


def feasible_interval(a: list[float], b: list[float], lo: float, hi: float) -> tuple[float, float] | None:
    """The steers in [lo, hi] that meet every row ``a_i delta <= b_i``, or None if there are none."""
    for ai, bi in zip(a, b, strict=True):
        if ai > 1e-12:
            hi = min(hi, bi / ai)
        elif ai < -1e-12:
            lo = max(lo, bi / ai)
        elif bi < 0.0:
            return None
    return (lo, hi) if lo <= hi else None


def max_margin_steer(a: list[float], b: list[float], lo: float, hi: float) -> float:
    """Steer in [lo, hi] maximising ``min_i (b_i - a_i delta)``.

    The objective is concave and piecewise linear, so its maximum is at a bound or at a crossing of two
    rows; all candidates are checked. Ties (e.g. heading straight at a circle, where no steer changes
    the margin) go to the left, the overtaking side in right-hand traffic.
    """
    cand = [hi, lo, min(max(0.0, lo), hi)]
    n = len(a)
    for i in range(n):
        for j in range(i + 1, n):
            da = a[i] - a[j]
            if abs(da) > 1e-12:
                d = (b[i] - b[j]) / da
                if lo < d < hi:
                    cand.append(d)
    margins = [min(bi - ai * d for ai, bi in zip(a, b, strict=True)) for d in cand]
    best = max(margins)
    tol = 1e-9 * max(1.0, abs(best))  # numerically equal margins count as a tie
    return next(d for d, m in zip(cand, margins, strict=True) if m >= best - tol)


class Controller:
    """One controller kind with its gains and limits; :meth:`step` solves one tick's QP."""

    def __init__(self, kind: str, gains: Gains, limits: Limits, dt: float):
        if kind not in CONTROLLERS:
            raise ValueError(f"unknown controller {kind!r}, expected one of {CONTROLLERS}")
        if gains.barrier_model not in BARRIER_MODELS:
            raise ValueError(f"unknown barrier model {gains.barrier_model!r}, expected one of {BARRIER_MODELS}")
        self.kind, self.gains, self.limits, self.dt = kind, gains, limits, dt
        self.use_barriers = kind != "hoclf"
        self.brake = kind == "hoclf-hocbf-brake"
        self.nu = 2 if self.brake else 1  # inputs: steer (and acceleration)
        self.ns = 2 if self.brake else 1  # slacks: HOCLF (and speed CLF)
        self.n_fixed = 8 if self.brake else 5  # rows before the barrier rows
        self._ws: dict[tuple[int, int, int], tuple] = {}
        self.last_steer = 0.0
        self.n_road = 0  # road-edge rows at the end of the barrier rows (relaxed QP weights)
        self._box: tuple | None = None  # workspace of the steer-only QP over one interval
        self._lohi = (-limits.steer_max_rad, limits.steer_max_rad)  # this tick's steer interval
        self.warm_up()

    def warm_up(self, max_rows: int = 4) -> None:
        """Build the workspaces of up to ``max_rows`` barrier rows and solve each once, before the tick loop.

        A process's first PIQP setup takes about 11 ms and each new problem size's first about 0.1 ms:
        paid here, not inside a tick.
        """
        zero = ClfRow(0.0, 0.0, 1.0)
        flat = Terms(1.0, 0.0, 0.0, 0.0, 0.0)
        rt = Rates(0.0, 1.0, 0.0)
        if not self.brake:
            self._solve_box(zero, (-0.1, 0.1))
        for nb in range(max_rows + 1):
            for nsoft in {0, nb}:
                self._solve(nb, nsoft, 1.0, 1.0, rt, zero, [flat] * nb)

    def _workspace(
        self, nb: int, nsoft: int
    ) -> tuple[piqp.DenseSolver, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Solver, P, G, h_u and c for ``nb`` barrier rows (``nsoft`` relaxed), with the fixed entries set."""
        key = (nb, nsoft, min(self.n_road, nsoft))
        relaxed = nsoft > 0
        ws = self._ws.get(key)
        if ws is not None:
            return ws
        g, nu, ns = self.gains, self.nu, self.ns
        nx = nsoft  # the first nsoft barrier rows get a slack each
        nz = nu + ns + nx
        rows = self.n_fixed + nb + nx
        # relaxed: safety first, so the tracking slacks weigh next to nothing against the barrier slacks
        w = 1e-6 if relaxed else 1.0
        p = [2.0] + ([2.0 * g.accel_weight] if self.brake else []) + [2.0 * w * g.slack_weight]
        p += [2.0 * w * g.speed_slack_weight] if self.brake else []
        # road edges weigh 1000 times more: the ego does not leave the road to ease an obstacle barrier
        n_road = min(self.n_road, nx)
        p += [2.0 * g.relaxation_penalty] * (nx - n_road) + [2e3 * g.relaxation_penalty] * n_road
        P = np.asfortranarray(np.diag(p))
        G = np.zeros((rows, nz), order="F")
        G[0, nu] = -1.0  # HOCLF slack
        G[1, 0], G[2, 0] = 1.0, -1.0  # steer interval
        if self.brake:
            G[5, 1], G[6, 1] = 1.0, -1.0  # acceleration interval
            G[7, nu + 1] = -1.0  # speed-CLF slack
        for j in range(nx):
            G[self.n_fixed + j, nu + ns + j] = -1.0  # barrier j's relaxation
            G[self.n_fixed + nb + j, nu + ns + j] = -1.0  # xi_j >= 0
        sol = piqp.DenseSolver()
        sol.settings.verbose = False
        # 1e-6 instead of PIQP's 1e-8 / 1e-9: three fewer microseconds a tick, steer changes < 1e-6 rad
        sol.settings.eps_abs = 1e-6
        sol.settings.eps_rel = 1e-6
        c = np.zeros(nz)
        if relaxed and self.brake:
            c[1] = 10.0  # brake as hard as the limits allow: with w_a = 0.01 the optimum is a = -500 m/s^2
        ws = self._ws[key] = (sol, P, G, np.zeros(rows), c)
        return ws

    def barrier_terms(self, s: State, v: float, rt: Rates, obstacles: list[Obstacle]) -> list[Terms]:
        br = self.brake
        return [barriers.circle_rates(s, v, rt, br, o.x, o.y, o.radius, o.vx, o.vy, o.ax, o.ay) for o in obstacles]

    def steer_interval(self) -> tuple[float, float]:
        """Steer angle and rate limits around the previous steer [rad]."""
        lim = self.limits
        step = lim.steer_rate_max_radps * self.dt
        return max(-lim.steer_max_rad, self.last_steer - step), min(lim.steer_max_rad, self.last_steer + step)

    def accel_interval(self, v: float) -> tuple[float, float]:
        lim = self.limits
        return -min(lim.decel_max_mps2, v / self.dt), lim.accel_max_mps2

    def _fill(self, G: np.ndarray, hu: np.ndarray, s_v: float, v_des: float, rt: Rates, track: ClfRow,
              rows: list[Terms]) -> None:  # fmt: skip
        """The rows that change every tick, a column at a time (one numpy call each, not one per entry)."""
        g = self.gains
        lo, hi = self._lohi
        amax = self.limits.lat_accel_max_mps2
        k, f = s_v * rt.thd, s_v * rt.thf
        a3, a4 = g.cbf_a3, g.cbf_a4
        n = self.n_fixed + len(rows)
        bar = [h.lf2 + a3 * h.d1 + a4 * h.value for h in rows]
        if self.brake:
            ka = s_v * rt.tha
            a_lo, a_hi = self.accel_interval(s_v)
            ev = s_v - v_des
            G[:n, 0] = [track.gd, 1.0, -1.0, k, -k, 0.0, 0.0, 0.0, *(-h.lglf for h in rows)]
            G[:n, 1] = [track.ga, 0.0, 0.0, ka, -ka, 1.0, -1.0, 2.0 * ev, *(-h.lga for h in rows)]
            hu[:n] = [track.b, hi, -lo, amax - f, amax + f, a_hi, -a_lo, -g.speed_clf_gain * ev * ev, *bar]
        else:
            G[:n, 0] = [track.gd, 1.0, -1.0, k, -k, *(-h.lglf for h in rows)]
            hu[:n] = [track.b, hi, -lo, amax - f, amax + f, *bar]

    def _solve_box(self, track: ClfRow, box: tuple[float, float]) -> tuple[int, np.ndarray, float]:
        """``min delta^2 + q slack^2`` s.t. the HOCLF row and ``box[0] <= delta <= box[1]``."""
        ws = self._box
        if ws is None:
            sol = piqp.DenseSolver()
            sol.settings.verbose = False
            sol.settings.eps_abs = sol.settings.eps_rel = 1e-6
            P = np.asfortranarray(np.diag([2.0, 2.0 * self.gains.slack_weight]))
            G = np.asfortranarray(np.array([[0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]]))
            ws = self._box = (sol, P, G, np.zeros(3), np.zeros(2))
        sol, P, G, hu, c = ws
        G[0, 0] = track.gd
        hu[0], hu[1], hu[2] = track.b, box[1], -box[0]
        t0 = time.perf_counter_ns()
        sol.setup(P, c, G=G, h_u=hu)
        status = sol.solve()
        return status, sol.result.x, (time.perf_counter_ns() - t0) * 1e-3

    def _solve(self, nb: int, nsoft: int, *fill_args) -> tuple[int, np.ndarray, float, np.ndarray, np.ndarray]:
        solver, P, G, hu, c = self._workspace(nb, nsoft)
        self._fill(G, hu, *fill_args)
        t0 = time.perf_counter_ns()
        solver.setup(P, c, G=G, h_u=hu)
        status = solver.solve()
        return status, solver.result.x, (time.perf_counter_ns() - t0) * 1e-3, G, hu

    def step(
        self, s: State, v: float, rt: Rates, track: ClfRow, rows: list[Terms], v_des: float = 0.0, n_road: int = 0
    ) -> Command:
        """Solve one tick: tracking row ``track``, barrier ``rows`` (obstacles, then ``n_road`` road edges).

        The relaxed QP relaxes every barrier row, the road edges with a 1000 times larger penalty.
        """
        nb, n0 = len(rows), self.n_fixed
        args = (v, v_des, rt, track, rows)
        lo, hi = self._lohi = self.steer_interval()
        solve_us = 0.0
        status = None
        if not self.brake:
            # every hard row but the HOCLF constrains the steer alone: together they are one interval, so
            # the QP is min delta^2 + q slack^2 over that interval (the same optimum, three rows for PIQP)
            g, amax = self.gains, self.limits.lat_accel_max_mps2
            k, f = v * rt.thd, v * rt.thf
            box = feasible_interval([k, -k], [amax - f, amax + f], lo, hi)
            if box is not None and rows:
                a3, a4 = g.cbf_a3, g.cbf_a4
                box = feasible_interval([-h.lglf for h in rows], [h.lf2 + a3 * h.d1 + a4 * h.value for h in rows], *box)
            if box is not None:
                status, x, us = self._solve_box(track, box)
                solve_us += us
                if status == piqp.PIQP_SOLVED:
                    xs = x.tolist()
                    if math.isfinite(xs[0] + xs[1]):
                        return self._command(xs, v, "solved", solve_us, False, False)
        else:
            status, x, us, G, hu = self._solve(nb, 0, *args)
            solve_us += us
            if status == piqp.PIQP_SOLVED:
                xs = x.tolist()
                if math.isfinite(sum(xs)):
                    return self._command(xs, v, "solved", solve_us, False, False)
        self.n_road = n_road
        status, x, us, G, hu = self._solve(nb, nb, *args)
        solve_us += us
        if status == piqp.PIQP_SOLVED:
            xs = x.tolist()
            if math.isfinite(sum(xs)):
                return self._command(xs, v, "relaxed", solve_us, True, False)
        # last resort: full braking, the steer within the rate and friction limits with the widest margin
        accel = self.accel_interval(v)[0] if self.brake else 0.0
        lo, hi = self._friction_interval(v, rt, accel, lo, hi)
        steer = self.last_steer
        if nb:
            b = hu[n0 : n0 + nb] - (G[n0 : n0 + nb, 1] * accel if self.brake else 0.0)  # margins at that braking
            steer = max_margin_steer(G[n0 : n0 + nb, 0].tolist(), b.tolist(), lo, hi)
        steer = min(max(steer, lo), hi)
        self.last_steer = steer
        name = "nonfinite" if status == piqp.PIQP_SOLVED else _STATUS.get(status, str(status))
        return Command(steer, accel, math.nan, name, solve_us, True, True)

    def _friction_interval(self, v: float, rt: Rates, accel: float, lo: float, hi: float) -> tuple[float, float]:
        """The part of the steer interval [lo, hi] within the lateral-acceleration limit at ``accel``.

        Where they do not meet (the drift alone exceeds the limit), the end of [lo, hi] nearest to it.
        """
        k = v * rt.thd
        if k <= 1e-12:
            return lo, hi
        amax = self.limits.lat_accel_max_mps2
        base = v * (rt.thf + rt.tha * accel)
        f_lo, f_hi = (-amax - base) / k, (amax - base) / k
        a, b = max(lo, f_lo), min(hi, f_hi)
        if a <= b:
            return a, b
        d = hi if f_lo > hi else lo
        return d, d

    def _command(self, x: list[float], v: float, status: str, solve_us: float, relaxed: bool, fb: bool) -> Command:
        lo, hi = self._lohi
        steer = min(max(x[0], lo), hi)  # within the limits exactly, not to the solver's tolerance
        accel = 0.0
        if self.brake:
            a_lo, a_hi = self.accel_interval(v)
            accel = min(max(x[1], a_lo), a_hi)
        self.last_steer = steer
        return Command(steer, accel, x[self.nu], status, solve_us, relaxed, fb)
