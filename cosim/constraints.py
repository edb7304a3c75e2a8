"""The barrier rows a controller kind plugs into its QP each tick: one HOCBF per road user, road edges.

Road users (paper eq. 20-24): a circle about each road user's footprint centre, of radius
``ego circumradius about its CG + road user's circumradius + barrier_margin_m`` (or the fixed
``barrier_radius_m``), so that ``h >= 0`` means the two footprints cannot touch. With
``barrier_model = "moving"`` the barrier uses the road user's velocity and acceleration as sensed;
``"static"`` freezes it within each tick, as the paper's eq. 21-23 do.

Disc covers (beyond the paper, ``[gains] barrier_shape = "discs"``): the ego's footprint and each road user's
covered by discs along their axes (:mod:`cosim.discs`; a static obstacle is its own disc), one HOCBF per pair
of discs, radius ``ego disc + road-user disc + barrier_margin_m``. A pair gets a row only if it could close
its gap within ``PAIR_HORIZON_S`` at the current relative speed plus ``PAIR_ACCEL_MPS2`` of relative
acceleration, so a road user in the next lane adds no row that cannot bind. With ``overtakers_exempt`` (the
default) a pair whose road-user disc is behind the ego disc along the ego's heading and catches up with it
gets no row either: an overtaking road user keeps its own lateral distance (as the law asks of it). The HOCBF
would otherwise object to a fast pass however clear: ``h' + p1 h >= 0`` asks a disc pair closing at ``c``
[m/s] along their distance to be at least ``c / p1`` beyond the radius (more in the squared form), and a car
passing at 5 m/s in the next lane is 0.4 m beyond it when level. The pair comes back into the QP when the
discs are level, where ``h' = 0`` and ``h > 0``. The braking controller's circle takes the same rule for a
road user whose centre is behind the ego's CG (the paper's controller keeps the paper's circle): a car
overtaking in the next lane is inside the circle, wider than a lane, and its relaxed QP accelerated
towards a bicyclist ahead to ease that car's barrier.

Road edges (beyond the paper): ``h_l = left - e_y >= 0`` and ``h_r = e_y - right >= 0``, the lateral
offsets from the reference path where the CG may go (the drivable road less half the ego's width and
``road_margin_m``), from :attr:`cosim.scene.Scene.road_bounds`.

Which of these a controller kind uses is fixed before the tick loop (:func:`cosim.simulate.row_sources`);
the tick calls both sources and stacks what they give.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from math import hypot

from cython.cimports.libc.math import cos, sin, sqrt  # libm's, called from C where compiled (setup.py)

from cosim import barriers, discs
from cosim.barriers import Circle, Lateral, Terms, circles_rates, road_edges
from cosim.config import Gains, VehicleParams
from cosim.reference import Projection
from cosim.sumo_bridge import Actor
from cosim.vehicle import Rates, State, YawRates

PAIR_HORIZON_S = 1.0  # a disc pair that cannot touch within this time gets no row [s]
PAIR_ACCEL_MPS2 = 20.0  # bound on the relative acceleration within the horizon: ~2 g [m/s^2]


def barrier_radii(gains: Gains, ego_radius_m: float, actors: list[Actor]) -> list[float]:
    """The radius [m] of each road user's barrier circle about the ego's CG."""
    if gains.barrier_radius_m > 0:
        return [gains.barrier_radius_m] * len(actors)
    base = ego_radius_m + gains.barrier_margin_m
    return [base + a.radius for a in actors]


def frozen(actor: Actor) -> Circle:
    """A road user frozen within the tick, as the paper's eq. 21-23 treat an obstacle (no velocity)."""
    return Circle(actor.x, actor.y)


def ahead_of_rear(s: State, cg_to_rear_m: float, actors: list[Actor]) -> list[bool]:
    """For each road user, whether any of its footprint lies ahead of the ego's rear bumper, along the ego's
    heading; the heading's cosine and sine computed once for all."""
    c, sn = cos(s.psi), sin(s.psi)
    return [(a.x - s.x) * c + (a.y - s.y) * sn > -(cg_to_rear_m + 0.5 * a.length) for a in actors]


