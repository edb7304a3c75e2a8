"""The co-simulation tick loop, as named stages.

Tick k is time ``t_k = k dt``, the label SUMO gives the state it reached in its step at ``t_k`` (its
outputs such as fcd.xml use the same label; ``libsumo.simulation.getTime()`` is then already
``t_k + dt``). SUMO's first step, at t = 0, inserts the vehicles and places the ego at s_0. Each tick:

    sensed   = sense(...)          # SUMO's road users at t_k near the ego, and as the sensor model sees them
    rows     = constrain(...)      # road plan (braking), tracking row, one HOCBF per road user, road edges
    cmd      = controller.step()   # the QP in PIQP: hard, relaxed, last resort
    applied  = act(...)            # actuation delay; crash scripts send their SUMO commands
    nxt      = plant.step(...)     # s_{k+1}: the single-track model
    advance(...)                   # moveToXY of s_{k+1}'s front bumper, SUMO's step: it reaches t_{k+1}
    record(...)                    # what the tick's rows are made of (the rows are built after the loop)

The loop ends after the scenario's ticks, when a goal is reached, or when the ego runs off the end of
its reference path. State carried across ticks lives in the :class:`Loop`'s objects, each documented:
the plant's state (:class:`cosim.vehicle.PlantState`), the tracker's segment hint, the controller's previous steer, the
road plan's offset and yielding (:class:`cosim.passing.RoadPlan`), the sensor's random generator, the commands in
flight, the scripts still pending.
"""

from __future__ import annotations

import contextlib
import functools
import gc
import math
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from time import perf_counter_ns
from typing import NamedTuple

import cython
import numpy as np
from cython.cimports.libc.math import isfinite  # libm's, called from C where compiled (setup.py)

from cosim import constraints, frames, passing
from cosim.barriers import Terms
from cosim.config import Robustness, VehicleParams
from cosim.controller import DESIGNS, Command, Controller, Design
from cosim.errors import PlantDiverged, RunTimeout
from cosim.frames import front_from_cg
from cosim.scene import Scene
from cosim.scripts import ScriptRunner
from cosim.sumo_bridge import Actor, RunFiles, SumoBridge, write_routes
from cosim.tables import ActorRow, TickRow
from cosim.tracking import Tracker, Tracking
from cosim.tuples import new_tuple
from cosim.tyres import Tyres
from cosim.vehicle import (
    ConstantSpeed,
    PlantState,
    Rates,
    State,
    VariableSpeed,
    critical_speed_mps,
    lateral_accel,
)

DEADLINE_EVERY = 50  # ticks between checks of a run's wall-time deadline


