"""Lane-use rules and passing for the braking controller with disc barriers: real SUMO runs, and the
shifted reference's tracker on its own."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import NETWORKS, SCENARIOS

from cosim import cli, scenario
from cosim.config import Gains
from cosim.errors import InputError
from cosim.overrides import parse_assignment
from cosim.passing import resolve
from cosim.sumo_bridge import Actor
from cosim.vehicle import State

BRAKE = "hoclf-hocbf-brake"


def run(out: Path, name: str, *sets: str) -> tuple[pd.Series, Path]:
    args = ["run", str(SCENARIOS / f"{name}.toml"), "--out", str(out), "--no-figures", "--no-fcd"]
    args += ["--controller", BRAKE]
    for s in sets:
        args += ["--set", s]
    assert cli.main(args) == 0
    return pd.read_csv(out / "summary.csv").iloc[0], out / name / BRAKE


@pytest.fixture(scope="module")
def oncoming(tmp_path_factory) -> dict[str, tuple[pd.Series, Path]]:
    return {rule: run(tmp_path_factory.mktemp(rule), "passing_oncoming", f"gains.oncoming_lane={rule}")
            for rule in ("when_free", "always")}  # fmt: skip


def in_oncoming_lane_with_the_car_ahead(folder: Path) -> int:
    """Ticks with the ego's footprint in the oncoming lane while the oncoming car is ahead of its rear."""
    ts = pd.read_csv(folder / "timeseries.csv")
    car = pd.read_csv(folder / "actors.csv").query("actor == 'car'")[["t_s", "x_m"]]
    both = ts.merge(car, on="t_s")
    return int((both.oncoming & (both.x_m > both.ego_cx_m - 2.5)).sum())


def test_the_oncoming_lane_is_used_only_when_no_one_comes_in_it(oncoming):
    row, folder = oncoming["when_free"]
    assert not row.collided and row.end_reason == "end_of_path"  # it passed the van and went on
    assert row.oncoming_ticks > 200 and in_oncoming_lane_with_the_car_ahead(folder) == 0
    assert row.bike_lane_ticks == row.sidewalk_ticks == row.off_pavement_ticks == 0  # never to the right
    assert row.min_h_solved >= 0 and row.min_gap_m > 1.0
    ts = pd.read_csv(folder / "timeseries.csv")
    assert ts.ego_v_mps.min() < 0.1  # it waited behind the van for the car to pass


def test_without_the_rule_it_pulls_out_in_front_of_the_oncoming_car(oncoming):
    row, folder = oncoming["always"]
    assert in_oncoming_lane_with_the_car_ahead(folder) > 100
    # its barrier broke, and it did not get past: it stops in the oncoming lane, where the car strikes it
    assert row.min_h_solved < 0 and row.end_reason != "end_of_path"


def test_the_braking_controller_passes_a_static_obstacle_instead_of_stalling(tmp_path):
    row, _ = run(tmp_path, "static_obstacle_discs")
    assert not row.collided and row.end_reason == "end_of_path"
    assert row.relaxed_ticks == 0 and row.min_h_solved >= 0
    assert row.oncoming_ticks == row.bike_lane_ticks == row.off_pavement_ticks == 0  # passed on the right
    off, _ = run(tmp_path / "off", "static_obstacle_discs", "gains.pass_stopped=off")
    assert off.end_reason == "duration" and off.min_speed_mps < 0.1  # without it: stuck in front of it


def test_the_rules_default_to_the_disc_behaviour_and_leave_the_circle_as_it_was():
    assert resolve(Gains()) == ("always", False)
    assert resolve(Gains(barrier_shape="discs")) == ("when_free", True)
    assert resolve(Gains(oncoming_lane="never", pass_stopped="on")) == ("never", True)


def test_unknown_rule_values_are_rejected_naming_the_file_and_field(tmp_path):
    import shutil

    shutil.copytree(NETWORKS, tmp_path / "networks")
    (tmp_path / "scenarios").mkdir()
    path = tmp_path / "scenarios" / "bad.toml"
    text = (SCENARIOS / "passing_oncoming.toml").read_text()
    path.write_text(text.replace('barrier_shape = "discs"', 'barrier_shape = "discs"\noncoming_lane = "sometimes"'))
    with pytest.raises(InputError, match=r"bad.toml: gains.oncoming_lane: unknown value 'sometimes', expected one of"):
        scenario.load(path)
    path.write_text(text.replace('barrier_shape = "discs"', 'barrier_shape = "discs"\npass_stoped = "on"'))
    with pytest.raises(InputError, match=r"gains.pass_stoped: unknown key"):
        scenario.load(path)


