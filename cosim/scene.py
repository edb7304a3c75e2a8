"""The scene: everything a run needs that does not change during the run, built once per scenario.

A :class:`Scene` holds the scenario, its parsed network (shared by every scene on the same network in
this process, see :func:`cosim.network.load_network`), the ego's reference path and start state, the
actors' route centre lines and route-file entries, the static obstacles and the conflict points of the
crash scripts. What the network gives along the reference path (the drivable road's edges for the
braking controller, the lane areas of the lane-use flags) is a :class:`PathAreas`, shared by every scene
on the same network and path. Every controller of a scenario runs on the same scene.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import sumolib

from cosim import frames, scripts
from cosim.config import VehicleParams
from cosim.errors import InputError
from cosim.lanes import LaneUse, close_slivers
from cosim.network import NetworkData, lane_position, load_network, route_polyline
from cosim.reference import ReferencePath, lateral_bounds
from cosim.scenario import Scenario, ego_polyline
from cosim.sumo_bridge import ActorRoute
from cosim.vehicle import State

OBSTACLE_VERTICES = 16  # a static obstacle's circle as a SUMO polygon


class PathAreas:
    """What one network and one reference path give, computed on first use: the drivable road's edges
    along the path (and the own-direction road's), and the lane areas prepared for per-tick tests.

    Shared by every scene on the same network and path in this process (:func:`path_areas`): a sweep's
    variants mostly differ in their road users, and the edges alone take about 30 ms a path.
    """

    def __init__(self, network: NetworkData, path: ReferencePath):
        self.network, self.path = network, path

    @functools.cached_property
    def road_bounds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Left and right edges of the drivable road as lateral offsets [m] at each path vertex, (N,) each
        (tuples: every scene on the path shares them)."""
        left, right = lateral_bounds(self.path, self.network.drivable)
        return tuple(left.tolist()), tuple(right.tolist())

    @functools.cached_property
    def lane_use(self) -> LaneUse:
        """The network's lane areas, with the oncoming lanes of this path, for per-tick tests."""
        nd = self.network
        return LaneUse(nd.lane_areas, nd.junction_shapes, nd.drivable, self.path.points, self.path.headings)

    @functools.cached_property
    def own_road_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right edges [m] of the own-direction road (the drivable road less its oncoming car lanes,
        slivers closed) at each path vertex, (N,) each, read-only (the braking controller's lane-use rule)."""
        own = close_slivers(self.network.drivable.difference(self.lane_use.areas["oncoming"]))
        left, right = lateral_bounds(self.path, own)
        left.setflags(write=False)
        right.setflags(write=False)
        return left, right


PATHS_PER_NETWORK = 32  # reference paths whose areas a network keeps (least recently used goes first)


def path_areas(network: NetworkData, path: ReferencePath) -> PathAreas:
    """The :class:`PathAreas` of ``network`` and ``path`` (by its vertices), kept with the network
    (``NetworkData.per_path``): every scene on both in this process gets the same one."""
    cache = network.per_path
    key = path.points.tobytes()
    got = cache.get(key)
    if got is None:
        got = cache[key] = PathAreas(network, path)
        if len(cache) > PATHS_PER_NETWORK:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return got


@dataclass(frozen=True, eq=False)
class Scene:
    """What every run of one scenario shares. Positions are SUMO network coordinates [m]."""

    scenario: Scenario
    network: NetworkData
    params: VehicleParams
    reference_xy: np.ndarray  # (N, 2) the ego's route with its lane change, before resampling
    path: ReferencePath  # the reference path the tracker and the road edges use
    goal_xy: tuple[float, float] | None  # the goal point of tracking = "goal" (else None)
    start: State  # the ego's state at t = 0 (CG)
    actor_paths: dict[str, np.ndarray]  # actor id -> (M, 2) route centre line
    actor_routes: tuple[ActorRoute, ...]  # the actors as written into the run's route file
    obstacle_shapes: dict[str, list[tuple[float, float]]]  # the scenario's static obstacles as polygons
    conflict_s: dict[str, float]  # actor id -> arc length of its conflict point on the path (scripts)

    @functools.cached_property
    def areas(self) -> PathAreas:
        """The road edges and lane areas along the reference path (shared with other scenes on both)."""
        return path_areas(self.network, self.path)

    @property
    def road_bounds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Left and right edges of the drivable road as lateral offsets [m] at each path vertex, (N,) each."""
        return self.areas.road_bounds

    @property
    def lane_use(self) -> LaneUse:
        """The network's lane areas, with the oncoming lanes of this reference path, for per-tick tests."""
        return self.areas.lane_use


def build(sc: Scenario) -> Scene:
    """The scene of scenario ``sc`` (its network must be built)."""
    p = sc.vehicle
    nd = load_network(sc.network.net_file)
    net = nd.net
    ref = ego_polyline(net, sc)
    path = ReferencePath(ref)
    goal = None
    if sc.reference.goal is not None:
        gp = sc.reference.goal
        goal = lane_position(net, gp.edge, gp.lane, gp.pos_m, gp.lat_m)[:2]
    actor_paths = {a.id: route_polyline(net, list(a.route), a.lane, a.vclass) for a in sc.actors}
    return Scene(
        scenario=sc,
        network=nd,
        params=p,
        reference_xy=ref,
        path=path,
        goal_xy=goal,
        start=start_state(sc, p, nd),
        actor_paths=actor_paths,
        actor_routes=tuple(actor_routes(sc, net)),
        obstacle_shapes={
            o.id: circle_shape(*lane_position(net, o.edge, o.lane, o.pos_m, o.lat_m)[:2], o.radius_m)
            for o in sc.obstacles
        },  # fmt: skip
        conflict_s=_conflicts(sc, path, actor_paths),
    )


def _conflicts(sc: Scenario, path: ReferencePath, actor_paths: dict[str, np.ndarray]) -> dict[str, float]:
    """The scripts' conflict points; a script that waits for a crossing that does not exist is an input error."""
    try:
        return scripts.conflicts(sc.actors, path, actor_paths)
    except ValueError as e:
        i = next((i for i, a in enumerate(sc.actors) if str(e).startswith(f"actor {a.id}:")), 0)
        raise InputError(f"{sc.path}: actors[{i}].script: {e}") from None


def start_state(sc: Scenario, p: VehicleParams, nd: NetworkData) -> State:
    """The ego's start state in its lane: front bumper at ``depart_pos_m``, with the scenario's offsets, no
    side slip and no yaw rate (its speed, the scenario's, is not part of the state)."""
    xf, yf, psi = sc.ego.start_front(nd.net)
    x, y = frames.cg_from_front(p, xf, yf, psi)
    return State(0.0, 0.0, x, y, psi)


def actor_routes(sc: Scenario, net: sumolib.net.Net) -> list[ActorRoute]:
    """The road users as the run's route file has them. One faster than the speed limit of its departure
    lane gets the speed factor that lets it depart and ride at its speed (SUMO refuses a departure above
    the limit times the factor, and caps the speed there), as the ego's type does."""
    routes = []
    for a in sc.actors:
        fastest = max(a.speed_mps, a.depart_speed_mps or 0.0)
        limit = net.getEdge(a.route[0]).getLane(a.lane).getSpeed()
        factor = 1.0 if fastest <= limit else 1.01 * fastest / limit
        routes.append(
            ActorRoute(a.id, a.vclass, a.route, a.lane, a.depart_pos_m, a.depart_s, a.speed_mps, a.depart_lat_m,
                       a.accel_mps2, a.depart_speed_mps, factor)
        )  # fmt: skip
    return routes


def circle_shape(x: float, y: float, r: float, n: int = OBSTACLE_VERTICES) -> list[tuple[float, float]]:
    """A circle of radius ``r`` [m] about (x, y) as an ``n``-gon."""
    return [(x + r * math.cos(2 * math.pi * i / n), y + r * math.sin(2 * math.pi * i / n)) for i in range(n)]
