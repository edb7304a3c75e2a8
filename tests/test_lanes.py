"""Lane use of a footprint on the urban_straight network: each lane kind, oncoming lanes, off the road."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import NETWORKS, SCENARIOS
from hypothesis import given, settings
from hypothesis import strategies as st

from cosim import batch, lanes, scene
from cosim.lanes import MIN_OVERLAP_M2, OUTSIDE_USES, SURE_INSET_M, USES, LaneUse, inner_points
from cosim.network import load_network
from cosim.reference import ReferencePath
from cosim.ssm import footprints

EAST = ReferencePath(np.array([[0.0, -4.8], [400.0, -4.8]]))  # E0 lane 2, eastbound


@pytest.fixture(scope="module")
def use() -> LaneUse:
    nd = load_network(NETWORKS / "urban_straight" / "urban_straight.net.xml")
    return LaneUse(nd.lane_areas, nd.junction_shapes, nd.drivable, EAST.points, EAST.headings)


# footprint centre y [m] -> the flags that hold (lanes: E0 sidewalk y < -7.9, bike lane -7.9..-6.4,
# car lanes -6.4..0, then W0 mirrored)
CASES = [
    (-4.8, set()),  # own lane
    (-1.6, set()),  # own direction, left lane
    (1.6, {"oncoming"}),
    (4.8, {"oncoming"}),
    (-7.15, {"bike_lane", "sidewalk", "offroad"}),  # 1.6 m wide in a 1.5 m bike lane: 5 cm on the sidewalk
    (-8.9, {"sidewalk", "offroad"}),
    (-25.0, {"off_pavement", "offroad"}),
    (-6.4, {"bike_lane", "offroad"}),  # straddling the car lane's edge
    (7.25, {"bike_lane", "sidewalk", "offroad"}),  # the other way's bike lane (6.4..7.9) is not an oncoming lane
    (8.9, {"sidewalk", "offroad"}),
]


@pytest.mark.parametrize(("y", "flags"), CASES)
def test_footprint_lane_use(use, y, flags):
    fp = footprints(np.array([200.0]), np.array([y]), np.array([0.0]), np.array([4.5]), np.array([1.6]))
    got = {name for name, v in use.classify(fp).items() if v[0]}
    assert got == flags


def test_oncoming_lanes_follow_the_path_direction():
    nd = load_network(NETWORKS / "urban_straight" / "urban_straight.net.xml")
    west = ReferencePath(np.array([[400.0, 4.8], [0.0, 4.8]]))
    lu = LaneUse(nd.lane_areas, nd.junction_shapes, nd.drivable, west.points, west.headings)
    fp = footprints(np.array([200.0, 200.0]), np.array([-4.8, 4.8]), np.zeros(2), np.full(2, 4.5), np.full(2, 1.6))
    assert list(lu.classify(fp)["oncoming"]) == [True, False]


def test_scenes_on_one_network_and_path_share_their_edges_and_lane_areas():
    """A sweep's variants differ in their road users: they share the road edges and lane areas of their
    network and path (computed once a process); a scene with another path gets its own."""
    from conftest import SCENARIOS

    from cosim import batch, scene
    from cosim.overrides import parse_assignment

    base = batch.prepare(SCENARIOS / "fars220.toml")
    faster = batch.prepare(SCENARIOS / "fars220.toml", (parse_assignment("actors.bike.speed_mps=6.5"),))
    a, b = scene.build(base), scene.build(faster)
    assert a.areas is b.areas and a.road_bounds is b.road_bounds and a.lane_use is b.lane_use
    other = scene.build(batch.prepare(SCENARIOS / "fars210.toml"))
    assert other.areas is not a.areas
    assert len(other.road_bounds[0]) == len(other.path.points)  # its own path's vertices


# --- the point tests that settle a footprint on an area's edge without an overlay -------------------


def exact_use(lu: LaneUse, fp: np.ndarray) -> dict[str, np.ndarray]:
    """:meth:`LaneUse.classify` by overlays of every footprint (no shortcut): the reference."""
    out = {}
    for name in USES:
        if name in OUTSIDE_USES:
            out[name] = shapely.area(shapely.difference(fp, lu.areas[OUTSIDE_USES[name]])) > MIN_OVERLAP_M2
        else:
            out[name] = shapely.area(shapely.intersection(fp, lu.areas[name])) > MIN_OVERLAP_M2
    return out


@pytest.fixture(scope="module")
def shipped_uses() -> dict[str, LaneUse]:
    """The lane use of a shipped scenario on each network (its path's oncoming lanes)."""
    return {f: scene.build(batch.prepare(SCENARIOS / f"{f}.toml")).lane_use for f in ("fars210", "fars220", "fars310")}


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    cx=st.floats(-50, 50),
    cy=st.floats(-50, 50),
    yaw=st.floats(-7, 7),
    length=st.floats(0.05, 8),
    width=st.floats(0.05, 3),
)
def test_inner_points_are_that_far_inside_their_footprint(cx, cy, yaw, length, width):
    """Each point of a usable footprint has a disc of SURE_INSET_M about it inside the footprint (a
    rectangle of any size and heading); footprints too thin for that are not usable."""
    fp = footprints(np.array([cx]), np.array([cy]), np.array([yaw]), np.array([length]), np.array([width]))
    pts = inner_points(fp)
    half = min(length, width) / 2
    if abs(half - SURE_INSET_M) > 1e-6:
        assert pts.usable[0] == (half > SURE_INSET_M)
    if pts.usable[0]:
        points = shapely.points(pts.x_m[0], pts.y_m[0])
        assert np.all(shapely.contains(fp[0], points))
        assert np.all(shapely.distance(points, fp[0].exterior) >= SURE_INSET_M - 1e-9)