@pytest.mark.parametrize("kind", ["sliding", "cross_track"])
@pytest.mark.parametrize(("offset", "rate"), [(0.6, 1.0), (0.0, -1.0)])  # ramping left; landing back on 0
def test_the_shifted_reference_moves_with_its_offset(kind, offset, rate):
    """While the offset ramps, the tracker's error is ``e_y - offset`` and its rate ``e_y' - offset'``: an ego
    on the shifted path and moving sideways with it (e_y = offset, e_y' = offset') gets no tracking demand,
    also on the tick the offset lands back on 0; with the rate left out it is told to steer back."""
    import math
    from types import SimpleNamespace

    import numpy as np

    from cosim.passing import OffsetTracker
    from cosim.reference import ReferencePath
    from cosim.tracking import Tracker
    from cosim.vehicle import Rates, State

    base = Tracker(ReferencePath(np.array([[0.0, 0.0], [400.0, 0.0]])), kind, 8.0, None, Gains())
    v = 10.0
    s = State(0.0, 0.0, 50.0, offset, math.asin(rate / v))  # heading so that e_y' = v sin(psi) = rate
    rt = Rates(0.0, 3.0, 0.0)
    moving = OffsetTracker(base, SimpleNamespace(offset_m=offset, offset_rate_mps=rate))(s, v, rt, False)
    assert moving.row == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert moving.lateral_error_m == pytest.approx(offset)  # measured from the reference path itself
    held = OffsetTracker(base, SimpleNamespace(offset_m=offset, offset_rate_mps=0.0))(s, v, rt, False)
    assert abs(held.row.b) > 1.0  # a held offset, the ego moving off it at 1 m/s: steer back


def test_the_plan_ramps_the_offset_at_its_rate():
    """RoadPlan.observe moves the offset towards the side of a stopped obstacle ahead by OFFSET_RATE_MPS dt a
    tick and says so in ``offset_rate_mps`` (what the tracker subtracts)."""
    from cosim import batch, scene
    from cosim.passing import OFFSET_RATE_MPS, RoadPlan
    from cosim.sumo_bridge import Actor

    sn = scene.build(batch.prepare(SCENARIOS / "static_obstacle_discs.toml"))
    dt = sn.scenario.dt_s
    plan = RoadPlan(sn, lambda actors: [1.5] * len(actors), dt)
    st, v = sn.start, sn.scenario.ego.speed_mps
    s0 = sn.path.project(st.x, st.y).s_m
    bx, by = sn.path.point_at(s0 + 15.0)  # a barrel on the path, 15 m ahead
    barrel = Actor("barrel", "static", bx, by, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7)
    offsets = []
    for _ in range(3):
        plan.observe(st, v, [barrel])
        offsets.append(plan.offset_m)
        assert abs(plan.offset_rate_mps) == pytest.approx(OFFSET_RATE_MPS)
    assert offsets == pytest.approx([k * plan.offset_rate_mps * dt for k in (1, 2, 3)])
    plan.observe(st, v, [])  # the obstacle gone: the offset ramps back at the same rate
    assert plan.offset_rate_mps == pytest.approx(-offsets[-1] / (3 * dt))


def test_yield_to_names_exactly_the_ticks_whose_speed_target_is_0(monkeypatch, tmp_path):
    """The recorded yield_to is the decision that set the tick's speed target (no tick of lag)."""
    from cosim import batch, controller, scene, simulate
    from cosim.sumo_bridge import RunFiles, SumoBridge

    targets = []

    class Spy(controller.Controller):  # the controller the run builds, noting each tick's speed target
        def step(self, v, rt, track, obstacles, road, v_des=0.0):
            targets.append(v_des)
            return super().step(v, rt, track, obstacles, road, v_des)

    monkeypatch.setattr(simulate, "Controller", Spy)
    sn = scene.build(batch.prepare(SCENARIOS / "right_hook.toml"))
    files = RunFiles(fcd=None, log=str(tmp_path / "sumo.log"), routes=str(tmp_path / "actors.rou.xml"))
    rec = simulate.run(sn, "hoclf-hocbf-brake", SumoBridge(), files)
    waiting = [t.yield_to != "" for t in rec.ticks]
    assert sum(waiting) > 100
    assert waiting == [v == 0.0 for v in targets]


def _yield_plan(name: str = "right_hook", **gains):
    """The braking controller's RoadPlan of scenario ``name`` with ``gains`` set; the turn speed off unless
    given (the yield rule alone sets the speed target: 0 or the desired speed)."""
    from cosim import passing
    from cosim import scene as scenes

    gains = {"turn_lat_accel_mps2": 0.0, **gains}
    sets = [parse_assignment(f"gains.{k}={str(v).lower()}") for k, v in gains.items()]
    sc = scenario.load(SCENARIOS / f"{name}.toml", sets)
    sn = scenes.build(sc)
    return sn, passing.RoadPlan(sn, lambda actors: [4.0] * len(actors), sc.dt_s)


