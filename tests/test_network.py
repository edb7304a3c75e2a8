"""Networks: netconvert builds from plain XML, the content hash marks a stale net, runs rebuild it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import NETWORKS

from cosim import cli
from cosim.errors import InputError
from cosim.network import Network, lane_position, load_network, route_polyline


def test_shipped_networks_are_up_to_date():
    from conftest import NETWORKS

    nets = [Network(p.name, p) for p in NETWORKS.iterdir() if p.is_dir()]
    assert nets
    for n in nets:
        assert not n.is_stale(), f"{n.name}: run `cosim networks build {n.name}`"


def test_edit_marks_stale_and_run_rebuilds(workspace, capsys):
    net = Network("urban_straight", workspace / "networks" / "urban_straight")
    assert not net.is_stale()
    edg = net.folder / "urban_straight.edg.xml"
    edg.write_text(
        edg.read_text().replace(
            'speed="13.89" name="Main Street eastbound"', 'speed="11.11" name="Main Street eastbound"'
        )
    )
    assert net.is_stale()
    code = cli.main(["run", str(workspace / "scenarios" / "path_tracking.toml"), "--out", str(workspace / "out")])
    assert code == 0
    assert "network urban_straight: sources changed, rebuilt" in capsys.readouterr().err
    assert not net.is_stale()
    lane = load_network(net.net_file).net.getEdge("E0").getLane(2)
    assert lane.getSpeed() == pytest.approx(11.11)


def test_netconvert_error_is_reported(workspace, capsys):
    net = Network("urban_straight", workspace / "networks" / "urban_straight")
    edg = net.folder / "urban_straight.edg.xml"
    edg.write_text(re.sub(r'from="west"', 'from="nowhere"', edg.read_text()))
    before = net.net_file.read_bytes()
    with pytest.raises(InputError, match="netconvert failed"):
        net.build()
    assert net.net_file.read_bytes() == before  # the old net stays whole
    out = workspace / "out"
    assert cli.main(["run", str(workspace / "scenarios" / "path_tracking.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "netconvert failed" in err[0], err  # no "rebuilding" line before the error
    assert not out.exists()


def test_networks_command(workspace, capsys):
    assert cli.main(["networks", "list", "--dir", str(workspace / "networks")]) == 0
    assert "urban_straight: up to date" in capsys.readouterr().out
    (workspace / "none").mkdir()  # a folder of no networks says so
    assert cli.main(["networks", "list", "--dir", str(workspace / "none")]) == 0
    assert capsys.readouterr().out.startswith(f"{workspace / 'none'}: no network folders")
    (workspace / "none" / "notes").mkdir()  # a folder in it that holds no network is named as such
    assert cli.main(["networks", "list", "--dir", str(workspace / "none")]) == 0
    assert capsys.readouterr().out.startswith("notes: no notes.net.xml and no sources (not a network folder")
    assert cli.main(["networks", "build", "urban_straight", "--dir", str(workspace / "networks")]) == 0
    assert cli.main(["networks", "build", "nope", "--dir", str(workspace / "networks")]) == 2
    # building all: a network whose sources are broken is its line, and the ones after it are built
    (workspace / "networks" / "driveway" / "driveway.nod.xml").write_text("<nodes><node id=")
    capsys.readouterr()
    assert cli.main(["networks", "build", "--dir", str(workspace / "networks")]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cosim: error: ") and "driveway" in err[0], err
    assert f"built {workspace / 'networks' / 'urban_straight' / 'urban_straight.net.xml'}" in captured.out


def test_lane_geometry_from_sumolib():
    from conftest import NETWORKS

    net = load_network(NETWORKS / "urban_straight" / "urban_straight.net.xml").net
    x, y, yaw = lane_position(net, "E0", 2, 100.0, 0.5)
    assert (x, y, yaw) == pytest.approx((100.0, -4.8 + 0.5, 0.0))
    pts = route_polyline(net, ["E0"], 3)
    assert pts[0] == pytest.approx([0.0, -1.6]) and pts[-1] == pytest.approx([400.0, -1.6])


def test_a_network_of_only_a_net_file_runs_without_a_rebuild(workspace, capsys):
    """A folder holding only <name>.net.xml (edited in netedit, say): its net is the source."""
    import shutil

    solo = workspace / "networks" / "solo"
    solo.mkdir()
    shutil.copy(workspace / "networks" / "urban_straight" / "urban_straight.net.xml", solo / "solo.net.xml")
    before = (solo / "solo.net.xml").stat().st_mtime_ns
    f = workspace / "scenarios" / "path_tracking.toml"
    f.write_text(f.read_text().replace('network = "urban_straight"', 'network = "solo"'))
    out = workspace / "out"
    assert cli.main(["run", str(f), "--controller", "hoclf", "--out", str(out), "--no-figures"]) == 0
    assert sorted(p.name for p in solo.iterdir()) == ["solo.net.xml"]  # no hash file, no rebuild
    assert (solo / "solo.net.xml").stat().st_mtime_ns == before
    # `networks build` of all of them says so and goes on to the next network (it stopped there, exit 2)
    nets = str(workspace / "networks")
    assert cli.main(["networks", "build", "--dir", nets]) == 0
    out = capsys.readouterr().out
    assert "solo: a .net.xml only, its own source: nothing to build" in out and "urban_straight.net.xml" in out
    assert cli.main(["networks", "build", "solo", "--dir", nets]) == 0
    assert (
        sorted(p.name for p in solo.iterdir()) == ["solo.net.xml"]
        and (solo / "solo.net.xml").stat().st_mtime_ns == before
    )


def test_netccfg_is_a_source_and_list_names_the_changed_file(workspace, capsys):
    net = Network("urban_straight", workspace / "networks" / "urban_straight")
    assert not net.is_stale()
    cfg = net.folder / "urban_straight.netccfg"
    cfg.write_text('<configuration>\n    <processing>\n        <no-turnarounds value="true"/>\n'
                   '    </processing>\n</configuration>\n')  # fmt: skip
    assert net.is_stale() and net.changed_files() == ["urban_straight.netccfg"]
    assert cli.main(["networks", "list", "--dir", str(workspace / "networks")]) == 0
    assert "urban_straight: stale: changed urban_straight.netccfg" in capsys.readouterr().out
    net.build()
    assert not net.is_stale()
    edg = net.folder / "urban_straight.edg.xml"
    edg.write_text(edg.read_text() + "\n")
    assert net.changed_files() == ["urban_straight.edg.xml"]


def test_rebuilding_unchanged_sources_leaves_the_net_byte_identical(workspace):
    net = Network("urban_straight", workspace / "networks" / "urban_straight")
    before_net, before_hash = net.net_file.read_bytes(), net.hash_file.read_bytes()
    net.build()  # netconvert writes a new time stamp; the net is otherwise the same
    assert net.net_file.read_bytes() == before_net
    assert net.hash_file.read_bytes() == before_hash  # the shipped record is the current format


def test_a_net_with_a_non_finite_shape_is_bad_input(workspace, capsys):
    """sumolib reads `nan` as a float: the net's shapes are checked on reading, with the file and the lane."""
    folder = workspace / "networks" / "urban_straight"
    for p in folder.iterdir():  # the net as its only source (edited by hand), so no rebuild replaces it
        if p.name != "urban_straight.net.xml":
            p.unlink()
    net = folder / "urban_straight.net.xml"
    text = net.read_text()
    lane = re.search(r'<lane id="(E0_1)"[^>]*shape="', text)
    assert lane is not None
    net.write_text(text[: lane.end()] + "nan,0.00 " + text[lane.end() :])
    code = cli.main(["check", str(workspace / "scenarios" / "path_tracking.toml")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"cosim: error: {net}: lane E0_1: shape has a coordinate that is not a finite number"]


def _hand_edited_net(workspace, edit) -> Path:
    """urban_straight's net as its only source (edited by hand, so no rebuild replaces it), after ``edit``."""
    folder = workspace / "networks" / "urban_straight"
    for p in folder.iterdir():
        if p.name != "urban_straight.net.xml":
            p.unlink()
    net = folder / "urban_straight.net.xml"
    text = net.read_text()
    edited = edit(text)
    assert edited != text
    net.write_text(edited)
    return net


@pytest.mark.parametrize(
    "edit, why",
    [
        (lambda t: re.sub(r'\s*<lane id="E0_1" [^>]*/>', "", t), "edge E0: no lane of index 1 (its lanes: 0, 2, 3; "),
        (lambda t: re.sub(r'\s*<lane id=":east_0_0" [^>]*/>', "", t),
         "connection from :east_0 to W0: fromLane 0: edge :east_0 has no lane of index 0 ("),
        (lambda t: re.sub(r'(<junction id="east" [^>]*?) shape="[^"]*"', r"\1", t),
         "junction east: shape: fewer than 3 "),
        (lambda t: re.sub(r'(<junction id="east" [^>]*?) shape="[^"]*"', r'\1 shape="400.00,0.00 400.00,-9.90"', t),
         "junction east: shape: fewer than 3 "),
    ],
    ids=["edge-lane", "internal-lane", "junction-shape", "junction-line"],
)  # fmt: skip
def test_a_net_missing_a_lane_or_a_junction_shape_is_bad_input(workspace, capsys, edit, why):
    """A <lane> taken out of a net by hand (sumolib fails with an IndexError) names the edge or the
    connection that lacks it; a junction without its outline (sumolib reads no shape, and lane use would
    count its area as off the road) names the junction. One line, exit 2."""
    net = _hand_edited_net(workspace, edit)
    code = cli.main(["check", str(workspace / "scenarios" / "path_tracking.toml")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {net}: {why}"), err


def test_an_edit_right_after_a_check_is_seen(workspace):
    """The source hash is kept only for files that have not changed in the last seconds: same-size edits
    within one time-stamp tick of the file system are all seen."""
    net = Network("urban_straight", workspace / "networks" / "urban_straight")
    edg = net.folder / "urban_straight.edg.xml"
    text = edg.read_text()
    assert 'speed="13.89"' in text
    for speed in ("11.11", "13.89", "12.22"):  # the same length each time, no pause between
        edg.write_text(text.replace('speed="13.89"', f'speed="{speed}"', 1))
        assert net.is_stale() == (speed != "13.89"), speed


def test_a_vehicle_keeping_its_lane_takes_the_lowest_of_equal_connections_open_to_its_class():
    """driveway: the driveway's lane D2M_0 connects to both lanes 1 and 2 of M2E; keeping its lane, a
    vehicle takes the lower of those its class may use (a bicycle lane 1, a car lane 2: lane 1 is a bike
    lane), as route_polyline draws it."""
    from cosim.network import route_lanes

    net = load_network(NETWORKS / "driveway" / "driveway.net.xml").net
    onto = sorted(c.getToLane().getIndex() for c in net.getLane("D2M_0").getOutgoing()
                  if c.getToLane().getEdge().getID() == "M2E")  # fmt: skip
    assert onto == [1, 2]
    assert [ln.getID() for ln in route_lanes(net, ["D2M", "M2E"], 0)] == ["D2M_0", "M2E_1"]
    with pytest.raises(ValueError, match="edge D2M has no lane 3"):
        route_lanes(net, ["D2M", "M2E"], 3)
    # of a class, of the connections open to it: M2E_1 is a bike lane, a car takes M2E_2
    assert [ln.getID() for ln in route_lanes(net, ["D2M", "M2E"], 0, "bicycle")] == ["D2M_0", "M2E_1"]
    assert [ln.getID() for ln in route_lanes(net, ["D2M", "M2E"], 0, "passenger")] == ["D2M_0", "M2E_2"]
    for vclass, lane in ((None, "M2E_1"), ("bicycle", "M2E_1"), ("passenger", "M2E_2")):
        end = route_polyline(net, ["D2M", "M2E"], 0, vclass)[-1]
        assert tuple(end) == net.getLane(lane).getShape()[-1], vclass
    # a class no connection there is open to (a road user that changes lanes on the way): the nearest
    assert tuple(route_polyline(net, ["D2M", "M2E"], 0, "pedestrian")[-1]) == net.getLane("M2E_1").getShape()[-1]
    with pytest.raises(ValueError, match="lane D2M_0 leads to edge M2E only through lanes or connections closed"):
        route_lanes(net, ["D2M", "M2E"], 0, "pedestrian")


FORKS_NODES = """<nodes>
 <node id="A0" x="-100" y="0"/><node id="W" x="0" y="0"/><node id="C" x="100" y="0" type="priority"/>
 <node id="E" x="200" y="0"/><node id="N" x="100" y="100"/><node id="S" x="100" y="-100"/>
 <node id="X" x="300" y="0" type="priority"/><node id="X2" x="400" y="0"/><node id="XN" x="300" y="100"/>
</nodes>"""
FORKS_EDGES = """<edges>
 <edge id="A" from="A0" to="W" numLanes="1"/><edge id="W2C" from="W" to="C" numLanes="3"/>
 <edge id="C2E" from="C" to="E" numLanes="2"/><edge id="E2X" from="E" to="X" numLanes="2"/>
 <edge id="X2X2" from="X" to="X2" numLanes="1"/><edge id="X2XN" from="X" to="XN" numLanes="1"/>
 <edge id="C2N" from="C" to="N" numLanes="2"/><edge id="C2S" from="C" to="S" numLanes="1"/>
 <edge id="E2C" from="E" to="C" numLanes="2"/>
</edges>"""
# forks: a lane onto two lanes of the next edge (one of them open to one class only), a fork two edges on
FORKS_CONNECTIONS = """<connections>
 <connection from="A" to="W2C" fromLane="0" toLane="0"/><connection from="A" to="W2C" fromLane="0" toLane="1"/>
 <connection from="W2C" to="C2S" fromLane="0" toLane="0" disallow="bicycle"/>
 <connection from="W2C" to="C2E" fromLane="1" toLane="0"/>
 <connection from="W2C" to="C2E" fromLane="1" toLane="1" allow="bicycle"/>
 <connection from="W2C" to="C2N" fromLane="2" toLane="1" allow="passenger"/>
 <connection from="W2C" to="C2N" fromLane="2" toLane="0"/>
 <connection from="C2E" to="E2X" fromLane="0" toLane="0"/><connection from="C2E" to="E2X" fromLane="1" toLane="1"/>
 <connection from="E2X" to="X2X2" fromLane="1" toLane="0"/><connection from="E2X" to="X2XN" fromLane="0" toLane="0"/>
 <connection from="E2C" to="C2S" fromLane="1" toLane="0" allow="passenger"/>
</connections>"""


def _sumo_keeps_lane(route: list[str], lane: int, vclass: str, k: int) -> list[str] | str:
    """The lanes (internal ones left out) a vehicle of ``vclass`` that never changes lanes takes along
    ``route`` in the loaded SUMO, or SUMO's refusal of its route."""
    import libsumo

    vid, vtype = f"v{k}", f"t{k}"
    libsumo.vehicletype.copy("DEFAULT_VEHTYPE", vtype)
    libsumo.vehicletype.setVehicleClass(vtype, vclass)
    libsumo.vehicletype.setParameter(vtype, "laneChangeModel.lcStrategic", "-1")
    libsumo.route.add(f"r{k}", route)
    try:
        libsumo.vehicle.add(vid, f"r{k}", typeID=vtype, departLane=str(lane), departSpeed="0")
    except libsumo.TraCIException as e:
        return f"refused: {e}"
    libsumo.simulationStep()
    libsumo.vehicle.setLaneChangeMode(vid, 0)
    lanes: list[str] = []
    for _ in range(3000):
        if vid not in libsumo.vehicle.getIDList():
            return lanes  # arrived
        ln = libsumo.vehicle.getLaneID(vid)
        if not ln.startswith(":") and (not lanes or lanes[-1] != ln):
            lanes.append(ln)
        libsumo.simulationStep()
    return f"stuck on {lanes[-1]}"


def test_a_vehicle_keeping_its_lane_takes_the_lanes_sumo_takes(tmp_path):
    """route_lanes against SUMO itself on a network of forks: of the next edge's lanes its lane leads to
    (and its class may use), SUMO takes the one it drives farthest from along the route, of equals the
    lowest index; where its class may go nowhere, SUMO refuses the route and cosim says why."""
    import subprocess

    import libsumo

    from cosim.network import route_lanes, sumo_binary
    from cosim.sumo_bridge import RunFiles, SumoBridge

    for name, text in (("nod", FORKS_NODES), ("edg", FORKS_EDGES), ("con", FORKS_CONNECTIONS)):
        (tmp_path / f"forks.{name}.xml").write_text(text)
    net_file = tmp_path / "forks.net.xml"
    subprocess.run([sumo_binary("netconvert"), "-n", tmp_path / "forks.nod.xml", "-e", tmp_path / "forks.edg.xml",
                    "-x", tmp_path / "forks.con.xml", "-o", net_file], check=True, capture_output=True)  # fmt: skip
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=True)  # (its dead ends' shapes are cosim's to refuse)
    cases = [
        (["W2C", "C2E"], 1, "bicycle"),  # C2E_0 or C2E_1 (bicycles only): equals, the lower
        (["W2C", "C2E"], 1, "passenger"),
        (["W2C", "C2N"], 2, "passenger"),  # C2N_0 or C2N_1 (cars only): equals, the lower
        (["W2C", "C2E", "E2X", "X2XN"], 1, "bicycle"),  # only C2E_0 leads on to X2XN: the nearest would not
        (["A", "W2C", "C2E"], 0, "passenger"),  # W2C_1 leads to C2E, W2C_0 does not
        (["E2C", "C2S"], 1, "passenger"),
    ]
    bridge = SumoBridge()
    bridge.start(str(net_file), 0.1, 1, RunFiles(None, str(tmp_path / "log"), None))
    try:
        for k, (route, lane, vclass) in enumerate(cases):
            ours = [ln.getID() for ln in route_lanes(net, route, lane, vclass)]
            assert _sumo_keeps_lane(route, lane, vclass, k) == ours, (route, lane, vclass)
        # closed by the lane it leads to (C2S_0 takes no bicycles) and by the connection's own disallow
        for k, (route, lane, why) in enumerate(((["E2C", "C2S"], 1, "E2C_1"), (["W2C", "C2S"], 0, "W2C_0"))):
            assert _sumo_keeps_lane(route, lane, "bicycle", len(cases) + k).startswith("refused: ")
            with pytest.raises(ValueError, match=f"lane {why} leads to edge C2S only through lanes or connections"):
                route_lanes(net, route, lane, "bicycle")
        assert libsumo.simulation.getMinExpectedNumber() == 0
    finally:
        bridge.close()
