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
The row and column layout is :mod:`cosim.qp`'s.

Every solve is checked. For the steer-only controllers every hard row but the HOCLF constrains the
steer alone, so together they are one interval: an exact feasibility test, and PIQP solves the same
QP with the interval as two rows (3 rows instead of 6 or more). When the hard QP is infeasible (or
PIQP does not solve it), the *relaxed* QP runs: each barrier row gets its own slack ``xi_i >= 0`` with the
large penalty ``relaxation_penalty`` (road edges 1000 times larger), the tracking slacks weigh next to
nothing, and the braking controller brakes as hard as the limits allow where no barrier slack is eased
by accelerating (a linear cost on ``a`` drives it to its lower limit, friction permitting; the slacks
weigh far more). The tick is counted (``relaxed``). If PIQP does not solve it, it solves it again with
the cost divided by its largest weight (the same minimiser, to within PIQP's tolerance at that scale;
another conditioning for its scaling and regularisation; counted as ``relaxed_retry``). If PIQP fails
on that too, or the QP has no barrier row to relax, the last resort is full braking with the steer of
the widest barrier margin within the rate and friction limits; it is counted as ``fallback``. A tick whose
QP data (speed, heading-rate terms, tracking or barrier rows) holds a NaN, an infinity or a number at
PIQP's infinity (1e30) in magnitude skips PIQP, which returns such a QP as solved (without the row): its
status is ``nonfinite_data``, it keeps the last steer within the rate limit and brakes fully (a
``fallback`` tick). Nothing raises.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import nan
from typing import NamedTuple

import cython
from cython.cimports.libc.math import fabs, isfinite  # libm's, called from C where compiled (setup.py)

from cosim import qp
from cosim.barriers import Terms
from cosim.config import CONTROLLERS, Gains, Limits
from cosim.qp import SOLVED, Rows, Workspace
from cosim.tracking import ClfRow
from cosim.tuples import new_tuple
from cosim.vehicle import Rates


@dataclass(frozen=True)
class Design:
    """What a controller kind plugs into the tick: its inputs and the barrier rows of its QP."""

    name: str
    accel_input: bool  # speed is a state and the acceleration a second input (else constant speed)
    actor_barriers: bool  # one HOCBF per road user and static obstacle
    behind_exempt: bool  # road users wholly behind the ego get no barrier (a follower keeps its own gap)
    road_edges: bool  # HOCBFs on the drivable road's edges


DESIGNS = {
    d.name: d
    for d in (
        Design("hoclf", accel_input=False, actor_barriers=False, behind_exempt=False, road_edges=False),
        Design("hoclf-hocbf", accel_input=False, actor_barriers=True, behind_exempt=False, road_edges=False),
        Design("hoclf-hocbf-brake", accel_input=True, actor_barriers=True, behind_exempt=True, road_edges=True),
    )
}
assert tuple(DESIGNS) == CONTROLLERS, "cosim.config.CONTROLLERS names the designs"

ROAD_PENALTY_FACTOR = 1e3  # the ego does not leave the road to ease an obstacle barrier
RELAXED_TRACKING_WEIGHT = 1e-6  # relaxed: safety first, the tracking slacks weigh next to nothing
# relaxed QP, steer's linear cost: where the steer cannot change a barrier's margin (heading straight at a
# road user, L_g L_f h = 0) the relaxed optimum is symmetric; this breaks the tie to the left, the overtaking
# side in right-hand traffic, by LEFT_TIE_BREAK / 2 rad, instead of leaving it to the solver's rounding
LEFT_TIE_BREAK = 2e-3
RELAXED_BRAKE_COST = 10.0  # c of a in the relaxed braking QP: with w_a = 0.01 the optimum is a = -500 m/s^2
# The relaxed QP's weights span up to 15 orders of magnitude (speed slack 2e-6 ... road-edge slack 2e9),
# and PIQP can stop at max_iter on one that is feasible (46 of the 1023 relaxed QPs of the shipped runs).
# Then it solves the QP again with the cost divided by its largest weight (the same minimiser, to within
# PIQP's tolerance at that scale): that solved all 46. Such a tick has status "relaxed_retry".


