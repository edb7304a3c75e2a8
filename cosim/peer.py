"""``cosim bench --peer``: the same scenario through the stack a researcher writes first, in the same run.

Three ways, one process, the same scenario and steer-only controller (default dynamic_obstacle,
``hoclf-hocbf``):

- ``traci_cvxpy_rebuilt``: SUMO as its own program over TraCI's socket, and the QP written in cvxpy and
  built anew every tick (variables, constraints, problem, canonicalisation, solve);
- ``traci_cvxpy_param``: the same with the QP built once per number of barrier rows, its data
  ``cvxpy.Parameter`` values set every tick (cvxpy's DPP path: canonicalised once);
- ``cosim``: :func:`cosim.simulate.run`, libsumo in-process and PIQP.

The peer QP has the rows of :class:`cosim.controller.Controller`'s QP (paper eq. 25): the tracking
HOCLF row, the steer angle and steer rate interval, the lateral-acceleration (friction) rows and one
HOCBF per road user (eq. 24), with the same cost; when it is infeasible the same relaxed QP (a slack per
barrier row, the tracking slack weighing next to nothing, the left tie-break); when that fails too, the
same last resort. Its terms come from cosim's own functions (:class:`cosim.tracking.Tracker`,
:class:`cosim.constraints.RoadUserBarriers`, the plant's ``rates`` and ``step``), so only the solver and
SUMO's client differ. SUMO goes through :class:`cosim.sumo_bridge.SumoBridge` with ``client="traci"``
(the bridge stays the only module that talks to SUMO), with the same context subscription cosim uses:
the peer is given TraCI at its best, not a getter per vehicle and variable.

The difference from cosim's own QP is what cvxpy cannot know: cosim solves the steer-only hard QP as
an interval (an exact feasibility test, three rows for PIQP; :meth:`Controller.hard_interval`),
the peer hands the solver every row, as one writes it first. Both have the same optimum.

Needs the ``peer`` extra (``pip install -e ".[peer]"``: cvxpy and traci); only ``cosim bench --peer``
imports this module (when it runs), and nothing else in cosim imports cvxpy.
"""

from __future__ import annotations

import contextlib
import math
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from cosim import batch, frames, scene, simulate
from cosim.barriers import Terms
from cosim.config import Gains, Limits
from cosim.controller import DESIGNS, LEFT_TIE_BREAK, RELAXED_TRACKING_WEIGHT, Command, max_margin_steer
from cosim.errors import InputError
from cosim.scripts import ScriptRunner
from cosim.sumo_bridge import Actor, RunFiles, SumoBridge, write_routes
from cosim.tracking import ClfRow, Tracker, Tracking
from cosim.tyres import Tyres
from cosim.vehicle import ConstantSpeed, PlantState, Rates

SOLVER_PREFERENCE = ("PIQP", "CLARABEL", "OSQP")  # cosim's own solver first: only the plumbing differs
PEER_CONTROLLERS = ("hoclf", "hoclf-hocbf")  # the steer-only controllers (the peer QP has no acceleration)


def _cvxpy():
    import cvxpy  # the optional extra; about 0.7 s to import

    return cvxpy


def pick_solver() -> str:
    """The first installed cvxpy solver of :data:`SOLVER_PREFERENCE`."""
    installed = set(_cvxpy().installed_solvers())
    for name in SOLVER_PREFERENCE:
        if name in installed:
            return name
    raise RuntimeError(f"none of the QP solvers {SOLVER_PREFERENCE} is installed for cvxpy")


class QpData(NamedTuple):
    """One tick's QP data, ``z = (delta, slack)``: rows ``steer_i delta (- slack) <= bound_i``."""

    gd: float  # tracking row: gd delta - slack <= b
    b: float
    lo: float  # steer interval [rad]
    hi: float
    k: float  # friction: |f + k delta| <= amax  ->  k delta <= amax - f,  -k delta <= amax + f
    f_up: float
    f_dn: float
    bar_a: list[float]  # barrier rows: bar_a delta <= bar_b (eq. 24 as -L_g L_f h delta <= ...)
    bar_b: list[float]


