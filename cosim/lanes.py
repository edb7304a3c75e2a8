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
polygon overlay; only footprints on an area's edge are intersected.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import shapely
import sumolib

MIN_OVERLAP_M2 = 0.01  # less than this in an area does not count (numerical slivers at lane edges)
ONCOMING_COS = math.cos(math.radians(120.0))  # a car lane is oncoming beyond this angle to the path
ONCOMING_REACH_M = 30.0  # lane segments farther from the path are not classified as oncoming
KINDS = ("car", "bike", "sidewalk", "junction")
USES = ("oncoming", "bike_lane", "sidewalk", "junction", "off_pavement", "offroad")  # per-tick flags


class LaneArea(NamedTuple):
    lane_id: str
    kind: str  # one of KINDS
    shape: tuple[tuple[float, float], ...]  # centre line [m]
    width_m: float
    polygon: shapely.Geometry


def lane_kind(lane: sumolib.net.lane.Lane) -> str | None:
    """car, bike or sidewalk from the classes the lane allows; None for other lanes (rail, ...)."""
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
        for g in self.areas.values():
            shapely.prepare(g)

    def classify(self, footprints: np.ndarray) -> dict[str, np.ndarray]:
        """Per footprint polygon (N,), a bool (N,) for each of :data:`USES`."""
        out = {
            name: _overlaps(self.areas[name], footprints) for name in ("oncoming", "bike_lane", "sidewalk", "junction")
        }
        out["off_pavement"] = _outside(self.areas["pavement"], footprints)
        out["offroad"] = _outside(self.areas["drivable"], footprints)
        return out


def _overlaps(area: shapely.Geometry, fp: np.ndarray) -> np.ndarray:
    """More than MIN_OVERLAP_M2 of each footprint lies in ``area``."""
    hit = np.asarray(shapely.intersects(area, fp), dtype=bool)
    inside = np.asarray(shapely.contains_properly(area, fp), dtype=bool)
    edge = hit & ~inside
    out = inside.copy()
    if edge.any():
        out[edge] = shapely.area(shapely.intersection(fp[edge], area)) > MIN_OVERLAP_M2
    return out


def _outside(area: shapely.Geometry, fp: np.ndarray) -> np.ndarray:
    """More than MIN_OVERLAP_M2 of each footprint lies outside ``area``."""
    inside = np.asarray(shapely.contains_properly(area, fp), dtype=bool)
    hit = np.asarray(shapely.intersects(area, fp), dtype=bool)
    out = ~inside  # wholly outside (no contact) counts without an overlay
    edge = hit & ~inside
    if edge.any():
        out[edge] = shapely.area(shapely.difference(fp[edge], area)) > MIN_OVERLAP_M2
    return out