@dataclass
class Record:
    """What one run produced: the rows of its tables and what happened (the tick loop appends)."""

    scene: Scene
    controller: str
    goal: tuple[float, float]  # the point goal_distance_m is measured to [m]
    barrier_value: Callable[[State, Actor, float], float]  # h of a road user (circle or disc pairs) [m^2]
    ticks: list[TickRow] = field(default_factory=list)
    actors: list[ActorRow] = field(default_factory=list)
    static_shapes: dict[str, tuple] = field(default_factory=dict)  # obstacle id -> polygon, as SUMO has it
    script_log: list[tuple[float, str, int]] = field(default_factory=list)  # (t [s], actor, step) fired
    end_reason: str = "duration"
    # per tick, what its rows are made of (references, no copies); :meth:`build_rows` turns them into
    # ``ticks`` and ``actors`` after the loop, so the tick only appends one tuple
    raw: list[TickRaw] = field(default_factory=list)
    tick_us: list[float] = field(default_factory=list)  # wall time of each whole tick, recording included [us]
    rows_s: float = 0.0  # wall time of build_rows after the loop [s]

    @property
    def params(self) -> VehicleParams:
        return self.scene.params

    def build_rows(self) -> None:
        """One TickRow of the ego per tick, one ActorRow per road user and tick (``h`` at the true
        positions); empties ``raw``."""
        actors, ticks = self.actors, self.ticks
        for (t_s, ego, truth, rows, out, yield_to), tick_us in zip(self.raw, self.tick_us, strict=True):
            s, v = ego.state, ego.speed_mps
            for a, rad in zip(truth, rows.radii, strict=True):
                h = self.barrier_value(s, a, rad)
                actors.append(
                    ActorRow(t_s, a.id, a.kind, a.x, a.y, a.heading, a.length, a.width, a.speed, a.vx, a.vy, rad, h)
                )
            tr, cmd = rows.tracking, out.cmd
            steer, accel = out.steer_rad, out.accel_mps2
            ticks.append(
                TickRow(
                    t_s=t_s, ego_x_m=s.x, ego_y_m=s.y, ego_psi_rad=s.psi, ego_beta_rad=s.beta, ego_r_radps=s.r,
                    ego_v_mps=v, steer_rad=steer, slack=cmd.slack, lateral_error_m=tr.lateral_error_m,
                    goal_distance_m=tr.goal_distance_m, qp_status=cmd.status, fallback=cmd.fallback,
                    solve_us=cmd.solve_us, controller_us=out.controller_us, step_us=tick_us,
                    sumo_step_us=out.sumo_step_us, accel_mps2=accel,
                    lat_accel_mps2=lateral_accel(rows.rates, v, steer, accel), relaxed=cmd.relaxed,
                    kinematic=out.next.kinematic, yield_to=yield_to or "",
                )
            )  # fmt: skip
        self.raw = []


class Sensed(NamedTuple):
    truth: list[Actor]  # road users and static obstacles as SUMO has them
    seen: list[Actor]  # the same as the controller senses them (with the sensor model's noise)


class Rows(NamedTuple):
    """What the QP of one tick is made of."""

    rates: Rates  # heading-rate terms of the plant's design model at the ego's state
    tracking: Tracking
    obstacles: list[Terms]  # HOCBF terms of the road users the design gives a barrier
    road: list[Terms]  # road-edge HOCBF terms
    radii: list[float]  # barrier radius of every sensed actor, in the order of Sensed.truth [m]


class Outcome(NamedTuple):
    """What one tick did."""

    cmd: Command  # the controller's command
    steer_rad: float  # the inputs that took effect (after the actuation delay)
    accel_mps2: float
    next: PlantState  # the plant's state at the next tick
    controller_us: float  # constrain + solve wall time [us]
    sumo_step_us: float  # SUMO's step alone [us]


class TickRaw(NamedTuple):
    """What one tick's rows are made of, as the tick left it (see :meth:`Record.build_rows`)."""

    t_s: float  # tick label [s]
    ego: PlantState  # the ego at t_s
    truth: list[Actor]  # road users and static obstacles as SUMO has them
    rows: Rows
    out: Outcome
    yield_to: str | None  # the road user the road plan yields to at a turn this tick, or None


class SensorModel:
    """Seeded Gaussian noise on every road user's position and velocity as the controller senses it.

    State across ticks: ``rng``, the random generator (seeded by ``[robustness] seed``).
    """

    def __init__(self, rb: Robustness):
        self.position_sd_m, self.velocity_sd_mps = rb.position_noise_m, rb.velocity_noise_mps
        self.noisy = rb.position_noise_m > 0 or rb.velocity_noise_mps > 0
        self.rng = np.random.default_rng(rb.seed)

    def __call__(self, actors: list[Actor]) -> list[Actor]:
        if not self.noisy:
            return actors
        return [a if a.kind == "static" else self._perturb(a) for a in actors]

    def _perturb(self, a: Actor) -> Actor:
        """``a`` as sensed: with velocity noise its speed is that of the sensed velocity (what the cone form
        and the passing rule read as moving or stopped), else SUMO's."""
        p, w, n = self.position_sd_m, self.velocity_sd_mps, self.rng.standard_normal
        x, y = a.x + p * n(), a.y + p * n()
        vx, vy = a.vx + w * n(), a.vy + w * n()
        return a._replace(x=x, y=y, vx=vx, vy=vy, speed=math.hypot(vx, vy) if w > 0.0 else a.speed)