class PeerController:
    """The steer-only controller's QPs in cvxpy; ``rebuild`` True: a new problem every tick.

    State across ticks, as in :class:`cosim.controller.Controller`: ``steer_prev_rad``.
    """

    def __init__(self, gains: Gains, limits: Limits, dt: float, solver: str, rebuild: bool):
        self.gains, self.limits, self.dt, self.solver, self.rebuild = gains, limits, dt, solver, rebuild
        self.cp = _cvxpy()
        self.steer_prev_rad = 0.0
        self._param: dict[tuple[int, bool], tuple] = {}  # (barrier rows, relaxed) -> (problem, vars, params)

    def data(self, v: float, rt: Rates, track: ClfRow, rows: list[Terms]) -> QpData:
        lim, g = self.limits, self.gains
        step = lim.steer_rate_max_radps * self.dt
        lo = max(-lim.steer_max_rad, self.steer_prev_rad - step)
        hi = min(lim.steer_max_rad, self.steer_prev_rad + step)
        amax = lim.lat_accel_max_mps2
        k, f = v * rt.thd, v * rt.thf
        bar_a = [-h.lglf for h in rows]
        bar_b = [h.lf2 + g.cbf_a3 * h.d1 + g.cbf_a4 * h.value for h in rows]
        return QpData(track.gd, track.b, lo, hi, k, amax - f, amax + f, bar_a, bar_b)

    def step(self, v: float, rt: Rates, track: ClfRow, rows: list[Terms]) -> Command:
        """The hard QP, the relaxed QP, the last resort (as :meth:`cosim.controller.Controller.step`)."""
        q = self.data(v, rt, track, rows)
        t0 = time.perf_counter_ns()
        for relaxed in (False, True):
            x = self._solve(q, relaxed)
            if x is not None:
                d = min(max(x[0], q.lo), q.hi)
                self.steer_prev_rad = d
                us = (time.perf_counter_ns() - t0) * 1e-3
                return Command(d, 0.0, x[1], "relaxed" if relaxed else "solved", us, relaxed, False)
        d = self._last_resort(q)
        self.steer_prev_rad = d
        return Command(d, 0.0, math.nan, "failed", (time.perf_counter_ns() - t0) * 1e-3, True, True)

    def _solve(self, q: QpData, relaxed: bool) -> tuple[float, float] | None:
        cp = self.cp
        if self.rebuild:
            prob, d, s = self._problem(q, relaxed)
        else:
            prob, d, s, set_data = self._parametrised(len(q.bar_a), relaxed)
            set_data(q)
        try:
            prob.solve(solver=self.solver)
        except cp.error.SolverError:
            return None
        if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or d.value is None:  # infeasible: the next QP
            return None
        return float(d.value), float(s.value)

    def _cost(self, d, s, xi, relaxed: bool):
        """``delta^2 + q slack^2`` (hard); relaxed: ``delta^2 + w q slack^2 + p sum xi^2 - c delta``."""
        cp, g = self.cp, self.gains
        if not relaxed:
            return cp.square(d) + g.slack_weight * cp.square(s)
        return (cp.square(d) + RELAXED_TRACKING_WEIGHT * g.slack_weight * cp.square(s)
                + g.relaxation_penalty * cp.sum_squares(xi) - LEFT_TIE_BREAK * d)  # fmt: skip

    def _problem(self, q: QpData, relaxed: bool):
        """A new cvxpy problem with this tick's numbers in it."""
        cp = self.cp
        d, s = cp.Variable(), cp.Variable()
        n = len(q.bar_a)
        xi = cp.Variable(n) if relaxed and n else None
        cons = [q.gd * d - s <= q.b, d <= q.hi, -d <= -q.lo, q.k * d <= q.f_up, -q.k * d <= q.f_dn]
        if n:
            lhs = np.array(q.bar_a) * d
            cons += [lhs - xi <= np.array(q.bar_b), xi >= 0] if xi is not None else [lhs <= np.array(q.bar_b)]
        return cp.Problem(cp.Minimize(self._cost(d, s, xi, relaxed)), cons), d, s

    def _parametrised(self, n: int, relaxed: bool):
        """The problem for ``n`` barrier rows, built once; its ``set_data`` fills the parameters."""
        key = (n, relaxed)
        if key not in self._param:
            cp = self.cp
            d, s = cp.Variable(), cp.Variable()
            gd, b, lo, hi, k, fu, fd = (cp.Parameter() for _ in range(7))
            cons = [gd * d - s <= b, d <= hi, -d <= -lo, k * d <= fu, -k * d <= fd]
            xi = None
            if n:
                a, bb = cp.Parameter(n), cp.Parameter(n)
                xi = cp.Variable(n) if relaxed else None
                cons += [a * d - xi <= bb, xi >= 0] if relaxed else [a * d <= bb]
            prob = cp.Problem(cp.Minimize(self._cost(d, s, xi, relaxed)), cons)

            def set_data(q: QpData) -> None:
                for p, val in ((gd, q.gd), (b, q.b), (lo, q.lo), (hi, q.hi), (k, q.k), (fu, q.f_up), (fd, q.f_dn)):
                    p.value = val
                if n:
                    a.value, bb.value = np.array(q.bar_a), np.array(q.bar_b)

            self._param[key] = (prob, d, s, set_data)
        return self._param[key]

    def _last_resort(self, q: QpData) -> float:
        """The steer within the rate and friction limits with the widest barrier margin."""
        lo, hi = q.lo, q.hi
        if q.k > 1e-12:
            f_lo, f_hi = -q.f_dn / q.k, q.f_up / q.k
            if max(lo, f_lo) <= min(hi, f_hi):
                lo, hi = max(lo, f_lo), min(hi, f_hi)
            else:
                lo = hi = hi if f_lo > hi else lo
        d = max_margin_steer(q.bar_a, q.bar_b, lo, hi) if q.bar_a else self.steer_prev_rad
        return min(max(d, lo), hi)


