"""Scenario files: every kind of mistake exits with status 2, one line naming file and field, no output."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from conftest import MINIMAL_SCENARIO

from cosim import cli, scenario
from cosim.errors import InputError
from cosim.network import load_network


def write(ws: Path, text: str, name: str = "bad.toml") -> Path:
    p = ws / "scenarios" / name
    p.write_text(text)
    return p


BASE = MINIMAL_SCENARIO


def test_base_scenario_loads(workspace):
    sc = scenario.load(write(workspace, BASE))
    assert sc.name == "bad" and sc.ticks == 200 and sc.actors[0].vclass == "bicycle"
    assert sc.gains.cbf_a3 == 3.0  # defaults fill what the file leaves out


CASES = [
    ("not toml", lambda t: t + "\n[ego\n", "not valid TOML"),
    ("unknown top key", lambda t: "durration_s = 3.0\n" + t, "durration_s: unknown key"),
    (
        "unknown nested key",
        lambda t: t.replace("speed_mps = 10.0", "speed_mps = 10.0\nsped = 1"),
        "ego.sped: unknown key",
    ),
    ("missing key", lambda t: t.replace("duration_s = 2.0\n", ""), "duration_s: missing required key"),
    (
        "missing nested key",
        lambda t: t.replace("lane = 2\ndepart_pos_m = 20.0", "depart_pos_m = 20.0"),
        "ego.lane: missing",
    ),
    ("wrong type", lambda t: t.replace("dt_s = 0.01", 'dt_s = "fast"'), "dt_s: expected a number, got 'fast'"),
    (
        "wrong list type",
        lambda t: t.replace(
            'route = ["E0"]\nlane = 2\ndepart_pos_m = 20.0', 'route = "E0"\nlane = 2\ndepart_pos_m = 20.0'
        ),
        "ego.route: expected a list",
    ),
    (
        "int for lane",
        lambda t: t.replace("lane = 2\ndepart_pos_m = 20.0", "lane = 2.5\ndepart_pos_m = 20.0"),
        "ego.lane: expected an integer",
    ),
    (
        "negative speed",
        lambda t: t.replace("speed_mps = 10.0", "speed_mps = -3.0"),
        "ego.speed_mps: expected at least 0.5 and at most 50, got -3.0",
    ),
    ("zero dt", lambda t: t.replace("dt_s = 0.01", "dt_s = 0.0"), "dt_s: expected at least 0.001 and at most 0.1"),
    ("negative gain", lambda t: t + "[gains]\ncbf_a3 = -1.0\n", "gains.cbf_a3: expected a positive value"),
    ("unknown gain", lambda t: t + "[gains]\ncbf_a5 = 1.0\n", "gains.cbf_a5: unknown key"),
    ("unknown controller", lambda t: t.replace('"hoclf-hocbf"]', '"mpc"]'), "controllers[1]: unknown controller 'mpc'"),
    ("unknown network", lambda t: t.replace('"urban_straight"', '"atlantis"'), "network: no network folder 'atlantis'"),
    (
        "unknown edge",
        lambda t: t.replace(
            'route = ["E0"]\nlane = 2\ndepart_pos_m = 20.0', 'route = ["E9"]\nlane = 2\ndepart_pos_m = 20.0'
        ),
        "ego.route[0]: no edge 'E9'",
    ),
    (
        "lane out of range",
        lambda t: t.replace("lane = 2\ndepart_pos_m = 40.0", "lane = 7\ndepart_pos_m = 40.0"),
        "actors[0].lane: edge 'E0' has lanes 0..3, got lane 7",
    ),
    (
        "position beyond lane",
        lambda t: t.replace("depart_pos_m = 40.0", "depart_pos_m = 1000.0"),
        "actors[0].depart_pos_m: expected 0..400.00 m along lane E0_2, got 1000.0",
    ),
    (
        "bad vclass",
        lambda t: t.replace('id = "bike"', 'id = "bike"\nvclass = "unicycle"'),
        "actors[0].vclass: unknown vclass",
    ),
    ("goal tracking without goal", lambda t: t + '[reference]\ntracking = "goal"\n', "reference.goal: missing"),
    ("dt not whole ms", lambda t: t.replace("dt_s = 0.01", "dt_s = 0.0155"), "dt_s: expected a whole number of ms"),
    ("bad name", lambda t: 'name = "../x"\n' + t, "name: expected letters"),
    ("negative seed", lambda t: t + "[robustness]\nseed = -1\n", "robustness.seed: expected a non-negative"),
    ("tiny kinematic switch", lambda t: t + "[gains]\nkinematic_below_mps = 0.05\n", "expected at least 0.5"),
    (
        "lane forbids vclass",
        lambda t: t.replace("lane = 2\ndepart_pos_m = 40.0", "lane = 0\ndepart_pos_m = 40.0"),
        "actors[0].lane: lane E0_0 does not allow vclass 'bicycle'",
    ),
    (
        "integer too large for a float",
        lambda t: t + "[gains]\nclf_a2 = 1" + "0" * 400 + "\n",
        "gains.clf_a2: expected a finite number, got an integer too large for a float",
    ),
    (
        "ego far off its lane",
        lambda t: t.replace("speed_mps = 10.0", "speed_mps = 10.0\nlateral_offset_m = 6.0"),
        "ego.lateral_offset_m: expected at most 1.6 m from the centre of lane E0_2, got 6.0",
    ),
    (
        "sublane resolution too fine",
        lambda t: t + "[sumo]\nlateral_resolution_m = 1e-4\n",
        "sumo.lateral_resolution_m: expected at least 0.1",
    ),
    (
        "sublane and lane-change duration",
        lambda t: t + "[sumo]\nlateral_resolution_m = 0.2\nlanechange_duration_s = 2.0\n",
        "sumo.lanechange_duration_s: SUMO takes either",
    ),
    *[
        (
            f"actor id {bad!r}",
            (lambda b: lambda t: t.replace('id = "bike"', f"id = {b!r}"))(bad),
            "actors[0].id: expected",
        )
        for bad in ("a;b", "a,b", "a b", "a'b", 'a"b', "", "x" * 101)
    ],
    ("tick of 1e-300 s", lambda t: t.replace("dt_s = 0.01", "dt_s = 1e-300"), "dt_s: expected at least 0.001"),
    ("tick of 2 s", lambda t: t.replace("dt_s = 0.01", "dt_s = 2.0"), "dt_s: expected at least 0.001 and at most 0.1"),
    (
        "departure after the end",
        lambda t: t.replace("speed_mps = 4.0", "speed_mps = 4.0\ndepart_s = 30.0"),
        "actors[0].depart_s: expected at most duration_s = 2.0, got 30.0",
    ),
    (
        "departure at the end",  # SUMO inserts it at the step after the last tick: never seen
        lambda t: t.replace("speed_mps = 4.0", "speed_mps = 4.0\ndepart_s = 2.0"),
        "actors[0].depart_s: 2 s departs after the run's last tick (1.99 s)",
    ),
    (
        "a lane step without gradual lane changes",
        lambda t: t + "[[actors.script]]\nat_s = 1.0\nlane = 3\n",
        "actors[0].script[0].lane: SUMO changes lanes in one step by default",
    ),
    (
        "a delay between ticks",
        lambda t: t + "[robustness]\nactuation_delay_s = 0.015\n",
        "robustness.actuation_delay_s: expected a whole number of ticks of dt_s = 0.01 s, got 0.015 s",
    ),
    (
        "departure just after the end",
        lambda t: t.replace("speed_mps = 4.0", "speed_mps = 4.0\ndepart_s = 2.01"),
        "actors[0].depart_s: expected at most duration_s = 2.0, got 2.01",
    ),
    (
        "script route elsewhere",
        lambda t: t + '[[actors.script]]\nat_s = 1.0\nroute = ["W0"]\n',
        "actors[0].script[0].route[0]: a new route must start on the actor's route",
    ),
    (
        "script route its lane does not take",  # the bike lane does not lead into the U-turn; lane 3 does
        lambda t: t + '[[actors.script]]\nat_s = 1.0\nroute = ["E0", "W0"]\n',
        "actors[0].script[0].route: lane E0_2 has no connection to edge W0: 'bike' keeps its lane E0_2",
    ),
    (
        "script route empty",
        lambda t: t + "[[actors.script]]\nat_s = 1.0\nroute = []\n",
        "actors[0].script[0].route: expected at least one edge",
    ),
    (
        "ego on the sidewalk",
        lambda t: t.replace("lane = 2\ndepart_pos_m = 20.0", "lane = 0\ndepart_pos_m = 20.0"),
        "ego.lane: lane E0_0 does not allow passenger cars",
    ),
    ("name too long", lambda t: f'name = "{"n" * 300}"\n' + t, "name: expected letters"),
    ("name with a newline", lambda t: 'name = "abc\\n"\n' + t, "name: expected letters"),
    (
        "ego speed 1e18",
        lambda t: t.replace("speed_mps = 10.0", "speed_mps = 1e18"),
        "ego.speed_mps: expected at least 0.5",
    ),
    (
        "ego speed 0.2",
        lambda t: t.replace("speed_mps = 10.0", "speed_mps = 0.2"),
        "ego.speed_mps: expected at least 0.5",
    ),
    (
        "absolute network path",
        lambda t: t.replace('"urban_straight"', '"/tmp/urban_straight"'),
        "network: expected the name",
    ),
    (
        "network path up",
        lambda t: t.replace('"urban_straight"', '"../networks/urban_straight"'),
        "network: expected the name",
    ),
    (
        "barrier radius too small",
        lambda t: t + "[gains]\nbarrier_radius_m = 1.0\n",
        "gains.barrier_radius_m: expected at least 3.45",
    ),
    (
        "arrays nested too deep for the TOML parser",
        lambda t: t + "[gains]\nzz = " + "[" * 2000 + "]" * 2000 + "\n",
        "not valid TOML: arrays or inline tables nested too deep",
    ),
    (
        "subnormal number (SUMO cannot read it)",
        lambda t: t.replace("depart_pos_m = 40.0", "depart_pos_m = 5e-324"),
        "actors[0].depart_pos_m: expected 0 or at least 2.22507e-308 in magnitude",
    ),
    (
        "controller listed twice",
        lambda t: t.replace('"hoclf-hocbf"]', '"hoclf-hocbf", "hoclf"]'),
        "controllers[2]: 'hoclf' is listed twice",
    ),
    *[
        (f"vehicle.{key} = {value}", (lambda k, v: lambda t: t + f"[vehicle]\n{k} = {v}\n")(key, value), message)
        for key, value, message in [
            ("mass_kg", "1e-300", "vehicle.mass_kg: expected at least 100 and at most 60000"),
            ("lf_m", "1e-300", "vehicle.lf_m: expected at least 0.1 and at most 10"),
            ("cf_n_per_rad", "1e300", "vehicle.cf_n_per_rad: expected at least 1000 and at most 1e+07"),
            ("width_m", "1e300", "vehicle.width_m: expected at least 0.3 and at most 3.5"),
            ("length_m", "1e300", "vehicle.length_m: expected at least 0.5 and at most 30"),
        ]
    ],
    ("huge barrier margin", lambda t: t + "[gains]\nbarrier_margin_m = 1e300\n", "gains.barrier_margin_m: expected at"),
    ("huge barrier radius", lambda t: t + "[gains]\nbarrier_radius_m = 1e300\n", "gains.barrier_radius_m: expected at"),
    (
        "lane change to a lane the route lacks",
        lambda t: t + "[reference]\nlane_change = { start_m = 30.0, length_m = 20.0, to_lane = 9 }\n",
        "reference.lane_change.to_lane: edge 'E0' has lanes 0..3, got lane 9",
    ),
    (
        "lane change onto the bike lane",
        lambda t: t + "[reference]\nlane_change = { start_m = 30.0, length_m = 20.0, to_lane = 1 }\n",
        "reference.lane_change.to_lane: lane E0_1 does not allow passenger cars",
    ),
    (
        "obstacle far beside its lane",
        lambda t: t + '[[obstacles]]\nid = "o"\nedge = "E0"\nlane = 2\npos_m = 60.0\nradius_m = 0.5\nlat_m = 1e300\n',
        "obstacles[0].lat_m: expected at least -50 and at most 50",
    ),
    (
        "obstacle named as the ego",
        lambda t: t + '[[obstacles]]\nid = "ego"\nedge = "E0"\nlane = 2\npos_m = 60.0\nradius_m = 0.5\n',
        "obstacles[0].id: 'ego' is the reserved id of the ego vehicle",
    ),
    (
        "script lane the actor may not use",
        lambda t: t + "[[actors.script]]\nat_s = 1.0\nlane = 0\n[sumo]\nlanechange_duration_s = 1.5\n",
        "actors[0].script[0].lane: lane 0 allows vclass",
    ),
    (
        "script lane",
        lambda t: t + "[[actors.script]]\nat_s = 1.0\nlane = 7\n[sumo]\nlanechange_duration_s = 1.5\n",
        "actors[0].script[0].lane: the route's edges have lanes 0..3, got 7",
    ),
]


@pytest.mark.parametrize(("label", "edit", "message"), CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_exits_2_with_one_line(workspace, capsys, label, edit, message):
    path = write(workspace, edit(BASE))
    out = workspace / "out"
    code = cli.main(["run", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and message in lines[0]
    assert "Traceback" not in err
    assert not out.exists()  # nothing written for that run


def test_missing_file_and_bad_controller_option(workspace, capsys):
    assert cli.main(["run", str(workspace / "nope.toml"), "--out", str(workspace / "o")]) == 2
    assert "no such scenario file" in capsys.readouterr().err
    good = write(workspace, BASE, "good.toml")
    assert cli.main(["run", str(good), "--controller", "mpc", "--out", str(workspace / "o")]) == 2
    assert "--controller: unknown controller 'mpc'" in capsys.readouterr().err
    assert not (workspace / "o").exists()


def test_unreadable_inputs_exit_2(workspace, capsys):
    assert cli.main(["run", str(workspace / "scenarios"), "--out", str(workspace / "o")]) == 2
    assert "cannot read the scenario file" in capsys.readouterr().err
    assert cli.main(["networks", "list", "--dir", str(workspace / "nowhere")]) == 2
    assert "no such networks folder" in capsys.readouterr().err
    assert cli.main(["bench", "--controller", "mpc"]) == 2
    assert "--controller: unknown controller 'mpc'" in capsys.readouterr().err
    (workspace / "res").mkdir()
    (workspace / "res" / "summary.csv").write_text("")
    assert cli.main(["report", str(workspace / "res")]) == 2
    assert "not a cosim summary" in capsys.readouterr().err


def test_every_shipped_scenario_loads():
    from conftest import SCENARIOS

    files = sorted(SCENARIOS.glob("*.toml"))
    assert len(files) >= 4
    for f in files:
        assert scenario.load(f).controllers


def test_a_left_turn_too_fast_for_the_road_is_rejected(workspace, capsys):
    text = (workspace / "scenarios" / "fars210.toml").read_text().replace("speed_mps = 7.0", "speed_mps = 40.0", 1)
    path = write(workspace, text, "fast_turn.toml")
    assert cli.main(["run", str(path), "--out", str(workspace / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "ego.speed_mps: the route's tightest curve has a radius of" in err and "more than mu g" in err
    assert len(err.splitlines()) == 1 and not (workspace / "out").exists()


@pytest.mark.parametrize("factor, ok", [(0.98, True), (1.02, False)])
def test_the_left_turn_speed_limit_is_friction(workspace, factor, ok):
    """fars210's left turn: a speed just under sqrt(mu g R) of its tightest curve loads, just over is refused."""
    f = workspace / "scenarios" / "fars210.toml"
    sc = scenario.load(f)
    radius = scenario.tightest_radius_m(load_network(sc.network.net_file).net, sc.ego.route, sc.ego.lane)
    speed = factor * math.sqrt(sc.limits.lat_accel_max_mps2 * radius)
    text = f.read_text().replace("speed_mps = 7.0", f"speed_mps = {speed!r}", 1)
    path = write(workspace, text, "turn.toml")
    if ok:
        assert scenario.load(path).ego.speed_mps == speed
    else:
        with pytest.raises(InputError, match="ego.speed_mps: the route's tightest curve"):
            scenario.load(path)


