"""Sweeps on real Dask clusters and real SUMO: the same runs.csv locally and on a cluster of separate
processes, variants that `cosim run` reproduces, resumption, kills of the parent and of a worker."""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time
import tomllib
import warnings
from pathlib import Path

import pandas as pd
import psutil
import pytest
from conftest import NETWORKS, ROOT, SCENARIOS

from cosim import cli, sweep_report, tables

TIMING = list(tables.TIMING_COLUMNS)
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}

SPEC = """
description = "NCAP CBNA, shortened: two car speeds x two random bicyclist speeds"
base = "../scenarios/ncap_cbna.toml"
controllers = ["hoclf", "hoclf-hocbf"]
heatmap = ["ego.speed_mps", "actors.bike.speed_mps"]
[grid]
"ego.speed_mps" = [9.0, 11.11]
duration_s = [4.5]
[random]
n = 2
seed = 7
"actors.bike.speed_mps" = { uniform = [3.5, 4.5] }
"""


def _project(root: Path) -> Path:
    shutil.copytree(NETWORKS, root / "networks")
    shutil.copytree(SCENARIOS, root / "scenarios", ignore=shutil.ignore_patterns("sweeps"))
    (root / "sweeps").mkdir()
    (root / "sweeps" / "short.toml").write_text(SPEC)
    return root


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    return _project(tmp_path_factory.mktemp("sweep"))