class PeerTick(NamedTuple):
    t_s: float
    x_m: float  # CG [m]
    y_m: float
    steer_rad: float
    status: str
    tick_us: float  # the whole tick [us]
    controller_us: float  # the cvxpy part: build (or set parameters), canonicalise, solve, all QPs [us]
    sumo_step_us: float  # SUMO's step over TraCI [us]
    traci_us: float  # every TraCI command of the tick after sensing: moveToXY, setSpeed, the step [us]


class _PeerRig(NamedTuple):
    """What every tick of a peer run uses, built once before SUMO starts."""

    plant: ConstantSpeed
    tracker: Tracker
    sources: simulate.Sources  # the design's barrier rows and road users' radii
    scripts: ScriptRunner


def run_peer(sn: scene.Scene, kind: str, ctl: PeerController, files: RunFiles, ticks: int) -> list[PeerTick]:
    """The tick loop a researcher writes: SUMO over TraCI, terms from cosim, the QP in cvxpy.

    ``ticks``: at most this many ticks (0: the scenario's). The same stages as :func:`cosim.simulate.tick`
    for a scenario without sensor noise or actuation delay, crash scripts included.
    """
    sc = sn.scenario
    rb = sc.robustness
    if rb.position_noise_m or rb.velocity_noise_mps or rb.actuation_delay_s:
        raise ValueError(f"{sc.name}: the peer comparison takes scenarios without [robustness] noise or delay")
    rig = _rig(sn, kind)
    bridge = SumoBridge(client="traci")
    write_routes(files.routes, list(sn.actor_routes))
    bridge.start(str(sc.network.net_file), sc.dt_s, sc.seed, files, sc.sumo.arguments())
    out: list[PeerTick] = []
    try:
        ego = simulate.insert_ego(bridge, sn)
        k0 = round(bridge.time_s() / sc.dt_s) - 1
        n = sc.ticks if ticks <= 0 else min(ticks, sc.ticks)
        for k in range(n):
            row, ego, tr = _peer_tick(bridge, sn, rig, ctl, ego, (k + k0) * sc.dt_s)
            out.append(row)
            if _arrived(sn, tr):
                break
    finally:
        bridge.close()
    return out


