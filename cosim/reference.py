"""Reference path: a polyline with arc length, heading and curvature, and the ego's projection onto it.

The path is built from SUMO lane shapes (see :func:`cosim.network.route_polyline`), resampled at a fixed
spacing so that heading and curvature are smooth enough for the cross-track HOCLF. Heading is
interpolated linearly between vertices; curvature is constant on a segment:
``kappa_i = wrap(psi_{i+1} - psi_i) / L_i``. Lateral error ``e_y`` is positive left of the path.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import cython
import numpy as np

from cosim.tuples import new_tuple


class Projection(NamedTuple):
    s_m: float  # arc length of the foot point
    e_y_m: float  # signed lateral offset, left positive
    psi_rad: float  # path heading at the foot point
    kappa_per_m: float  # path curvature at the foot point
    index: int  # segment index, a hint for the next query


def resample(points: np.ndarray, step_m: float) -> np.ndarray:
    """Points every ``step_m`` [m] of arc length along a polyline ``points`` of shape (N, 2)."""
    pts = np.asarray(points, dtype=float)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-6])
    pts = pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    n = max(int(math.ceil(s[-1] / step_m)), 1)
    si = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(si, s, pts[:, 0]), np.interp(si, s, pts[:, 1])])


def smoothstep5(t: np.ndarray) -> np.ndarray:
    """Quintic blend 0 -> 1 on t in [0, 1] with zero first and second derivatives at both ends."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)


def blend(a: np.ndarray, b: np.ndarray, start_m: float, length_m: float, step_m: float = 0.5) -> np.ndarray:
    """A lane change from polyline ``a`` to the parallel polyline ``b`` over ``[start_m, start_m + length_m]``.

    Both are resampled by arc length of ``a``; the blend weight is :func:`smoothstep5`.
    """
    ra = resample(a, step_m)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ra, axis=0).T))])
    rb_full = resample(b, step_m)
    sb = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rb_full, axis=0).T))])
    # the same arc length on b, scaled in case the two lanes differ slightly in length
    sb_at = s * (sb[-1] / s[-1])
    rb = np.column_stack([np.interp(sb_at, sb, rb_full[:, 0]), np.interp(sb_at, sb, rb_full[:, 1])])
    w = smoothstep5((s - start_m) / length_m)[:, None]
    return ra + w * (rb - ra)


@cython.cclass
class ReferencePath:
    """A resampled polyline; :meth:`project` finds the foot point of a position near a hint segment.

    Where compiled (``setup.py``), an extension type whose per-segment tables are C arrays of doubles:
    the projection reads them without an attribute lookup or a Python float each (the same doubles as
    the lists plain Python reads). Its attributes are read-only there."""

    points = cython.declare(object, visibility="readonly")
    headings = cython.declare(object, visibility="readonly")
    s = cython.declare(object, visibility="readonly")
    length_m = cython.declare(cython.double, visibility="readonly")
    kappa = cython.declare(object, visibility="readonly")
    _x0 = cython.declare(cython.double[::1])
    _y0 = cython.declare(cython.double[::1])
    _ux = cython.declare(cython.double[::1])
    _uy = cython.declare(cython.double[::1])
    _len = cython.declare(cython.double[::1])
    _s0 = cython.declare(cython.double[::1])
    _vpsi = cython.declare(cython.double[::1])
    _dpsi = cython.declare(cython.double[::1])
    _kappa = cython.declare(cython.double[::1])
    _n = cython.declare(cython.Py_ssize_t)

    def __init__(self, points: np.ndarray, step_m: float = 0.5):
        pts = resample(points, step_m)
        if len(pts) < 2:
            raise ValueError("a reference path needs at least two distinct points")
        d = np.diff(pts, axis=0)
        seg_len = np.hypot(d[:, 0], d[:, 1])
        seg_psi = np.arctan2(d[:, 1], d[:, 0])
        # vertex headings: circular mean of the adjacent segments
        vpsi = np.empty(len(pts))
        vpsi[0], vpsi[-1] = seg_psi[0], seg_psi[-1]
        mid = seg_psi[:-1] + 0.5 * np.angle(np.exp(1j * (seg_psi[1:] - seg_psi[:-1])))
        vpsi[1:-1] = mid
        dpsi = np.angle(np.exp(1j * np.diff(vpsi)))
        self.points = pts  # (N, 2) [m]
        self.headings = vpsi  # (N,) vertex headings [rad]
        self.s = np.concatenate([[0.0], np.cumsum(seg_len)])  # (N,) [m]
        self.length_m = float(self.s[-1])
        self.kappa = dpsi / seg_len  # (N-1,) [1/m]
        # per segment (vertex for _vpsi): C arrays where compiled, else plain lists (the per-tick projection
        # loop is faster on Python floats than on numpy scalars)
        table = _c_doubles if cython.compiled else _floats
        self._x0 = table(pts[:-1, 0])
        self._y0 = table(pts[:-1, 1])
        self._ux = table(d[:, 0] / seg_len)
        self._uy = table(d[:, 1] / seg_len)
        self._len = table(seg_len)
        self._s0 = table(self.s[:-1])
        self._vpsi = table(vpsi)
        self._dpsi = table(dpsi)
        self._kappa = table(self.kappa)
        self._n = len(seg_len)

    # fmt: off
    @cython.locals(x=cython.double, y=cython.double, hint=cython.Py_ssize_t, n=cython.Py_ssize_t,
                   i=cython.Py_ssize_t, j=cython.Py_ssize_t, start=cython.Py_ssize_t, step=cython.Py_ssize_t,
                   d2=cython.double, d2n=cython.double, ux=cython.double, uy=cython.double, px=cython.double,
                   py=cython.double, t=cython.double, seg=cython.double, frac=cython.double)
    # fmt: on
    def project(self, x: float, y: float, hint: int = -1) -> Projection:
        """Foot point of (x, y) [m] on the path.

        With ``hint`` < 0 every segment is searched; otherwise the search walks from segment ``hint`` to
        the neighbour that is closer until none is (the ego moves far less than a segment per tick).
        Runs on C doubles where compiled (``setup.py``), in the same operations as plain Python.
        """
        n = self._n
        if hint < 0:  # the first of the nearest segments
            i, d2 = 0, _segment_d2(self, 0, x, y)
            for j in range(1, n):
                d2n = _segment_d2(self, j, x, y)
                if d2n < d2:
                    i, d2 = j, d2n
        else:
            i = min(hint, n - 1)
            d2 = _segment_d2(self, i, x, y)
            start = i
            for step in (1, -1):
                if step < 0 and i != start:
                    break  # it moved forward: the segment behind is the one it left, farther
                while 0 <= i + step < n:
                    d2n = _segment_d2(self, i + step, x, y)
                    if d2n >= d2:
                        break
                    i, d2 = i + step, d2n
        ux, uy, seg = self._ux[i], self._uy[i], self._len[i]
        px, py = x - self._x0[i], y - self._y0[i]
        t = px * ux + py * uy
        if t < 0.0 and i > 0:
            t = 0.0
        elif t > seg and i < n - 1:
            t = seg
        frac = t / seg  # clamped to [0, 1] as min(max(frac, 0.0), 1.0) does (a NaN stays)
        if 0.0 > frac:
            frac = 0.0
        if 1.0 < frac:
            frac = 1.0
        return new_tuple(Projection, (self._s0[i] + t, ux * py - uy * px, self._vpsi[i] + frac * self._dpsi[i],
                                      self._kappa[i], i))  # fmt: skip

    def max_curvature(self, window_m: float) -> float:
        """The largest heading change per arc length [1/m] over any stretch of ``window_m`` [m] (a curvature
        that the resampling's vertex-to-vertex noise does not inflate)."""
        h = np.unwrap(self.headings)
        end = np.minimum(np.searchsorted(self.s, self.s + window_m), len(self.s) - 1)
        ds = self.s[end] - self.s
        ok = ds > 0.5 * window_m
        return float(np.max(np.abs(h[end] - h)[ok] / ds[ok])) if ok.any() else 0.0

    def point_at(self, s_m: float) -> tuple[float, float]:
        """Position [m] at arc length ``s_m``, clamped to the path."""
        s = min(max(s_m, 0.0), self.length_m)
        return float(np.interp(s, self.s, self.points[:, 0])), float(np.interp(s, self.s, self.points[:, 1]))


