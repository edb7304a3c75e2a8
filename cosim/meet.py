"""Actors timed to meet the ego: where an actor must start so that it strikes the ego's front at a given
point of its width, at constant speeds along both undisturbed paths.

An ``[[actors]]`` table may give ``meet = { impact_point = p, lead_s = T }`` instead of ``depart_pos_m``.

**The impact point** ``p`` is a fraction of the ego's width across its front bumper, measured from its
right edge as seen by its driver (Euro NCAP's convention, FACTS.md section 3: "% of car width, 0 = right
edge"): 0 is the right front corner, 0.5 the middle of the bumper, 1 the left front corner, the same for
an actor coming from the right (CBNA) or the left (CBFA). It is where the actor's footprint centre (for
a bicyclist, the middle of the bicycle) lies across the ego's front at the moment of impact, i.e. the
lateral offset ``y = (p - 0.5) W`` [m] of that centre from the ego's centre line, left positive. For an
actor riding along the ego's path (Euro NCAP CBLA), ``p`` is its lateral position relative to the ego's
front.

**The moment of impact** is the first contact of the two footprints on their undisturbed motions: the
actor's footprint centre is ``d = L_a/2 |cos D| + W_a/2 |sin D|`` ahead of the ego's bumper line (its
nearest point on that line; ``D`` the heading difference, ``L_a``, ``W_a`` its length and width), so
``C = P + (c + d) t + y n``, with ``P`` the ego's CG on its path, ``c`` the CG-to-front distance, ``t``
and ``n`` the path's unit tangent and left normal there.

**The undisturbed motions**: the ego's CG runs along its reference path at ``speed_mps`` (heading =
the path's, no side slip) from its front bumper at ``depart_pos_m``; the actor's footprint centre runs
along its route's lane centre line, ``lat_m`` to its left, at its ``speed_mps`` from its departure.

Two kinds of meeting (:func:`solve`):

- ``crossing``: the actor's line crosses the curve the impact point ``C`` sweeps as the ego drives on
  (CBNA, CBFA, a left cross). Where they cross fixes both arc lengths, so the time of the meeting is
  the ego's: with the ego's ``depart_pos_m`` given, the meeting is when the ego gets there (``lead_s``
  must then be omitted); without it, the meeting is at ``t = lead_s`` and the ego starts ``lead_s *
  speed_mps`` before it (Euro NCAP: every test starts 4 s before the impact, at every car speed).
- ``along``: the actor rides along the ego's path (CBLA): its lateral offset is what sets the impact
  point (so ``depart_lat_m`` must be omitted and is computed), and ``lead_s`` the time of the meeting,
  from the ego's given ``depart_pos_m``.

The actor starts ``T * v_a`` before its meeting position (``T`` the time of the meeting) and rides from
t = 0; when that would be before its route's start, it departs later, at the first tick that puts its
front bumper at or beyond the start. Positions along a route are arc lengths of its centre line, which
is SUMO's lane position wherever the lanes are straight (every shipped meeting).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import shapely

from cosim.config import check_number
from cosim.reference import ReferencePath

IMPACT_POINT_RANGE = (0.0, 1.0)  # right front corner .. left front corner
LEAD_RANGE_S = (0.1, 600.0)  # [s]
ALONG_MAX_ANGLE_RAD = math.radians(30.0)  # an actor this close to the ego's heading rides "along" it
REFINE = 4  # fixed-point passes for the heading-dependent half extent d


@dataclass(frozen=True)
class MeetSpec:
    """``[[actors]] meet``: ``impact_point`` (0 right front corner, 0.5 middle, 1 left front corner of the
    ego's bumper), ``lead_s`` [s] (the time of the meeting, see the module docstring for when it is needed)."""

    impact_point: float
    lead_s: float | None = None

    def __post_init__(self) -> None:
        check_number(self, "impact_point", low=IMPACT_POINT_RANGE[0], allow_low=True, high=IMPACT_POINT_RANGE[1])
        if self.lead_s is not None:
            check_number(self, "lead_s", low=LEAD_RANGE_S[0], allow_low=True, high=LEAD_RANGE_S[1])


class EgoMotion(NamedTuple):
    path: np.ndarray  # (N, 2) the reference path the CG follows [m]
    speed_mps: float
    cg_to_front_m: float
    width_m: float
    depart_pos_m: float | None  # front bumper's arc length at t = 0; None: placed by the meeting


class ActorMotion(NamedTuple):
    path: np.ndarray  # (M, 2) the route's lane centre line [m]
    speed_mps: float
    length_m: float
    width_m: float
    lat_m: float  # its footprint centre's offset left of the centre line [m]
    lat_free: bool  # the scenario left depart_lat_m out: an "along" meeting may set it


@dataclass(frozen=True)
class Meeting:
    """A resolved meeting: what the scenario's actor (and ego) get, and where and when they meet."""

    kind: str  # "crossing" | "along"
    time_s: float  # t of the first contact
    ego_depart_pos_m: float  # the ego's front bumper at t = 0, along its first lane
    actor_depart_pos_m: float  # the actor's front bumper at its departure, along its first lane
    actor_depart_s: float
    actor_lat_m: float  # the actor's offset left of its lane centre
    actor_xy: tuple[float, float]  # its footprint centre at the meeting [m]
    ego_front_xy: tuple[float, float]  # the ego's front bumper centre at the meeting [m]


class MeetError(ValueError):
    """The meeting cannot be arranged; ``field`` names the scenario field to change."""

    def __init__(self, field: str, reason: str):
        super().__init__(reason)
        self.field, self.reason = field, reason


def _unit(psi: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([math.cos(psi), math.sin(psi)])
    return t, np.array([-t[1], t[0]])


def _at(path: ReferencePath, s: float) -> tuple[np.ndarray, float]:
    """Point [m] and heading [rad] at arc length ``s`` (clamped to the path)."""
    s = min(max(s, 0.0), path.length_m)
    p = np.array([np.interp(s, path.s, path.points[:, 0]), np.interp(s, path.s, path.points[:, 1])])
    psi = float(np.interp(s, path.s, np.unwrap(path.headings)))
    return p, psi


def _half_extent(actor: ActorMotion, dpsi: float) -> float:
    """The actor footprint's half extent [m] along the ego's heading, at heading difference ``dpsi``."""
    return 0.5 * actor.length_m * abs(math.cos(dpsi)) + 0.5 * actor.width_m * abs(math.sin(dpsi))


def _offset_line(path: ReferencePath, lat_m: float) -> np.ndarray:
    """The path's points moved ``lat_m`` to their left, (N, 2)."""
    n = np.column_stack([-np.sin(path.headings), np.cos(path.headings)])
    return path.points + lat_m * n


def _first_crossing(curve: np.ndarray, line: np.ndarray) -> float | None:
    """Arc length along polyline ``curve`` of its first crossing with polyline ``line``, if any."""
    a = shapely.LineString(curve)
    hit = a.intersection(shapely.LineString(line))
    pts = [g for g in getattr(hit, "geoms", [hit]) if g.geom_type == "Point" and not g.is_empty]
    if not pts:
        return None
    return min(a.project(g) for g in pts)


def _crossing(ego: EgoMotion, ep: ReferencePath, actor: ActorMotion, ap: ReferencePath, y: float,
              s_from: float) -> tuple[float, float] | None:  # fmt: skip
    """(ego CG arc, actor centre arc) [m] where the actor's line meets the ego's impact curve, or None."""
    keep = ep.s >= s_from - 1e-9
    s_e = ep.s[keep]
    if len(s_e) < 2:
        return None
    line = _offset_line(ap, actor.lat_m)
    d = 0.5 * actor.width_m  # a first guess: crossing at right angles
    for _ in range(REFINE):
        t = np.column_stack([np.cos(ep.headings[keep]), np.sin(ep.headings[keep])])
        n = np.column_stack([-t[:, 1], t[:, 0]])
        curve = ep.points[keep] + (ego.cg_to_front_m + d) * t + y * n
        u = _first_crossing(curve, line)
        if u is None:
            return None
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(curve, axis=0).T))])
        s = float(np.interp(u, arc, s_e))
        p, psi = _at(ep, s)
        te, ne = _unit(psi)
        c = p + (ego.cg_to_front_m + d) * te + y * ne
        sig = ap.project(float(c[0]), float(c[1]))
        d = _half_extent(actor, sig.psi_rad - psi)
    return s, sig.s_m