class Command(NamedTuple):
    steer_rad: float
    accel_mps2: float  # 0 for the constant-speed controllers
    slack: float  # tracking slack (NaN on a last-resort tick)
    # "solved", "relaxed", "relaxed_retry", or on a last-resort tick the failed relaxed solve's status name
    # ("nonfinite" when it solved to non-finite values), or "nonfinite_data" (non-finite QP data, no solve)
    status: str
    solve_us: float  # PIQP setup + solve wall time [us], all solves of the tick
    relaxed: bool  # the hard QP's solution was not applied: the relaxed QP's, or the last resort's (fallback)
    fallback: bool  # PIQP failed on the relaxed QP and its retry too: the input is the max-margin steer


Interval = tuple[float, float]  # (lo, hi)


@cython.locals(r=tuple, t=tuple, total=cython.double, x=cython.double)
def finite_data(v: float, v_des: float, rt: Rates, track: ClfRow, rows: list[Terms]) -> bool:
    """Whether every number a tick's QP is built from is finite and below PIQP's infinity in magnitude:
    one sum of magnitudes (a NaN or an infinity anywhere makes it fail the test, unlike ``min``/``max``,
    which pass a NaN over), every magnitude added in order to one double (in C where compiled; not
    ``sum``, whose float loop compensates from Python 3.12 on), then ``total < qp.PIQP_INFINITY`` (false
    for a NaN). A bound at PIQP's infinity or beyond is none to PIQP: it drops the row and solves without
    it (a barrier gone, with three lines printed), so such data counts as non-finite."""
    # every field by position, through tuple's own indexing where compiled (a NamedTuple subclass's goes
    # through a Python-level __getitem__ call, about 750 instructions each)
    r, t = cython.cast(tuple, rt), cython.cast(tuple, track)
    total = fabs(v) + fabs(v_des) + fabs(r[0]) + fabs(r[1]) + fabs(r[2]) + fabs(t[0]) + fabs(t[1]) + fabs(t[2])
    for row in rows:
        if isinstance(row, tuple):  # Terms: tuple's own iteration where compiled
            for x in cython.cast(tuple, row):
                total += fabs(x)
        else:
            for x in row:
                total += fabs(x)
    return total < qp.PIQP_INFINITY


# the braking hard QP's row blocks before its barrier rows, and their sizes: the rows _write_hard writes
HARD_HEAD_ROWS = (("tracking", 1), ("steer", 2), ("friction", 2), ("accel", 2), ("speed_clf", 1))
HARD_HEAD = sum(n for _, n in HARD_HEAD_ROWS)  # 8


def _check_hard_layout(layout: qp.Layout, nb: int) -> None:
    """The braking hard QP's layout is the one :func:`_write_hard` writes in: :data:`HARD_HEAD_ROWS`, then
    ``nb`` barrier rows (raises if :func:`cosim.qp.controller_layout` changed without it)."""
    filled = [(name, layout.rows(name)) for name in layout.row_names if layout.rows(name)]
    if filled != [*HARD_HEAD_ROWS, *([("barriers", nb)] if nb else [])]:
        raise RuntimeError(f"the braking hard QP's rows {filled} are not the ones _write_hard writes")


class HardConstants(NamedTuple):
    """What the braking hard QP's rows take from the limits and gains (:func:`_write_hard`)."""

    lat_accel_max_mps2: float
    cbf_a3: float  # [1/s]
    cbf_a4: float  # [1/s^2]
    decel_max_mps2: float
    accel_max_mps2: float
    dt_s: float
    speed_clf_gain: float  # c_v [1/s]


@cython.cclass
class HardColumns:
    """A braking hard QP workspace's steer, accel and bound entries (:attr:`cosim.qp.Workspace.entries`),
    held as C views where compiled: made once per workspace, not once per tick."""

    sc = cython.declare(cython.double[::1])
    ac = cython.declare(cython.double[::1])
    bc = cython.declare(cython.double[::1])

    def __init__(self, entries: tuple):
        self.sc, self.ac, self.bc = entries

    @cython.cfunc
    @cython.locals(i=cython.Py_ssize_t, steer=cython.double, accel=cython.double, bound=cython.double)
    def put(self, i: int, steer: float, accel: float, bound: float) -> None:
        """Row ``i`` of the QP: ``steer delta + accel a (+ slack) <= bound``."""
        self.sc[i], self.ac[i], self.bc[i] = steer, accel, bound


