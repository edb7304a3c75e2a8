"""The co-simulation tick loop: SUMO actors -> barriers -> QP -> single-track step -> SUMO.

Tick k is time ``t_k = k dt``, the label SUMO gives the state it reached in its step at ``t_k`` (its
outputs such as fcd.xml use the same label; ``libsumo.simulation.getTime()`` is then already
``t_k + dt``). SUMO's first step, at t = 0, inserts the vehicles and places the ego at s_0:

    actors   = bridge.actors()                        # SUMO's state at t_k, ego included at s_k
    track    = tracker(s_k)                           # HOCLF terms, lateral error
    hs       = barrier terms per actor                # HOCBF terms (barrier controllers)
    cmd      = controller.step(s_k, track, hs)        # PIQP
    s_{k+1}  = rk4_step(s_k, cmd.steer)               # single-track model
    bridge.place_ego(front bumper of s_{k+1}); bridge.step()   # SUMO advances to t_{k+1}

The loop ends after the scenario's ticks, when a goal is reached, or when the ego runs off the end of
its reference path.
"""

from __future__ import annotations

import gc
import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from cosim import barriers
from cosim.controller import Controller, Obstacle, Tracker
from cosim.network import drivable_area, lane_position, read_net, route_polyline
from cosim.reference import ReferencePath, blend, lateral_bounds
from cosim.scenario import Scenario
from cosim.scripts import ScriptRunner
from cosim.sumo_bridge import ActorRoute, SumoBridge, write_routes
from cosim.vehicle import (
    State,
    VehicleParams,
    coefficients,
    front_bumper,
    lateral_accel,
    rates,
    rk4_step,
    step,
    sumo_angle_deg,
)

# recorded per tick; metrics.tables adds the footprint centre (ego_cx_m, ego_cy_m) after ego_y_m
TIMESERIES_COLUMNS = (
    "t_s", "ego_x_m", "ego_y_m", "ego_psi_rad", "ego_beta_rad", "ego_r_radps",
    "ego_v_mps", "steer_rad", "slack", "lateral_error_m", "goal_distance_m", "qp_status", "fallback",
    "solve_us", "controller_us", "step_us", "sumo_step_us", "accel_mps2", "lat_accel_mps2", "relaxed",
    "kinematic",
)  # fmt: skip
ACTOR_COLUMNS = (
    "t_s", "actor", "kind", "x_m", "y_m", "heading_rad", "length_m", "width_m", "speed_mps",
    "vx_mps", "vy_mps", "barrier_radius_m", "h",
)  # fmt: skip


@dataclass
class Record:
    """What one run produced, as rows of plain tuples (the tick loop appends, metrics reads)."""

    scenario: Scenario
    controller: str
    params: VehicleParams
    reference: np.ndarray  # (N, 2) reference path [m]
    goal: tuple[float, float]
    ticks: list[tuple] = field(default_factory=list)  # TIMESERIES_COLUMNS
    actors: list[tuple] = field(default_factory=list)  # ACTOR_COLUMNS
    static_shapes: dict[str, tuple] = field(default_factory=dict)  # obstacle id -> polygon
    script_log: list[tuple[float, str, int]] = field(default_factory=list)  # (t [s], actor, step) fired
    drivable: object = None  # shapely geometry of the drivable road
    actor_paths: dict[str, np.ndarray] = field(default_factory=dict)  # actor id -> route centre line
    end_reason: str = "duration"


def circle_shape(x: float, y: float, r: float, n: int = 16) -> list[tuple[float, float]]:
    return [(x + r * math.cos(2 * math.pi * i / n), y + r * math.sin(2 * math.pi * i / n)) for i in range(n)]


def build_reference(sc: Scenario) -> np.ndarray:
    """The ego's reference polyline (N, 2) [m]: its route's lanes, with the scenario's lane change."""
    net = read_net(str(sc.network.net_file))
    pts = route_polyline(net, list(sc.ego.route), sc.ego.lane)
    lc = sc.reference.lane_change
    if lc is not None:
        pts = blend(pts, route_polyline(net, list(sc.ego.route), lc.to_lane), lc.start_m, lc.length_m)
    return pts


def initial_state(sc: Scenario, p: VehicleParams) -> State:
    net = read_net(str(sc.network.net_file))
    xf, yf, yaw = lane_position(net, sc.ego.route[0], sc.ego.lane, sc.ego.depart_pos_m, sc.ego.lateral_offset_m)
    psi = yaw + math.radians(sc.ego.heading_offset_deg)
    d = p.cg_to_front_m
    return State(0.0, 0.0, xf - d * math.cos(psi), yf - d * math.sin(psi), psi)