def test_other_footprint_shapes_are_not_usable():
    """A non-convex quadrilateral and polygons of other corner counts get no inner points."""
    dart = shapely.Polygon([(0, 0), (4, 1), (0, 2), (1, 1)])
    square = shapely.box(0, 0, 2, 2)
    assert not inner_points(np.array([dart, square])).usable[0] and inner_points(np.array([square])).usable[0]
    assert not inner_points(np.array([shapely.Polygon([(0, 0), (3, 0), (0, 3)])])).usable.any()
    assert not inner_points(np.array([shapely.Point(0, 0).buffer(2)])).usable.any()


def edge_segments(area: shapely.Geometry) -> np.ndarray:
    """The edge of ``area`` as two-point line strings (M,): an STRtree of them answers nearest queries fast."""
    out = []
    for ring in shapely.get_parts(area.boundary):
        xy = shapely.get_coordinates(ring)
        out.append(shapely.linestrings(np.stack([xy[:-1], xy[1:]], axis=1)))
    return np.concatenate(out)


def test_shrunk_and_grown_areas_keep_their_distance_from_the_edge(shipped_uses):
    """Every point of a shrunk area is at least 0.985 SURE_INSET_M inside the area, every point beyond
    a grown one as far outside it (measured at eleven points of every segment of their edges: GEOS's
    buffer is not exact, its arcs are chords), so a disc of more than twice MIN_OVERLAP_M2 settles a
    footprint. (Of a point inside the shrunk area, the way to the area's edge crosses the shrunk one's.)"""
    r = 0.985 * SURE_INSET_M
    assert math.pi * r**2 > 2 * MIN_OVERLAP_M2
    for lu in shipped_uses.values():
        for name, sure in lu.sure.items():
            area = lu.areas[name]
            grown = name in OUTSIDE_USES.values()
            assert area.within(sure) if grown else sure.within(area)
            ends = shapely.get_coordinates(edge_segments(sure)).reshape(-1, 2, 2)  # (M, 2 ends, xy)
            along = np.linspace(0.0, 1.0, 11)[None, :, None]
            edge = (ends[:, :1] + along * (ends[:, 1:] - ends[:, :1])).reshape(-1, 2)  # 10 steps a segment
            tree = shapely.STRtree(edge_segments(area))
            _, dist = tree.query_nearest(shapely.points(edge), return_distance=True, all_matches=False)
            assert dist.min() >= r, (name, dist.min())


EDGES_Y = (-7.9, -6.4, 0.0, 6.4, 7.9)  # urban_straight: lane edges across the road [m]


@settings(derandomize=True, database=None, deadline=None, max_examples=150)
@given(
    x=st.lists(st.floats(5, 395), min_size=20, max_size=20),
    edge=st.lists(st.sampled_from(EDGES_Y), min_size=20, max_size=20),
    side=st.lists(st.floats(-1.2, 1.2), min_size=20, max_size=20),
    yaw=st.floats(-0.4, 0.4),
    width=st.floats(0.1, 2.0),
)
def test_classify_equals_the_overlay_of_every_footprint(use, x, edge, side, yaw, width):
    """Footprints across the lane edges of urban_straight, over an edge by anything from a sliver to their
    whole width (some too thin for a point test): every flag as the overlay of the whole footprint has it."""
    y = np.array(edge) + np.array(side) * (0.5 * width + 0.2)
    fp = footprints(np.array(x), y, np.full(20, yaw), np.full(20, 4.5), np.full(20, width))
    got, want = use.classify(fp), exact_use(use, fp)
    assert all(np.array_equal(got[k], want[k]) for k in USES)


def test_classify_equals_the_overlay_along_the_shipped_paths(shipped_uses):
    """Footprints along each shipped path (every metre, pushed sideways 0-4 m, turned up to 0.5 rad) on
    the three networks: every flag as the overlay of the whole footprint has it."""
    rng = np.random.default_rng(7)
    for name, lu in shipped_uses.items():
        path = scene.build(batch.prepare(SCENARIOS / f"{name}.toml")).path
        s = np.arange(0.0, path.length_m, 1.0)
        xy = np.array([path.point_at(v) for v in s])
        n = len(xy)
        off = rng.uniform(-4, 4, n)
        yaw = rng.uniform(-0.5, 0.5, n)
        fp = footprints(xy[:, 0] + off * rng.uniform(-1, 1, n), xy[:, 1] + off, yaw, np.full(n, 4.8), np.full(n, 1.9))
        got, want = lu.classify(fp), exact_use(lu, fp)
        assert all(np.array_equal(got[k], want[k]) for k in USES), name


