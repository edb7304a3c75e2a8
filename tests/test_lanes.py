"""Lane use of a footprint on the urban_straight network: each lane kind, oncoming lanes, off the road."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NETWORKS

from cosim.lanes import LaneUse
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