def _bike(x: float, y: float, speed: float, heading: float = 0.0, accel: float = 0.0) -> Actor:
    c, s = math.cos(heading), math.sin(heading)
    return Actor("bike", "bicycle", x, y, heading, 1.6, 0.65, speed, speed * c, speed * s, accel * c, accel * s, 0.87)


def test_a_left_turn_waits_until_the_road_user_is_out_of_the_swept_band():
    """fars210_same's left turn across a bicyclist riding straight on at its left: where the bicyclist's line
    crosses the path (found here with shapely) and how far past it the bicyclist's rear leaves the ego's
    swept band (its half width over the sine of the crossing angle), against RoadPlan._crossing."""
    import shapely

    from cosim import batch, passing
    from cosim import scene as scenes

    sn = scenes.build(batch.prepare(SCENARIOS / "fars210_same.toml"))
    plan = passing.RoadPlan(sn, lambda actors: [4.0] * len(actors), sn.scenario.dt_s)
    s_turn = next(t for t in passing.turns_ahead(sn.path) if t is not None)[0]
    path = shapely.LineString(sn.path.points)
    for lateral in (1.2, 2.5):  # the bicyclist's line: east, this far left of the straight approach
        y = 148.4 + lateral
        cross = path.intersection(shapely.LineString([(100.0, y), (200.0, y)]))
        s_c = path.project(cross)
        (ax, ay), (bx, by) = path.interpolate(s_c - 0.1).coords[0], path.interpolate(s_c + 0.1).coords[0]
        sin_a = abs(by - ay) / math.hypot(bx - ax, by - ay)
        clear_x = cross.x + 0.8 + plan.half_width_m / max(sin_a, passing.YIELD_MIN_SIN)
        assert sn.path.project(cross.x, y).s_m > s_turn  # the crossing lies beyond the turn's start
        cr = plan._crossing(_bike(clear_x - 0.05, y, 3.0), s_turn)
        assert cr.past_m < cr.clear_m
        cr = plan._crossing(_bike(clear_x + 0.05, y, 3.0), s_turn)
        assert cr.past_m >= cr.clear_m
    assert plan._crossing(_bike(150.0, 148.4 - 2.0, 3.0), s_turn) is None  # on its right: the line never crosses


