"""SUMO's own outputs agree with cosim's: the ego's speed and acceleration in fcd.xml are the model's, and
every bicyclist of the shipped scenarios moves continuously at the speed SUMO reports."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import NETWORKS, SCENARIOS

from cosim import cli, scenario
from cosim.config import CONTROLLERS
from cosim.sumo_bridge import RunFiles, SumoBridge

SPEED_TOL_MPS = 0.05  # fcd.xml rounds speeds to 0.01 m/s
STEP_SLACK_M = 0.02  # a tick's step may exceed speed x dt by this (fcd.xml rounds positions to 0.01 m)
WINDOW_S = 0.2  # speed from positions: the chord over this window, centred on the tick
WINDOW_TOL_MPS = 0.3


def fcd_tracks(path: Path) -> dict[str, pd.DataFrame]:
    """Each vehicle of a fcd.xml: ``t_s, x_m, y_m`` (front bumper), ``speed_mps, accel_mps2``, by time."""
    rows: dict[str, list[tuple[float, float, float, float, float]]] = {}
    for ts in ET.parse(path).getroot().iter("timestep"):
        t = round(float(ts.get("time")), 6)
        for v in ts.iter("vehicle"):
            rows.setdefault(v.get("id"), []).append(
                (t, float(v.get("x")), float(v.get("y")), float(v.get("speed")), float(v.get("acceleration")))
            )
    cols = ["t_s", "x_m", "y_m", "speed_mps", "accel_mps2"]
    return {vid: pd.DataFrame(r, columns=cols) for vid, r in rows.items()}


@pytest.fixture(scope="module")
def dynamic(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("outputs")
    assert cli.main(["run", str(SCENARIOS / "dynamic_obstacle.toml"), "--out", str(out)]) == 0
    return out / "dynamic_obstacle"


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_fcd_has_the_ego_speed_and_acceleration_of_the_model(dynamic, controller):
    """At every tick, t = 0 included, and through the swerve onto the oncoming lanes."""
    ts = pd.read_csv(dynamic / controller / "timeseries.csv")
    ego = fcd_tracks(dynamic / controller / "fcd.xml")["ego"].set_index("t_s")
    fcd = ego.loc[ts.t_s.round(6)]  # a KeyError if a tick is missing
    assert np.abs(fcd.speed_mps.to_numpy() - ts.ego_v_mps.to_numpy()).max() <= SPEED_TOL_MPS
    # SUMO's acceleration at t is the speed's change over the step that ended at t: the input applied at t - dt
    assert np.abs(fcd.accel_mps2.to_numpy()[1:] - ts.accel_mps2.to_numpy()[:-1]).max() <= SPEED_TOL_MPS


def bicyclists(path: Path) -> list[str]:
    return [a.id for a in scenario.load(path).actors if a.vclass == "bicycle"]


WITH_BICYCLISTS = [p for p in sorted(SCENARIOS.glob("*.toml")) if bicyclists(p)]


def test_the_shipped_scenarios_have_bicyclists_that_turn_and_merge():
    names = {p.stem for p in WITH_BICYCLISTS}
    assert {"fars220", "fars310", "fars310_fast", "dynamic_obstacle"} <= names


@pytest.mark.parametrize("path", WITH_BICYCLISTS, ids=lambda p: p.stem)
def test_bicyclists_move_continuously_at_their_reported_speed(tmp_path, path):
    """No step longer than speed x dt (+ rounding), and the speed from positions is the reported one."""
    dt = scenario.load(path).dt_s
    assert cli.main(["run", str(path), "--controller", "hoclf", "--out", str(tmp_path)]) == 0
    tracks = fcd_tracks(tmp_path / path.stem / "hoclf" / "fcd.xml")
    half = round(0.5 * WINDOW_S / dt)
    for bike in bicyclists(path):
        tr = tracks[bike]
        assert len(tr) > 4 * half and np.allclose(np.diff(tr.t_s), dt)  # in SUMO at every step
        x, y, v = tr.x_m.to_numpy(), tr.y_m.to_numpy(), tr.speed_mps.to_numpy()
        step = np.hypot(np.diff(x), np.diff(y))
        assert (step <= v[1:] * dt + STEP_SLACK_M).all(), f"{bike} jumps at t = {tr.t_s[1 + np.argmax(step)]}"
        chord = np.hypot(x[2 * half :] - x[: -2 * half], y[2 * half :] - y[: -2 * half]) / (2 * half * dt)
        err = np.abs(chord - v[half:-half])
        assert err.max() <= WINDOW_TOL_MPS, f"{bike}: {err.max():.2f} m/s at t = {tr.t_s[half + np.argmax(err)]}"


def test_the_ego_keeps_its_speed_when_it_comes_back_onto_its_lanes(tmp_path):
    """Off the road SUMO takes the given speed; on the step back it keeps last step's speed and
    acceleration, which the bridge restores before the next step (no acceleration spike after it)."""
    dt, a, v0 = 0.01, -2.0, 10.0
    bridge = SumoBridge()
    fcd = tmp_path / "fcd.xml"
    net = str(NETWORKS / "urban_straight" / "urban_straight.net.xml")
    bridge.start(net, dt, 1, RunFiles(str(fcd), str(tmp_path / "log"), None))
    bridge.add_ego(["E0"], 2, 30.0, 4.5, 1.6, v0)
    bridge.insert(30.0, -4.8, 0.0, v0)
    x, v = 30.0, v0
    for k in range(1, 150):  # ticks 50-99 beyond the left edge of E0 (y = 0): off its route's lanes
        v += a * dt
        x += v * dt
        bridge.place_ego(x, 3.0 if 50 <= k < 100 else -4.8, 0.0, v, a)
        bridge.step()
    bridge.close()
    ego = fcd_tracks(fcd)["ego"]
    want = v0 + a * dt * np.arange(150)
    assert np.abs(ego.speed_mps - want).drop([100]).max() <= 0.006  # 100: back on the road, one step late
    assert abs(ego.speed_mps[100] - want[99]) <= 0.006
    # SUMO's acceleration is 0 on the step off the road and stale on the step back; right everywhere else
    assert np.abs(ego.accel_mps2 - a).drop([0, 50, 100]).max() <= 0.006


def test_a_road_user_faster_than_its_lanes_limit_rides_at_its_speed(tmp_path):
    """passing_car's car at 15.4 m/s on Main Street (limit 13.89 m/s): SUMO would refuse its departure
    (and cap its speed at the limit); its type's speed factor lets it ride at its speed, as the ego's does."""
    out = tmp_path / "out"
    args = ["run", str(SCENARIOS / "passing_car.toml"), "--controller", "hoclf", "--out", str(out),
            "--no-figures", "--no-fcd", "--set", "actors.car.speed_mps=15.4"]  # fmt: skip
    assert cli.main(args) == 0
    assert pd.read_csv(out / "summary.csv").status.iloc[0] == "ok"
    car = pd.read_csv(out / "passing_car" / "hoclf" / "actors.csv").query("actor == 'car'")
    assert car.speed_mps.iloc[0] == pytest.approx(15.4) and car.speed_mps.max() == pytest.approx(15.4)


def test_sumo_ssm_device_agrees_with_cosim_ttc_on_a_same_lane_case(workspace):
    """ncap_cbla: the ego closes on a bicyclist ahead in its lane. SUMO's lane-based TTC and cosim's
    footprint-based one measure the same thing there: within 10 % wherever both are defined."""
    from cosim.ssm import read_sumo_ssm

    f = workspace / "scenarios" / "ncap_cbla.toml"
    f.write_text(f.read_text() + "\n[sumo]\nssm_device = true\n")
    out = workspace / "out"
    assert cli.main(["run", str(f), "--controller", "hoclf-hocbf-brake", "--out", str(out)]) == 0
    folder = out / "ncap_cbla" / "hoclf-hocbf-brake"
    sumo = read_sumo_ssm(folder / "ssm.xml")
    ac = pd.read_csv(folder / "actors.csv")
    both = ac[ac.actor == "bike"].merge(sumo[sumo.foe == "bike"], on="t_s", suffixes=("_cosim", "_sumo"))
    both = both[(both.ttc_s_cosim > 0) & (both.ttc_s_sumo > 0)]
    assert len(both) > 300
    rel = (both.ttc_s_cosim - both.ttc_s_sumo).abs() / both.ttc_s_sumo
    assert rel.max() < 0.10


def test_a_standing_ego_stays_in_sumo(workspace):
    """The braking controller stops before the static obstacle and waits there for over 300 s, SUMO's
    default time-to-teleport for a vehicle standing still: it must not vanish from SUMO."""
    src = (workspace / "scenarios" / "static_obstacle.toml").read_text()
    text = "\n".join(
        'duration_s = 320.0' if ln.startswith("duration_s") else 'dt_s = 0.1' if ln.startswith("dt_s")
        else 'controllers = ["hoclf-hocbf-brake"]' if ln.startswith("controllers") else ln
        for ln in src.splitlines()
    )  # fmt: skip
    f = workspace / "scenarios" / "still.toml"
    f.write_text(text + "\n")
    out = workspace / "out"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd"]) == 0
    r = pd.read_csv(out / "still" / "hoclf-hocbf-brake" / "summary.csv").iloc[0]
    assert r.status == "ok" and r.ticks == 3200 and r.end_reason == "duration"
    assert r.min_speed_mps < 1e-6 and not r.collided  # it stood still before the obstacle to the end


def test_the_traci_path_of_gui_runs_gives_the_libsumo_summary(tmp_path):
    """`cosim run --gui` drives sumo-gui through TraCI with the same calls as libsumo. Headless, the same
    path with the `sumo` program must give the same summary as libsumo for fars210 (timing aside)."""
    from cosim import batch, scene

    sc = batch.prepare(SCENARIOS / "fars210.toml")
    sn = scene.build(sc)
    rows = {}
    for client in ("libsumo", "traci"):
        bridge = SumoBridge(client, "sumo")
        out = tmp_path / client
        rows[client] = [batch.execute(sn, c, out, bridge, batch.RunOptions(figures=False)) for c in sc.controllers]
    timing = ["median_solve_us", "median_controller_us"]
    a, b = (pd.DataFrame(rows[c]).drop(columns=timing) for c in ("libsumo", "traci"))
    assert (a.status == "ok").all()
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_replay_puts_every_vehicle_where_fcd_has_it(tmp_path, capsys):
    """cosim replay of fars210: every vehicle, every step, within 0.01 m of the run's fcd.xml."""
    out = tmp_path / "out"
    assert cli.main(["run", str(SCENARIOS / "fars210.toml"), "--controller", "hoclf", "--out", str(out)]) == 0
    folder = out / "fars210" / "hoclf"
    assert cli.main(["replay", str(folder)]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith(f"replayed {folder}: every vehicle within ")
    assert float(line.split("within ")[1].split(" m")[0]) <= 0.01
    assert not list(folder.glob(".*"))  # the replay leaves nothing behind
    assert cli.main(["replay", str(tmp_path)]) == 2  # not a run folder
    err = capsys.readouterr().err
    assert err == f"cosim: error: {tmp_path}: not a run folder (cosim run and batch write one a run: " + (
        "<out>/<scenario>/<controller>/)\n"
    )
    # a road user without rows in actors.csv (it never came within sensing range) gets its class's size
    from cosim import replay

    sizes = replay.read_records(folder).sizes
    assert sizes["bike"] == (1.6, 0.65, "bicycle")  # as SUMO had it
    (folder / "actors.csv").write_text((folder / "actors.csv").read_text().splitlines()[0] + "\n")
    assert replay.read_records(folder).sizes == sizes


DAMAGED_RECORDS = {  # file: (what is written into it, what the one line says)
    "fcd.xml": [("", "ParseError"), ('<fcd-export><timestep time="0.00"><vehicle id="ego" x="1"/>', "ParseError"),
                ('<fcd-export><timestep time="0.00"><vehicle id="ego" x="1" angle="0"/></timestep></fcd-export>',
                 "TypeError"),
                ('<fcd-export><timestep time="1.00"/><timestep time="1.00"/></fcd-export>', "increasing time"),
                ('<fcd-export><timestep time="0.00"><vehicle id="ghost" x="1" y="1" angle="0"/></timestep>'
                 '</fcd-export>',
                 "vehicle 'ghost' is not in scenario.toml"),
                # the replay ran on for 10 min and more with this angle
                ('<fcd-export><timestep time="0.00"><vehicle id="ego" x="1" y="1" angle="1e300"/></timestep>'
                 '</fcd-export>', "angle is beyond +-360 degrees"),
                ('<fcd-export><timestep time="nan"><vehicle id="ego" x="1" y="1" angle="0"/></timestep>'
                 '</fcd-export>', "time is not a finite number")],
    "actors.csv": [("", "EmptyDataError"), ("a,b\n1,2\n", "KeyError: 'kind'"),
                   ("t_s,actor,kind,length_m,width_m\n0,o1,spaceship,1.6,0.65\n",
                    "vClass 'spaceship' is none of bicycle, passenger"),  # SUMO's own error, a traceback
                   ("t_s,actor,kind,length_m,width_m\n0,o1,bicycle,nan,0.65\n", "a size of nan x 0.65 m"),
                   ("t_s,actor,kind,length_m,width_m\n0,o1,bicycle,1.6,0\n", "a size of 1.6 x 0.0 m")],
    "scenario.toml": [("[vehicle]\nwidth_m = -1.0\n", "width_m: expected a positive value"),
                      ("vehicle = 3\n", "AttributeError"), ("", "not the run's scenario file: no network")],
    "provenance.json": [("{}", "KeyError: 'net_file'"), ('{"net_file": "/nowhere/x.net.xml"}', "is no file here"),
                        ("[]", "TypeError")],
    "obstacles.json": [
        ('{"o1": [1, 2]}', "TypeError"), ("[1]", "AttributeError"), ("{bad", "JSONDecodeError"),
        # emptied, or another run's: the replay would leave the scenario's obstacle out, silently
        ("{}", "(obstacles [], but scenario.toml has ['"),
        ('{"other": [[0, 0], [1, 0], [1, 1]]}', "(obstacles ['other'], but scenario.toml has ['"),
    ],
}  # fmt: skip


TRUNCATED_NET = (NETWORKS / "crossroads" / "crossroads.net.xml").read_text()[:3000]


@pytest.mark.parametrize("net, message", [("<net/>", "KeyError: 'version'"), (TRUNCATED_NET, "SAXParseException"),
                                          ('<net version="1.20"/>', "has no edge")])  # fmt: skip
def test_replay_of_a_run_whose_network_is_damaged_names_provenance(tmp_path, capsys, net, message):
    """SUMO crashed (exit 139) on a network without edges and printed its own lines for a truncated one:
    the network is read whole before SUMO starts, and a damaged one is one line, exit 2."""
    out = tmp_path / "out"
    assert cli.main(["run", str(SCENARIOS / "ncap_cbna.toml"), "--controller", "hoclf", "--out", str(out),
                     "--no-figures"]) == 0  # fmt: skip
    folder = out / "ncap_cbna" / "hoclf"
    bad = tmp_path / "bad.net.xml"
    bad.write_text(net)
    record = json.loads((folder / "provenance.json").read_text())
    (folder / "provenance.json").write_text(json.dumps({**record, "net_file": str(bad)}))
    capsys.readouterr()
    assert cli.main(["replay", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {folder / 'provenance.json'}: ") and message in err[0]
    assert not list(folder.glob(".*"))


def test_replay_of_damaged_records_names_the_file(tmp_path, capsys):
    """Every damaged record is one line naming its file, exit 2, before SUMO starts; nothing left behind."""
    out = tmp_path / "out"
    assert cli.main(["run", str(SCENARIOS / "static_obstacle.toml"), "--controller", "hoclf", "--out", str(out)]) == 0
    good = out / "static_obstacle" / "hoclf"
    for name, cases in DAMAGED_RECORDS.items():
        for text, message in cases:
            folder = tmp_path / "damaged"
            shutil.rmtree(folder, ignore_errors=True)
            shutil.copytree(good, folder)
            (folder / name).write_text(text)
            capsys.readouterr()
            assert cli.main(["replay", str(folder)]) == 2, (name, text)
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and err[0].startswith(f"cosim: error: {folder / name}: ") and message in err[0], err
            assert not list(folder.glob(".*"))
    # without obstacles.json a replay would leave the scenario's obstacle out, silently
    (folder / "obstacles.json").unlink()
    capsys.readouterr()
    assert cli.main(["replay", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"cosim: error: {folder}: not a run folder with its records (missing obstacles.json, the "
                   "polygons of the 1 obstacle(s) scenario.toml has)"]  # fmt: skip
