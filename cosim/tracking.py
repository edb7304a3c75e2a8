"""The HOCLF row of the QP: what keeps the ego on its path (or takes it to a goal point).

Tracking kinds (``[reference] tracking``):

- ``sliding`` (default, beyond the paper): ``V = sigma^2`` on ``sigma = e_y' + lambda e_y``, relative
  degree one in the steer: ``V' + c V <= slack``;
- ``cross_track``: ``V = e_y^2`` (Frenet, with curvature), the eq. (19) form
  ``V'' + a1 V' + a2 V <= slack``;
- ``lookahead``: the paper's eq. (15)-(19), ``V = |p - g|^2`` for a goal point ``lookahead_m`` ahead on
  the path;
- ``goal``: the same for a fixed goal point (paper Fig. 5).

Every row is written ``gd delta + ga a - slack <= b`` (:class:`ClfRow`).
"""

from __future__ import annotations

from math import hypot
from typing import NamedTuple

from cosim import barriers
from cosim.barriers import Circle, Lateral, lateral, sliding
from cosim.config import TRACKING, Gains
from cosim.reference import Projection, ReferencePath
from cosim.tuples import new_tuple
from cosim.vehicle import Rates, State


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
    proj: Projection  # the projection itself
    lat: Lateral  # the lateral offset's derivatives at the projection


class Tracker:
    """One tracking kind on one reference path.

    State across ticks: ``segment_hint``, the path segment of the last projection, where the next
    projection's search starts (the ego moves far less than a segment per tick).
    """

    def __init__(
        self, path: ReferencePath, kind: str, lookahead_m: float, goal_xy: tuple[float, float] | None, gains: Gains
    ):
        if kind not in TRACKING:
            raise ValueError(f"unknown tracking {kind!r}, expected one of {TRACKING}")
        if kind == "goal" and goal_xy is None:
            raise ValueError("tracking 'goal' needs a goal point")
        self.path, self.kind, self.lookahead_m, self.gains = path, kind, lookahead_m, gains
        self.goal = goal_xy if goal_xy is not None else path.point_at(path.length_m)
        self.segment_hint = -1  # -1: search the whole path

    def __call__(self, s: State, v: float, rt: Rates, accel_input: bool) -> Tracking:
        pr = self.path.project(s.x, s.y, self.segment_hint)
        self.segment_hint = pr.index
        gx, gy = self.goal
        g = self.gains
        lat = lateral(s, v, rt, accel_input, pr)
        if self.kind == "sliding":
            val, lfv, lgd, lga, _ = sliding(lat, g.sliding_lambda)
            row = new_tuple(ClfRow, (lgd, lga, -(lfv + g.sliding_rate * val)))  # V' + c V <= slack
        else:
            if self.kind == "cross_track":
                t = barriers.cross_track_rates(lat)
            else:
                tx, ty = self.path.point_at(pr.s_m + self.lookahead_m) if self.kind == "lookahead" else (gx, gy)
                t = barriers.circle_rates(s, v, rt, accel_input, Circle(tx, ty), 0.0)
            val = t.value
            row = new_tuple(ClfRow, (t.lglf, t.lga, -(t.lf2 + g.clf_a1 * t.d1 + g.clf_a2 * t.value)))  # eq. 19
        goal_dist = hypot(s.x - gx, s.y - gy)
        return new_tuple(Tracking, (row, val, pr.e_y_m, goal_dist, pr.s_m, pr, lat))
