"""FARS 210 / 220 / 310 end to end through SUMO: the baseline hits the bicyclist, the HOCBF does not."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
from conftest import SCENARIOS
from test_simulate import fcd_positions

from cosim import cli

FARS = ["fars210", "fars220", "fars310"]


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fars")
    files = [str(SCENARIOS / f"{n}.toml") for n in FARS]
    assert cli.main(["batch", *files, "--out", str(out), "--jobs", "2", "--quiet"]) == 0
    return out


@pytest.mark.parametrize("name", FARS)
def test_baseline_collides_with_the_bicyclist(results, name):
    r = pd.read_csv(results / name / "hoclf" / "summary.csv").iloc[0]
    assert bool(r.collided) and r.closest_actor == "bike" and r.min_gap_m == 0.0


@pytest.mark.parametrize("name", FARS)
def test_barrier_controller_avoids_and_returns(results, name):
    r = pd.read_csv(results / name / "hoclf-hocbf" / "summary.csv").iloc[0]
    assert not bool(r.collided) and r.min_gap_m > 0.0
    assert r.final_lateral_error_m <= 0.25  # back near its path after passing
    ac = pd.read_csv(results / name / "hoclf-hocbf" / "actors.csv")
    ts = pd.read_csv(results / name / "hoclf-hocbf" / "timeseries.csv")
    solved = ts.loc[ts.qp_status == "solved", "t_s"]
    assert (ac.loc[ac.t_s.isin(solved), "h"] >= 0).all()


def test_more_than_one_actor_at_once(results):
    ac = pd.read_csv(results / "fars220" / "hoclf-hocbf" / "actors.csv")
    assert set(ac.actor) == {"bike", "car"}
    both = ac.groupby("t_s").actor.nunique()
    assert (both == 2).sum() > 100  # barriers for both in the same QP over many ticks


def test_scripted_manoeuvres_happen_in_sumo(results):
    # FARS 220: the bicyclist leaves the bike lane (y = -7.15) for the car lane (y = -4.8) on its script
    ac = pd.read_csv(results / "fars220" / "hoclf" / "actors.csv")
    bike = ac[ac.actor == "bike"]
    assert bike.y_m.iloc[0] < -6.5 and bike.y_m.iloc[-1] > -5.5
    # FARS 310: the bicyclist waits, then rides out of the driveway
    ac = pd.read_csv(results / "fars310" / "hoclf" / "actors.csv")
    bike = ac[ac.actor == "bike"]
    assert bike.speed_mps.iloc[0] < 0.1 and bike.speed_mps.max() > 4.5


@pytest.mark.parametrize("name", FARS)
def test_bicyclist_positions_match_fcd(results, name):
    folder = results / name / "hoclf-hocbf"
    fcd = fcd_positions(folder / "fcd.xml")
    ac = pd.read_csv(folder / "actors.csv")
    ac = ac[ac.actor == "bike"]
    assert len(ac) > 50
    for r in ac.itertuples():
        fx, fy, ang = fcd[(round(r.t_s, 6), r.actor)]
        yaw = math.radians(90 - ang)
        assert (
            math.hypot(fx - 0.5 * r.length_m * math.cos(yaw) - r.x_m, fy - 0.5 * r.length_m * math.sin(yaw) - r.y_m)
            < 0.02
        )


def test_report_on_a_results_folder(results, capsys):
    assert cli.main(["report", str(results)]) == 0
    out = capsys.readouterr().out
    assert "== fars210" in out and "hoclf-hocbf" in out
    md = (results / "report.md").read_text()
    assert (results / "comparison.png").stat().st_size > 0
    for name in FARS:
        assert f"## {name}" in md and f"({name}/hoclf-hocbf/trajectory.png)" in md
    # the summary itself names its folder; another file is no folder
    assert cli.main(["report", str(results / "summary.csv")]) == 0
    again = capsys.readouterr().out
    assert again == out and (results / "report.md").read_text() == md
    assert cli.main(["report", str(results / "report.md")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    why = "not a folder (give the results folder that holds summary.csv)"
    assert err == [f"cosim: error: {results / 'report.md'}: {why}"]


def test_report_without_results_is_an_input_error(tmp_path, capsys):
    assert cli.main(["report", str(tmp_path)]) == 2
    assert "no summary.csv" in capsys.readouterr().err