def run(
    sc: Scenario,
    kind: str,
    bridge: SumoBridge,
    fcd_file: str,
    log_file: str,
    route_file: str,
    params: VehicleParams | None = None,
) -> Record:
    """Run scenario ``sc`` with controller ``kind`` through ``bridge``.

    SUMO reads the scene's road users from ``route_file`` (written here) and writes ``fcd_file`` and
    ``log_file``.
    """
    p = params or VehicleParams()
    net = read_net(str(sc.network.net_file))
    ref_pts = build_reference(sc)
    path = ReferencePath(ref_pts)
    goal = None
    if sc.reference.goal is not None:
        gp = sc.reference.goal
        gx, gy, _ = lane_position(net, gp.edge, gp.lane, gp.pos_m, gp.lat_m)
        goal = (gx, gy)
    tracker = Tracker(path, sc.reference.tracking, sc.reference.lookahead_m, goal, sc.gains)
    ctl = Controller(kind, sc.gains, sc.limits, sc.dt_s)
    rec = Record(sc, kind, p, ref_pts, tracker.goal)
    rec.drivable = drivable_area(net)
    routes = [
        ActorRoute(a.id, a.vclass, a.route, a.lane, a.depart_pos_m, a.depart_s, a.speed_mps, a.depart_lat_m,
                   a.accel_mps2, a.depart_speed_mps)
        for a in sc.actors
    ]  # fmt: skip
    write_routes(route_file, routes)
    rec.actor_paths = {a.id: route_polyline(net, list(a.route), a.lane) for a in sc.actors}
    extra: tuple[str, ...] = ()
    if sc.sumo.lateral_resolution_m > 0:
        extra += ("--lateral-resolution", repr(sc.sumo.lateral_resolution_m))
    if sc.sumo.lanechange_duration_s > 0:
        extra += ("--lanechange.duration", repr(sc.sumo.lanechange_duration_s))
    scripts = ScriptRunner(sc.actors, path, rec.actor_paths)
    road = lateral_bounds(path, rec.drivable) if ctl.brake else None
    bridge.start(str(sc.network.net_file), sc.dt_s, sc.seed, fcd_file, log_file, route_file, extra)
    try:
        bridge.sensing_range_m = sc.gains.sensing_range_m
        bridge.add_ego(list(sc.ego.route), sc.ego.lane, sc.ego.depart_pos_m, p.length_m, p.width_m)
        for o in sc.obstacles:
            ox, oy, _ = lane_position(net, o.edge, o.lane, o.pos_m, o.lat_m)
            bridge.add_obstacle(o.id, circle_shape(ox, oy, o.radius_m))
        s = initial_state(sc, p)
        xf, yf = front_bumper(p, s.x, s.y, s.psi)
        bridge.insert(xf, yf, sumo_angle_deg(s.psi))
        rec.static_shapes = {o.actor.id: o.shape for o in bridge.static}
        # the loop allocates only acyclic tuples: the cyclic collector's pauses would only add jitter
        gc_was_on = gc.isenabled()
        gc.disable()
        try:
            _loop(sc, bridge, ctl, tracker, p, s, rec, scripts, road)
        finally:
            if gc_was_on:
                gc.enable()
            rec.script_log = scripts.fired
    finally:
        bridge.close()
    return rec