class _Plan(NamedTuple):
    """A meeting before the actor's departure is worked out: its kind, time and arc lengths [m]."""

    kind: str  # "crossing" | "along"
    time_s: float  # T, the time of the meeting
    ego_cg0_m: float  # the ego CG's arc length along its path at t = 0
    ego_cg_m: float  # ... at the meeting
    actor_sig_m: float  # the actor's footprint centre's arc length along its route at the meeting
    actor_lat_m: float  # its offset left of its route's centre line


def solve(ego: EgoMotion, actor: ActorMotion, impact_point: float, lead_s: float | None,
          dt_s: float) -> Meeting:  # fmt: skip
    """Where (and when) the actor must start to meet the ego at ``impact_point`` (see the module docstring).

    ``dt_s`` [s]: the tick; a delayed departure is rounded up to it. Raises :class:`MeetError` naming the
    field (``meet``, ``meet.lead_s``, ``depart_lat_m``, ``ego.depart_pos_m``) when it cannot be arranged.
    """
    ep, ap = ReferencePath(ego.path), ReferencePath(actor.path)
    y = (impact_point - 0.5) * ego.width_m
    s_from = 0.0 if ego.depart_pos_m is None else ego.depart_pos_m - ego.cg_to_front_m
    hit = _crossing(ego, ep, actor, ap, y, s_from)
    # a fixed line that crosses is a crossing; a free one rides along the ego when it runs parallel to it
    if hit is not None and (not actor.lat_free or not _parallel(ep, ap, hit[0])):
        plan = _crossing_plan(ego, hit, lead_s, actor.lat_m)
    else:
        plan = _along_plan(ego, actor, (ep, ap), y, impact_point, lead_s)
    return _meeting(ego, actor, (ep, ap), y, plan, dt_s)