# fmt: off
@cython.cfunc
@cython.locals(cols=HardColumns, v=cython.double, v_des=cython.double, lo=cython.double, hi=cython.double,
               amax=cython.double, a3=cython.double, a4=cython.double, decel=cython.double, accel_max=cython.double,
               dt=cython.double, gain=cython.double, thf=cython.double, thd=cython.double, tha=cython.double,
               k=cython.double, f=cython.double, ka=cython.double, stop=cython.double, ev=cython.double,
               i=cython.Py_ssize_t, c=tuple, r=tuple, t=tuple, h=tuple, value=cython.double, d1=cython.double,
               lf2=cython.double, lglf=cython.double, lga=cython.double)
# fmt: on
def _write_hard(cols: HardColumns, v: float, v_des: float, rt: Rates, track: ClfRow, steer: Interval,
                constants: HardConstants, rows: list[Terms]) -> None:  # fmt: skip
    """:meth:`Controller._fill_hard` compiled: the rows of :data:`HARD_HEAD_ROWS`, then the barrier rows,
    written into ``cols``, each entry the double :meth:`Controller._blocks` and :meth:`Controller._limit_blocks`
    compute, in the same operations (``tests/test_build.py`` compares). The NamedTuples are read by
    position (tuple's own indexing, see :func:`finite_data`)."""
    if cols.sc.shape[0] != HARD_HEAD + len(rows):
        raise ValueError(f"a workspace of {cols.sc.shape[0]} filled rows for {HARD_HEAD + len(rows)}")
    c = cython.cast(tuple, constants)
    r = cython.cast(tuple, rt)
    t = cython.cast(tuple, track)
    amax, a3, a4, decel, accel_max, dt, gain = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    lo, hi = steer
    thf, thd, tha = r[0], r[1], r[2]
    k, f, ka = v * thd, v * thf, v * tha  # v theta' = f + k delta + ka a
    stop = v / dt
    ev = v - v_des
    cols.put(0, t[0], t[1], t[2])  # tracking (ClfRow gd, ga, b)
    cols.put(1, 1.0, 0.0, hi)  # steer interval, upper
    cols.put(2, -1.0, 0.0, -lo)  # and lower
    cols.put(3, k, ka, amax - f)  # friction, upper
    cols.put(4, -k, -ka, amax + f)  # and lower
    cols.put(5, 0.0, 1.0, accel_max)  # accel interval (Controller.accel_interval), upper
    cols.put(6, 0.0, -1.0, stop if stop < decel else decel)  # lower: a >= -min(decel, v / dt)
    cols.put(7, 0.0, 2.0 * ev, -gain * ev * ev)  # speed CLF
    i = HARD_HEAD
    for row in rows:  # HOCBF rows
        h = cython.cast(tuple, row if isinstance(row, tuple) else tuple(row))  # Terms (any sequence: a tuple of it)
        value, d1, lf2, lglf, lga = h[0], h[1], h[2], h[3], h[4]
        cols.put(i, -lglf, -lga, lf2 + a3 * d1 + a4 * value)
        i += 1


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