def test_the_braking_controller_yields_at_a_turn_to_a_road_user_on_its_inside():
    # right_hook's path: east along y = 148.4, the right turn starts at x = 143.4; the bike lane is 2.4 m
    # to the right of the ego's lane centre
    sn, plan = _yield_plan()
    y0, lane = 148.4, 148.4 - 2.4
    # 14 m before the turn at 5 m/s: a yield begun here stops it 12-15 m on (2 v / c_v + 2 m, + 3 m)
    ego = State(0.0, 0.0, 129.4, y0, 0.0)

    def target(*seen: Actor, v: float = 5.0, s: State = ego, yielding: str | None = None) -> float:
        plan.yielding_to = yielding  # None: not yielding before this tick
        plan.observe_turn(v, 5.0, sn.path.project(s.x, s.y), list(seen))
        return plan.speed_target(5.0)

    assert target() == 5.0
    assert target(_bike(120.0, lane, 6.5)) == 0.0  # behind on the right, at the turn before the ego is clear
    assert target(_bike(120.0, y0 + 2.4, 6.5)) == 5.0  # on the left: not on the inside of a right turn
    assert target(_bike(150.0, lane, 6.5)) == 5.0  # past the turn's start and clear of the crossing
    assert target(_bike(144.0, lane, 6.5)) == 0.0  # past the turn's start, short of the crossing: in the way
    assert target(_bike(90.0, lane, 5.0)) == 5.0  # 10.7 s from the turn: the ego is through by then
    assert target(_bike(120.0, lane, 6.5, math.pi / 2)) == 5.0  # crossing, its line not through the turn
    assert target(_bike(120.0, lane, 6.5), s=State(0.0, 0.0, 100.0, y0, 0.0)) == 5.0  # no turn within 25 m
    assert target(_bike(136.0, lane, 6.5), s=State(0.0, 0.0, 136.0, y0, 0.0)) == 5.0  # too late to stop: committed
    assert target(_bike(120.0, y0 - 30.0, 6.5)) == 5.0  # 30 m to the side: another road, not the turn's inside
    # behind in the ego's own lane, 0.5 m right of the path (within the ego's half width): a follower, not
    # a road user on the turn's inside
    assert target(_bike(120.0, y0 - 0.5, 6.5)) == 5.0
    # 15.4 m before the turn a yield would stop it more than 5 m short of it: it drives on and decides
    # nearer; once yielding it goes on yielding there
    far = State(0.0, 0.0, 128.0, y0, 0.0)
    assert target(_bike(118.6, lane, 6.5), s=far) == 5.0
    assert target(_bike(118.6, lane, 6.5), s=far, yielding="bike") == 0.0
    # yielding and slowing to 4.5 m/s, 24.4 m before the point where the turn has turned by YIELD_TURN_RAD:
    # within 5 s at the desired 5 m/s, not at 4.5 m/s; the look-ahead is the desired speed's, so it goes on
    assert target(_bike(110.0, lane, 6.5), v=4.5, s=State(0.0, 0.0, 121.5, y0, 0.0), yielding="bike") == 0.0
    # waiting, it waits for a bicyclist past the turn's start until its rear is out of the ego's swept band:
    # the path crosses the bike lane's line at x = 147.4 at 57 degrees, so from x = 149.1 (its half length
    # 0.8 m and the ego's half width 0.805 m over sin 57 degrees)
    wait = State(0.0, 0.0, 139.0, y0, 0.0)
    assert target(_bike(145.0, lane, 6.5), v=0.1, s=wait, yielding="bike") == 0.0
    assert target(_bike(149.05, lane, 6.5), v=0.1, s=wait, yielding="bike") == 0.0
    assert target(_bike(149.15, lane, 6.5), v=0.1, s=wait, yielding="bike") == 5.0
    assert target(_bike(145.0, lane, 0.2), v=0.1, s=wait, yielding="bike") == 5.0  # it stopped: the barriers'
    # one that slowed to a crawl far before the turn no longer arrives in time: the wait ends (it held the
    # ego for tens of seconds when a wait lasted until the road user had cleared, whatever its speed)
    assert target(_bike(125.0, lane, 0.6), v=0.1, s=wait, yielding="bike") == 5.0
    # a second bicyclist just past the turn's start when the first has cleared: waited for in turn
    assert target(_bike(143.5, lane, 2.0), v=0.1, s=wait, yielding="first") == 0.0
    # waiting 14 m before the turn it sets off at half its desired speed (5.6 s to the turn), so a
    # bicyclist 21.7 s away is not waited for, one 2.5 s away is
    assert target(_bike(100.0, lane, 2.0), v=0.1, yielding="other") == 5.0
    assert target(_bike(136.0, lane, 3.0), v=0.1, yielding="other") == 0.0
    sn_off, off = _yield_plan(yield_on_turns=False)
    off.observe_turn(5.0, 5.0, sn_off.path.project(ego.x, ego.y), [_bike(120.0, lane, 6.5)])
    assert off.speed_target(5.0) == 5.0


def test_arrival_time_takes_a_road_user_speeding_up_at_its_acceleration():
    from cosim.passing import arrival_s

    t = arrival_s(10.0, _bike(0.0, 0.0, 1.0, 0.3, accel=2.0))
    assert 1.0 * t + 0.5 * 2.0 * t * t == pytest.approx(10.0)  # covers 10 m speeding up from 1 m/s at 2 m/s^2
    assert arrival_s(10.0, _bike(0.0, 0.0, 1.0, 0.3, accel=-2.0)) == pytest.approx(10.0)  # slowing: at its speed
    assert arrival_s(-1.0, _bike(0.0, 0.0, 1.0)) == 0.0  # already there


def test_the_braking_controller_yields_at_a_turn_to_a_road_user_crossing_it():
    """fars210's left turn: a bicyclist riding south across it on x = 145.62 is waited for when it enters
    the ego's swept band at the crossing (found here with shapely) before the ego is YIELD_CLEAR_S past
    reaching the crossing, also when it is only setting off, and not once it has cleared the band."""
    import shapely

    from cosim import passing

    sn, plan = _yield_plan("fars210")
    s_turn = next(t for t in passing.turns_ahead(sn.path) if t is not None)[0]
    path = shapely.LineString(sn.path.points)
    cross = path.intersection(shapely.LineString([(145.62, 200.0), (145.62, 100.0)]))
    s_c = path.project(cross)
    (ax, ay), (bx, by) = path.interpolate(s_c - 0.1).coords[0], path.interpolate(s_c + 0.1).coords[0]
    band = 0.8 + plan.half_width_m / (abs(bx - ax) / math.hypot(bx - ax, by - ay))  # the bike's rear out of it
    ego = State(0.0, 0.0, s_turn - 13.5, 148.4, 0.0)  # at 5 m/s a yield begun here stops it 1.5 m before the turn
    t_ego = (s_c - ego.x) / 5.0  # to the crossing [s]
    south = -math.pi / 2

    def target(bike: Actor) -> float:
        plan.yielding_to = None
        plan.observe_turn(5.0, 5.0, sn.path.project(ego.x, ego.y), [bike])
        return plan.speed_target(5.0)

    def at(t_user: float) -> float:  # y of a bicyclist at 5 m/s that enters the band in t_user
        return cross.y + band + 5.0 * t_user

    assert target(_bike(145.62, at(t_ego + passing.YIELD_CLEAR_S - 0.1), 5.0, south)) == 0.0
    assert target(_bike(145.62, at(t_ego + passing.YIELD_CLEAR_S + 0.1), 5.0, south)) == 5.0  # the ego turns first
    assert target(_bike(145.62, cross.y, 5.0, south)) == 0.0  # in the band
    assert target(_bike(145.62, cross.y - band + 0.05, 5.0, south)) == 0.0
    assert target(_bike(145.62, cross.y - band - 0.05, 5.0, south)) == 5.0  # cleared
    assert target(_bike(145.62, cross.y + 15.0, 5.0, -south)) == 5.0  # riding away from the crossing
    # setting off 15 m from the band at 0.6 m/s: 25 s at that speed, 3.6 s speeding up at 2 m/s^2
    assert target(_bike(145.62, cross.y + band + 15.0, 0.6, south)) == 5.0
    assert target(_bike(145.62, cross.y + band + 15.0, 0.6, south, accel=2.0)) == 0.0