ObstacleRows = Callable[[State, float, Rates, list[Actor], list[float]], list[Terms]]
RoadRows = Callable[[Projection, Lateral], list[Terms]]


class RoadUserBarriers:
    """One HOCBF per sensed road user; with ``behind_exempt`` (the braking controller), none for those wholly
    behind the ego, nor, with ``overtakers_exempt``, for those overtaking it (:func:`circle_kept`)."""

    def __init__(self, params: VehicleParams, gains: Gains, accel_input: bool, behind_exempt: bool):
        self.accel_input = accel_input
        self.moving = gains.barrier_model == "moving"
        # a road user wholly behind is its own follower's business: with a barrier, the braking QP
        # accelerated towards the obstacle ahead to keep off a car approaching from behind
        self.behind_exempt = behind_exempt
        self.overtakers_exempt = behind_exempt and gains.overtakers_exempt
        self.rear_m = params.cg_to_rear_m

    def __call__(self, s: State, v: float, rt: Rates, seen: list[Actor], radii: list[float]) -> list[Terms]:
        if self.behind_exempt:
            keep = circle_kept(s, v, self.rear_m, seen, self.overtakers_exempt)
            if not all(keep):  # most ticks every road user keeps its barrier: nothing to drop
                seen = [a for a, k in zip(seen, keep, strict=True) if k]
                radii = [r for r, k in zip(radii, keep, strict=True) if k]
        circles = seen if self.moving else [frozen(a) for a in seen]
        return circles_rates(s, v, rt, self.accel_input, circles, radii)


