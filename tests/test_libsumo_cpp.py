"""cosim.libsumo_cpp: the tick's libsumo calls made to SUMO's C++ functions directly give what the calls
through libsumo's Python module give, and SUMO refusing a call still raises SUMO's own exception."""

from __future__ import annotations

import libsumo
import pytest
from conftest import NETWORKS, SCENARIOS

from cosim import batch, bench, scene, simulate, sumo_bridge
from cosim.sumo_bridge import EGO, RunFiles, SumoBridge

pytestmark = pytest.mark.skipif(sumo_bridge.libsumo_cpp is None, reason="cosim.libsumo_cpp is not compiled")


def _timing_free(row) -> tuple:
    return tuple(v for k, v in row._asdict().items() if not k.endswith("_us"))


def _run(sn, through_cpp: bool, tmp_path, tag: str) -> simulate.Record:
    bridge = SumoBridge()
    if not through_cpp:
        bridge._cpp = None
    files = RunFiles(None, str(tmp_path / f"log_{tag}"), str(tmp_path / f"rou_{tag}"))
    return simulate.run(sn, "hoclf-hocbf-brake", bridge, files)


def test_a_run_through_the_cpp_calls_is_the_run_through_the_python_module_to_the_last_bit(tmp_path):
    """dynamic_obstacle with nine more bicyclists in range, braking controller: every tick's row and every
    road user's row equal (the ego's state, the road users as read, the commands), timings aside."""
    sn = bench.with_road_users(scene.build(batch.prepare(SCENARIOS / "dynamic_obstacle.toml")), 9)
    fast, plain = _run(sn, True, tmp_path, "cpp"), _run(sn, False, tmp_path, "py")
    assert len(fast.ticks) == len(plain.ticks) == sn.scenario.ticks
    assert [_timing_free(r) for r in fast.ticks] == [_timing_free(r) for r in plain.ticks]
    assert [_timing_free(r) for r in fast.actors] == [_timing_free(r) for r in plain.actors]
    assert len({r.actor for r in fast.actors if r.kind != "static"}) == 10  # every road user was read


def test_road_users_are_those_in_range_in_id_order(tmp_path):
    bridge = SumoBridge()
    net = str(NETWORKS / "urban_straight" / "urban_straight.net.xml")
    bridge.start(net, 0.01, 1, RunFiles(None, str(tmp_path / "log"), None))
    try:
        bridge.add_ego(["E0"], 2, 30.0, 4.5, 1.6, 10.0)
        bridge.insert(30.0, -4.8, 0.0, 10.0)
        v = libsumo.vehicle
        ex, ey = v.getPosition(EGO)
        for vid, x in (("b", 60.0), ("a", 45.0), ("far", 200.0), ("Z", 31.0)):  # "Z" < "a" in byte order
            v.add(vid, "", typeID="DEFAULT_VEHTYPE")
            v.moveToXY(vid, "", 0, x, -1.6, 90.0, 2)
        bridge.step()
        ex, ey = v.getPosition(EGO)
        got = sumo_bridge.libsumo_cpp.road_users(EGO, 40.0)
        want = [
            (vid, *v.getPosition(vid), v.getAngle(vid), v.getSpeed(vid), v.getAcceleration(vid))
            for vid in sorted(v.getIDList())
            if vid != EGO and ((v.getPosition(vid)[0] - ex) ** 2 + (v.getPosition(vid)[1] - ey) ** 2) ** 0.5 <= 40.0
        ]
        assert [r[0] for r in got] == ["Z", "a", "b"]
        assert got == want
    finally:
        bridge.close()


def test_sumo_refusing_a_call_raises_its_own_exception(tmp_path):
    """The C++ call's error comes out as RuntimeError; the bridge repeats the call through the Python module,
    which raises SUMO's exception type, as without cosim.libsumo_cpp."""
    bridge = SumoBridge()
    net = str(NETWORKS / "urban_straight" / "urban_straight.net.xml")
    bridge.start(net, 0.01, 1, RunFiles(None, str(tmp_path / "log"), None))
    try:
        with pytest.raises(RuntimeError, match="not known"):
            sumo_bridge.libsumo_cpp.speed(EGO)
        with pytest.raises(libsumo.TraCIException, match="not known"):
            bridge.place_ego(30.0, -4.8, 0.0, 10.0, 0.0)  # no ego in this simulation
        with pytest.raises(libsumo.TraCIException, match="not known"):
            bridge._read_actors()
    finally:
        bridge.close()