def test_turn_speeds_keep_the_lateral_acceleration_and_are_reached_slowing_gently():
    """A straight, a quarter circle of radius 10 m, a straight: the turn speed on the arc is sqrt(a R), before
    it no more than slowing at TURN_DECEL_MPS2 reaches (and exactly that where it binds), after it none."""
    import numpy as np

    from cosim.passing import TURN_DECEL_MPS2, turn_speeds
    from cosim.reference import ReferencePath

    arc = np.linspace(0.0, np.pi / 2, 200)
    pts = np.vstack([np.column_stack([np.linspace(-50.0, 0.0, 100), np.zeros(100)]),
                     np.column_stack([10.0 * np.sin(arc), 10.0 - 10.0 * np.cos(arc)])[1:],
                     np.column_stack([np.full(100, 10.0), np.linspace(10.0, 60.0, 100)])[1:]])  # fmt: skip
    path = ReferencePath(pts)
    u = turn_speeds(path, 3.0, TURN_DECEL_MPS2)
    s = path.s
    on_arc = (s > 55.0) & (s < 60.0)  # well inside the arc (50 m ... 65.7 m)
    assert u[on_arc] == pytest.approx(math.sqrt(3.0 * 10.0), rel=0.02)
    before = s < 45.0  # d m before the arc: the speed that reaches the arc's slowing at 2 m/s^2
    d = 50.0 - s[before]
    assert u[before] == pytest.approx(np.sqrt(3.0 * 10.0 + 2 * TURN_DECEL_MPS2 * d), rel=0.02)
    assert np.isinf(u[s > 70.0]).all()  # the last straight: nothing ahead to slow for


def test_the_braking_controller_slows_for_a_turn_and_keeps_to_its_lane(tmp_path):
    # fars210's left turn at 8 m/s, the bicyclist held back: without the turn speed the ego takes the turn
    # at about 6 m/s^2 of lateral acceleration and a footprint corner enters the exit's bike lane; with it
    # it slows to about 4-5 m/s before the turn and keeps within the comfort it was given
    held = ("ego.speed_mps=8", "actors.bike.script.1.speed_mps=0.0")
    row, _ = run(tmp_path / "on", "fars210", *held)
    assert row.bike_lane_ticks == row.offroad_ticks == 0 and row.relaxed_ticks == 0
    assert row.max_lat_accel_mps2 <= 3.0 + 0.1 and row.min_speed_mps < 5.0
    off, _ = run(tmp_path / "off", "fars210", *held, "gains.turn_lat_accel_mps2=0")
    assert off.bike_lane_ticks > 10 and off.max_lat_accel_mps2 > 5.0 and off.min_speed_mps > 5.0


def _fars210_plan():
    """fars210's plan (turn speed off), the turn's start, the path as shapely, and an ego 13.5 m before the
    turn at 5 m/s (a yield begun there stops it 1.5 m before the turn)."""
    import shapely

    from cosim import passing

    sn, plan = _yield_plan("fars210")
    s_turn = next(t for t in passing.turns_ahead(sn.path) if t is not None)[0]
    return sn, plan, s_turn, shapely.LineString(sn.path.points), State(0.0, 0.0, s_turn - 13.5, 148.4, 0.0)


def _target(sn, plan, ego: State, a: Actor, v: float = 5.0, yielding: str | None = None) -> float:
    plan.yielding_to = yielding
    plan.observe_turn(v, 5.0, sn.path.project(ego.x, ego.y), [a])
    return plan.speed_target(5.0)


