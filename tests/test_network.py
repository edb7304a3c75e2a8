"""Networks: netconvert builds from plain XML, the content hash marks a stale net, runs rebuild it."""

from __future__ import annotations

import re

import pytest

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
    assert "network urban_straight: sources changed, rebuilding" in capsys.readouterr().err
    assert not net.is_stale()
    lane = load_network(net.net_file).net.getEdge("E0").getLane(2)
    assert lane.getSpeed() == pytest.approx(11.11)


def test_netconvert_error_is_reported(workspace):
    net = Network("urban_straight", workspace / "networks" / "urban_straight")
    edg = net.folder / "urban_straight.edg.xml"
    edg.write_text(re.sub(r'from="west"', 'from="nowhere"', edg.read_text()))
    before = net.net_file.read_bytes()
    with pytest.raises(InputError, match="netconvert failed"):
        net.build()
    assert net.net_file.read_bytes() == before  # the old net stays whole


def test_networks_command(workspace, capsys):
    assert cli.main(["networks", "list", "--dir", str(workspace / "networks")]) == 0
    assert "urban_straight: up to date" in capsys.readouterr().out
    assert cli.main(["networks", "build", "urban_straight", "--dir", str(workspace / "networks")]) == 0
    assert cli.main(["networks", "build", "nope", "--dir", str(workspace / "networks")]) == 2


def test_lane_geometry_from_sumolib():
    from conftest import NETWORKS

    net = load_network(NETWORKS / "urban_straight" / "urban_straight.net.xml").net
    x, y, yaw = lane_position(net, "E0", 2, 100.0, 0.5)
    assert (x, y, yaw) == pytest.approx((100.0, -4.8 + 0.5, 0.0))
    pts = route_polyline(net, ["E0"], 3)
    assert pts[0] == pytest.approx([0.0, -1.6]) and pts[-1] == pytest.approx([400.0, -1.6])