def _crossing_plan(ego: EgoMotion, hit: tuple[float, float], lead_s: float | None, lat_m: float) -> _Plan:
    """A crossing at ``hit`` = (ego CG arc, actor centre arc) [m]: its time is the ego's given start, or
    ``lead_s`` [s] with the ego placed that long before it."""
    c = ego.cg_to_front_m
    s_cg, sig_c = hit
    if ego.depart_pos_m is None:
        if lead_s is None:
            raise MeetError("meet.lead_s", "missing: without ego.depart_pos_m the meeting's time is lead_s")
        T = lead_s
        s_cg0 = s_cg - ego.speed_mps * T
        if s_cg0 + c < 0.0:
            why = f"{lead_s:g} s at {ego.speed_mps:g} m/s before the meeting"
            before = f"{-(s_cg0 + c):.1f} m before its route's start"
            raise MeetError("meet.lead_s", f"the ego would start {before} ({why}); shorten lead_s")
    else:
        s_from = ego.depart_pos_m - c
        if lead_s is not None:
            t_ego = (s_cg - s_from) / ego.speed_mps
            raise MeetError("meet.lead_s", f"the ego's depart_pos_m already fixes the meeting (t = {t_ego:.2f} s); "
                            "omit lead_s, or omit ego.depart_pos_m so that the meeting places the ego")  # fmt: skip
        s_cg0 = s_from
        T = (s_cg - s_cg0) / ego.speed_mps
    return _Plan("crossing", T, s_cg0, s_cg, sig_c, lat_m)