@cython.cclass
class Controller:
    """The QP of one design with its gains and limits; :meth:`step` solves one tick.

    State across ticks: ``steer_prev_rad``, the steer the controller commanded last tick (the steer-rate
    limit is an interval around it). Workspaces (PIQP solver and matrices) are kept per QP shape. Where
    compiled, an extension type: its attributes read-only but ``steer_prev_rad`` and ``trace``, and the
    tick's own pieces called from C.
    """

    design = cython.declare(object, visibility="readonly")
    gains = cython.declare(object, visibility="readonly")
    limits = cython.declare(object, visibility="readonly")
    dt = cython.declare(cython.double, visibility="readonly")
    accel_input = cython.declare(cython.bint, visibility="readonly")
    steer_prev_rad = cython.declare(cython.double, visibility="public")
    trace = cython.declare(object, visibility="public")  # see :meth:`trace_qps`
    # read every tick: looked up once (frozen configs)
    _steer_max_rad = cython.declare(cython.double)
    _steer_step_rad = cython.declare(cython.double)
    _lat_accel_max_mps2 = cython.declare(cython.double)
    _cbf_a3 = cython.declare(cython.double)
    _cbf_a4 = cython.declare(cython.double)
    _decel_max_mps2 = cython.declare(cython.double)
    _accel_max_mps2 = cython.declare(cython.double)
    _hard_constants = cython.declare(object)
    _ws = cython.declare(dict)
    _box = cython.declare(object)
    _hard_columns = cython.declare(dict)

    def __init__(self, design: Design, gains: Gains, limits: Limits, dt: float):
        self.design, self.gains, self.limits, self.dt = design, gains, limits, dt
        self.accel_input = design.accel_input
        self._steer_max_rad, self._steer_step_rad = limits.steer_max_rad, limits.steer_rate_max_radps * dt
        self._lat_accel_max_mps2 = limits.lat_accel_max_mps2
        self._cbf_a3, self._cbf_a4 = gains.cbf_a3, gains.cbf_a4
        self._decel_max_mps2, self._accel_max_mps2 = limits.decel_limit_mps2, limits.accel_limit_mps2
        self._hard_constants = HardConstants(
            limits.lat_accel_max_mps2, gains.cbf_a3, gains.cbf_a4, limits.decel_limit_mps2, limits.accel_limit_mps2, dt,
            gains.speed_clf_gain,
        )  # fmt: skip
        self.steer_prev_rad = 0.0
        self._ws = {}  # (rows, relaxed rows, relaxed road rows) -> Workspace
        self._box = None  # the steer-only hard QP's Workspace, made at its first solve
        self._hard_columns = {}  # Workspace -> HardColumns: the braking hard QPs' (compiled: _fill_hard)
        self.trace = None
        self.warm_up()

    def warm_up(self, max_rows: int = 4) -> None:
        """Build the workspaces of up to ``max_rows`` barrier rows and solve each once, before the tick loop.

        A process's first PIQP setup takes about 11 ms and each new problem size's first about 0.1 ms:
        paid here, not inside a tick.
        """
        zero = ClfRow(0.0, 0.0, 1.0)
        flat = Terms(1.0, 0.0, 0.0, 0.0, 0.0)
        rt = Rates(0.0, 1.0, 0.0)
        box = (-0.1, 0.1)
        if not self.accel_input:
            self._solve_box(zero, box)
        for nb in range(max_rows + 1):
            blocks = self._blocks(1.0, 1.0, zero, box, *self._limit_blocks(1.0, rt, [flat] * nb))
            for nsoft in {0, nb}:
                self._workspace(nb, nsoft, 0).fill(blocks)
                self._workspace(nb, nsoft, 0).solve()
        self.steer_prev_rad = 0.0

    def trace_qps(self, trace: list[list] | None) -> None:
        """From now on, append one list per tick to ``trace`` with a copy of every QP solved in it
        (:attr:`cosim.qp.Workspace.trace`); None stops it."""
        self.trace = trace
        for ws in self._workspaces():
            ws.trace = trace

    def _workspaces(self) -> list[Workspace]:
        return [*self._ws.values(), *([self._box] if self._box is not None else [])]

    # --- the QP's pieces ---------------------------------------------------------------------------

    @cython.ccall
    @cython.locals(dmax=cython.double, step=cython.double, prev=cython.double)
    def steer_interval(self) -> Interval:
        """(lo, hi): steer angle and rate limits around the previous steer [rad]."""
        dmax, step, prev = self._steer_max_rad, self._steer_step_rad, self.steer_prev_rad
        return max(-dmax, prev - step), min(dmax, prev + step)

    @cython.ccall
    @cython.locals(v=cython.double, decel=cython.double)
    def accel_interval(self, v: float) -> Interval:
        """Acceleration limits [m/s^2]: never more deceleration than stops the ego within the tick."""
        decel = self._decel_max_mps2
        return -min(decel, v / self.dt), self._accel_max_mps2

    @cython.ccall
    def _workspace(self, nb: int, nsoft: int, n_road: int) -> Workspace:
        """The workspace for ``nb`` barrier rows, ``nsoft`` of them relaxed, the last ``n_road`` road edges."""
        key = (nb, nsoft, min(n_road, nsoft))
        ws = self._ws.get(key)
        if ws is None:
            ws = self._ws[key] = self._new_workspace(nb, nsoft, key[2])
            ws.trace = self.trace
        return ws

    def _new_workspace(self, nb: int, nsoft: int, n_road: int) -> Workspace:
        g = self.gains
        relaxed = nsoft > 0
        w = RELAXED_TRACKING_WEIGHT if relaxed else 1.0
        penalty = 2.0 * g.relaxation_penalty
        weights: dict[str, float | list[float]] = {
            "steer": 2.0,
            "track_slack": 2.0 * w * g.slack_weight,
            "relax": [penalty] * (nsoft - n_road) + [ROAD_PENALTY_FACTOR * penalty] * n_road,
        }
        linear = {"steer": -LEFT_TIE_BREAK} if relaxed else {}
        if self.accel_input:
            weights["accel"] = 2.0 * g.accel_weight
            weights["speed_slack"] = 2.0 * w * g.speed_slack_weight
            if relaxed:
                linear["accel"] = RELAXED_BRAKE_COST  # brake as hard as the limits allow
        layout = qp.controller_layout(self.accel_input, nb, nsoft)
        if self.accel_input and not relaxed:
            _check_hard_layout(layout, nb)
        largest = max(max(w, default=0.0) if isinstance(w, list) else w for w in weights.values())
        ws = Workspace(layout, weights, linear, retry_scale=1.0 / largest if relaxed else None)
        ws.set_slack("tracking", "track_slack")
        ws.set_slack("speed_clf", "speed_slack")
        ws.set_slack("barriers", "relax")  # the first nsoft barrier rows
        ws.set_slack("relax_nonneg", "relax")
        return ws

    def _limit_blocks(self, v: float, rt: Rates, rows: list[Terms]) -> tuple[Rows, Rows]:
        """The friction and barrier blocks: the rows the steer-only interval and the full QP share."""
        amax = self._lat_accel_max_mps2
        k, f = v * rt.thd, v * rt.thf  # v theta' = f + k delta + ka a
        a3, a4 = self._cbf_a3, self._cbf_a4
        rows = [h if isinstance(h, Terms) else Terms(*h) for h in rows]  # a row as any sequence, as elsewhere
        bar_steer = [-h.lglf for h in rows]
        bar_bound = [h.lf2 + a3 * h.d1 + a4 * h.value for h in rows]
        if not self.accel_input:
            return new_tuple(Rows, ((k, -k), (), (amax - f, amax + f))), new_tuple(Rows, (bar_steer, (), bar_bound))
        ka = v * rt.tha
        friction = new_tuple(Rows, ((k, -k), (ka, -ka), (amax - f, amax + f)))
        return friction, new_tuple(Rows, (bar_steer, [-h.lga for h in rows], bar_bound))

    def _blocks(
        self, v: float, v_des: float, track: ClfRow, steer: Interval, friction: Rows, barriers: Rows
    ) -> dict[str, Rows]:
        """Every row block's changing entries (:class:`cosim.qp.Rows`) for this tick."""
        if not self.accel_input:
            return {
                "tracking": new_tuple(Rows, ((track.gd,), (), (track.b,))),
                "steer": new_tuple(Rows, ((1.0, -1.0), (), (steer[1], -steer[0]))),
                "friction": friction,
                "barriers": barriers,
            }
        acc = self.accel_interval(v)
        ev = v - v_des
        return {
            "tracking": new_tuple(Rows, ((track.gd,), (track.ga,), (track.b,))),
            "steer": new_tuple(Rows, ((1.0, -1.0), (0.0, 0.0), (steer[1], -steer[0]))),
            "friction": friction,
            "accel": new_tuple(Rows, ((0.0, 0.0), (1.0, -1.0), (acc[1], -acc[0]))),
            "speed_clf": new_tuple(Rows, ((0.0,), (2.0 * ev,), (-self.gains.speed_clf_gain * ev * ev,))),
            "barriers": barriers,
        }

    @cython.ccall
    def _fill_hard(self, ws: Workspace, v: float, v_des: float, rt: Rates, track: ClfRow, steer: Interval,
                   rows: list[Terms]) -> None:  # fmt: skip
        """The braking controller's hard QP into ``ws``: the entries :meth:`Workspace.fill` writes from
        :meth:`_blocks`. Compiled, straight into the matrices' memory on C doubles (:func:`_write_hard`, no
        blocks built: the relaxed QP builds them when it runs); plain Python, through the blocks."""
        if not cython.compiled:
            ws.fill(self._blocks(v, v_des, track, steer, *self._limit_blocks(v, rt, rows)))
            return
        cols = self._hard_columns.get(ws)
        if cols is None:
            cols = self._hard_columns[ws] = HardColumns(ws.entries)
        _write_hard(cols, v, v_des, rt, track, steer, self._hard_constants, rows)

    # --- one tick ------------------------------------------------------------------------------------

    def step(
        self, v: float, rt: Rates, track: ClfRow, obstacles: list[Terms], road: list[Terms], v_des: float = 0.0
    ) -> Command:
        """Solve one tick: tracking row ``track``, barrier rows of road users ``obstacles`` and road edges ``road``.

        ``v``: speed [m/s]; ``rt``: the heading-rate terms at the current state; ``v_des``: desired speed
        (braking controller). Order: the hard QP, the relaxed QP, the last resort.
        """
        if self.trace is not None:
            self.trace.append([])
        rows = obstacles + road
        steer = self.steer_interval()
        if not finite_data(v, v_des, rt, track, rows):
            return self._hold(v, steer)
        if self.accel_input:
            ws = self._workspace(len(rows), 0, 0)
            self._fill_hard(ws, v, v_des, rt, track, steer, rows)
            sol = ws.solve()
            if sol.status == SOLVED and isfinite(sum(sol.x)):
                return self._command(sol.x, ws.layout, v, steer, "solved", sol.solve_us, False)
            friction, barriers = self._limit_blocks(v, rt, rows)
            blocks = self._blocks(v, v_des, track, steer, friction, barriers)
            return self._recover(v, rt, steer, blocks, barriers, len(road), sol.solve_us)
        # steer only: the hard QP's interval first, the blocks of the relaxed QP only when it is needed
        box = self.hard_interval(v, rt, rows, steer)
        solve_us = 0.0
        if box is not None:
            sol, layout = self._solve_box(track, box)
            solve_us = sol.solve_us
            if sol.status == SOLVED and isfinite(sum(sol.x)):
                return self._command(sol.x, layout, v, steer, "solved", solve_us, False)
        friction, barriers = self._limit_blocks(v, rt, rows)
        blocks = self._blocks(v, v_des, track, steer, friction, barriers)
        return self._recover(v, rt, steer, blocks, barriers, len(road), solve_us)

    def _recover(
        self, v: float, rt: Rates, steer: Interval, blocks: dict[str, Rows], barriers: Rows, n_road: int,
        solve_us: float,
    ) -> Command:  # fmt: skip
        """The hard QP failed: the relaxed QP, else the last resort. ``solve_us``: PIQP's time so far [us]."""
        n = len(barriers.steer)
        ws = self._workspace(n, n, n_road)
        ws.fill(blocks)
        relaxed = ws.solve()
        solve_us += relaxed.solve_us
        if relaxed.status == SOLVED and isfinite(sum(relaxed.x)):
            return self._command(relaxed.x, ws.layout, v, steer, "relaxed", solve_us, True)
        if ws.has_retry:  # a QP without barrier rows has no slacks and no retry
            retry = ws.solve_retry()
            solve_us += retry.solve_us
            if retry.status == SOLVED and isfinite(sum(retry.x)):
                return self._command(retry.x, ws.layout, v, steer, "relaxed_retry", solve_us, True)
        # the status of the first relaxed solve names a last-resort tick
        name = "nonfinite" if relaxed.status == SOLVED else qp.status_name(relaxed.status)
        return self._last_resort(v, rt, steer, barriers, name, solve_us)

    # fmt: off
    @cython.locals(v=cython.double, lo=cython.double, hi=cython.double, amax=cython.double, k=cython.double,
                   f=cython.double, a3=cython.double, a4=cython.double, a=cython.double, b=cython.double, h=tuple,
                   value=cython.double, d1=cython.double, lf2=cython.double, lglf=cython.double)
    # fmt: on
    def hard_interval(self, v: float, rt: Rates, rows: list[Terms], steer: Interval) -> Interval | None:
        """The steer-only hard QP's feasible steers: the steer interval cut by the friction rows and every
        barrier row (each ``a delta <= b``), or None when it is empty.

        Every hard row but the HOCLF constrains the steer alone: together they are one interval, so the
        hard QP is ``min delta^2 + q slack^2`` over it (the same optimum, three rows for PIQP). One pass
        over the rows, without building the blocks (the relaxed QP builds them when it runs). On C doubles
        where compiled (the same operations in the same order as plain Python).
        """
        lo, hi = steer
        amax = self._lat_accel_max_mps2
        k, f = v * rt.thd, v * rt.thf  # friction: k delta <= amax - f and -k delta <= amax + f
        if k > 1e-12:
            hi, lo = min(hi, (amax - f) / k), max(lo, (amax + f) / -k)
        elif k < -1e-12:
            lo, hi = max(lo, (amax - f) / k), min(hi, (amax + f) / -k)
        elif amax - f < 0.0 or amax + f < 0.0:
            return None
        a3, a4 = self._cbf_a3, self._cbf_a4
        for row in rows:  # HOCBF: -lglf delta <= lf2 + a3 d1 + a4 h
            h = cython.cast(tuple, row if isinstance(row, tuple) else tuple(row))  # Terms, by position
            value, d1, lf2, lglf = h[0], h[1], h[2], h[3]
            a, b = -lglf, lf2 + a3 * d1 + a4 * value
            if a > 1e-12:
                hi = min(hi, b / a)
            elif a < -1e-12:
                lo = max(lo, b / a)
            elif b < 0.0:
                return None
        return (lo, hi) if lo <= hi else None

    def _solve_box(self, track: ClfRow, box: tuple[float, float]) -> tuple[qp.Solution, qp.Layout]:
        """``min delta^2 + q slack^2`` s.t. the HOCLF row and ``box[0] <= delta <= box[1]``."""
        ws = self._box
        if ws is None:
            ws = self._box = Workspace(qp.box_layout(), {"steer": 2.0, "track_slack": 2.0 * self.gains.slack_weight})
            ws.set_slack("tracking", "track_slack")
            ws.set_fixed("steer", "steer", (1.0, -1.0))
        ws.fill_box(track.gd, track.b, box[0], box[1])
        return ws.solve(), ws.layout

    def _last_resort(
        self, v: float, rt: Rates, steer: Interval, barriers: Rows, status: str, solve_us: float
    ) -> Command:
        """Full braking, and the steer within the rate and friction limits with the widest barrier margin."""
        accel = self.accel_interval(v)[0] if self.accel_input else 0.0
        lo, hi = self._friction_interval(v, rt, accel, steer)
        d = self.steer_prev_rad
        if barriers.steer:
            bound = barriers.bound
            if self.accel_input:  # the margins at that braking
                bound = [b - a * accel for a, b in zip(barriers.accel, barriers.bound, strict=True)]
            d = max_margin_steer(barriers.steer, bound, lo, hi)
        d = min(max(d, lo), hi)
        self.steer_prev_rad = d
        return Command(d, accel, nan, status, solve_us, True, True)

    def _hold(self, v: float, steer: Interval) -> Command:
        """Non-finite QP data: the last steer within the rate limit and full braking, no solve."""
        accel = 0.0
        if self.accel_input:  # a NaN speed has no stopping limit: the largest deceleration
            accel = self.accel_interval(v)[0] if isfinite(v) else -self.limits.decel_limit_mps2
        d = min(max(self.steer_prev_rad, steer[0]), steer[1])
        self.steer_prev_rad = d
        return Command(d, accel, nan, "nonfinite_data", 0.0, True, True)

    def _friction_interval(self, v: float, rt: Rates, accel: float, steer: Interval) -> Interval:
        """The part of the steer interval within the lateral-acceleration limit at ``accel``.

        Where they do not meet (the drift alone exceeds the limit), the end of the interval nearest to it.
        """
        lo, hi = steer
        k = v * rt.thd
        if k <= 1e-12:
            return steer
        amax = self.limits.lat_accel_max_mps2
        base = v * (rt.thf + rt.tha * accel)
        f_lo, f_hi = (-amax - base) / k, (amax - base) / k
        a, b = max(lo, f_lo), min(hi, f_hi)
        if a <= b:
            return a, b
        d = hi if f_lo > hi else lo
        return d, d

    @cython.ccall
    @cython.locals(xs=cython.double, xa=cython.double, lo=cython.double, hi=cython.double, d=cython.double,
                   accel=cython.double)  # fmt: skip
    def _command(
        self, x: list[float], layout: qp.Layout, v: float, steer: Interval, status: str, solve_us: float, relaxed: bool
    ) -> Command:
        """The solution ``x``'s inputs, clipped to the exact limits (not to the solver's tolerance)."""
        xs, lo, hi = x[layout.steer_col], steer[0], steer[1]
        d = min(max(xs, lo), hi)
        accel = 0.0
        if self.accel_input:
            lo, hi = self.accel_interval(v)
            xa = x[layout.accel_col]
            accel = min(max(xa, lo), hi)
        self.steer_prev_rad = d
        return new_tuple(Command, (d, accel, x[layout.slack_col], status, solve_us, relaxed, False))