def _rig(sn: scene.Scene, kind: str) -> _PeerRig:
    """The plant, tracker, barrier rows of controller ``kind`` and crash scripts of scene ``sn``."""
    sc, p = sn.scenario, sn.params
    plant = ConstantSpeed(p, sc.ego.speed_mps, Tyres(p, sc.limits.friction_mu))
    tracker = Tracker(sn.path, sc.reference.tracking, sc.reference.lookahead_m, sn.goal_xy, sc.gains)
    sources = simulate.row_sources(DESIGNS[kind], sn, plant)
    return _PeerRig(plant, tracker, sources, ScriptRunner(sc.actors, sn.conflict_s))


def _peer_tick(bridge: SumoBridge, sn: scene.Scene, rig: _PeerRig, ctl: PeerController, ego: PlantState,
               t_s: float) -> tuple[PeerTick, PlantState, Tracking]:  # fmt: skip
    """One tick at ``t_s`` [s]: sense, rows, the cvxpy QP, crash scripts, integrate, place, SUMO's step.
    Returns its timings, the ego's next state and the tracking terms (for the end test)."""
    perf = time.perf_counter_ns
    p, dt_s = sn.params, sn.scenario.dt_s
    t0 = perf()
    seen = bridge.actors()
    s, v = ego.state, ego.speed_mps
    rt = rig.plant.rates(s, v)
    tr = rig.tracker(s, v, rt, False)
    rows = rig.sources.obstacles(s, v, rt, seen, rig.sources.radii(seen))
    cmd = ctl.step(v, rt, tr.row, rows)
    if rig.scripts.pending:
        _run_scripts(bridge, rig.scripts, t_s, tr.s_m, ego, seen)
    nxt = rig.plant.step(s, v, cmd.steer_rad, 0.0, dt_s)
    ns = nxt.state
    t_place = perf()
    bridge.place_ego(*frames.front_from_cg(p, ns.x, ns.y, ns.psi), ns.psi, nxt.speed_mps, 0.0)
    t1 = perf()
    bridge.step()
    t2 = perf()
    row = PeerTick(
        t_s,
        s.x,
        s.y,
        cmd.steer_rad,
        cmd.status,
        (t2 - t0) * 1e-3,
        cmd.solve_us,
        (t2 - t1) * 1e-3,
        (t2 - t_place) * 1e-3,
    )
    return row, nxt, tr


def _run_scripts(bridge: SumoBridge, scripts: ScriptRunner, t_s: float, ego_s_m: float, ego: PlantState,
                 seen: list[Actor]) -> None:  # fmt: skip
    """The crash-script steps due at ``t_s`` [s], the ego at arc ``ego_s_m`` [m] of its path, sent to SUMO."""
    s, v = ego.state, ego.speed_mps
    present = bridge.present()
    xy = {a.id: (a.x, a.y) for a in seen}
    for vid in scripts.need_positions(present) - xy.keys():  # the sensed ones need no extra TraCI call
        xy[vid] = bridge.centre(vid)
    for vid, st in scripts.due(t_s, ego_s_m, (s.x, s.y), v, xy, present):
        bridge.command(vid, st.speed_mode, st.speed_mps, st.lane, st.lane_change_duration_s, st.route)


def _arrived(sn: scene.Scene, tr: Tracking) -> bool:
    """The run is over: within the goal tolerance (goal tracking) or the front near the path's end."""
    sc = sn.scenario
    if sc.reference.tracking == "goal":
        return tr.goal_distance_m <= sc.reference.goal_tolerance_m
    return tr.s_m >= sn.path.length_m - sn.params.cg_to_front_m - 0.5


def _median(xs: list[float]) -> float:
    return round(float(np.median(xs)), 2) if xs else math.nan