@pytest.fixture(scope="module")
def local_sweep(project) -> Path:
    out = project / "results" / "local"
    assert cli.main(["sweep", str(project / "sweeps" / "short.toml"), "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A Dask cluster of separate processes: `dask scheduler` and `dask worker ... --nthreads 1`."""
    folder = tmp_path_factory.mktemp("cluster")
    sched_file = folder / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sched = subprocess.Popen(
        [*dask, "--scheduler-file", str(sched_file), "--port", "0", "--host", "127.0.0.1", "--no-dashboard"],
        env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    for _ in range(300):
        if sched_file.exists():
            break
        time.sleep(0.1)
    address = json.loads(sched_file.read_text())["address"]
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--nworkers", "2",
         "--no-dashboard", "--memory-limit", "2GiB"],
        env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    from distributed import Client

    with Client(address, timeout="30s") as c:
        c.wait_for_workers(2, timeout=120)
    yield sched_file
    for p in (worker, sched):
        p.send_signal(signal.SIGINT)
    for p in (worker, sched):
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()


def _runs(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "runs.csv").drop(columns=TIMING)


def test_a_sweep_writes_every_output(local_sweep):
    df = pd.read_csv(local_sweep / "runs.csv")
    assert len(df) == 8 and (df.status == "ok").all()
    assert list(df.variant.unique()) == ["v0000", "v0001", "v0002", "v0003"]
    assert list(df.columns[:5]) == ["variant", "ego.speed_mps", "duration_s", "actors.bike.speed_mps", "controller"]
    assert sorted(p.name for p in (local_sweep / "variants").iterdir()) == [f"v000{i}.toml" for i in range(4)]
    assert not (local_sweep / "runs").exists()  # lean: nothing per run
    assert df.groupby("controller").size().to_dict() == {"hoclf": 4, "hoclf-hocbf": 4}
    # the baseline hits the bicyclist in every variant at the protocol's car speed, the paper's avoids it
    base = df[df.controller == "hoclf"]
    assert base[base["ego.speed_mps"] == 11.11].collided.all()
    assert not df[df.controller == "hoclf-hocbf"].collided.any()
    rates = pd.read_csv(local_sweep / "rates.csv")
    overall = rates[rates.axis == "all"].set_index("controller")
    k = int(base.collided.sum())
    assert overall.loc["hoclf", "collisions"] == k and overall.loc["hoclf", "runs"] == 4
    assert overall.loc["hoclf", "collision_ci_low"] <= k / 4 <= overall.loc["hoclf", "collision_ci_high"]
    assert set(rates[rates.axis == "ego.speed_mps"].value) == {9.0, 11.11}
    md = (local_sweep / "report.md").read_text()
    assert "cosim run" in md and "variants/v000" in md
    assert (local_sweep / "heatmap_hoclf.png").stat().st_size > 0


def test_the_same_runs_on_a_cluster_of_separate_processes(project, local_sweep, cluster):
    out = project / "results" / "cluster"
    spec = str(project / "sweeps" / "short.toml")
    assert cli.main(["sweep", spec, "--out", str(out), "--scheduler", str(cluster), "--quiet"]) == 0
    pd.testing.assert_frame_equal(_runs(local_sweep), _runs(out))


def _same(a, b) -> bool:
    """Equal as written (a one-row CSV reads 9 where a column of many reads 9.0)."""
    try:
        return float(a) == float(b) or (pd.isna(a) and pd.isna(b))
    except (TypeError, ValueError):
        return str(a) == str(b)


def test_cosim_run_of_a_variant_gives_its_row(project, local_sweep, tmp_path):
    df = pd.read_csv(local_sweep / "runs.csv")
    rng = random.Random(3)
    for i in rng.sample(range(len(df)), 5):
        row = df.iloc[i]
        f = local_sweep / "variants" / f"{row.variant}.toml"
        assert cli.main(["run", str(f), "--controller", row.controller, "--out", str(tmp_path), "--no-fcd",
                         "--no-figures"]) == 0  # fmt: skip
        got = pd.read_csv(tmp_path / f"ncap_cbna.{row.variant}" / row.controller / "summary.csv").iloc[0]
        for c in tables.SUMMARY_COLUMNS:
            if c not in TIMING:
                assert _same(got[c], row[c]), (row.variant, c, got[c], row[c])


def test_a_rerun_runs_only_what_is_missing_or_changed(project, local_sweep, capsys):
    spec = project / "sweeps" / "short.toml"
    assert cli.main(["sweep", str(spec), "--out", str(local_sweep), "--quiet"]) == 0
    assert "(0 now, 8 from before)" in capsys.readouterr().out
    changed = project / "sweeps" / "changed.toml"
    changed.write_text(SPEC.replace("[9.0, 11.11]", "[9.0, 11.5]"))
    out = project / "results" / "changed"
    shutil.copytree(local_sweep, out)
    # the copy is still short.toml's folder: another sweep file there would replace its runs.csv and
    # delete its variant files, so it is refused and nothing changes
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert cli.main(["sweep", str(changed), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {out}: the folder of the sweep {spec}"), err
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    (out / "sweep.json").unlink()  # as the message says: the folder becomes changed.toml's
    assert cli.main(["sweep", str(changed), "--out", str(out), "--quiet"]) == 0
    assert "(4 now, 4 from before)" in capsys.readouterr().out  # the variants at 11.5 m/s, both controllers
    df = pd.read_csv(out / "runs.csv")
    assert len(df) == 8 and set(df["ego.speed_mps"]) == {9.0, 11.5}


def test_a_rerun_runs_again_a_row_whose_status_is_not_final(project, local_sweep, capsys):
    """A row of runs.csv whose status is neither ok nor error (emptied by hand, a timeout, a dead worker,
    an interruption) is run again; an error is final (its input is at fault) and kept."""
    out = project / "results" / "edited"
    shutil.copytree(local_sweep, out)
    df = pd.read_csv(out / "runs.csv", keep_default_na=False)
    again = ["", "timeout: still running", "worker died: its process ended", "interrupted"]
    df.loc[1:4, "status"] = again
    df.loc[5, "status"] = "error: kept as it is"
    df.to_csv(out / "runs.csv", index=False)
    # exit 1: the kept error row is a failed run of the sweep
    assert cli.main(["sweep", str(project / "sweeps" / "short.toml"), "--out", str(out), "--quiet"]) == 1
    assert "(4 now, 4 from before)" in capsys.readouterr().out
    status = pd.read_csv(out / "runs.csv").status
    assert status[5] == "error: kept as it is" and (status.drop(index=5) == "ok").all()


def test_check_accepts_a_sweep_and_rejects_bad_ones(project, capsys):
    spec = project / "sweeps" / "short.toml"
    assert cli.main(["check", str(spec)]) == 0
    assert "4 variants" in capsys.readouterr().out
    cases = {
        "bogus = 1\n": "bogus: unknown key",
        '[grid]\n"actors.bik.speed_mps" = [3.0]\n': "grid.actors.bik.speed_mps: no actor 'bik'",
        '[grid]\n"ego.speed_mps" = [60.0]\n': "v0000 (ego.speed_mps = 60.0): ego.speed_mps: expected at least 0.5",
        # the draw would replace the grid's value
        '[grid]\n"ego.speed_mps" = [5.0]\n[random]\nn = 2\n"ego.speed_mps" = { uniform = [4.0, 6.0] }\n': (
            "random.ego.speed_mps: also an axis of [grid]"
        ),
        '[grid]\n"ego.speed_mps" = { start = 5.0, stop = 1.0, step = 1.0 }\n': "grid.ego.speed_mps: expected step > 0",
        '[random]\nn = 2\n"gains.cbf_a3" = { gamma = [1, 2] }\n': "random.gains.cbf_a3: expected one of",
        'heatmap = ["ego.speed_mps", "x"]\n[grid]\n"ego.speed_mps" = [5.0]\n': "heatmap[1]: 'x' is not an axis",
        'heatmap = ["ego.speed_mps", "ego.speed_mps"]\n[grid]\n"ego.speed_mps" = [5.0]\n': "is also heatmap[0]",
        # spans and widths beyond a float, values no variant file can hold, file names the OS refuses
        '[grid]\n"ego.speed_mps" = { start = -1e308, stop = 1e308, step = 1.0 }\n': "more than 100000 values",
        '[grid]\n"ego.speed_mps" = { start = 1.0, stop = 2.0, step = 5e-324 }\n': "more than 100000 values",
        '[grid]\n"ego.speed_mps" = [1979-05-27]\n': "grid.ego.speed_mps[0]: not a scenario value",
        '[random]\nn = 2\n"ego.speed_mps" = { choice = [07:32:00] }\n': "choice[0]: not a scenario value",
        '[random]\nn = 2\n"ego.speed_mps" = { uniform = [-1e308, 1e308] }\n': "uniform: the width b - a overflows",
        # what the sweep sets in every variant itself, and axes of which one holds the other
        '[grid]\n"name" = ["a", "b"]\n': "grid.name: the sweep names and describes each variant itself",
        'controllers = ["hoclf"]\n[grid]\n"controllers" = [["hoclf-hocbf"]]\n': (
            "grid.controllers: the sweep file's controllers replace it in every variant"
        ),
        '[grid]\n"ego" = [{ speed_mps = 8.0 }]\n[random]\nn = 2\n"ego.speed_mps" = { uniform = [4.0, 6.0] }\n': (
            "random.ego.speed_mps: lies in grid.ego"
        ),
        '[grid]\n"ego.speed_mps" = [5.0]\n"ego" = [{ speed_mps = 8.0 }]\n': "grid.ego: lies in grid.ego.speed_mps",
    }
    for i, (text, message) in enumerate(cases.items()):
        bad = project / "sweeps" / f"bad{i}.toml"
        bad.write_text('base = "../scenarios/ncap_cbna.toml"\n' + text)
        assert cli.main(["check", str(bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(bad) in err[0] and message in err[0], err
    # a check that only a scene makes: the bicyclist of this variant rides west on the far side, never
    # crossing the ego's path, so its ego_time_to_conflict_s step could never fire
    bad = project / "sweeps" / "no_crossing.toml"
    bad.write_text('base = "../scenarios/fars310.toml"\n[grid]\n"actors.bike.route" = [["E2M", "M2W"]]\n'
                   '"actors.bike.lane" = [1]\n')  # fmt: skip
    assert cli.main(["check", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{bad}: variant v0000 (" in err[0], err
    assert "actors[0].script: actor bike: its route never crosses the ego's reference path" in err[0], err
    for i, (base, message) in enumerate({"x" * 5000: "not a usable file name", "a\\u0000b": "embedded null"}.items()):
        bad = project / "sweeps" / f"bad_base{i}.toml"
        bad.write_text(f'base = "{base}"\n')
        assert cli.main(["sweep", str(bad), "--out", str(project / "results" / "never")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{bad}: base: " in err[0] and message in err[0], err
    assert not (project / "results" / "never").exists()


def test_a_scenario_and_a_sweep_file_each_name_the_other_command(project, capsys):
    scenario_file, sweep_file = project / "scenarios" / "ncap_cbna.toml", project / "sweeps" / "short.toml"
    for command, path, message in [
        (["run", str(sweep_file)], sweep_file, "a sweep file (it has a base), not a scenario file: cosim sweep"),
        (["sweep", str(scenario_file)], scenario_file, "a scenario file (it has a network), not a sweep file"),
    ]:
        assert cli.main([*command, "--out", str(project / "results" / "never")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"cosim: error: {path}: {message}"), err
    assert not (project / "results" / "never").exists()


def test_set_goes_into_every_variant_file(project, capsys):
    """``cosim sweep --set``: the base with the override, then the variants' values; a variant file
    alone reproduces the run, so the override is in it (and in its hash: a rerun without it runs again)."""
    from cosim import scenario, sweep

    spec = sweep.load_spec(project / "sweeps" / "short.toml")
    out = project / "results" / "discs"
    plain = sweep.plan(spec, out)
    discs = sweep.plan(spec, out, (("gains.barrier_shape", "discs"),))
    assert [v.id for v in discs.variants] == [v.id for v in plain.variants]
    for vid, path in discs.files.items():
        sc = scenario.from_raw(tomllib.loads(discs.texts[vid]), path)
        assert sc.gains.barrier_shape == "discs" and "--set gains.barrier_shape" in sc.description
        assert discs.sha[vid] != plain.sha[vid]
    bad = ["sweep", str(project / "sweeps" / "short.toml"), "--out", str(out), "--set", "gains.bogus=1"]
    assert cli.main(bad) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gains.bogus" in err[0], err
    assert not out.exists()  # nothing half-written
    # a path the sweep varies (or one inside or around it): each variant's value would replace the --set
    for path, axis in [("ego.speed_mps", "grid.ego.speed_mps"), ("actors.bike", "random.actors.bike.speed_mps")]:
        assert cli.main([*bad[:4], "--set", f"{path}=10"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"cosim: error: {spec.path}: {axis}: the sweep varies it"), err
        assert f"--set {path}" in err[0] and not out.exists()
    # the sweep file's controllers replace the base's in every variant: a --set of them would do nothing
    assert cli.main([*bad[:4], "--set", 'controllers=["hoclf-hocbf-brake"]']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {spec.path}: controllers: the sweep file lists"), err


def test_wilson_interval():
    assert sweep_report.wilson(0, 6) == (0.0, pytest.approx(0.390, abs=1e-3))
    assert sweep_report.wilson(2, 6) == (pytest.approx(0.0968, abs=1e-4), pytest.approx(0.7000, abs=1e-4))
    assert sweep_report.wilson(5, 5)[1] == 1.0 and all(map(math.isnan, sweep_report.wilson(0, 0)))


def test_rates_tell_relaxed_while_moving_and_stopped_at_the_end_apart():
    # four finished runs and a failed one: relaxed only while standing, relaxed while moving, stopped at
    # the end for 1 s (counted) and for 0.99 s (not), every other flag never set
    nan = math.nan
    rows = [dict(relaxed_ticks=r, relaxed_standing_ticks=s, final_standing_s=f, status="ok") for r, s, f in
            ((76, 76, 0.0), (30, 12, 0.0), (0, 0, 1.0), (0, 0, 0.99))]  # fmt: skip
    rows.append(dict(relaxed_ticks=nan, relaxed_standing_ticks=nan, final_standing_s=nan, status="error: x"))
    df = pd.DataFrame(rows).assign(controller="c", collided=False, min_gap_m=1.0, fallback_ticks=0,
                                   offroad_ticks=0, oncoming_ticks=0)  # fmt: skip
    r = sweep_report.rates(df, []).iloc[0]
    assert (r.runs, r.failed, r.relaxed_rate, r.relaxed_moving_rate, r.stopped_at_end_rate) == (4, 1, 0.5, 0.25, 0.25)
    assert r.fallback_rate == r.offroad_rate == r.oncoming_rate == 0.0
    # gaps that are no number (an edited runs.csv: "inf", "x") are left out of the gap quantiles, quietly
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = sweep_report.rates(df.assign(min_gap_m=[1.0, math.inf, "x", 3.0, nan]), []).iloc[0]
    assert (r.min_gap_p05, r.min_gap_p50, r.min_gap_p95) == pytest.approx((1.1, 2.0, 2.9))


def test_a_range_includes_its_stop_and_worst_lists_collisions_first():
    from cosim import sweep

    assert sweep._range(Path("s.toml"), "grid.x", {"start": 4.6, "stop": 6.2, "step": 0.4}) == (4.6, 5.0, 5.4, 5.8, 6.2)
    df = pd.DataFrame({"variant": ["v0", "v1", "v2"], "controller": "c", "status": "ok",
                       "collided": [False, True, False], "min_gap_m": [0.5, 0.0, 0.1]})  # fmt: skip
    assert list(sweep_report.worst(df, "c").variant) == ["v1", "v2", "v0"]


def test_each_grid_point_draws_its_own_random_values(tmp_path):
    """A variant's random draws come from (seed, grid point, draw index): they differ between grid points,
    and a variant keeps its draw when n grows (the first draws of a larger sweep are the smaller's)."""
    from cosim import sweep

    def spec(n: int) -> sweep.Spec:
        f = tmp_path / f"n{n}.toml"
        draw = '"actors.bike.speed_mps" = { uniform = [3.0, 5.0] }'
        grid = '[grid]\n"ego.speed_mps" = [10.0, 11.0]'
        f.write_text(f'base = "{SCENARIOS / "ncap_cbna.toml"}"\n{grid}\n[random]\nn = {n}\nseed = 3\n{draw}\n')
        return sweep.load_spec(f)

    small, large = sweep.variants(spec(2)), sweep.variants(spec(3))
    draws = {v.id: dict(v.values)["actors.bike.speed_mps"] for v in small}
    assert len(set(draws.values())) == 4  # two grid points x two draws, all different
    first_point = [dict(v.values)["actors.bike.speed_mps"] for v in large if v.grid_index == 0]
    assert first_point[:2] == [draws["v0000"], draws["v0001"]]


def test_a_heatmap_cell_is_the_smallest_gap_of_its_runs():
    df = pd.DataFrame({"controller": "c", "status": "ok", "collided": [False, False, True, False],
                       "min_gap_m": [0.5, 2.0, 0.0, 3.0], "x": [1, 1, 2, 2], "y": [0.5, 0.5, 0.5, 0.5]})  # fmt: skip
    fig = sweep_report.heatmap_figure(df, "c", "x", "y")
    try:
        assert fig.axes[0].images[0].get_array().tolist() == [[0.5, 0.0]]
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_each_rate_counts_its_own_flag():
    """oncoming, off-road and fallback rates each from their own column (here all different)."""
    df = pd.DataFrame({"controller": "c", "status": "ok", "collided": False, "min_gap_m": 1.0,
                       "relaxed_ticks": 0, "relaxed_standing_ticks": 0, "final_standing_s": 0.0,
                       "oncoming_ticks": [3, 0, 0, 0], "offroad_ticks": [1, 1, 0, 0],
                       "fallback_ticks": [2, 2, 2, 0]})  # fmt: skip
    r = sweep_report.rates(df, []).iloc[0]
    assert (r.oncoming_rate, r.offroad_rate, r.fallback_rate) == (0.25, 0.5, 0.75)


def test_a_failed_runs_row_says_nothing_of_a_collision():
    assert tables.SummaryRow.failed("s", "c", "boom").collided == ""


def _as_from_a_terminal() -> None:
    # a shell starts background jobs with SIGINT ignored, and Python then never raises KeyboardInterrupt:
    # give the sweep the disposition it has when started from a terminal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sweep_process(spec: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "cosim.cli", "sweep", str(spec), "--out", str(out), "--quiet", "--workers", "2", *extra],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_as_from_a_terminal,
    )  # fmt: skip


def _wait_for(predicate, timeout_s: float = 120.0) -> None:
    end = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < end, "timed out waiting"
        time.sleep(0.05)


def _rows(out: Path) -> int:
    try:
        return len(pd.read_csv(out / "runs.csv"))
    except (FileNotFoundError, pd.errors.EmptyDataError):
        return 0


LONG_SPEC = SPEC.replace("n = 2", "n = 4")  # 16 runs: long enough to be killed midway


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_sweep_killed_midway_and_rerun_has_every_run_once(project, sig):
    spec = project / "sweeps" / "long.toml"
    spec.write_text(LONG_SPEC)
    out = project / "results" / f"killed-{sig.name}"  # inside the project: the variants find its networks/
    p = _sweep_process(spec, out)
    _wait_for(lambda: _rows(out) > 0 or p.poll() is not None)
    assert p.poll() is None, p.communicate()
    kids = psutil.Process(p.pid).children(recursive=True)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert p.returncode == 130 and "interrupted" in err
        df = pd.read_csv(out / "runs.csv")
        assert len(df) == 16 and (df.status == "interrupted").any() and (df.status == "ok").any()
    else:
        assert p.returncode == -signal.SIGKILL
    _wait_for(lambda: not any(k.is_running() and k.status() != psutil.STATUS_ZOMBIE for k in kids), 30)
    p = _sweep_process(spec, out)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    df = pd.read_csv(out / "runs.csv")
    assert len(df) == 16 and (df.status == "ok").all()
    assert not df.duplicated(["variant", "controller"]).any()
    assert not list(out.rglob("*.part"))


def test_a_worker_killed_during_a_run_is_that_runs_row(project):
    spec = project / "sweeps" / "long.toml"
    spec.write_text(LONG_SPEC)
    out = project / "results" / "worker-killed"
    p = _sweep_process(spec, out)
    parts: list[Path] = []

    def running() -> bool:  # a run in progress: SUMO's log is open under its worker's pid
        parts[:] = list(out.glob("runs/*/*/.sumo.log.*.part"))
        return bool(parts) or p.poll() is not None

    _wait_for(running)
    assert p.poll() is None, p.communicate()
    pid = int(parts[0].name.split(".")[-2])
    victim = parts[0].parent
    os.kill(pid, signal.SIGKILL)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 1, err
    df = pd.read_csv(out / "runs.csv")
    dead = df[df.status.str.startswith("worker died")]
    assert len(dead) == 1 and (df.status == "ok").sum() == 15
    assert f"ncap_cbna.{dead.variant.iloc[0]}" == victim.parent.name and dead.controller.iloc[0] == victim.name
    assert (victim / "sumo.log").exists() and not list(out.rglob("*.part"))


def test_an_axis_of_lists_is_one_value_per_list(project, capsys):
    """A grid axis whose values are lists (a route) or random choices of them: each list is one value of the
    axis, in runs.csv as its TOML text, in rates.csv and the heatmap as such; a rerun reads the rows back
    and runs nothing again (the lists made rates.csv's grouping fail after every run was done). The rerun
    removes a variant file of an earlier sweep into the folder, and leaves a file of the user's there."""
    spec = project / "sweeps" / "routes.toml"
    spec.write_text("""
base = "../scenarios/ncap_cbna.toml"
controllers = ["hoclf"]
heatmap = ["ego.route", "ego.speed_mps"]
[grid]
"ego.route" = [["W2C", "C2E"]]
"ego.speed_mps" = [10.0, 11.11]
duration_s = [4.5]
""")
    out = project / "results" / "routes"
    for ran in (2, 0):
        assert cli.main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "1"]) == 0
        if ran:  # a rerun removes the variant files the sweep no longer has, and only those
            (out / "variants" / "v0099.toml").write_text("# of an earlier, larger sweep\n")
            (out / "variants" / "vehicle_notes.toml").write_text("# the user's own\n")
        assert capsys.readouterr().out.startswith(f"2 runs ({ran} now, {2 - ran} from before), 2 ok")
        runs = pd.read_csv(out / "runs.csv")
        assert list(runs["ego.route"]) == ['["W2C", "C2E"]'] * 2
        rates = pd.read_csv(out / "rates.csv", keep_default_na=False)
        assert rates[rates.axis == "ego.route"][["value", "runs"]].values.tolist() == [['["W2C", "C2E"]', 2]]
        assert (out / "heatmap_hoclf.png").exists()
    assert sorted(f.name for f in (out / "variants").iterdir()) == ["v0000.toml", "v0001.toml", "vehicle_notes.toml"]


def test_a_sweep_outside_the_project_finds_the_base_scenarios_network(project, tmp_path, monkeypatch, capsys):
    """A sweep file anywhere, its base a scenario of the project, its --out outside the project, run from a
    folder with no networks/: the variants are written outside the project, and each finds the base's
    network (before, every variant failed: no network folder above it or in ./networks)."""
    elsewhere = tmp_path / "notes"
    elsewhere.mkdir()
    spec = elsewhere / "speeds.toml"
    spec.write_text(f"""
base = "{project / "scenarios" / "ncap_cbna.toml"}"
controllers = ["hoclf"]
[grid]
"ego.speed_mps" = [10.0, 11.11]
duration_s = [4.5]
""")
    monkeypatch.chdir(elsewhere)
    out = tmp_path / "out"
    assert cli.main(["check", str(spec)]) == 0
    assert capsys.readouterr().out.startswith(f"ok     {spec} (a sweep: 2 variants)")
    for ran in (2, 0):
        assert cli.main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "1"]) == 0
        assert capsys.readouterr().out.startswith(f"2 runs ({ran} now, {2 - ran} from before), 2 ok")
    runs = pd.read_csv(out / "runs.csv")
    assert list(runs.status) == ["ok", "ok"] and sorted((out / "variants").iterdir())


def test_swept_values_are_written_exactly_and_a_rerun_keeps_them(project, capsys):
    """Two speeds 1e-7 m/s apart and a drawn bicyclist speed (6 decimals): runs.csv, rates.csv and report.md
    hold each as the variant file has it (%.6g wrote 8 for both speeds and 4.805 for 4.805003), and a rerun,
    which keeps the earlier rows, gives the same files, the wall time aside (it read the rounded values back:
    one speed of 2 runs)."""
    spec = project / "sweeps" / "close.toml"
    spec.write_text("""
base = "../scenarios/ncap_cbna.toml"
controllers = ["hoclf"]
[grid]
"ego.speed_mps" = [8.0000001, 8.0000002]
duration_s = [4.5]
[random]
n = 1
seed = 3
"actors.bike.speed_mps" = { uniform = [4.0, 5.0] }
""")
    out = project / "results" / "close"
    files = {}
    for ran in (2, 0):
        assert cli.main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "1"]) == 0
        assert capsys.readouterr().out.startswith(f"2 runs ({ran} now, {2 - ran} from before), 2 ok")
        md = [line for line in (out / "report.md").read_text().splitlines() if "wall time" not in line]
        files[ran] = [(out / "runs.csv").read_text(), (out / "rates.csv").read_text(), "\n".join(md)]
    assert files[2] == files[0]
    runs = pd.read_csv(out / "runs.csv")
    assert list(runs["ego.speed_mps"]) == [8.0000001, 8.0000002]
    variant_files = [tomllib.loads((out / "variants" / f"{v}.toml").read_text()) for v in runs.variant]
    drawn = [v["actors"][0]["speed_mps"] for v in variant_files]
    assert list(runs["actors.bike.speed_mps"]) == drawn and all(round(d, 3) != d for d in drawn)
    rates = pd.read_csv(out / "rates.csv")
    assert sorted(rates[rates.axis == "ego.speed_mps"].value.astype(float)) == [8.0000001, 8.0000002]
    assert "| 8.0000001 |" in files[0][2] and "| 8.0000002 |" in files[0][2]


def test_a_local_cluster_starts_no_more_workers_than_runs(project, capsys):
    """One run with --workers 2: one local worker starts (another would only cost its start and about 250
    MB), and the report says so in the singular."""
    spec = project / "sweeps" / "single.toml"
    spec.write_text('base = "../scenarios/ncap_cbna.toml"\ncontrollers = ["hoclf"]\n[grid]\nduration_s = [4.5]\n')
    out = project / "results" / "single"
    assert cli.main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "2"]) == 0
    assert capsys.readouterr().out.splitlines()[0].endswith(" on 1 worker)")
    assert "s wall time on 1 worker." in (out / "report.md").read_text()