def _loop(
    sc: Scenario,
    bridge: SumoBridge,
    ctl: Controller,
    tracker: Tracker,
    p: VehicleParams,
    s: State,
    rec: Record,
    scripts: ScriptRunner,
    road: tuple[np.ndarray, np.ndarray] | None,
) -> None:
    g, rb = sc.gains, sc.robustness
    dt = sc.dt_s
    v = v_des = sc.ego.speed_mps
    ego_r = p.circumradius_m
    fixed_r = g.barrier_radius_m
    margin = g.barrier_margin_m
    barriers_on, brake = ctl.use_barriers, ctl.brake
    moving = g.barrier_model == "moving"
    v_kin = g.kinematic_below_mps if brake else 0.0
    side = 0.5 * p.width_m + g.road_margin_m  # the CG keeps this far inside the drivable edges
    rear = 0.5 * p.length_m - p.cg_to_center_m  # CG to rear bumper [m]
    goal_mode = sc.reference.tracking == "goal"
    goal_tol = sc.reference.goal_tolerance_m
    end_s = tracker.path.length_m - p.cg_to_front_m - 0.5
    rng = np.random.default_rng(rb.seed)
    pos_sd, vel_sd = rb.position_noise_m, rb.velocity_noise_mps
    noisy = pos_sd > 0 or vel_sd > 0
    delay = deque([(0.0, 0.0)] * round(rb.actuation_delay_s / dt))  # commands in flight
    perf = time.perf_counter_ns
    ticks, actor_rows = rec.ticks, rec.actors
    hint = -1
    k0 = round(bridge.time_s() / dt) - 1  # label of the state SUMO reached in its last step
    coeffs = coefficients(p, v)
    for k in range(sc.ticks):
        t0 = perf()
        t_s = (k + k0) * dt
        actors = bridge.actors()
        c0 = perf()
        kinematic = v < v_kin
        if brake and not kinematic:
            coeffs = coefficients(p, v)  # the single-track coefficients at the current speed
        rt = rates(s, coeffs, v, p, kinematic)
        tr = tracker(s, v, rt, brake, hint)
        hint = tr.hint
        obstacles = []
        for a in actors:
            rad = fixed_r if fixed_r > 0 else ego_r + a.radius + margin
            ox, oy, vx, vy = a.x, a.y, a.vx, a.vy
            if noisy and a.kind != "static":
                ox, oy = ox + pos_sd * rng.standard_normal(), oy + pos_sd * rng.standard_normal()
                vx, vy = vx + vel_sd * rng.standard_normal(), vy + vel_sd * rng.standard_normal()
            if moving:
                obstacles.append(Obstacle(ox, oy, vx, vy, a.ax, a.ay, rad))
            else:
                obstacles.append(Obstacle(ox, oy, 0.0, 0.0, 0.0, 0.0, rad))
        seen = obstacles
        if brake:  # a road user wholly behind the ego is its own follower's business: no barrier
            c_psi, s_psi = math.cos(s.psi), math.sin(s.psi)
            seen = [
                o
                for a, o in zip(actors, obstacles, strict=True)
                if (a.x - s.x) * c_psi + (a.y - s.y) * s_psi > -(rear + 0.5 * a.length)
            ]
        hs = ctl.barrier_terms(s, v, rt, seen) if barriers_on else []
        rows = hs
        if road is not None:
            pr = tr.proj
            left, right = road[0][pr.index] - side, road[1][pr.index] + side
            rows = hs + list(barriers.road_edges(s, v, rt, True, pr.e_y_m, pr.psi_rad, pr.kappa_per_m,
                                                 left, right, tr.lat))  # fmt: skip
        cmd = ctl.step(s, v, rt, tr.row, rows, v_des, len(rows) - len(hs))
        c1 = perf()
        if scripts.pending:  # crash scripts act on SUMO before its next step
            present = bridge.present()
            xy = {a.id: (a.x, a.y) for a in actors}
            for vid in scripts.need_positions(present) - xy.keys():  # beyond the sensing range
                xy[vid] = bridge.centre(vid)
            for vid, st in scripts.due(t_s, tr.s_m, (s.x, s.y), v, xy, present):
                bridge.command(vid, st.speed_mode, st.speed_mps, st.lane, st.lane_change_duration_s, st.route)
        for a, o in zip(actors, obstacles, strict=True):
            # h of the true position (the controller may have seen a noisy one)
            h = (s.x - a.x) ** 2 + (s.y - a.y) ** 2 - o.radius**2
            actor_rows.append(
                (t_s, a.id, a.kind, a.x, a.y, a.heading, a.length, a.width, a.speed, a.vx, a.vy, o.radius, h)
            )
        delay.append((cmd.steer_rad, cmd.accel_mps2))
        steer, accel = delay.popleft()
        if brake:
            s_next, v_next = step(s, v, steer, accel, p, dt, v_kin, None if kinematic else coeffs)
        else:
            s_next, v_next = rk4_step(s, steer, coeffs, v, dt), v
        xf, yf = front_bumper(p, s_next.x, s_next.y, s_next.psi)
        bridge.place_ego(xf, yf, sumo_angle_deg(s_next.psi))
        b0 = perf()
        bridge.step()
        b1 = perf()
        ticks.append(
            (t_s, s.x, s.y, s.psi, s.beta, s.r, v, steer, cmd.slack, tr.lateral_error_m, tr.goal_distance_m,
             cmd.status, cmd.fallback, cmd.solve_us, (c1 - c0) * 1e-3, (b1 - t0) * 1e-3, (b1 - b0) * 1e-3,
             accel, lateral_accel(rt, v, steer, accel), cmd.relaxed, kinematic)
        )  # fmt: skip
        s, v = s_next, v_next
        if goal_mode and tr.goal_distance_m <= goal_tol:
            rec.end_reason = "goal"
            break
        if not goal_mode and tr.s_m >= end_s:
            rec.end_reason = "end_of_path"
            break
