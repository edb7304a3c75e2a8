"""Lane use: which parts of the network the ego's footprint covers, tick by tick.

Every lane of the network is an area (its centre line buffered by half its width) of one kind, from
the vehicle classes SUMO lets on it:

- ``car``: passenger cars may use it (shared with bicycles or not);
- ``bike``: bicycles but not passenger cars (a bike lane);
- ``sidewalk``: pedestrians only;
- internal (junction) lanes and the junctions' shapes form the ``junction`` area.

Relative to the ego's reference path, a car lane segment is ``oncoming`` where it runs against the path
(its heading more than 120 degrees from the path's at the nearest path point, within 30 m of the path).
Per tick (:meth:`LaneUse.classify`) the ego's footprint is tested against each area: a tick counts
when more than :data:`MIN_OVERLAP_M2` of the footprint lies in it (``off_pavement``: outside every
lane and junction; ``offroad``: outside the drivable road, i.e. the car lanes and junctions, oncoming
ones included). The tests are prepared: a footprint wholly inside or wholly outside an area costs no
polygon overlay, and neither does one on an area's edge that a point test settles (:func:`inner_points`:
a disc in both the footprint and the area holds more than the threshold); only the rest are intersected.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import shapely
import sumolib

MIN_OVERLAP_M2 = 0.01  # less than this in an area does not count (numerical slivers at lane edges)
ONCOMING_COS = math.cos(math.radians(120.0))  # a car lane is oncoming beyond this angle to the path
ONCOMING_REACH_M = 30.0  # lane segments farther from the path are not classified as oncoming
KINDS = ("car", "bike", "sidewalk", "junction")
USES = ("oncoming", "bike_lane", "sidewalk", "junction", "off_pavement", "offroad")  # per-tick flags
OVERLAP_USES = ("oncoming", "bike_lane", "sidewalk", "junction")  # a flag per area the footprint is in
OUTSIDE_USES = {"off_pavement": "pavement", "offroad": "drivable"}  # a flag per area it leaves
# Radius of the discs that settle an edge footprint without an overlay [m]: a point this far inside the
# footprint and inside the area shrunk by it (outside the area grown by it) has a disc in both. GEOS's
# buffer is within about 1.5 % of the distance of the exact one (its arcs are chords of 8 segments a
# quadrant: 0.5 %; it simplifies its input by about 1 %), so the disc's radius is at least 0.985 of this
# (tests/test_lanes.py measures it on the shipped networks).
SURE_INSET_M = 0.1
BUFFER_QUAD_SEGS = 8
assert math.pi * (0.985 * SURE_INSET_M) ** 2 > 2.5 * MIN_OVERLAP_M2  # the disc settles it, with margin


class LaneArea(NamedTuple):
    lane_id: str
    kind: str  # one of KINDS
    shape: tuple[tuple[float, float], ...]  # centre line [m]
    width_m: float
    polygon: shapely.Geometry


def lane_kind(lane: sumolib.net.lane.Lane) -> str | None:
    """junction for a junction's internal lane; else car, bike or sidewalk from the classes the lane
    allows; None for other lanes (rail, ...)."""
    if lane.getEdge().getFunction() == "internal":
        return "junction"
    if lane.allows("passenger"):
        return "car"
    if lane.allows("bicycle"):
        return "bike"
    if lane.allows("pedestrian"):
        return "sidewalk"
    return None


def lane_areas(net: sumolib.net.Net) -> list[LaneArea]:
    """Every lane of ``net`` (internal ones included) with a kind, as an area."""
    out = []
    for edge in net.getEdges(withInternal=True):
        for lane in edge.getLanes():
            kind = lane_kind(lane)
            shape = tuple(lane.getShape())
            if kind is None or len(shape) < 2:
                continue
            poly = shapely.LineString(shape).buffer(0.5 * lane.getWidth(), cap_style="flat")
            out.append(LaneArea(lane.getID(), kind, shape, lane.getWidth(), poly))
    return out


def junction_shapes(net: sumolib.net.Net) -> list[shapely.Geometry]:
    return [shapely.Polygon(n.getShape()).buffer(0) for n in net.getNodes() if len(n.getShape()) >= 3]


SLIVER_M = 0.05  # gaps up to twice this between adjacent lane polygons are closed (numerical slivers)


def close_slivers(area: shapely.Geometry) -> shapely.Geometry:
    """``area`` buffered out and back by :data:`SLIVER_M`: the slivers between adjacent lanes closed (every
    area cosim tests a footprint against or takes road edges from)."""
    return area.buffer(SLIVER_M).buffer(-SLIVER_M)


def _union(polys: list[shapely.Geometry]) -> shapely.Geometry:
    return close_slivers(shapely.union_all(polys)) if polys else shapely.Polygon()


def oncoming_segments(areas: list[LaneArea], path_xy: np.ndarray, path_psi: np.ndarray) -> list[shapely.Geometry]:
    """The pieces of car lanes that run against the path (vertices ``path_xy`` (N, 2), headings (N,))."""
    tree = shapely.STRtree(shapely.points(path_xy))
    out = []
    for a in areas:
        if a.kind != "car":
            continue
        for (x0, y0), (x1, y1) in zip(a.shape[:-1], a.shape[1:], strict=True):
            seg_len = math.hypot(x1 - x0, y1 - y0)
            if seg_len < 1e-6:
                continue
            mid = shapely.Point(0.5 * (x0 + x1), 0.5 * (y0 + y1))
            i = int(tree.nearest(mid))
            if mid.distance(tree.geometries[i]) > ONCOMING_REACH_M:
                continue
            cos = ((x1 - x0) * math.cos(path_psi[i]) + (y1 - y0) * math.sin(path_psi[i])) / seg_len
            if cos < ONCOMING_COS:
                seg = shapely.LineString([(x0, y0), (x1, y1)])
                out.append(seg.buffer(0.5 * a.width_m, cap_style="flat"))
    return out


class LaneUse:
    """The areas of one scene (one network and one reference path), prepared for per-tick tests."""

    def __init__(
        self, areas: list[LaneArea], junctions: list[shapely.Geometry], drivable: shapely.Geometry,
        path_xy: np.ndarray, path_psi: np.ndarray,
    ):  # fmt: skip
        """``areas`` and ``junctions`` of the network (:func:`lane_areas`, :func:`junction_shapes`), its
        ``drivable`` road, and the reference path's vertices (N, 2) [m] and headings (N,) [rad]."""
        by_kind = {k: [a.polygon for a in areas if a.kind == k] for k in KINDS}
        self.areas: dict[str, shapely.Geometry] = {
            "oncoming": _union(oncoming_segments(areas, path_xy, path_psi)),
            "bike_lane": _union(by_kind["bike"]),
            "sidewalk": _union(by_kind["sidewalk"]),
            "junction": _union(by_kind["junction"] + junctions),
            "pavement": _union([a.polygon for a in areas] + junctions),
            "drivable": drivable,
        }
        # the point tests' areas, keyed as ``areas``: those a footprint must be in shrunk, those it must leave grown
        self.sure = {name: shrunk(self.areas[name]) for name in OVERLAP_USES}
        self.sure.update({area: grown(self.areas[area]) for area in OUTSIDE_USES.values()})
        for g in (*self.areas.values(), *self.sure.values()):
            shapely.prepare(g)

    def classify(self, footprints: np.ndarray) -> dict[str, np.ndarray]:
        """Per footprint polygon (N,), a bool (N,) for each of :data:`USES`."""
        pts = functools.cache(lambda: inner_points(footprints))  # only if a footprint is on an area's edge
        out = {name: _overlaps(self.areas[name], self.sure[name], footprints, pts) for name in OVERLAP_USES}
        for name, area in OUTSIDE_USES.items():
            out[name] = _outside(self.areas[area], self.sure[area], footprints, pts)
        return out