class ActuationDelay:
    """Commands in flight: a command takes effect ``ticks`` ticks after it was given (zero before).

    State across ticks: ``queue``, the (steer [rad], accel [m/s^2]) commands given but not yet applied.
    """

    def __init__(self, ticks: int):
        self.queue: deque[tuple[float, float]] = deque([(0.0, 0.0)] * ticks)

    def __call__(self, steer_rad: float, accel_mps2: float) -> tuple[float, float]:
        self.queue.append((steer_rad, accel_mps2))
        return self.queue.popleft()


@cython.dataclasses.dataclass
@cython.cclass
class Loop:
    """The objects the ticks of one run share. Where compiled, an extension type: the tick's stages
    (their ``lp`` a C-typed Loop) read its fields without an attribute lookup."""

    scene: Scene
    design: Design
    bridge: SumoBridge
    plant: ConstantSpeed | VariableSpeed
    tracker: Tracker
    controller: Controller
    obstacle_rows: constraints.ObstacleRows
    road_rows: constraints.RoadRows
    sensor: SensorModel
    delay: ActuationDelay
    scripts: ScriptRunner
    record: Record
    dt_s: float  # tick
    v_des_mps: float  # the ego's desired speed (the speed CLF's target)
    goal_tolerance_m: float | None  # tracking = "goal": the run ends this close to the goal; else None
    end_s_m: float  # path tracking: the run ends when the ego's projection passes this arc length
    radii: Callable[[list[Actor]], list[float]]  # each sensed road user's barrier radius [m]
    plan: passing.RoadPlan | None = None  # lane-use rules, passing and yielding (braking controller), else None


class Sources(NamedTuple):
    """The barrier rows a design plugs in and how a road user's barrier is measured, chosen once before
    the loop (``[gains] barrier_shape``)."""

    obstacles: constraints.ObstacleRows
    road: constraints.RoadRows
    radii: Callable[[list[Actor]], list[float]]  # each sensed road user's barrier radius [m]
    value: Callable[[State, Actor, float], float]  # h of a road user at the ego's state [m^2]


def row_sources(design: Design, scene: Scene, plant: ConstantSpeed | VariableSpeed) -> Sources:
    """The barrier-row sources a design plugs in: circles or disc pairs for road users, road edges."""
    g, p = scene.scenario.gains, scene.params
    road_rows = constraints.RoadEdgeBarriers(scene.road_bounds, p, g) if design.road_edges else constraints.no_road_rows
    if g.barrier_shape == "discs":
        cover = constraints.RoadUserDiscs(p, g, design.accel_input, design.behind_exempt, plant.yaw_rates)
        obstacles = cover if design.actor_barriers else constraints.no_obstacle_rows
        return Sources(obstacles, road_rows, cover.radii, cover.value)
    obstacles = constraints.no_obstacle_rows
    if design.actor_barriers:
        obstacles = constraints.RoadUserBarriers(p, g, design.accel_input, design.behind_exempt)
    radii = functools.partial(constraints.barrier_radii, g, p.circumradius_m)
    return Sources(obstacles, road_rows, radii, constraints.circle_value)