def _fp(width: float) -> np.ndarray:
    return footprints(np.zeros(1), np.zeros(1), np.zeros(1), np.full(1, 4.5), np.full(1, width))


def test_a_thin_area_across_a_footprint_is_not_settled_by_a_point():
    """A 4 mm strip through the footprint's centre holds 0.0072 m^2 of it, a 4 mm slit cut through an area
    leaves as much outside: neither counts, although the centre lies in the strip (in the slit); a needle
    of a footprint, 2 mm wide, counts nowhere (0.009 m^2 in all), although its centre is deep inside."""
    strip = shapely.box(-0.002, -5.0, 0.002, 5.0)
    slit = shapely.box(-10, -10, 10, 10).difference(strip)
    fp, points = _fp(1.8), lambda: inner_points(_fp(1.8))
    assert shapely.contains_xy(strip, 0.0, 0.0) and not shapely.intersects_xy(slit, 0.0, 0.0)
    assert not lanes._overlaps(strip, lanes.shrunk(strip), fp, points)[0]
    assert not lanes._outside(slit, lanes.grown(slit), fp, points)[0]
    needle = _fp(0.002)
    half = shapely.box(-1.0, -10, 10, 10)  # the needle's centre 1 m inside, 1.25 m of it outside
    assert not lanes._overlaps(half, lanes.shrunk(half), needle, lambda: inner_points(needle))[0]
    outer = shapely.box(1.0, -10, 10, 10)  # the needle's centre 1 m outside
    assert not lanes._outside(outer, lanes.grown(outer), needle, lambda: inner_points(needle))[0]


def test_a_lane_across_the_path_is_not_oncoming():
    """driveway: the driveway's lanes run north-south across the eastbound path (W2M, M2E at y = 38.4): a
    footprint in one, 18 m from the path, is in a car lane, and no lane against the path's direction."""
    nd = load_network(NETWORKS / "driveway" / "driveway.net.xml")
    east = ReferencePath(np.array([[0.0, 38.4], [400.0, 38.4]]))
    lu = LaneUse(nd.lane_areas, nd.junction_shapes, nd.drivable, east.points, east.headings)
    for x, yaw in ((151.5, math.pi / 2), (148.5, -math.pi / 2)):  # D2M northbound, M2D southbound
        fp = footprints(np.array([x]), np.array([20.0]), np.array([yaw]), np.array([4.5]), np.array([1.6]))
        assert {name for name, v in lu.classify(fp).items() if v[0]} == set(), x


def test_a_junction_beyond_its_lanes_is_pavement():
    """driveway's junction where none of its internal lanes runs (a corner of its shape): a footprint there
    is in the junction, on the pavement and on the drivable road."""
    nd = load_network(NETWORKS / "driveway" / "driveway.net.xml")
    east = ReferencePath(np.array([[0.0, 38.4], [400.0, 38.4]]))
    lu = LaneUse(nd.lane_areas, nd.junction_shapes, nd.drivable, east.points, east.headings)
    lanes = shapely.union_all([a.polygon for a in nd.lane_areas])
    shapes = [j if isinstance(j, shapely.Geometry) else shapely.Polygon(j) for j in nd.junction_shapes]
    free = max(shapes, key=lambda j: j.area).difference(lanes)
    piece = max(getattr(free, "geoms", [free]), key=lambda g: g.area)
    circle = shapely.maximum_inscribed_circle(piece)  # its centre and a point on the circle
    (cx, cy), r = circle.coords[0], circle.length
    assert r >= 0.3
    fp = footprints(np.array([cx]), np.array([cy]), np.array([0.0]), np.array([0.4]), np.array([0.4]))
    assert {name for name, v in lu.classify(fp).items() if v[0]} == {"junction"}


def test_a_lane_against_the_path_is_oncoming_only_within_its_reach():
    """Westbound car lanes beside an eastbound path along y = 0: the one 3.2 m away and the one 2 m within
    ONCOMING_REACH_M are oncoming; one 2 m beyond it (a road across the block) is not, nor is a bike lane
    or an eastbound car lane."""

    def lane(lane_id: str, kind: str, y: float, westbound: bool = True) -> lanes.LaneArea:
        shape = ((100.0, y), (0.0, y)) if westbound else ((0.0, y), (100.0, y))
        return lanes.LaneArea(lane_id, kind, shape, 3.2, shapely.LineString(shape).buffer(1.6, cap_style="flat"))

    reach = lanes.ONCOMING_REACH_M
    areas = [
        lane("near", "car", 3.2),
        lane("within", "car", reach - 2.0),
        lane("beyond", "car", reach + 2.0),
        lane("bike", "bike", 6.4),
        lane("same_way", "car", -3.2, westbound=False),
    ]
    path = ReferencePath(np.array([[0.0, 0.0], [100.0, 0.0]]))
    found = shapely.union_all(lanes.oncoming_segments(areas, path.points, path.headings))
    for a in areas:
        inside = found.contains(shapely.Point(50.0, a.shape[0][1]))
        assert inside == (a.lane_id in ("near", "within")), a.lane_id
