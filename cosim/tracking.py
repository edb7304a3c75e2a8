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

import cython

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


@cython.cclass
class Tracker:
    """One tracking kind on one reference path.

    State across ticks: ``segment_hint``, the path segment of the last projection, where the next
    projection's search starts (the ego moves far less than a segment per tick). Where compiled, an
    extension type (its attributes read-only but ``segment_hint``); a subclass may add its own.
    """

    path = cython.declare(object, visibility="readonly")
    kind = cython.declare(str, visibility="readonly")
    lookahead_m = cython.declare(cython.double, visibility="readonly")
    gains = cython.declare(object, visibility="readonly")
    goal = cython.declare(tuple, visibility="readonly")  # (x, y) [m]
    segment_hint = cython.declare(cython.Py_ssize_t, visibility="public")
    # read every tick, looked up once (frozen gains)
    _sliding = cython.declare(cython.bint)
    _sliding_lambda = cython.declare(cython.double)
    _sliding_rate = cython.declare(cython.double)

    def __init__(
        self, path: ReferencePath, kind: str, lookahead_m: float, goal_xy: tuple[float, float] | None, gains: Gains
    ):
        if kind not in TRACKING:
            raise ValueError(f"unknown tracking {kind!r}, expected one of {TRACKING}")
        if kind == "goal" and goal_xy is None:
            raise ValueError("tracking 'goal' needs a goal point")
        self.path, self.kind, self.lookahead_m, self.gains = path, kind, lookahead_m, gains
        self.goal = tuple(goal_xy if goal_xy is not None else path.point_at(path.length_m))
        self.segment_hint = -1  # -1: search the whole path
        self._sliding = kind == "sliding"
        self._sliding_lambda, self._sliding_rate = gains.sliding_lambda, gains.sliding_rate

    @cython.locals(st=tuple, x=cython.double, y=cython.double, gx=cython.double, gy=cython.double)
    def __call__(self, s: State, v: float, rt: Rates, accel_input: bool) -> Tracking:
        st = cython.cast(tuple, s)  # State (beta, r, x, y, psi) by position (tuple's own indexing)
        x, y = st[2], st[3]
        pr = self.path.project(x, y, self.segment_hint)
        self.segment_hint = cython.cast(tuple, pr)[4]  # Projection.index
        gx, gy = self.goal
        lat = lateral(s, v, rt, accel_input, pr)
        if self._sliding:
            val, lfv, lgd, lga, _ = sliding(lat, self._sliding_lambda)
            row = new_tuple(ClfRow, (lgd, lga, -(lfv + self._sliding_rate * val)))  # V' + c V <= slack
        else:
            g = self.gains
            if self.kind == "cross_track":
                t = barriers.cross_track_rates(lat)
            else:
                tx, ty = self.path.point_at(pr.s_m + self.lookahead_m) if self.kind == "lookahead" else (gx, gy)
                t = barriers.circle_rates(s, v, rt, accel_input, Circle(tx, ty), 0.0)
            val = t.value
            row = new_tuple(ClfRow, (t.lglf, t.lga, -(t.lf2 + g.clf_a1 * t.d1 + g.clf_a2 * t.value)))  # eq. 19
        goal_dist = hypot(x - gx, y - gy)
        return new_tuple(Tracking, (row, val, pr.e_y_m, goal_dist, pr.s_m, pr, lat))