def run(
    scene: Scene, kind: str, bridge: SumoBridge, files: RunFiles, deadline: float | None = None,
    qp_trace: list | None = None, on_ticks: Callable[[int], None] | None = None,
) -> Record:  # fmt: skip
    """Run ``scene`` with controller ``kind`` through ``bridge``; SUMO writes ``files.fcd`` and ``files.log``.

    ``deadline``: a ``time.monotonic()`` value; past it the run raises :class:`RunTimeout` (checked every
    :data:`DEADLINE_EVERY` ticks). ``qp_trace``: a list that gets a copy of every QP the run solves
    (:meth:`Controller.trace_qps`). ``on_ticks(k)``: called every :data:`DEADLINE_EVERY` ticks with the
    number of ticks run (a progress bar).
    """
    lp = _setup(scene, DESIGNS[kind], bridge)
    if qp_trace is not None:
        lp.controller.trace_qps(qp_trace)
    write_routes(files.routes, list(scene.actor_routes))
    sc = scene.scenario
    bridge.start(str(sc.network.net_file), sc.dt_s, sc.seed, files, sc.sumo.arguments())
    try:
        ego = _insert(lp)
        with collector_paused():
            k0 = round(bridge.time_s() / sc.dt_s) - 1  # label of the state SUMO reached in its last step
            for k in range(sc.ticks):
                if k % DEADLINE_EVERY == 0:
                    if deadline is not None and time.monotonic() > deadline:
                        raise RunTimeout(f"past its wall-time budget at t = {k * sc.dt_s:g} s of {sc.duration_s:g} s")
                    if on_ticks is not None:
                        on_ticks(k)
                ego, end = tick(lp, (k + k0) * sc.dt_s, ego)
                if end:
                    lp.record.end_reason = end
                    break
            t0 = time.perf_counter()
            lp.record.build_rows()
            lp.record.rows_s = time.perf_counter() - t0
    finally:
        lp.record.script_log = lp.scripts.fired
        bridge.close()
    return lp.record


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off, and back on after if it was on: the loop and the rows allocate
    only acyclic tuples, so its pauses (which grow with what the run keeps) would only add jitter."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def sumo_alone(
    scene: Scene, bridge: SumoBridge, files: RunFiles, ticks: int, after_step: Callable[[int], None] | None = None
) -> list[float]:
    """SUMO's step on its own: the scene's road users and the ego inserted as :func:`run` does, then
    ``ticks`` steps with no controller and nothing sent (the ego keeps its start speed along its lane).
    Each step's wall time [us]. ``after_step(k)``, if given, runs after step ``k`` (0-based), untimed:
    what shares the core with SUMO in place of cosim's tick (``cosim bench``'s interleaved PIQP)."""
    lp = _setup(scene, DESIGNS["hoclf"], bridge)
    write_routes(files.routes, list(scene.actor_routes))
    sc = scene.scenario
    bridge.start(str(sc.network.net_file), sc.dt_s, sc.seed, files, sc.sumo.arguments())
    perf = perf_counter_ns
    out = []
    try:
        _insert(lp)
        with collector_paused():  # as in the loop
            for k in range(ticks):
                t0 = perf()
                bridge.step()
                out.append((perf() - t0) * 1e-3)
                if after_step is not None:
                    after_step(k)
    finally:
        bridge.close()
    return out


def _setup(scene: Scene, design: Design, bridge: SumoBridge) -> Loop:
    sc, p = scene.scenario, scene.params
    v0 = sc.ego.speed_mps
    tyres = Tyres(p, sc.limits.friction_mu)
    if design.accel_input:
        plant: ConstantSpeed | VariableSpeed = VariableSpeed(p, sc.gains.kinematic_below_mps, tyres)
    else:
        plant = ConstantSpeed(p, v0, tyres)
    ref = sc.reference
    tracker = Tracker(scene.path, ref.tracking, ref.lookahead_m, scene.goal_xy, sc.gains)
    sources = row_sources(design, scene, plant)
    plan, road_rows = None, sources.road
    lane_rules = passing.resolve(sc.gains) != ("always", False)  # else the road edges are the full road's
    if design.road_edges and (lane_rules or sc.gains.yield_on_turns or sc.gains.turn_lat_accel_mps2 > 0):
        plan = passing.RoadPlan(scene, sources.radii, sc.dt_s)
        if lane_rules:
            road_rows = passing.RuledRoadEdges(plan, p, sc.gains)
        if plan.passing:
            tracker = passing.OffsetTracker(tracker, plan)
    return Loop(
        scene=scene,
        design=design,
        bridge=bridge,
        plant=plant,
        tracker=tracker,
        controller=Controller(design, sc.gains, sc.limits, sc.dt_s),
        obstacle_rows=sources.obstacles,
        road_rows=road_rows,
        sensor=SensorModel(sc.robustness),
        delay=ActuationDelay(round(sc.robustness.actuation_delay_s / sc.dt_s)),
        scripts=ScriptRunner(sc.actors, scene.conflict_s),
        record=Record(scene, design.name, tracker.goal, sources.value),
        dt_s=sc.dt_s,
        v_des_mps=v0,
        goal_tolerance_m=ref.goal_tolerance_m if ref.tracking == "goal" else None,
        end_s_m=scene.path.length_m - p.cg_to_front_m - 0.5,
        radii=sources.radii,
        plan=plan,
    )