def test_check_validates_without_running(workspace, capsys):
    good = write(workspace, BASE, "good.toml")
    bad = write(workspace, BASE.replace("dt_s = 0.01", "dt_s = 0.0155"), "bad.toml")
    assert cli.main(["check", str(good)]) == 0
    assert "1 of 1 scenario files are valid" in capsys.readouterr().out
    assert cli.main(["check", str(good), str(bad)]) == 2
    cap = capsys.readouterr()
    assert cap.err.strip().splitlines() == [
        f"cosim: error: {bad}: dt_s: expected a whole number of ms (SUMO's time resolution), got 0.0155"
    ]
    assert "1 of 2 scenario files are valid" in cap.out
    assert not list(workspace.glob("**/timeseries.csv"))  # nothing ran


def test_a_script_waiting_for_a_crossing_that_never_comes_is_an_input_error(workspace, capsys):
    east = 'route = ["E0"]\nlane = 2\ndepart_pos_m = 40.0'
    oncoming = BASE.replace(east, east.replace("E0", "W0"))
    path = write(workspace, oncoming + "[[actors.script]]\nego_time_to_conflict_s = 2.0\nspeed_mps = 5.0\n")
    assert cli.main(["run", str(path), "--out", str(workspace / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: actors[0].script: actor bike: its route never crosses the ego's reference path" in err
    assert not (workspace / "out").exists()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("depart_pos_m = 40.0", "depart_pos_m = 21.0\ndepart_lat_m = 0.0"),
         "actors[0].depart_pos_m: 'bike' would start touching the ego"),
        (("depart_pos_m = 40.0", "depart_pos_m = 21.0"), None),  # at the lane's right edge, beside the ego
        (("depart_pos_m = 40.0", "depart_pos_m = 21.0\ndepart_lat_m = 0.0\ndepart_s = 0.5"), None),  # later
        (("depart_pos_m = 40.0", "depart_pos_m = 14.0\ndepart_lat_m = 0.0"), None),  # behind the rear bumper
        ((BASE, BASE + '[[obstacles]]\nid = "barrel"\nedge = "E0"\nlane = 2\npos_m = 18.0\nradius_m = 0.5\n'),
         "obstacles[0].pos_m: 'barrel' touches the ego's footprint at its start"),
        # beside the ego (its side 0.9 m from the lane centre): 0.4 m off it touches, 0.55 m off does not
        ((BASE, BASE + '[[obstacles]]\nid = "barrel"\nedge = "E0"\nlane = 2\npos_m = 18.0\nradius_m = 0.5\n'
                       'lat_m = 1.3\n'),
         "obstacles[0].pos_m: 'barrel' touches the ego's footprint at its start"),
        ((BASE, BASE + '[[obstacles]]\nid = "barrel"\nedge = "E0"\nlane = 2\npos_m = 18.0\nradius_m = 0.5\n'
                       'lat_m = 1.45\n'), None),
    ],
)  # fmt: skip
def test_a_road_user_or_obstacle_on_the_ego_at_the_start_is_an_input_error(workspace, capsys, edit, message):
    """The run would begin in contact and count it as the controller's collision."""
    path = write(workspace, BASE.replace(*edit))
    code = cli.main(["check", str(path)])
    err = capsys.readouterr().err
    if message is None:
        assert code == 0, err
    else:
        assert code == 2 and f"{path}: {message}" in err, err


