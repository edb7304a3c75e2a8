"""SUMO's lane changer held (cosim.sumo_bridge): no lane may be changed from until a script asks for a lane
change, which gives the network's own permissions back; a run held is the run not held, to the last bit."""

from __future__ import annotations

import libsumo
import pytest
from conftest import NETWORKS, SCENARIOS

from cosim import batch, scene, simulate
from cosim.sumo_bridge import EGO, LEFT, RIGHT, RunFiles, SumoBridge

NET = str(NETWORKS / "urban_straight" / "urban_straight.net.xml")


class _NotHeld(SumoBridge):
    """SUMO's lane changer as SUMO runs it: every vehicle weighed every step."""

    def _hold_lane_changes(self) -> None:
        self._held_lanes = None


class _Watching(SumoBridge):
    """The ego as SUMO has it after every step, and whether the lane changer was held before each."""

    def __init__(self):
        super().__init__()
        self.ego_in_sumo, self.held = [], []

    def step(self) -> None:
        self.held.append(self._held_lanes is not None)
        super().step()
        v = libsumo.vehicle
        self.ego_in_sumo.append((*v.getPosition(EGO), v.getSpeed(EGO), v.getLaneID(EGO), v.getLateralLanePosition(EGO)))


class _WatchingNotHeld(_Watching, _NotHeld):
    pass


def _timing_free(row) -> tuple:
    return tuple(v for k, v in row._asdict().items() if not k.endswith("_us"))


def _permissions() -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    lane = libsumo.lane
    ids = lane.getIDList()
    return {lid: (lane.getChangePermissions(lid, LEFT), lane.getChangePermissions(lid, RIGHT)) for lid in ids}


@pytest.mark.parametrize(
    ("name", "controller", "released"),
    [
        ("passing_car", "hoclf-hocbf-brake", False),  # a car overtakes the ego in the next lane: nothing released
        ("fars220", "hoclf-hocbf-brake", True),  # scripted merges over 1.5 s: released at the first
    ],
)
def test_a_run_with_the_lane_changer_held_is_the_run_without_it(tmp_path, name, controller, released):
    """Every tick's row and every road user's row equal, timings aside, and the ego as SUMO has it after
    every step; the hold lasts the whole run, or ends at the first scripted lane change."""
    sn = scene.build(batch.prepare(SCENARIOS / f"{name}.toml"))
    runs = []
    for tag, bridge in (("held", _Watching()), ("not_held", _WatchingNotHeld())):
        files = RunFiles(None, str(tmp_path / f"log_{tag}"), str(tmp_path / f"rou_{tag}"))
        runs.append((simulate.run(sn, controller, bridge, files), bridge))
    (held, held_bridge), (plain, plain_bridge) = runs
    assert len(held.ticks) == len(plain.ticks) == sn.scenario.ticks
    assert [_timing_free(r) for r in held.ticks] == [_timing_free(r) for r in plain.ticks]
    assert [_timing_free(r) for r in held.actors] == [_timing_free(r) for r in plain.actors]
    assert held_bridge.ego_in_sumo == plain_bridge.ego_in_sumo
    assert held_bridge.held[0] and not any(plain_bridge.held)
    assert all(held_bridge.held) is not released
    if released:  # held up to a script step, released from then on
        first_free = held_bridge.held.index(False)
        assert 0 < first_free < len(held_bridge.held) and not any(held_bridge.held[first_free:])
        assert any(step.lane is not None for a in sn.scenario.actors for step in a.script)


def _asymmetric_net(tmp_path) -> str:
    """urban_straight with lane E0_2 letting bicycles change to the left and cars to the right only."""
    text = (NETWORKS / "urban_straight" / "urban_straight.net.xml").read_text()
    lane = '<lane id="E0_2" index="2" allow="passenger bicycle"'
    assert text.count(lane) == 1
    path = tmp_path / "asymmetric.net.xml"
    path.write_text(text.replace(lane, f'{lane} changeLeft="bicycle" changeRight="passenger"'))
    return str(path)


def _own_permissions(net: str, tmp_path) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Every lane's change permissions in ``net`` as SUMO loads it (a bridge that never holds)."""
    free = _NotHeld()
    free.start(net, 0.1, 1, RunFiles(None, str(tmp_path / "log_free"), None))
    try:
        return _permissions()
    finally:
        free.close()


def test_held_lanes_allow_no_change_and_a_scripted_lane_change_gives_the_networks_own_back(tmp_path):
    """Held, no class may change from any lane that has a neighbour, either way (a lane of a one-lane edge
    keeps its own: there is nothing to change to); after a script's lane step every lane has the network's
    own permissions again, each way (a lane whose two differ), and the road user changes."""
    net = _asymmetric_net(tmp_path)
    own = _own_permissions(net, tmp_path)
    assert own["E0_2"] == (("bicycle",), ("passenger",))
    bridge = SumoBridge()
    bridge.start(net, 0.1, 1, RunFiles(None, str(tmp_path / "log"), None))
    try:
        multi = {lid for lid in own if libsumo.edge.getLaneNumber(libsumo.lane.getEdgeID(lid)) >= 2}
        assert "E0_2" in multi and set(own) - multi  # both kinds in this network
        assert _permissions() == {lid: ((), ()) if lid in multi else own[lid] for lid in own}
        libsumo.route.add("along", ["E0"])
        libsumo.vehicle.add("car", "along", typeID="DEFAULT_VEHTYPE", departLane="3", departPos="10")
        bridge.step()
        bridge.command("car", lane=2, lane_change_duration_s=5.0)
        assert _permissions() == own
        for _ in range(5):
            bridge.step()
        assert libsumo.vehicle.getLaneIndex("car") == 2
    finally:
        bridge.close()


def test_the_sublane_model_holds_nothing(tmp_path):
    """With SUMO's sublane model the changer also moves vehicles sideways within a lane: no lane is held,
    and nothing of a run before (held on another network) is given back at a scripted lane change."""
    own = _own_permissions(NET, tmp_path)
    bridge = SumoBridge()
    bridge.start(_asymmetric_net(tmp_path), 0.1, 1, RunFiles(None, str(tmp_path / "log0"), None))
    bridge.start(NET, 0.1, 1, RunFiles(None, str(tmp_path / "log"), None), ("--lateral-resolution", "0.8"))
    try:
        assert _permissions() == own
        libsumo.route.add("along", ["E0"])
        libsumo.vehicle.add("car", "along", typeID="DEFAULT_VEHTYPE", departLane="3", departPos="10")
        bridge.step()
        bridge.command("car", lane=2)
        assert _permissions() == own
    finally:
        bridge.close()