def _along_plan(ego: EgoMotion, actor: ActorMotion, paths: tuple[ReferencePath, ReferencePath], y: float,
                impact_point: float, lead_s: float | None) -> _Plan:  # fmt: skip
    """An actor riding along the ego's path (``paths`` = (ego's, actor's)): the ego's start and ``lead_s``
    [s] fix where the ego is; the actor's lateral offset is what puts it at ``y`` [m] across the bumper."""
    ep, ap = paths
    if not actor.lat_free:
        off = f"{actor.lat_m:+.2f} m off its lane centre"
        raise MeetError("meet", f"the actor's route ({off}) never meets the ego's front at impact point "
                        f"{impact_point:g}; omit depart_lat_m to let meet set it")  # fmt: skip
    if ego.depart_pos_m is None:
        raise MeetError("ego.depart_pos_m", "missing: an actor riding along the ego's path (meet) needs the "
                        "ego's start")  # fmt: skip
    if lead_s is None:
        raise MeetError("meet.lead_s", "missing: an actor riding along the ego's path needs the meeting's time")
    c = ego.cg_to_front_m
    s_cg0 = ego.depart_pos_m - c
    s_cg = s_cg0 + ego.speed_mps * lead_s
    if s_cg > ep.length_m:
        raise MeetError("meet.lead_s", f"the ego leaves its path before t = {lead_s:g} s")
    p, psi = _at(ep, s_cg)
    te, ne = _unit(psi)
    pr = ap.project(*(p + c * te))
    d = _half_extent(actor, pr.psi_rad - psi)
    for _ in range(REFINE):
        pt = p + (c + d) * te + y * ne
        pr = ap.project(float(pt[0]), float(pt[1]))
        d = _half_extent(actor, pr.psi_rad - psi)
    if abs(math.cos(pr.psi_rad - psi)) < math.cos(ALONG_MAX_ANGLE_RAD):
        raise MeetError("meet", "the actor's route neither crosses the ego's path nor runs along it")
    if ego.speed_mps - actor.speed_mps * math.cos(pr.psi_rad - psi) <= 0.0:  # it would come from behind
        raise MeetError(
            "meet",
            f"the actor rides the ego's way at {actor.speed_mps:g} m/s, not slower than the "
            f"ego's {ego.speed_mps:g}: the ego's front never reaches it (it would pass through)",
        )
    return _Plan("along", lead_s, s_cg0, s_cg, pr.s_m, pr.e_y_m)


def _meeting(ego: EgoMotion, actor: ActorMotion, paths: tuple[ReferencePath, ReferencePath], y: float,
             plan: _Plan, dt_s: float) -> Meeting:  # fmt: skip
    """The :class:`Meeting` of ``plan``: where both are at its time, and the actor's departure (delayed to
    a tick of ``dt_s`` [s] when it would have to start before its route)."""
    ep, ap = paths
    c, T, sig_c = ego.cg_to_front_m, plan.time_s, plan.actor_sig_m
    p, psi = _at(ep, plan.ego_cg_m)
    te, ne = _unit(psi)
    d = _half_extent(actor, _at(ap, sig_c)[1] - psi)
    c_xy = p + (c + d) * te + y * ne
    front_at_meet = sig_c + 0.5 * actor.length_m  # the actor's front bumper along its route
    if front_at_meet > ap.length_m + 1e-6 or sig_c < 0.0:
        raise MeetError("meet", "the meeting point lies beyond the actor's route")
    depart_s, front0 = 0.0, front_at_meet - actor.speed_mps * T
    if front0 < 0.0:  # it would have to start before its route: depart later, from the route's start
        depart_s = math.ceil((T - front_at_meet / actor.speed_mps) / dt_s - 1e-9) * dt_s
        front0 = front_at_meet - actor.speed_mps * (T - depart_s)
    return Meeting(
        kind=plan.kind,
        time_s=T,
        ego_depart_pos_m=plan.ego_cg0_m + c,
        actor_depart_pos_m=max(front0, 0.0),
        actor_depart_s=depart_s,
        actor_lat_m=float(plan.actor_lat_m),
        actor_xy=(float(c_xy[0]), float(c_xy[1])),
        ego_front_xy=tuple(float(v) for v in p + c * te),  # type: ignore[arg-type]
    )


def _parallel(ep: ReferencePath, ap: ReferencePath, s_cg: float) -> bool:
    """The actor's route runs (within 30 degrees) along the ego's path at ego arc ``s_cg``."""
    p, psi = _at(ep, s_cg)
    return abs(math.cos(ap.project(float(p[0]), float(p[1])).psi_rad - psi)) > math.cos(ALONG_MAX_ANGLE_RAD)