def test_check_of_a_sweep_finds_the_variant_that_starts_in_contact(workspace, capsys):
    """The start check is the loader's: `cosim check` of a sweep names the variant and the field."""
    write(workspace, BASE.replace("depart_pos_m = 40.0", "depart_pos_m = 40.0\ndepart_lat_m = 0.0"), "base.toml")
    spec = workspace / "scenarios" / "s.toml"
    spec.write_text('base = "base.toml"\n[grid]\n"ego.depart_pos_m" = [20.0, 39.0]\n')
    assert cli.main(["check", str(spec)]) == 2
    err = capsys.readouterr().err
    assert f"{spec}: variant v0001 (ego.depart_pos_m = 39.0): actors[0].depart_pos_m: 'bike' would start" in err, err


def test_a_script_route_is_checked_on_the_lane_the_road_user_keeps(workspace):
    """A road user changes lanes only by a script lane step (its type has no strategic lane changes): the
    U-turn E0 -> W0 leaves from lane 3 only, so from lane 3 the route loads, from lane 2 it does not (SUMO
    would stop the bicyclist at the lane's end); with a lane step in the script, the lane at the route's
    step is not known before the run, and the route's edges alone are checked."""
    uturn = '[[actors.script]]\nat_s = 1.0\nroute = ["E0", "W0"]\n'
    bike_lane = "lane = 2\ndepart_pos_m = 40.0"
    assert bike_lane in BASE
    sc = scenario.load(write(workspace, BASE.replace(bike_lane, "lane = 3\ndepart_pos_m = 40.0") + uturn))
    assert sc.actors[0].script[0].route == ("E0", "W0")
    with pytest.raises(InputError, match=r"script\[0\]\.route: lane E0_2 has no connection to edge W0"):
        scenario.load(write(workspace, BASE + uturn))
    lane_step = "[[actors.script]]\nat_s = 0.5\nlane = 3\n"
    sumo = "[sumo]\nlanechange_duration_s = 1.0\n"
    sc = scenario.load(write(workspace, BASE + lane_step + uturn + sumo))
    assert [st.lane for st in sc.actors[0].script] == [3, None]