def _c_doubles(values: np.ndarray) -> np.ndarray:
    """A contiguous float64 copy of ``values``, for a C array of doubles (a typed memoryview)."""
    return np.ascontiguousarray(values, dtype=np.float64).copy()


def _floats(values: np.ndarray) -> list[float]:
    """``values`` as a list of Python floats (the same doubles)."""
    return values.tolist()


# fmt: off
@cython.cfunc
@cython.returns(cython.double)
@cython.locals(path=ReferencePath, i=cython.Py_ssize_t, x=cython.double, y=cython.double, px=cython.double,
               py=cython.double, ux=cython.double, uy=cython.double, seg=cython.double, t=cython.double,
               qx=cython.double, qy=cython.double)
# fmt: on
def _segment_d2(path: ReferencePath, i: int, x: float, y: float) -> float:
    """Squared distance [m^2] from (x, y) to segment i of ``path`` (the end segments extend beyond the
    path's ends); a C function where compiled."""
    px, py = x - path._x0[i], y - path._y0[i]
    ux, uy, seg = path._ux[i], path._uy[i], path._len[i]
    t = px * ux + py * uy
    if t < 0.0 and i > 0:
        t = 0.0
    elif t > seg and i < path._n - 1:
        t = seg
    qx, qy = px - t * ux, py - t * uy
    return qx * qx + qy * qy


def lateral_bounds(path: ReferencePath, area, reach_m: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
    """Left and right edges of ``area`` (a shapely geometry) as lateral offsets [m] at each path vertex.

    A ray along the path normal through each vertex is cut by the area; the piece that holds the vertex
    gives (left, right), left positive. Where the vertex is outside the area, the nearest piece is used.
    Shapes (N,) each.
    """
    import shapely

    n = len(path.points)
    left, right = np.full(n, reach_m), np.full(n, -reach_m)
    psi = path.headings
    nx, ny = -np.sin(psi), np.cos(psi)
    for i, (x, y) in enumerate(path.points):
        ray = shapely.LineString(
            [(x - reach_m * nx[i], y - reach_m * ny[i]), (x + reach_m * nx[i], y + reach_m * ny[i])]
        )
        cut = ray.intersection(area)
        pieces = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "LineString" and not g.is_empty]
        if not pieces:
            continue
        spans = []
        for g in pieces:
            t = [(px - x) * nx[i] + (py - y) * ny[i] for px, py in g.coords]
            spans.append((min(t), max(t)))
        inside = [sp for sp in spans if sp[0] <= 0.0 <= sp[1]]
        lo, hi = inside[0] if inside else min(spans, key=lambda sp: min(abs(sp[0]), abs(sp[1])))
        left[i], right[i] = hi, lo
    return left, right