def test_a_car_going_straight_into_the_lane_the_ego_turns_into_is_yielded_to():
    # from the south, straight on into the exit lane (x = 151.6): its line runs along the end of the turn,
    # on the lane centre or 0.1 m to either side, and it does not cross the path; in time it is waited for
    sn, plan, s_turn, path, ego = _fars210_plan()
    for dx in (-0.1, 0.0, 0.1):
        car = Actor("car", "passenger", 151.6 + dx, 130.0, math.pi / 2, 4.5, 1.8, 10.0, 0.0, 10.0, 0.0, 0.0, 2.4)
        assert _target(sn, plan, ego, car) == 0.0, dx
        cr = plan._crossing(car, s_turn)
        assert cr.past_m < 0.0 and s_turn < cr.s_m < s_turn + 20.0, dx
        far = car._replace(y=40.0)  # 11 s off: the ego has turned by then
        assert _target(sn, plan, ego, far) == 5.0, dx


def test_a_car_ahead_in_the_lane_the_ego_turns_into_is_followed_not_waited_for():
    # northbound on the exit lane's centre line: the path meets its line where the exit lane begins (found
    # here with shapely) and then runs along it. A car whose rear is past that point by the ego's half width
    # (the band at a shallow meeting, YIELD_MIN_SIN) is a leader to follow, however far ahead (no crossing
    # under the car from the sign of cos(pi / 2)'s float noise), and so is one on the path nearer
    import shapely

    from cosim import passing

    sn, plan, s_turn, path, ego = _fars210_plan()
    on_line = path.intersection(shapely.LineString([(151.6, 100.0), (151.6, 200.0)]))
    meet_y = float(shapely.get_coordinates(on_line)[:, 1].min())  # the path runs along its line from there
    clear_y = meet_y + 0.5 * 4.5 + plan.half_width_m / passing.YIELD_MIN_SIN
    for y in np.arange(clear_y + 0.05, 185.0, 0.25):
        car = Actor("car", "passenger", 151.6, y, math.pi / 2, 4.5, 1.8, 5.0, 0.0, 5.0, 0.0, 0.0, 2.4)
        assert _target(sn, plan, ego, car) == 5.0, y
        assert _target(sn, plan, ego, car, yielding="car") == 5.0, y
    for y in np.arange(meet_y + 0.05, clear_y + 0.05, 0.25):  # on the exit lane, on the path: a leader too
        car = Actor("car", "passenger", 151.6, y, math.pi / 2, 4.5, 1.8, 5.0, 0.0, 5.0, 0.0, 0.0, 2.4)
        assert _target(sn, plan, ego, car) == 5.0, y
    # a leader in the turn itself, on the ego's path and heading along it: where it has turned by less and by
    # more than YIELD_PARALLEL_RAD from the ego's heading
    for ahead in (2.0, 6.0):
        x, y = sn.path.point_at(s_turn + ahead)
        psi = sn.path.project(x, y).psi_rad
        c, sn_ = math.cos(psi), math.sin(psi)
        lead = Actor("car", "passenger", x, y, psi, 4.5, 1.8, 5.0, 5.0 * c, 5.0 * sn_, 0.0, 0.0, 2.4)
        assert (abs(psi) > passing.YIELD_PARALLEL_RAD) == (ahead == 6.0)
        assert _target(sn, plan, ego, lead) == 5.0, ahead


def test_of_two_crossings_the_one_ahead_of_the_road_user_counts():
    # a line that crosses the turn twice, the first crossing behind the road user: it is the second, still
    # ahead, that the road user has to clear (shapely finds both)
    import shapely
    import shapely.ops

    from cosim import passing

    sn, plan, s_turn, path, ego = _fars210_plan()
    bike = _bike(148.1, 153.0, 4.0, 1.26)
    u = (math.cos(1.26), math.sin(1.26))
    turn = shapely.ops.substring(path, s_turn, s_turn + passing.YIELD_CROSS_LOOK_M)
    line = shapely.LineString([(148.1 - 40 * u[0], 153.0 - 40 * u[1]), (148.1 + 40 * u[0], 153.0 + 40 * u[1])])
    hits = sorted(path.project(p) for p in shapely.get_parts(turn.intersection(line)))
    assert len(hits) == 2
    cr = plan._crossing(bike, s_turn)
    assert cr.s_m == pytest.approx(hits[1], abs=0.05) and cr.past_m < 0.0