def test_a_road_user_routed_through_a_turn_closed_to_its_class_is_bad_input():
    """fars210_same's bicyclist rides in the car lane; turned right there, its lane leads into C2S only
    through the passenger-only lane C2S_2, where SUMO stopped it for the rest of the run, silently (the
    ego then passed it at 0.04 m). From the bike lane it turns."""
    from conftest import SCENARIOS

    from cosim import overrides

    def load(*sets: str) -> scenario.Scenario:
        return scenario.load(SCENARIOS / "fars210_same.toml", tuple(map(overrides.parse_assignment, sets)))

    turn = 'actors.bike.route=["W2C", "C2S"]'
    with pytest.raises(InputError) as e:
        load(turn)
    assert str(e.value) == (
        f"{SCENARIOS / 'fars210_same.toml'}: actors[0].route: lane W2C_2 leads to edge C2S only through lanes or "
        "connections closed to it (to C2S_2): vclass 'bicycle' keeps its lane (a road user changes lanes only "
        "by a script lane step) and would stop at its end; start it on a lane open to it there, or add a lane step"
    )
    from cosim.network import route_lanes

    net = load_network(load().network.net_file).net
    assert [ln.getID() for ln in route_lanes(net, ["W2C", "C2S"], 1, "bicycle")] == ["W2C_1", "C2S_1"]  # bike lane
    # a car keeping lane 2 takes the turn: the permissions are the class's
    assert [ln.getID() for ln in route_lanes(net, ["W2C", "C2S"], 2, "passenger")] == ["W2C_2", "C2S_2"]