class RoadUserDiscs:
    """One HOCBF per (ego disc, road-user disc) pair that could bind within ``PAIR_HORIZON_S``.

    ``yaw(s, v)`` gives the design model's yaw acceleration terms (the plant's ``yaw_rates``). The
    covers of road users are cached by id.

    State across ticks (``disc_barrier = "cone"``): ``cone_for``, per road user sensed at the last tick,
    whether its pairs take the collision cone (:func:`takes_cone`, decided when it is first sensed and kept
    while it stays sensed, so that the form does not flip as the ego turns to avoid it).
    """

    def __init__(self, params: VehicleParams, gains: Gains, accel_input: bool, behind_exempt: bool,
                 yaw: Callable[[State, float], YawRates]):  # fmt: skip
        self.accel_input, self.behind_exempt, self.yaw = accel_input, behind_exempt, yaw
        self.moving = gains.barrier_model == "moving"
        self.rear_m = params.cg_to_rear_m
        self.ego = discs.cover(params.length_m, params.width_m, params.cg_to_center_m)
        self._ego_reach = max(abs(o) for o in self.ego.offsets_m)  # farthest ego disc centre from the CG [m]
        self.margin_m = gains.barrier_margin_m
        self.overtakers_exempt = gains.overtakers_exempt
        self.distance = gains.disc_barrier == "distance"  # h = |d| - R [m], else |d|^2 - R^2 [m^2]
        self.cone = gains.disc_barrier == "cone"  # rows of the collision cone (the record keeps |d|^2 - R^2)
        self._cone_gains = (barriers.slower_root(gains.cbf_a3, gains.cbf_a4), gains.cbf_a4)  # rate, a4
        self.cone_for: dict[str, bool] = {}
        # per road user id, static obstacles apart (a polygon may share a vehicle's id): (its disc cover, how
        # far its farthest disc centre lies from its centre [m]); an id's footprint is SUMO's vehicle type's
        # (or the polygon's), the same all run, as the bridge's size cache takes it
        self._covers: dict[str, tuple[discs.DiscCover, float]] = {}
        self._static_covers: dict[str, tuple[discs.DiscCover, float]] = {}

    def cover(self, a: Actor) -> discs.DiscCover:
        """The road user's disc cover: a static obstacle is one disc of its radius."""
        return self._cover_reach(a)[0]

    def _cover_reach(self, a: Actor) -> tuple[discs.DiscCover, float]:
        """The road user's disc cover and how far its farthest disc centre lies from its footprint centre
        [m], both cached by id (taken anew each tick, the two cost about 6,000 instructions a road user)."""
        static = a.kind == "static"
        cache = self._static_covers if static else self._covers
        got = cache.get(a.id)
        if got is None:
            cov = discs.DiscCover((0.0,), a.radius) if static else discs.cover(a.length, a.width)
            got = cache[a.id] = (cov, max(abs(o) for o in cov.offsets_m))
        return got

    def radii(self, actors: list[Actor]) -> list[float]:
        """Each road user's pair radius: ego disc + its disc + margin [m]."""
        base = self.ego.radius_m + self.margin_m
        return [base + self.cover(a).radius_m for a in actors]

    def points(self, a: Actor) -> list[discs.MovingPoint]:
        """The road user's disc centres as the barrier sees them (frozen with ``barrier_model = "static"``)."""
        if self.moving:
            centre = discs.MovingPoint(a.x, a.y, a.vx, a.vy, a.ax, a.ay)
        else:
            centre = discs.MovingPoint(a.x, a.y, 0.0, 0.0, 0.0, 0.0)
        return discs.actor_discs(centre, a.heading, self.cover(a))

    def value(self, s: State, a: Actor, radius_m: float) -> float:
        """The smallest ``h`` over the road user's disc pairs [m^2], or [m] in the distance form (``h >= 0``:
        the footprints do not touch)."""
        cp, sp = cos(s.psi), sin(s.psi)
        ch, sh = cos(a.heading), sin(a.heading)
        # the disc centres of :meth:`points` (positions only: no MovingPoint per disc, the record's hot path)
        theirs = [(a.x + o * ch, a.y + o * sh) for o in self.cover(a).offsets_m]
        d2 = min(
            (s.x + ahead * cp - qx) ** 2 + (s.y + ahead * sp - qy) ** 2
            for qx, qy in theirs
            for ahead in self.ego.offsets_m
        )
        return sqrt(d2) - radius_m if self.distance else d2 - radius_m * radius_m

    def __call__(self, s: State, v: float, rt: Rates, seen: list[Actor], radii: list[float]) -> list[Terms]:
        if self.behind_exempt:
            keep = ahead_of_rear(s, self.rear_m, seen)
            pairs = [(a, r) for a, r, k in zip(seen, radii, keep, strict=True) if k]
        else:
            pairs = list(zip(seen, radii, strict=True))
        ego = discs.EgoMotion(s, v, rt, self.yaw(s, v), self.accel_input)
        cp, sp = cos(s.psi), sin(s.psi)
        th = s.beta + s.psi
        vx, vy = v * cos(th), v * sin(th)
        reach = 0.5 * PAIR_ACCEL_MPS2 * PAIR_HORIZON_S**2
        ego_reach = self._ego_reach
        if self.cone:
            ct, st = cos(th), sin(th)
            known = self.cone_for
            self.cone_for = {a.id: known[a.id] if a.id in known else takes_cone(a, ct, st) for a in seen}
        rows = []
        for a, radius in pairs:
            # one bound for all of a road user's pairs: most road users are too far for any to matter
            wx, wy = (a.vx, a.vy) if self.moving else (0.0, 0.0)
            lead = hypot(s.x - a.x, s.y - a.y) - ego_reach - self._cover_reach(a)[1] - radius
            if lead > (hypot(vx - wx, vy - wy) + abs(s.r) * ego_reach) * PAIR_HORIZON_S + reach:
                continue
            cone = self.cone and self.cone_for[a.id]
            for q in self.points(a):
                for ahead in self.ego.offsets_m:
                    dx, dy = s.x + ahead * cp - q.x, s.y + ahead * sp - q.y
                    ex, ey = vx - ahead * s.r * sp - q.vx, vy + ahead * s.r * cp - q.vy
                    if self.overtakers_exempt and overtaking(dx * cp + dy * sp, ex * cp + ey * sp):
                        continue
                    if hypot(dx, dy) - radius <= hypot(ex, ey) * PAIR_HORIZON_S + reach:
                        rows.append(self._pair(ego, ahead, q, radius, cone))
        return rows

    def _pair(self, ego: discs.EgoMotion, ahead_m: float, q: discs.MovingPoint, radius_m: float, cone: bool) -> Terms:
        """The row terms of one disc pair: the collision cone where ``cone``, else the distance form
        ``[gains] disc_barrier`` names."""
        if cone:
            return barriers.first_order(discs.disc_pair_cone(ego, ahead_m, q, radius_m), *self._cone_gains)
        t = discs.disc_pair(ego, ahead_m, q, radius_m)
        return discs.distance_form(t, radius_m) if self.distance else t