def insert_ego(bridge: SumoBridge, scene: Scene) -> PlantState:
    """The ego, the static obstacles and the first SUMO step; the ego's state at the first tick."""
    sc, p = scene.scenario, scene.params
    bridge.sensing_range_m = sc.gains.sensing_range_m
    bridge.add_ego(list(sc.ego.route), sc.ego.lane, sc.ego.depart_pos_m, p.length_m, p.width_m, sc.ego.speed_mps)
    for oid, shape in scene.obstacle_shapes.items():
        bridge.add_obstacle(oid, shape)
    s = scene.start
    bridge.insert(*frames.front_from_cg(p, s.x, s.y, s.psi), s.psi, sc.ego.speed_mps)
    return PlantState(s, sc.ego.speed_mps, False)


@cython.locals(lp=Loop)
def _insert(lp: Loop) -> PlantState:
    """:func:`insert_ego`, and the static obstacles' polygons as SUMO has them into the record."""
    ego = insert_ego(lp.bridge, lp.scene)
    lp.record.static_shapes = {o.actor.id: o.shape for o in lp.bridge.static}
    return ego


@cython.locals(lp=Loop, ps=tuple, st=tuple, total=cython.double)
def tick(lp: Loop, t_s: float, ego: PlantState) -> tuple[PlantState, str | None]:
    """One tick at time label ``t_s`` [s]: the ego's state at the next tick, and why the run ends (or None)."""
    perf = perf_counter_ns
    t0 = perf()
    sensed = sense(lp)
    c0 = perf()
    rows = constrain(lp, ego, sensed)
    v_des = lp.v_des_mps if lp.plan is None else lp.plan.speed_target(lp.v_des_mps)  # 0 while yielding
    cmd = lp.controller.step(ego.speed_mps, rows.rates, rows.tracking.row, rows.obstacles, rows.road, v_des)
    c1 = perf()
    steer, accel = act(lp, t_s, ego, sensed, rows, cmd)
    nxt = lp.plant.step(ego.state, ego.speed_mps, steer, accel, lp.dt_s)
    ps = cython.cast(tuple, nxt)  # the next state and speed finite: one sum, in C where compiled
    st = cython.cast(tuple, ps[0])
    total = st[0]
    total += st[1]
    total += st[2]
    total += st[3]
    total += st[4]
    total += ps[1]
    if not isfinite(total):
        raise PlantDiverged(diverged(lp.scene.params, t_s, ego.speed_mps))
    sumo_ns = advance(lp, nxt, accel)
    out = new_tuple(Outcome, (cmd, steer, accel, nxt, (c1 - c0) * 1e-3, sumo_ns * 1e-3))
    record(lp, t_s, ego, sensed, rows, out)
    end = end_reason(lp, rows.tracking)
    lp.record.tick_us.append((perf() - t0) * 1e-3)
    return nxt, end


def diverged(p: VehicleParams, t_s: float, v_mps: float) -> str:
    """Why a run stops at tick ``t_s`` [s] whose next state is not finite (speed ``v_mps`` [m/s] before it)."""
    why = f"the ego's state is not finite after t = {t_s:.2f} s: the vehicle model diverged"
    v_crit = critical_speed_mps(p)
    if p.tyre == "linear" and v_mps > v_crit:
        why += (
            f" (linear tyres on an oversteering car, lf cf > lr cr: above its critical speed, {v_crit:.2g} m/s, "
            f"the model is unstable; the ego was at {v_mps:.3g} m/s)"
        )
    return why