DRIVEWAY_CAR = """
name = "car_out"
network = "driveway"
duration_s = 10.0
dt_s = 0.01
controllers = ["hoclf"]

[ego]
route = ["W2M", "M2E"]
lane = 2
depart_pos_m = 10.0
speed_mps = 10.0

[[actors]]
id = "car"
vclass = "passenger"
route = ["D2M", "M2E"]
lane = 0
depart_pos_m = 5.0
speed_mps = 5.0

[[actors.script]]
at_s = 1.0
route = ["M2E", "E2M"]
"""


def test_a_car_leaving_the_driveway_is_where_sumo_puts_it_and_may_turn_from_there(workspace):
    """The driveway's lane leads onto M2E_1 (a bike lane) and M2E_2; SUMO puts a car on M2E_2, from where
    it may U-turn at E. The script's new route is checked from there (it said "keeps its lane M2E_1"), and
    the car's predicted path and an ego leaving the driveway follow M2E_2 too."""
    from cosim import scene

    sc = scenario.load(write(workspace, DRIVEWAY_CAR, "car_out.toml"))
    net = load_network(sc.network.net_file).net
    m2e_2_end = net.getLane("M2E_2").getShape()[-1]
    assert tuple(scene.build(sc).actor_paths["car"][-1]) == m2e_2_end
    out = DRIVEWAY_CAR.replace('route = ["W2M", "M2E"]\nlane = 2', 'route = ["D2M", "M2E"]\nlane = 0')
    out = out.replace("speed_mps = 10.0", "speed_mps = 4.0")  # the driveway's turn: a 3.9 m radius
    ego_out = scenario.load(write(workspace, out.split("[[actors]]")[0], "ego_out.toml"))
    assert tuple(scenario.ego_polyline(net, ego_out)[-1]) == m2e_2_end