def test_a_crossing_wait_holds_through_an_estimates_jitter_and_a_waiting_ego_sets_off_at_half_speed():
    sn, plan, s_turn, path, ego = _fars210_plan()
    from cosim import passing

    cross = path.intersection(shapely_line_x(145.62))
    s_c = path.project(cross)
    (ax, ay), (bx, by) = path.interpolate(s_c - 0.1).coords[0], path.interpolate(s_c + 0.1).coords[0]
    band = 0.8 + plan.half_width_m / (abs(bx - ax) / math.hypot(bx - ax, by - ay))
    south = -math.pi / 2

    def bike_in(t_user: float) -> Actor:  # a bicyclist at 5 m/s that enters the band in t_user
        return _bike(145.62, cross.y + band + 5.0 * t_user, 5.0, south)

    limit = (s_c - ego.x) / 5.0 + passing.YIELD_CLEAR_S
    assert _target(sn, plan, ego, bike_in(limit + 0.5)) == 5.0  # not waited for: it comes after the ego
    assert _target(sn, plan, ego, bike_in(limit + 0.5), yielding="bike") == 0.0  # waited for: it still is
    assert _target(sn, plan, ego, bike_in(limit + passing.YIELD_HOLD_S + 0.1), yielding="bike") == 5.0
    # standing 13.5 m before the turn after a wait for another (its "first"), the ego's time is at half its
    # desired speed (2.5 m/s), not at 0.1 m/s
    limit = (s_c - ego.x) / 2.5 + passing.YIELD_CLEAR_S
    assert _target(sn, plan, ego, bike_in(limit - 0.1), v=0.1, yielding="first") == 0.0
    assert _target(sn, plan, ego, bike_in(limit + 0.1), v=0.1, yielding="first") == 5.0


def test_an_oncoming_bicyclist_is_yielded_to_where_its_line_crosses_the_left_turn():
    # westbound on y = 153.95 (fars210_oncoming's bike lane) across the ego's left turn from the west
    sn, plan, s_turn, path, ego = _fars210_plan()
    import shapely

    from cosim import passing

    cross = path.intersection(shapely.LineString([(200.0, 153.95), (100.0, 153.95)]))
    s_c = path.project(cross)
    assert s_turn < s_c < s_turn + passing.YIELD_CROSS_LOOK_M
    limit = (s_c - ego.x) / 5.0 + passing.YIELD_CLEAR_S
    entry = plan._crossing(_bike(cross.x + 20.0, 153.95, 5.0, math.pi), s_turn)
    assert entry.s_m == pytest.approx(s_c, abs=0.05) and entry.past_m == pytest.approx(-20.0, abs=0.01)
    x_in = cross.x + entry.clear_m + 5.0 * (limit - 0.1)  # enters the band 0.1 s before the limit
    assert _target(sn, plan, ego, _bike(x_in, 153.95, 5.0, math.pi)) == 0.0
    assert _target(sn, plan, ego, _bike(x_in + 1.0, 153.95, 5.0, math.pi)) == 5.0
    assert _target(sn, plan, ego, _bike(cross.x - entry.clear_m - 0.05, 153.95, 5.0, math.pi)) == 5.0  # cleared


def test_a_bicyclist_setting_off_behind_the_ego_is_yielded_to_at_a_right_turn():
    # right_hook: 23.4 m behind the turn's start at 0.6 m/s, speeding up at 2 m/s^2: 4.6 s, not 39 s
    sn, plan = _yield_plan()
    ego = State(0.0, 0.0, 129.4, 148.4, 0.0)
    lane = 148.4 - 2.4
    assert _target(sn, plan, ego, _bike(120.0, lane, 0.6, accel=2.0)) == 0.0
    assert _target(sn, plan, ego, _bike(120.0, lane, 0.6)) == 5.0


def shapely_line_x(x: float):
    import shapely

    return shapely.LineString([(x, 200.0), (x, 100.0)])


def test_the_turn_speed_of_a_tick_is_the_lowest_in_reach():
    # RoadPlan.observe_turn's shortcut (only turn speeds below the desired speed are scanned) against the
    # plain minimum over the vertices from the foot point to the look-ahead, along fars210's path
    from cosim import passing

    sn, plan = _yield_plan("fars210", turn_lat_accel_mps2=3.0, yield_on_turns=False)
    u = passing.turn_speeds(sn.path, 3.0, passing.TURN_DECEL_MPS2)
    step = sn.path.length_m / (len(sn.path.s) - 1)
    for v_des in (4.0, 7.0):
        for s in np.arange(100.0, 160.0, 0.7):
            x, y = sn.path.point_at(s)
            pr = sn.path.project(x, y)
            for v in (0.0, 3.0, v_des):
                plan.observe_turn(v, v_des, pr, [])
                ahead = int(v * passing.TURN_LAG_FACTOR * 2.0 / sn.scenario.gains.speed_clf_gain / step)
                expect = min(v_des, float(u[pr.index : pr.index + 1 + ahead].min()))
                assert plan.speed_target(v_des) == pytest.approx(expect), (v_des, s, v)


