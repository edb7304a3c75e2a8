"""End to end through real SUMO and real PIQP: the paper's four controller experiments (section 3)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd
import pytest
from conftest import SCENARIOS

from cosim import cli
from cosim.config import VehicleParams

PAPER = ["path_tracking", "static_obstacle", "static_obstacles_goal", "dynamic_obstacle"]


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("results")
    files = [str(SCENARIOS / f"{n}.toml") for n in PAPER]
    assert cli.main(["batch", *files, "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    return out


def summary(results: Path, scenario: str, controller: str) -> pd.Series:
    df = pd.read_csv(results / "summary.csv")
    row = df[(df.scenario == scenario) & (df.controller == controller)]
    assert len(row) == 1
    return row.iloc[0]


def test_every_run_writes_its_files(results):
    df = pd.read_csv(results / "summary.csv")
    assert (df.status == "ok").all()
    for _, r in df.iterrows():
        folder = results / r.scenario / r.controller
        for name in ("timeseries.csv", "actors.csv", "summary.csv", "fcd.xml", "trajectory.png", "distance.png"):
            assert (folder / name).stat().st_size > 0, folder / name
        assert not list(folder.glob(".*.part"))
    ts = pd.read_csv(results / "dynamic_obstacle" / "hoclf-hocbf" / "timeseries.csv")
    for col in (
        "t_s",
        "ego_x_m",
        "ego_y_m",
        "ego_cx_m",
        "ego_cy_m",
        "ego_psi_rad",
        "ego_beta_rad",
        "ego_r_radps",
        "ego_v_mps",
        "steer_rad",
        "slack",
        "lateral_error_m",
        "goal_distance_m",
        "qp_status",
        "solve_us",
    ):
        assert col in ts.columns
    ac = pd.read_csv(results / "dynamic_obstacle" / "hoclf-hocbf" / "actors.csv")
    for col in (
        "t_s",
        "actor",
        "kind",
        "x_m",
        "y_m",
        "heading_rad",
        "length_m",
        "width_m",
        "speed_mps",
        "center_distance_m",
        "gap_m",
        "h",
    ):
        assert col in ac.columns


def test_path_tracking_error(results):
    r = summary(results, "path_tracking", "hoclf")
    assert r.max_lateral_error_m <= 0.05
    assert r.qp_failed_ticks == 0


def test_static_obstacle_baseline_hits_and_barrier_avoids(results):
    base, safe = summary(results, "static_obstacle", "hoclf"), summary(results, "static_obstacle", "hoclf-hocbf")
    assert bool(base.collided) and base.min_gap_m == 0.0
    assert not bool(safe.collided) and safe.min_gap_m > 0.0
    assert safe.final_lateral_error_m <= 0.2  # back on its path


def test_goal_reached_past_three_obstacles(results):
    r = summary(results, "static_obstacles_goal", "hoclf-hocbf")
    assert r.end_reason == "goal" and r.final_goal_distance_m <= 1.0
    assert not bool(r.collided)
    ac = pd.read_csv(results / "static_obstacles_goal" / "hoclf-hocbf" / "actors.csv")
    assert sorted(ac.actor.unique()) == ["o1", "o2", "o3"]  # the bridge read all three SUMO polygons


def test_dynamic_obstacle(results):
    base, safe = summary(results, "dynamic_obstacle", "hoclf"), summary(results, "dynamic_obstacle", "hoclf-hocbf")
    assert bool(base.collided)
    assert safe.min_center_distance_m >= 2.0 and not bool(safe.collided)


@pytest.mark.parametrize("scenario", PAPER[1:])
def test_barrier_is_nonnegative_at_every_solved_tick(results, scenario):
    folder = results / scenario / "hoclf-hocbf"
    ts = pd.read_csv(folder / "timeseries.csv")
    ac = pd.read_csv(folder / "actors.csv")
    solved = ts.loc[ts.qp_status == "solved", "t_s"]
    h = ac.loc[ac.t_s.isin(solved), "h"]
    assert len(h) > 0 and (h >= 0).all()
    # h >= 0 keeps the centres a barrier radius apart, and the radius covers both footprints
    assert (ac.loc[ac.t_s.isin(solved), "gap_m"] > 0).all()


def fcd_positions(path: Path) -> dict[tuple[float, str], tuple[float, float, float]]:
    out = {}
    for ts in ET.parse(path).getroot().iter("timestep"):
        t = float(ts.get("time"))
        for v in ts.iter("vehicle"):
            out[(round(t, 6), v.get("id"))] = (float(v.get("x")), float(v.get("y")), float(v.get("angle")))
    return out


def test_positions_match_sumo_fcd_output(results):
    """actors.csv (footprint centres) and the ego's state agree with SUMO's own FCD (front bumpers)."""
    folder = results / "dynamic_obstacle" / "hoclf-hocbf"
    fcd = fcd_positions(folder / "fcd.xml")
    ac = pd.read_csv(folder / "actors.csv")
    for r in ac.itertuples():
        fx, fy, ang = fcd[(round(r.t_s, 6), r.actor)]
        yaw = math.radians(90 - ang)
        cx, cy = fx - 0.5 * r.length_m * math.cos(yaw), fy - 0.5 * r.length_m * math.sin(yaw)
        assert math.hypot(cx - r.x_m, cy - r.y_m) < 0.02  # FCD rounds to 0.01 m
    p = VehicleParams()
    ts = pd.read_csv(folder / "timeseries.csv")
    for r in ts.itertuples():
        fx, fy, _ = fcd[(round(r.t_s, 6), "ego")]
        ex = r.ego_x_m + p.cg_to_front_m * math.cos(r.ego_psi_rad)
        ey = r.ego_y_m + p.cg_to_front_m * math.sin(r.ego_psi_rad)
        assert math.hypot(fx - ex, fy - ey) < 0.02


def test_every_run_says_what_produced_it(results):
    import json

    from cosim.network import load_network

    folder = results / "dynamic_obstacle" / "hoclf-hocbf"
    info = json.loads((folder / "provenance.json").read_text())
    assert info["controller"] == "hoclf-hocbf" and info["scenario"] == "dynamic_obstacle"
    assert info["sumo"].startswith("SUMO 1.28")
    assert info["versions"]["piqp"] and info["versions"]["python"]
    assert info["net_sha256"] == load_network(info["net_file"]).sha256
    assert (folder / "scenario.toml").read_bytes() == (SCENARIOS / "dynamic_obstacle.toml").read_bytes()


def test_a_last_resort_tick_counts_as_fallback_not_as_relaxed():
    """The summary's QP counts of a run whose ticks are marked as the loop marks them: a relaxed QP applied
    (``relaxed``), the last resort (``relaxed`` and ``fallback``: no QP solution applied). Every failed
    tick counts once: qp_failed = relaxed + fallback (no shipped run has a last-resort tick to show it)."""
    import tempfile

    from cosim import batch, metrics, scene, simulate
    from cosim.sumo_bridge import RunFiles, SumoBridge

    sc = batch.prepare(SCENARIOS / "ncap_cbna.toml")
    with tempfile.TemporaryDirectory() as tmp:
        files = RunFiles(None, str(Path(tmp) / "log"), str(Path(tmp) / "rou"))
        rec = simulate.run(scene.build(sc), "hoclf-hocbf", SumoBridge(), files)
    tab = metrics.tables(rec)
    ts = tab.timeseries.copy()
    ts.loc[:9, ["qp_status", "relaxed", "fallback"]] = ["relaxed", True, False]  # ticks 0-9
    ts.loc[10:14, ["qp_status", "relaxed", "fallback"]] = ["max_iter", True, True]  # ticks 10-14
    ts.loc[15:, ["qp_status", "relaxed", "fallback"]] = ["solved", False, False]
    row = metrics.summarize(rec, tab._replace(timeseries=ts))
    assert (row["relaxed_ticks"], row["fallback_ticks"], row["qp_failed_ticks"]) == (10, 5, 15)
    assert row["qp_status_counts"] == f"solved={len(ts) - 15} relaxed=10 max_iter=5"


def test_path_trackings_reference_changes_lanes_where_its_file_says():
    """path_tracking: from lane 2 (y = -4.8) to lane 3 (y = -1.6) of E0, starting 50 m along it over 40 m:
    the reference is on lane 2 up to x = 50, halfway (y = -3.2) at x = 70 (the quintic blend's middle),
    on lane 3 from x = 90."""
    import numpy as np

    from cosim import batch, scene

    sn = scene.build(batch.prepare(SCENARIOS / "path_tracking.toml"))
    lc = sn.scenario.reference.lane_change
    assert (lc.start_m, lc.length_m, lc.to_lane) == (50.0, 40.0, 3)
    x, y = sn.path.points[:, 0], sn.path.points[:, 1]
    assert np.interp(70.0, x, y) == pytest.approx(-3.2, abs=0.01)
    assert np.allclose(y[x <= 50.0], -4.8) and np.allclose(y[x >= 90.0], -1.6)
