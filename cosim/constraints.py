"""The barrier rows a controller kind plugs into its QP each tick: one HOCBF per road user, road edges.

Road users (paper eq. 20-24): a circle about each road user's footprint centre, of radius
``ego circumradius about its CG + road user's circumradius + barrier_margin_m`` (or the fixed
``barrier_radius_m``), so that ``h >= 0`` means the two footprints cannot touch. With
``barrier_model = "moving"`` the barrier uses the road user's velocity and acceleration as sensed;
``"static"`` freezes it within each tick, as the paper's eq. 21-23 do.

Road edges (beyond the paper): ``h_l = left - e_y >= 0`` and ``h_r = e_y - right >= 0``, the lateral
offsets from the reference path where the CG may go (the drivable road less half the ego's width and
``road_margin_m``), from :attr:`cosim.scene.Scene.road_bounds`.

Which of these a controller kind uses is fixed before the tick loop (:func:`cosim.simulate.row_sources`);
the tick calls both sources and stacks what they give.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from cosim import barriers
from cosim.barriers import Circle, Lateral, Terms
from cosim.config import Gains, VehicleParams
from cosim.reference import Projection
from cosim.sumo_bridge import Actor
from cosim.vehicle import Rates, State


def barrier_radii(gains: Gains, ego_radius_m: float, actors: list[Actor]) -> list[float]:
    """The radius [m] of each road user's barrier circle about the ego's CG."""
    if gains.barrier_radius_m > 0:
        return [gains.barrier_radius_m] * len(actors)
    base = ego_radius_m + gains.barrier_margin_m
    return [base + a.radius for a in actors]


def frozen(actor: Actor) -> Circle:
    """A road user frozen within the tick, as the paper's eq. 21-23 treat an obstacle (no velocity)."""
    return Circle(actor.x, actor.y)


def wholly_behind(s: State, cg_to_rear_m: float, actor: Actor) -> bool:
    """The road user's footprint lies behind the ego's rear bumper, along the ego's heading."""
    return not ahead_of_rear(s, cg_to_rear_m, [actor])[0]


def ahead_of_rear(s: State, cg_to_rear_m: float, actors: list[Actor]) -> list[bool]:
    """For each road user, whether any of its footprint lies ahead of the ego's rear bumper, along the ego's
    heading (not :func:`wholly_behind`); the heading's cosine and sine computed once for all."""
    c, sn = math.cos(s.psi), math.sin(s.psi)
    return [(a.x - s.x) * c + (a.y - s.y) * sn > -(cg_to_rear_m + 0.5 * a.length) for a in actors]


ObstacleRows = Callable[[State, float, Rates, list[Actor], list[float]], list[Terms]]
RoadRows = Callable[[Projection, Lateral], list[Terms]]


class RoadUserBarriers:
    """One HOCBF per sensed road user; with ``behind_exempt``, none for those wholly behind the ego."""

    def __init__(self, params: VehicleParams, gains: Gains, accel_input: bool, behind_exempt: bool):
        self.accel_input = accel_input
        self.moving = gains.barrier_model == "moving"
        # a road user wholly behind is its own follower's business: with a barrier, the braking QP
        # accelerated towards the obstacle ahead to keep off a car approaching from behind
        self.behind_exempt = behind_exempt
        self.rear_m = params.cg_to_rear_m

    def __call__(self, s: State, v: float, rt: Rates, seen: list[Actor], radii: list[float]) -> list[Terms]:
        if self.behind_exempt:
            ahead = ahead_of_rear(s, self.rear_m, seen)
            if not all(ahead):  # most ticks every road user is ahead: nothing to drop
                seen = [a for a, keep in zip(seen, ahead, strict=True) if keep]
                radii = [r for r, keep in zip(radii, ahead, strict=True) if keep]
        circles = seen if self.moving else [frozen(a) for a in seen]
        return barriers.circles_rates(s, v, rt, self.accel_input, circles, radii)


class RoadEdgeBarriers:
    """The two road-edge HOCBFs at the ego's projection on its reference path."""

    def __init__(self, bounds: tuple[list[float], list[float]], params: VehicleParams, gains: Gains):
        self.left, self.right = bounds  # lateral offsets of the drivable edges per path vertex [m]
        self.side_m = 0.5 * params.width_m + gains.road_margin_m  # the CG keeps this far inside the edges

    def __call__(self, pr: Projection, lat: Lateral) -> list[Terms]:
        return list(barriers.road_edges(lat, self.left[pr.index] - self.side_m, self.right[pr.index] + self.side_m))


def no_obstacle_rows(s: State, v: float, rt: Rates, seen: list[Actor], radii: list[float]) -> list[Terms]:
    return []


def no_road_rows(pr: Projection, lat: Lateral) -> list[Terms]:
    return []