def shrunk(area: shapely.Geometry) -> shapely.Geometry:
    """``area`` less the band of :data:`SURE_INSET_M` along its edge (:func:`_overlaps`' point test)."""
    return area.buffer(-SURE_INSET_M, quad_segs=BUFFER_QUAD_SEGS)


def grown(area: shapely.Geometry) -> shapely.Geometry:
    """``area`` with a band of :data:`SURE_INSET_M` around it (:func:`_outside`'s point test)."""
    return area.buffer(SURE_INSET_M, quad_segs=BUFFER_QUAD_SEGS)


class InnerPoints(NamedTuple):
    """Points of each footprint at least :data:`SURE_INSET_M` inside it (:func:`inner_points`)."""

    x_m: np.ndarray  # (N, 9)
    y_m: np.ndarray  # (N, 9)
    usable: np.ndarray  # (N,) bool: False where the footprint is not a convex quadrilateral that wide


def inner_points(fp: np.ndarray) -> InnerPoints:
    """Nine points of each footprint polygon (N,), each with a disc of radius :data:`SURE_INSET_M` about
    it inside the footprint: the mean c of the corners, and the corners and edge midpoints of the
    footprint scaled about c by ``1 - SURE_INSET_M / d``, d the least distance from c to an edge.

    Why they are that far inside, for a convex polygon: the distance to an edge's line is affine along a
    segment, so a point ``c + s (corner - c)`` is at least ``(1 - s) d`` from every edge; midpoints of two
    such points too. Footprints that are not convex quadrilaterals, or closer than that to an edge, are
    not ``usable``."""
    n = len(fp)
    counts = shapely.get_num_coordinates(fp)
    if n == 0 or not np.all(counts == 5):  # 4 corners and the closing one
        return InnerPoints(np.zeros((n, 9)), np.zeros((n, 9)), np.zeros(n, dtype=bool))
    corners = shapely.get_coordinates(fp).reshape(n, 5, 2)[:, :4]
    edges = np.roll(corners, -1, axis=1) - corners
    turns = edges[..., 0] * np.roll(edges, -1, axis=1)[..., 1] - edges[..., 1] * np.roll(edges, -1, axis=1)[..., 0]
    convex = np.all(turns > 0, axis=1) | np.all(turns < 0, axis=1)
    c = corners.mean(axis=1, keepdims=True)
    rel = c - corners
    lengths = np.hypot(edges[..., 0], edges[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.min(np.abs(edges[..., 0] * rel[..., 1] - edges[..., 1] * rel[..., 0]) / lengths, axis=1)
        usable = convex & (d > SURE_INSET_M)
        scale = np.where(usable, 1.0 - SURE_INSET_M / d, 0.0)
    inner = c + scale[:, None, None] * (corners - c)
    pts = np.concatenate([c, inner, 0.5 * (inner + np.roll(inner, -1, axis=1))], axis=1)
    return InnerPoints(pts[..., 0], pts[..., 1], usable)


Points = Callable[[], InnerPoints]  # the footprints' inner points, computed on the first call


def _settled(edge: np.ndarray, points: Points, holds: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """(N,) bool: the ``edge`` footprints with a usable inner point at which ``holds(x, y)`` (vectorised)."""
    out = np.zeros(len(edge), dtype=bool)
    pts = points()
    idx = np.flatnonzero(edge & pts.usable)
    if len(idx):
        out[idx] = np.asarray(holds(pts.x_m[idx], pts.y_m[idx]), dtype=bool).any(axis=1)
    return out


def _overlaps(area: shapely.Geometry, area_shrunk: shapely.Geometry, fp: np.ndarray, points: Points) -> np.ndarray:
    """More than MIN_OVERLAP_M2 of each footprint lies in ``area`` (``area_shrunk``: :func:`shrunk`)."""
    hit = np.asarray(shapely.intersects(area, fp), dtype=bool)
    inside = np.asarray(shapely.contains_properly(area, fp), dtype=bool)
    out = inside.copy()
    edge = hit & ~inside
    if edge.any():  # a point's disc in the shrunk area settles it; the rest are intersected
        sure = _settled(edge, points, lambda x, y: shapely.contains_xy(area_shrunk, x, y))
        out[sure] = True
        rest = edge & ~sure
        out[rest] = shapely.area(shapely.intersection(fp[rest], area)) > MIN_OVERLAP_M2
    return out


def _outside(area: shapely.Geometry, area_grown: shapely.Geometry, fp: np.ndarray, points: Points) -> np.ndarray:
    """More than MIN_OVERLAP_M2 of each footprint lies outside ``area`` (``area_grown``: :func:`grown`)."""
    inside = np.asarray(shapely.contains_properly(area, fp), dtype=bool)
    hit = np.asarray(shapely.intersects(area, fp), dtype=bool)
    out = ~inside  # wholly outside (no contact) counts without an overlay
    edge = hit & ~inside
    if edge.any():  # a point's disc outside the grown area settles it; the rest are differenced
        sure = _settled(edge, points, lambda x, y: ~shapely.intersects_xy(area_grown, x, y))
        rest = edge & ~sure
        out[rest] = shapely.area(shapely.difference(fp[rest], area)) > MIN_OVERLAP_M2
    return out