def deviations(peer: list[PeerTick], ref: list) -> dict:
    """The largest steer [rad] and CG position [m] differences of a peer run from cosim's ``ref`` ticks
    (:class:`cosim.tables.TickRow`), tick by tick, and the ticks where they solved a different QP."""
    pairs = list(zip(peer, ref[: len(peer)], strict=True))
    return {
        "ticks_compared": len(pairs),
        "max_steer_deviation_rad": max((abs(a.steer_rad - b.steer_rad) for a, b in pairs), default=0.0),
        "max_position_deviation_m": max(
            (math.hypot(a.x_m - b.ego_x_m, a.y_m - b.ego_y_m) for a, b in pairs), default=0.0
        ),  # fmt: skip
        # the hard QP in one, the relaxed in the other (cosim's last resort counts as a relaxed tick)
        "qp_mismatch_ticks": sum((a.status == "relaxed" or a.status == "failed") != b.relaxed for a, b in pairs),
        "relaxed_ticks": sum(a.status != "solved" for a in peer),  # relaxed QP or last resort
    }


def compare(scenario_path: str, kind: str = "hoclf-hocbf", ticks: int = 0, repeat: int = 3,
            solver: str | None = None, fcd: bool = True) -> dict:  # fmt: skip
    """Run the scenario the three ways and compare: per-tick medians, their ratios, the largest deviations.

    ``ticks``: how many ticks of each run are measured and compared (0: all of them); ``repeat``: cosim
    runs (its medians are over the same ticks of every run; the first warms caches); ``fcd``: SUMO writes
    its FCD output in every run (False: in none).
    """
    if kind not in PEER_CONTROLLERS:
        raise InputError(f"--controller: --peer compares the steer-only {', '.join(PEER_CONTROLLERS)}, got {kind!r}")
    installed = _cvxpy().installed_solvers()
    if solver is not None and solver.upper() not in installed:
        raise InputError(f"--peer-solver: {solver!r} is not installed for cvxpy; installed: {', '.join(installed)}")
    sc = batch.prepare(scenario_path)
    sn = scene.build(sc)
    solver = solver.upper() if solver else pick_solver()
    result: dict = {"scenario": sc.name, "controller": kind, "dt_s": sc.dt_s, "cvxpy_solver": solver, "fcd": fcd}
    with tempfile.TemporaryDirectory(prefix="cosim-peer-") as tmp:

        def files(tag: str) -> RunFiles:
            fcd_file, log, routes = (str(Path(tmp) / f"{tag}.{n}") for n in ("fcd.xml", "log", "rou.xml"))
            return RunFiles(fcd_file if fcd else None, log, routes)

        cosim_ticks = []
        bridge = SumoBridge()
        for i in range(max(repeat, 1)):
            rec = simulate.run(sn, kind, bridge, files(f"cosim{i}"))
            cosim_ticks.append(rec.ticks if ticks <= 0 else rec.ticks[:ticks])
        ref = cosim_ticks[-1]
        n = len(ref)
        peers = {}
        # TraCI prints its connection retries on stdout, which carries the JSON result
        with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")  # counted as solved, checked
            for name, rebuild in (("traci_cvxpy_rebuilt", True), ("traci_cvxpy_param", False)):
                ctl = PeerController(sc.gains, sc.limits, sc.dt_s, solver, rebuild)
                peers[name] = run_peer(sn, kind, ctl, files(name), n)
    flat = [t for run in cosim_ticks for t in run]
    cosim_tick = _median([t.step_us for t in flat])
    result["ticks_measured"] = n
    result["measured"] = f"the first {n} of {sc.ticks} ticks of every run" if n < sc.ticks else "every tick"
    result["ticks_of_scenario"] = sc.ticks
    result["cosim"] = {
        "runs": len(cosim_ticks),
        "tick_us_median": cosim_tick,
        "controller_us_median": _median([t.controller_us for t in flat]),
        "sumo_step_us_median": _median([t.sumo_step_us for t in flat]),
    }
    for name, pt in peers.items():
        tick = _median([t.tick_us for t in pt])
        result[name] = {
            "tick_us_median": tick,
            "controller_us_median": _median([t.controller_us for t in pt]),
            "sumo_step_us_median": _median([t.sumo_step_us for t in pt]),
            "traci_us_median": _median([t.traci_us for t in pt]),
            "ratio_to_cosim": round(tick / cosim_tick, 1),
            **deviations(pt, ref),
        }
    result["cosim"]["relaxed_ticks"] = sum(t.relaxed for t in ref)
    return result