def test_a_road_user_beside_the_ego_in_the_oncoming_lane_occupies_it():
    """passing_oncoming's plan: a road user whose centre is in the oncoming lane counts from the ego's rear
    bumper on (here 2.45 m behind the CG): 1 m behind the CG, beside the ego, it occupies the lane; 3 m
    behind, past the bumper, it does not."""
    sn, plan = _yield_plan("passing_oncoming")
    s = sn.start
    lane_y = 151.6  # the oncoming lane's centre, 3.2 m left of the ego's
    assert plan.rear_m > 2.0
    assert plan.oncoming_occupied(s, [_bike(s.x - 1.0, lane_y, 5.0, math.pi)])
    assert not plan.oncoming_occupied(s, [_bike(s.x - 3.0, lane_y, 5.0, math.pi)])
    assert not plan.oncoming_occupied(s, [_bike(s.x + 10.0, s.y, 5.0)])  # ahead in the ego's own lane


def test_the_plan_keeps_passing_an_obstacle_until_the_rear_bumper_is_past_it():
    """A stopped obstacle 2 m behind the CG is still beside the ego (its rear bumper is 2.45 m behind the
    CG, the obstacle's barrier 1.5 m): the plan keeps its offset; 4.5 m behind, it is passed."""
    from cosim import batch, scene
    from cosim.passing import RoadPlan
    from cosim.sumo_bridge import Actor

    sn = scene.build(batch.prepare(SCENARIOS / "static_obstacle_discs.toml"))
    plan = RoadPlan(sn, lambda actors: [1.5] * len(actors), sn.scenario.dt_s)
    st, v = sn.start, sn.scenario.ego.speed_mps
    s0 = sn.path.project(st.x, st.y).s_m
    assert plan.rear_m > 2.0

    def barrel(behind_m: float) -> Actor:
        bx, by = sn.path.point_at(s0 - behind_m)
        return Actor("barrel", "static", bx, by, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7)

    plan.observe(st, v, [barrel(2.0)])
    assert plan.target is not None and plan.target[0] == "barrel"
    plan.observe(st, v, [barrel(4.5)])
    assert plan.target is None


def test_the_plan_passes_only_on_a_side_the_ego_fits():
    """A stopped obstacle 1.5 m left of the path (barrier 2 m) 15 m ahead on urban_straight: passing it on
    the right would put the path 0.8 m right, where the ego's half width and road margin do not fit in the
    road; the plan passes it on the left."""
    from cosim import batch, scene
    from cosim.passing import RoadPlan
    from cosim.sumo_bridge import Actor

    sn = scene.build(batch.prepare(SCENARIOS / "static_obstacle_discs.toml"))
    plan = RoadPlan(sn, lambda actors: [2.0] * len(actors), sn.scenario.dt_s)
    st, v = sn.start, sn.scenario.ego.speed_mps
    bx, by = sn.path.point_at(sn.path.project(st.x, st.y).s_m + 15.0)
    plan.observe(st, v, [Actor("barrel", "static", bx, by + 1.5, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7)])
    assert plan.target == ("barrel", +1) and plan.offset_m > 0.0


def test_a_narrowed_road_edge_is_held_at_the_cg_while_the_cg_is_beyond_it():
    """passing_oncoming's plan with the oncoming lane left out: a CG inside the own-direction road sees that
    road's left edge; a CG already in the oncoming lane sees its edge at the CG (h = 0), not behind it; a CG
    beyond the whole road's edge sees the whole road's edge. The right edge, never narrowed here, is the
    road's in every case."""
    from cosim.barriers import Lateral
    from cosim.passing import RuledRoadEdges

    sn, plan = _yield_plan("passing_oncoming")
    edges = RuledRoadEdges(plan, sn.params, sn.scenario.gains)
    pr = sn.path.project(sn.start.x, sn.start.y)
    i = pr.index
    side = edges.side_m
    own_left, full_left = plan.own[0][i] - side, plan.full[0][i] - side
    full_right = plan.full[1][i] + side
    assert full_left - own_left > 2.0  # the oncoming lane's width, less nothing
    plan.narrowed = True

    def left_h(e_y: float) -> tuple[float, float]:
        left, right = edges(pr, Lateral(e_y, 0.0, 0.0, 1.0, 0.0))
        return left.value, right.value

    inside = own_left - 0.5
    assert left_h(inside) == pytest.approx((0.5, inside - full_right))
    between = own_left + 1.0
    assert left_h(between) == pytest.approx((0.0, between - full_right))
    beyond = full_left + 0.3
    assert left_h(beyond) == pytest.approx((-0.3, beyond - full_right))
    plan.narrowed = False  # the whole road: the oncoming lane is the ego's to use
    assert left_h(between)[0] == pytest.approx(full_left - between)