@cython.locals(lp=Loop)
def sense(lp: Loop) -> Sensed:
    """SUMO's road users within the sensing range and the static obstacles, true and as sensed."""
    truth = lp.bridge.actors()
    return new_tuple(Sensed, (truth, lp.sensor(truth) if lp.sensor.noisy else truth))


@cython.locals(lp=Loop)
def constrain(lp: Loop, ego: PlantState, sensed: Sensed) -> Rows:
    """The tracking row and the barrier rows the design plugs in, at the ego's state."""
    s, v = ego.state, ego.speed_mps
    if lp.plan is not None:  # this tick's road bounds and reference offset, before the rows
        lp.plan.observe(s, v, sensed.seen)
    rt = lp.plant.rates(s, v)
    tr = lp.tracker(s, v, rt, lp.design.accel_input)
    if lp.plan is not None:  # yielding at a turn, on the tracker's projection
        lp.plan.observe_turn(v, lp.v_des_mps, tr.proj, sensed.seen)
    radii = lp.radii(sensed.seen)
    obstacles = lp.obstacle_rows(s, v, rt, sensed.seen, radii)
    return new_tuple(Rows, (rt, tr, obstacles, lp.road_rows(tr.proj, tr.lat), radii))


@cython.locals(lp=Loop)
def act(lp: Loop, t_s: float, ego: PlantState, sensed: Sensed, rows: Rows, cmd: Command) -> tuple[float, float]:
    """Crash scripts whose trigger holds send their SUMO commands; the inputs that take effect now."""
    scripts, bridge = lp.scripts, lp.bridge
    if scripts.pending:  # crash scripts act on SUMO before its next step
        present = bridge.present()
        xy = {a.id: (a.x, a.y) for a in sensed.truth}
        for vid in scripts.need_positions(present) - xy.keys():  # beyond the sensing range
            xy[vid] = bridge.centre(vid)
        s = ego.state
        for vid, st in scripts.due(t_s, rows.tracking.s_m, (s.x, s.y), ego.speed_mps, xy, present):
            bridge.command(vid, st.speed_mode, st.speed_mps, st.lane, st.lane_change_duration_s, st.route)
    return lp.delay(cmd.steer_rad, cmd.accel_mps2)


@cython.locals(lp=Loop)
def advance(lp: Loop, nxt: PlantState, accel_mps2: float) -> int:
    """Place the ego's front bumper at its next state, with its speed and the acceleration [m/s^2] that
    took it there, and let SUMO take its step; the step's wall time [ns]."""
    s = nxt.state
    lp.bridge.place_ego(*front_from_cg(lp.scene.params, s.x, s.y, s.psi), s.psi, nxt.speed_mps, accel_mps2)
    t0 = perf_counter_ns()
    lp.bridge.step()
    return perf_counter_ns() - t0


@cython.locals(lp=Loop)
def record(lp: Loop, t_s: float, ego: PlantState, sensed: Sensed, rows: Rows, out: Outcome) -> None:
    """Keep what the rows of tick ``t_s`` are made of; :meth:`Record.build_rows` builds them after the loop."""
    yield_to = lp.plan.yielding_to if lp.plan is not None else None
    lp.record.raw.append(new_tuple(TickRaw, (t_s, ego, sensed.truth, rows, out, yield_to)))


@cython.locals(lp=Loop)
def end_reason(lp: Loop, tr: Tracking) -> str | None:
    """``goal`` when a goal point is reached, ``end_of_path`` at the path's end, else None."""
    if lp.goal_tolerance_m is not None:
        return "goal" if tr.goal_distance_m <= lp.goal_tolerance_m else None
    return "end_of_path" if tr.s_m >= lp.end_s_m else None
