"""The HOCLF-HOCBF quadratic program of paper eq. (25), solved with PIQP each tick.

Decision variables ``z = (delta, slack)``: front steer [rad] and the HOCLF slack. With ``u_ref = 0``:

    min  delta^2 + q slack^2
    s.t. L_f^2 V + L_g L_f V delta + a1 V' + a2 V <= slack                    (eq. 19)
         L_f^2 h_i + L_g L_f h_i delta + a3 h_i' + a4 h_i >= 0   per obstacle   (eq. 24)
         -delta_max <= delta <= delta_max

PIQP's dense form is ``min 1/2 z'Pz + c'z  s.t.  G z <= h_u``, so ``P = diag(2, 2q)``, ``c = 0``. The steer
limit is two rows of ``G`` rather than a variable bound: PIQP is faster here without infinite bounds on
the free slack (measured: 10.6 us against 15.5 us for a three-row problem).

Controller kinds:
- ``hoclf``: tracking only, no barriers, the baseline that strictly follows its reference path;
- ``hoclf-hocbf``: the paper's controller, one HOCBF per obstacle.

Every solve is checked. The steer is the only variable the barrier rows constrain, so their
feasibility is an exact interval test, done before PIQP: an empty interval is reported as ``infeasible``
without a call to PIQP (whose infeasibility detection takes 30+ iterations). When the interval is
empty or PIQP does not return ``solved``, the input is the *max-margin fallback*:
the steer within its limit that maximises the smallest barrier margin ``b_i - a_i delta`` (rows written as
``a_i delta <= b_i``); with no barrier rows, the previous steer. The tick is counted as failed.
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
from cosim.reference import ReferencePath
from cosim.vehicle import Coefficients, State

CONTROLLERS = ("hoclf", "hoclf-hocbf")
TRACKING = ("cross_track", "lookahead", "goal")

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
    steer_max_rad: float = 0.5  # front-wheel steer limit
    barrier_margin_m: float = 0.5  # added to the footprint circumradii for the barrier radius
    barrier_radius_m: float = 0.0  # > 0 overrides the radius computed from the footprints
    sensing_range_m: float = 40.0  # road users farther from the ego get no barrier


class Obstacle(NamedTuple):
    """A barrier circle: centre [m], velocity [m/s], acceleration [m/s^2], radius [m]."""

    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float
    radius: float


class Tracking(NamedTuple):
    terms: Terms  # of the HOCLF
    lateral_error_m: float  # cross-track error to the reference path
    goal_distance_m: float  # distance to the goal (the path's end, or the goal point)
    s_m: float  # arc length of the projection on the path
    hint: int  # path segment, for the next projection


class Tracker:
    """The HOCLF target: cross-track error (default), a look-ahead point on the path, or a fixed goal."""

    def __init__(self, path: ReferencePath, kind: str, lookahead_m: float, goal_xy: tuple[float, float] | None):
        if kind not in TRACKING:
            raise ValueError(f"unknown tracking {kind!r}, expected one of {TRACKING}")
        if kind == "goal" and goal_xy is None:
            raise ValueError("tracking 'goal' needs a goal point")
        self.path, self.kind, self.lookahead_m = path, kind, lookahead_m
        self.goal = goal_xy if goal_xy is not None else path.point_at(path.length_m)

    def __call__(self, s: State, c: Coefficients, v: float, hint: int) -> Tracking:
        pr = self.path.project(s.x, s.y, hint)
        gx, gy = self.goal
        goal_dist = math.hypot(s.x - gx, s.y - gy)
        if self.kind == "cross_track":
            terms = barriers.cross_track(s, c, v, pr.e_y_m, pr.psi_rad, pr.kappa_per_m)
        elif self.kind == "lookahead":
            lx, ly = self.path.point_at(pr.s_m + self.lookahead_m)
            terms = barriers.goal_point(s, c, v, lx, ly)
        else:
            terms = barriers.goal_point(s, c, v, gx, gy)
        return Tracking(terms, pr.e_y_m, goal_dist, pr.s_m, pr.index)


class Command(NamedTuple):
    steer_rad: float
    slack: float
    status: str  # PIQP's status name, e.g. "solved"
    solve_us: float  # PIQP setup + solve wall time [us]
    fallback: bool  # True when the input is the fallback, not the QP's solution


def _feasible(a: list[float], b: list[float], steer_max: float) -> bool:
    """Whether some steer in [-steer_max, steer_max] meets every row ``a_i delta <= b_i``."""
    lo, hi = -steer_max, steer_max
    for ai, bi in zip(a, b, strict=True):
        if ai > 1e-12:
            hi = min(hi, bi / ai)
        elif ai < -1e-12:
            lo = max(lo, bi / ai)
        elif bi < 0.0:
            return False
    return lo <= hi


def max_margin_steer(a: list[float], b: list[float], steer_max: float) -> float:
    """Steer in [-steer_max, steer_max] maximising ``min_i (b_i - a_i delta)``.

    The objective is concave and piecewise linear, so its maximum is at a bound or at a crossing of two
    rows; all candidates are checked. Ties (e.g. heading straight at a circle, where no steer changes
    the margin) go to the left, the overtaking side in right-hand traffic.
    """
    cand = [steer_max, -steer_max, 0.0]
    n = len(a)
    for i in range(n):
        for j in range(i + 1, n):
            da = a[i] - a[j]
            if abs(da) > 1e-12:
                d = (b[i] - b[j]) / da
                if -steer_max < d < steer_max:
                    cand.append(d)
    margins = [min(bi - ai * d for ai, bi in zip(a, b, strict=True)) for d in cand]
    best = max(margins)
    tol = 1e-9 * max(1.0, abs(best))  # numerically equal margins count as a tie
    return next(d for d, m in zip(cand, margins, strict=True) if m >= best - tol)


class Controller:
    """One controller kind with its gains at one speed; :meth:`step` solves one tick's QP."""

    def __init__(self, kind: str, gains: Gains, coeffs: Coefficients, v_mps: float):
        if kind not in CONTROLLERS:
            raise ValueError(f"unknown controller {kind!r}, expected one of {CONTROLLERS}")
        self.kind, self.gains, self.coeffs, self.v = kind, gains, coeffs, v_mps
        self.use_barriers = kind != "hoclf"
        self._P = np.asfortranarray(np.diag([2.0, 2.0 * gains.slack_weight]))
        self._c = np.zeros(2)
        self._ws: dict[int, tuple[piqp.DenseSolver, np.ndarray, np.ndarray]] = {}
        self._last_steer = 0.0

    def _workspace(self, rows: int) -> tuple[piqp.DenseSolver, np.ndarray, np.ndarray]:
        """A solver and preallocated (G, h_u) for a QP with ``rows`` inequality rows."""
        ws = self._ws.get(rows)
        if ws is None:
            sol = piqp.DenseSolver()
            sol.settings.verbose = False
            # 1e-6 instead of PIQP's 1e-8 / 1e-9: three fewer microseconds a tick, steer changes < 1e-6 rad
            sol.settings.eps_abs = 1e-6
            sol.settings.eps_rel = 1e-6
            G = np.zeros((rows, 2), order="F")
            G[0, 1] = -1.0  # slack column of the HOCLF row
            G[1, 0], G[2, 0] = 1.0, -1.0  # steer limit rows
            hu = np.zeros(rows)
            hu[1] = hu[2] = self.gains.steer_max_rad
            ws = self._ws[rows] = (sol, G, hu)
        return ws

    def barrier_terms(self, s: State, obstacles: list[Obstacle]) -> list[Terms]:
        c, v = self.coeffs, self.v
        return [barriers.circle(s, c, v, o.x, o.y, o.radius, o.vx, o.vy, o.ax, o.ay) for o in obstacles]

    def step(self, s: State, track: Terms, hs: list[Terms]) -> Command:
        """Solve eq. (25) for state ``s`` given the HOCLF terms and one barrier's terms per obstacle."""
        g = self.gains
        dmax = g.steer_max_rad
        solver, G, hu = self._workspace(3 + len(hs))
        G[0, 0] = track.lglf
        hu[0] = -(track.lf2 + g.clf_a1 * track.d1 + g.clf_a2 * track.value)
        a3, a4 = g.cbf_a3, g.cbf_a4
        for i, h in enumerate(hs, start=3):
            G[i, 0] = -h.lglf
            hu[i] = h.lf2 + a3 * h.d1 + a4 * h.value
        if hs and not _feasible(G[3:, 0].tolist(), hu[3:].tolist(), dmax):
            steer = max_margin_steer(G[3:, 0].tolist(), hu[3:].tolist(), dmax)
            self._last_steer = steer
            return Command(steer, math.nan, "infeasible", 0.0, True)
        t0 = time.perf_counter_ns()
        solver.setup(self._P, self._c, G=G, h_u=hu)
        status = solver.solve()
        solve_us = (time.perf_counter_ns() - t0) * 1e-3
        if status == piqp.PIQP_SOLVED:
            steer, slack = solver.result.x.tolist()
            if math.isfinite(steer) and math.isfinite(slack):
                steer = min(max(steer, -dmax), dmax)
                self._last_steer = steer
                return Command(steer, slack, "solved", solve_us, False)
        if hs:
            steer = max_margin_steer(G[3:, 0].tolist(), hu[3:].tolist(), dmax)
        else:
            steer = self._last_steer
        self._last_steer = steer
        return Command(steer, math.nan, _STATUS.get(status, str(status)), solve_us, True)