CONE_COS = 0.5  # the collision cone holds road users moving within 60 degrees of the ego's heading
CONE_MOVING_MPS = 0.5  # ... at least this fast [m/s]


def takes_cone(a: Actor, cos_th: float, sin_th: float) -> bool:
    """A static obstacle, or a road user moving roughly the ego's way (``cos_th, sin_th``: the ego's
    velocity heading): the collision cone's cases, one the ego follows, overtakes or passes. One crossing,
    coming towards the ego or at rest (it may set off across the ego's path) is not the ego's alone to
    keep out of the cone (stopped in its path, the ego would still be in it): the squared form holds those."""
    if a.kind == "static":
        return True
    return a.speed >= CONE_MOVING_MPS and a.vx * cos_th + a.vy * sin_th >= CONE_COS * a.speed


def overtaking(ahead_m: float, closing_mps: float) -> bool:
    """A road-user disc behind the ego disc (``ahead_m`` > 0: the ego disc's lead along the ego's heading
    [m]) that catches up with it (``closing_mps`` < 0: the ego disc's speed less the road-user disc's along
    the heading [m/s]) is overtaking it (or running into it from behind): keeping clear is its business."""
    return ahead_m > 0.0 and closing_mps < 0.0


def circle_kept(s: State, v: float, cg_to_rear_m: float, actors: list[Actor], exempt_overtakers: bool) -> list[bool]:
    """For each road user, whether the braking controller's circle keeps its barrier: not when its footprint
    is wholly behind the ego's rear bumper (:func:`ahead_of_rear`), nor, with ``exempt_overtakers``, when
    its centre is behind the ego's CG along the ego's heading and catches up with it (:func:`overtaking`).
    ``v``: the ego's speed [m/s]. One pass, the heading's cosine and sine computed once."""
    c, sn = cos(s.psi), sin(s.psi)
    ev = v * cos(s.beta)  # the ego's velocity along its heading
    out = []
    for a in actors:
        lead = (s.x - a.x) * c + (s.y - a.y) * sn  # the ego's CG ahead of the road user's centre [m]
        if lead >= cg_to_rear_m + 0.5 * a.length:
            out.append(False)
        else:
            out.append(not (exempt_overtakers and overtaking(lead, ev - a.vx * c - a.vy * sn)))
    return out


def circle_value(s: State, a: Actor, radius_m: float) -> float:
    """``h`` of the circle of ``radius_m`` [m] about the road user, at the ego's CG [m^2]."""
    return (s.x - a.x) ** 2 + (s.y - a.y) ** 2 - radius_m**2


class RoadEdgeBarriers:
    """The two road-edge HOCBFs at the ego's projection on its reference path."""

    def __init__(self, bounds: tuple[Sequence[float], Sequence[float]], params: VehicleParams, gains: Gains):
        self.left, self.right = bounds  # lateral offsets of the drivable edges per path vertex [m]
        self.side_m = 0.5 * params.width_m + gains.road_margin_m  # the CG keeps this far inside the edges

    def __call__(self, pr: Projection, lat: Lateral) -> list[Terms]:
        return list(road_edges(lat, self.left[pr.index] - self.side_m, self.right[pr.index] + self.side_m))


def no_obstacle_rows(s: State, v: float, rt: Rates, seen: list[Actor], radii: list[float]) -> list[Terms]:
    return []


def no_road_rows(pr: Projection, lat: Lateral) -> list[Terms]:
    return []
