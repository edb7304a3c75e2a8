"""cosim.libsumo_cpp: the tick's libsumo calls made to SUMO's C++ functions directly give what the calls
through libsumo's Python module give, and SUMO refusing a call still raises SUMO's own exception."""

from __future__ import annotations

import math
import struct

import libsumo
import pytest
from conftest import NETWORKS, SCENARIOS

from cosim import batch, bench, scene, simulate, sumo_bridge
from cosim.sumo_bridge import EGO, RunFiles, SumoBridge

pytestmark = pytest.mark.skipif(sumo_bridge.libsumo_cpp is None, reason="cosim.libsumo_cpp is not compiled")


def _bits(values) -> list[bytes]:
    """Each float as its 8 bytes: equal only if equal to the last bit."""
    return [struct.pack("<d", x) for x in values]


def _timing_free(row) -> tuple:
    return tuple(v for k, v in row._asdict().items() if not k.endswith("_us"))


class _Watched:
    """cosim.libsumo_cpp with its calls counted and any fallback (a RuntimeError) recorded."""

    def __init__(self):
        self.calls, self.failures = {}, []

    def __getattr__(self, name):
        fn = getattr(sumo_bridge.libsumo_cpp, name)

        def call(*args):
            self.calls[name] = self.calls.get(name, 0) + 1
            try:
                return fn(*args)
            except RuntimeError as e:
                self.failures.append((name, e))
                raise

        return call


class _Recording(SumoBridge):
    """A bridge that keeps the ego as SUMO has it after every step: position, angle, speed, acceleration,
    lane and lateral offset in it."""

    def __init__(self):
        super().__init__()
        self.ego_in_sumo = []

    def step(self) -> None:
        super().step()
        v = libsumo.vehicle
        self.ego_in_sumo.append((
            *v.getPosition(EGO), v.getAngle(EGO), v.getSpeed(EGO), v.getAcceleration(EGO), v.getLaneID(EGO),
            v.getLateralLanePosition(EGO),
        ))  # fmt: skip


def _run(sn, through_cpp: bool, tmp_path, tag: str) -> tuple[simulate.Record, _Recording]:
    bridge = _Recording()
    bridge._cpp = _Watched() if through_cpp else None
    files = RunFiles(None, str(tmp_path / f"log_{tag}"), str(tmp_path / f"rou_{tag}"))
    return simulate.run(sn, "hoclf-hocbf-brake", bridge, files), bridge


def test_a_run_through_the_cpp_calls_is_the_run_through_the_python_module_to_the_last_bit(tmp_path):
    """dynamic_obstacle with nine more bicyclists in range, braking controller: every tick's row and every
    road user's row equal (the ego's state, the road users as read, the commands), timings aside; the ego
    as SUMO has it after every step equal (what moveToXY and setSpeed set); and every tick through C++,
    none through the fallback."""
    sn = bench.with_road_users(scene.build(batch.prepare(SCENARIOS / "dynamic_obstacle.toml")), 9)
    (fast, fast_bridge), (plain, plain_bridge) = _run(sn, True, tmp_path, "cpp"), _run(sn, False, tmp_path, "py")
    ticks = sn.scenario.ticks
    assert len(fast.ticks) == len(plain.ticks) == ticks
    assert [_timing_free(r) for r in fast.ticks] == [_timing_free(r) for r in plain.ticks]
    assert [_timing_free(r) for r in fast.actors] == [_timing_free(r) for r in plain.actors]
    assert len({r.actor for r in fast.actors if r.kind != "static"}) == 10  # every road user was read
    assert fast_bridge.ego_in_sumo == plain_bridge.ego_in_sumo and len(fast_bridge.ego_in_sumo) >= ticks
    assert fast_bridge._cpp.failures == []
    assert fast_bridge._cpp.calls["road_users"] == ticks
    assert fast_bridge._cpp.calls["place"] == ticks + 1  # and once at the insertion


def test_road_users_are_those_in_range_in_id_order(tmp_path):
    bridge = SumoBridge()
    net = str(NETWORKS / "urban_straight" / "urban_straight.net.xml")
    bridge.start(net, 0.01, 1, RunFiles(None, str(tmp_path / "log"), None))
    try:
        bridge.add_ego(["E0"], 2, 30.0, 4.5, 1.6, 10.0)
        bridge.insert(30.0, -4.8, 0.0, 10.0)
        v = libsumo.vehicle
        for vid, x in (("b", 60.0), ("a", 45.0), ("far", 200.0), ("Z", 31.0)):  # "Z" < "a" in byte order
            v.add(vid, "", typeID="DEFAULT_VEHTYPE")
            v.moveToXY(vid, "", 0, x, -1.6, 90.0, 2)
        bridge.step()
        ex, ey = v.getPosition(EGO)
        got = sumo_bridge.libsumo_cpp.road_users(EGO, 40.0, sumo_bridge.Actor, bridge._dims, bridge._read_dims)
        assert sorted(bridge._dims) == ["Z", "a", "b"]  # read from SUMO once each, for the Python path too
        want = []
        for vid in sorted(v.getIDList()):
            x, y = v.getPosition(vid)
            dx, dy = x - ex, y - ey
            if vid != EGO and math.sqrt(dx * dx + dy * dy) <= 40.0:  # the bridge's range test
                want.append(bridge._actor(vid, x, y, v.getAngle(vid), v.getSpeed(vid), v.getAcceleration(vid)))
        assert [a.id for a in got] == ["Z", "a", "b"]
        assert all(type(a) is sumo_bridge.Actor for a in got)
        assert [_bits(a[2:]) for a in got] == [_bits(a[2:]) for a in want] and got == want
        assert [hash(a) for a in got] == [hash(a) for a in want]  # a tuple made in place hashes as any other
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
