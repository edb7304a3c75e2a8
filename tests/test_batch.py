"""Batches: worker processes, stable and job-count independent summaries, failures isolated."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import time
import tomllib
from pathlib import Path

import pandas as pd
import pytest
from conftest import MINIMAL_SCENARIO, ROOT

import cosim
from cosim import batch, cli, network

TIMING = ["median_solve_us", "median_controller_us"]


def test_jobs_do_not_change_the_summary(workspace):
    files = [str(workspace / "scenarios" / f) for f in ("dynamic_obstacle.toml", "static_obstacle.toml")]
    assert cli.main(["batch", *files, "--out", str(workspace / "j1"), "--jobs", "1", "--quiet"]) == 0
    assert cli.main(["batch", *files, "--out", str(workspace / "j2"), "--jobs", "2", "--quiet"]) == 0
    a = pd.read_csv(workspace / "j1" / "summary.csv").drop(columns=TIMING)
    b = pd.read_csv(workspace / "j2" / "summary.csv").drop(columns=TIMING)
    assert list(a.scenario) == ["dynamic_obstacle"] * 3 + ["static_obstacle"] * 3
    pd.testing.assert_frame_equal(a, b)


def test_a_failing_run_is_isolated(workspace, capsys):
    bad = workspace / "scenarios" / "broken.toml"
    bad.write_text((workspace / "scenarios" / "path_tracking.toml").read_text() + "\nbogus = 1\n")
    out = workspace / "out"
    code = cli.main(
        [
            "batch",
            str(bad),
            str(workspace / "scenarios" / "path_tracking.toml"),
            "--out",
            str(out),
            "--jobs",
            "2",
            "--quiet",
        ]
    )
    assert code == 1
    df = pd.read_csv(out / "summary.csv")
    assert list(df.scenario) == ["broken", "path_tracking", "path_tracking"]
    assert df.status[0].startswith("error: ") and "bogus: unknown key" in df.status[0]
    assert (df.status[1:] == "ok").all() and (out / "path_tracking" / "hoclf" / "timeseries.csv").exists()
    assert not (out / "broken").exists()


@pytest.mark.parametrize("case", ["broken file", "override no file takes"])
def test_a_batch_where_nothing_loads_is_bad_input(workspace, capsys, case):
    """Every file fails to load (or to take ``--set``): exit 2, one line naming the file and field, no output."""
    good = workspace / "scenarios" / "path_tracking.toml"
    if case == "broken file":
        bad = workspace / "scenarios" / "broken.toml"
        bad.write_text(good.read_text() + "\nbogus = 1\n")
        args, where = [str(bad)], f"{bad}: reference.bogus: unknown key"
    else:
        static = workspace / "scenarios" / "static_obstacle.toml"
        args, where = [str(good), str(static), "--set", "actors.bik.speed_mps=3"], f"{good}: --set actors.bik"
    out = workspace / "nothing"
    assert cli.main(["batch", *args, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {where}"), err
    assert ("none of the 2 scenario files loads" in err[0]) == (case != "broken file")
    assert not out.exists()


def test_cosim_run_stopped_by_sigterm_writes_what_finished(workspace, monkeypatch, capsys):
    """SIGTERM during the second of three runs: exit 130, the first run's row and files, the others
    ``interrupted``, the stopped run's folder cleaned (its sumo.log kept, no temporary files)."""
    real, calls = batch.simulate.run, []

    def run(scene, controller, bridge, files, deadline=None, on_ticks=None):
        calls.append(controller)

        def ticks(k: int) -> None:
            if len(calls) == 2 and k >= 100:  # well inside the second run: SUMO is writing its files
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)  # the handler raises here

        return real(scene, controller, bridge, files, deadline, on_ticks=ticks)

    monkeypatch.setattr(batch.simulate, "run", run)
    before = signal.getsignal(signal.SIGTERM)
    out = workspace / "out"
    f = workspace / "scenarios" / "dynamic_obstacle.toml"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd"]) == 130
    assert signal.getsignal(signal.SIGTERM) == before and len(calls) == 2
    assert "interrupted" in capsys.readouterr().err
    df = pd.read_csv(out / "summary.csv")
    assert list(df.status) == ["ok", "interrupted", "interrupted"]
    first, second = (out / "dynamic_obstacle" / c for c in df.controller[:2])
    assert (first / "timeseries.csv").exists() and (first / "summary.csv").exists()
    assert sorted(p.name for p in second.iterdir()) == ["sumo.log"]
    assert not list(out.rglob(".*.part")) and not (out / "report.md").exists()


def test_rerun_replaces_old_results(workspace):
    f = str(workspace / "scenarios" / "path_tracking.toml")
    out = workspace / "out"
    assert cli.main(["run", f, "--out", str(out)]) == 0
    ts = out / "path_tracking" / "hoclf" / "timeseries.csv"
    ts.write_text("stale\n")
    (ts.parent / ".fcd.xml.123.part").write_text("what a killed run left")
    assert cli.main(["run", f, "--out", str(out)]) == 0
    assert ts.read_text().startswith("t_s,")
    assert not list(out.rglob(".*.part"))


def test_bench_prints_one_json_object(workspace, capsys):
    f = str(workspace / "scenarios" / "dynamic_obstacle.toml")
    assert cli.main(["bench", "--scenario", f, "--repeat", "1", "--no-fcd", "--actors", "0,4"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "fcd" not in data
    run = data["no_fcd"]
    assert run["ticks"] == 1100
    for key in ("controller_us_median", "step_us_median", "sumo_step_us_median", "piqp_us_median",
                "realtime_factor", "isolated_sumo_step_us_median", "isolated_piqp_us_median",
                "interleaved_sumo_step_us_median", "interleaved_piqp_us_median"):  # fmt: skip
        assert run[key] > 0
    for parts in ("isolated", "interleaved"):  # the tick over the sum of its two parts, measured another way
        sumo, piqp = run[f"{parts}_sumo_step_us_median"], run[f"{parts}_piqp_us_median"]
        # the printed parts are rounded to 0.01 us, the ratio to 0.01: within 0.015 of the ratio of the printed
        assert run[f"tick_over_{parts}"] == pytest.approx(run["step_us_median"] / (sumo + piqp), abs=0.015)
    # the Python rest is what the tick spends outside SUMO's step and PIQP; of it, the calls into SUMO
    # (reading the road users, placing the ego) replayed alone take only a part
    assert 0 < run["python_us_median"] < run["step_us_median"]
    assert 0 < run["isolated_bridge_us_median"] < run["python_us_median"]
    scaling = data["actors"]["no_fcd"]
    assert scaling["added_road_users"] == [0, 4]
    assert set(scaling["slope_us_per_road_user"]) >= {"step_us", "sumo_step_us", "controller_us"}
    # the added road users ride away from the ego: they do not change what the controller does
    assert abs(scaling["relaxed_ticks"][1] - scaling["relaxed_ticks"][0]) <= 10
    # which modules ran compiled: exactly the tick's modules that have an extension module in the package
    listed = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["cosim"]["compiled"]
    cython_only = ["libsumo_cpp", "tuples_c"]  # written in Cython (.pyx), built where they compile
    built = {m for m in [*listed, *cython_only] if list(Path(cosim.__file__).parent.glob(f"{m}.cpython-*"))}
    assert set(data["compiled"]) == built


def test_bench_rejects_bad_actor_counts():
    assert cli.main(["bench", "--actors", "10,x"]) == 2


def test_bench_rejects_runs_and_ticks_it_cannot_time(capsys):
    """No run to time, a negative count of peer ticks, a road-user count twice (5,5 fitted a slope to no
    spread), or a run too short to time (one tick printed NaN, which is no JSON): exit 2 with one line
    naming the option or field."""
    for args, option in ((["--repeat", "0"], "--repeat"), (["--repeat", "-3"], "--repeat"),
                         (["--peer", "--peer-ticks", "-1"], "--peer-ticks"), (["--actors", "5,5"], "--actors: each"),
                         (["--set", "duration_s=0.01"], "cosim bench needs at least 10 ticks")):  # fmt: skip
        assert cli.main(["bench", *args]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and option in err[0], err


def test_bench_finds_its_default_scenario_from_any_folder(monkeypatch, tmp_path, capsys):
    """Without --scenario, the shipped dynamic_obstacle, also when cosim runs from another folder."""
    monkeypatch.chdir(tmp_path)
    assert cli.main(["bench", "--repeat", "1", "--no-fcd"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["scenario"] == "dynamic_obstacle" and data["no_fcd"]["ticks"] == 1100


def test_bench_peer_rejects_what_it_would_ignore(capsys):
    """``--peer`` runs the scenario file as it is, in one FCD mode: added road users, an override or both
    FCD modes are exit 2 with one line naming the option, before anything runs."""
    for extra, option in ((["--actors", "10"], "--actors"), (["--set", "ego.speed_mps=9"], "--set"),
                          (["--fcd", "--no-fcd"], "--fcd and --no-fcd")):  # fmt: skip
        assert cli.main(["bench", "--peer", *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and option in err[0]


def test_bench_set_applies_to_the_scenario_and_the_scaling_scene(workspace, capsys):
    """``--set`` changes what is timed: with disc barriers the controller relaxes its QP as often as a
    run with the same override does, in the scenario and in the scaling scene with no road user added."""
    from cosim import scene, simulate
    from cosim.overrides import parse_assignment
    from cosim.sumo_bridge import RunFiles, SumoBridge

    f = str(workspace / "scenarios" / "dynamic_obstacle.toml")
    disc = "gains.barrier_shape=discs"
    args = ["bench", "--scenario", f, "--repeat", "1", "--no-fcd", "--actors", "0", "--set", disc]
    assert cli.main(args) == 0
    data = json.loads(capsys.readouterr().out)
    sc = batch.prepare(f, (parse_assignment(disc),))
    files = RunFiles(None, str(workspace / "log"), str(workspace / "rou"))
    rec = simulate.run(scene.build(sc), "hoclf-hocbf", SumoBridge(), files)
    relaxed = sum(t.relaxed for t in rec.ticks)
    assert data["no_fcd"]["relaxed_ticks"] == relaxed
    # the scaling scene with none added is the scenario with a longer sensing range: the same bicyclist
    assert data["actors"]["no_fcd"]["relaxed_ticks"] == [relaxed]
    circle = batch.prepare(f)
    assert circle.gains.barrier_shape == "circle" and relaxed != sum(  # the override is what changed it
        t.relaxed for t in simulate.run(scene.build(circle), "hoclf-hocbf", SumoBridge(),
                                        RunFiles(None, str(workspace / "log2"), str(workspace / "rou2"))).ticks
    )  # fmt: skip
    assert cli.main(["bench", "--peer", "--set", disc]) == 2  # the peer runs the file as it is


def test_duplicate_scenario_names_do_not_overwrite_each_other(workspace):
    a = workspace / "scenarios" / "a.toml"
    b = workspace / "scenarios" / "b.toml"
    text = (workspace / "scenarios" / "path_tracking.toml").read_text()
    a.write_text('name = "same"\n' + text)
    b.write_text('name = "same"\n' + text)
    out = workspace / "out"
    assert cli.main(["batch", str(a), str(b), "--out", str(out), "--jobs", "1", "--quiet"]) == 1
    df = pd.read_csv(out / "summary.csv")
    assert list(df.status[:2]) == ["ok", "ok"] and "is also the name of" in df.status[2]


@pytest.mark.parametrize("command", ["run", "batch", "sweep"])
@pytest.mark.parametrize("out", ["file", "below a file", "empty", "dangling link"])
def test_a_bad_out_is_bad_input_before_anything_runs(workspace, capsys, command, out):
    f = workspace / "plain_file"
    f.write_text("x")
    (workspace / "link").symlink_to(workspace / "nowhere")
    target = {"file": str(f), "below a file": str(f / "sub"), "empty": "", "dangling link": str(workspace / "link")}
    path = workspace / "scenarios" / "path_tracking.toml"
    if command == "sweep":
        path = workspace / "scenarios" / "sweep.toml"
        path.write_text('base = "path_tracking.toml"\n[grid]\n"ego.speed_mps" = [8.0]\n')
    assert cli.main([command, str(path), "--out", target[out]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cosim: error: --out"), err
    assert f.read_text() == "x" and not (workspace / "nowhere").exists() and not (workspace / "summary.csv").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["batch", "--workers", "abc"], "argument --workers/--jobs: invalid int value: 'abc' (see cosim batch --help)"),
        (["run"], "the following arguments are required: scenario (see cosim run --help)"),
        (["run", "{f}", "--set", ".ego=3"], "--set .ego=3: '.ego' is not a dotted path"),
        (["run", "{f}", "--set", "gains" + ".a" * 600 + "=1", "--set", "duration_s=1"], "addresses nothing"),
        (["check", "{fifo}"], "not a regular file"),
        (["check", "/tmp/" + "y" * 300 + ".toml"], "File name too long"),
        (["bench", "--actors", "0,99999999999"], "--actors: counts must be 0..1000"),
        (["sweep", "{sweep}", "--memory-limit", "1e400"], "--memory-limit: expected a size"),
        (["sweep", "{sweep}", "--memory-limit", ""], "--memory-limit: expected a size"),  # Dask: 0 bytes
        # a local worker per run, each allowed 2 GiB: 1000 of them do not fit a machine's memory
        (["batch", "--workers", "1000"], "--workers 1000: at most "),
        (["sweep", "{sweep}", "--scheduler", "{f}", "--quiet"], "not a scheduler file"),
        (["networks", "list", "../elsewhere"], "NAME is a folder of networks, not a path"),
        (["run", "{f}", "--out", "/proc/cosim-nowhere"], "--out /proc/cosim-nowhere: cannot make the folder"),
        (["replay", "{ws}", "--delay-ms", "nan"], "--delay-ms: expected 0 to 60000 ms"),
    ],
)
def test_odd_command_lines_are_one_line_and_exit_2(workspace, capsys, monkeypatch, args, message):
    """What a bad-input campaign found giving tracebacks, hangs or usage blocks: one line, exit 2."""
    f, fifo, sweep_file = workspace / "scenarios" / "path_tracking.toml", workspace / "fifo.toml", workspace / "s.toml"
    os.mkfifo(fifo)  # reading it would block: no writer
    sweep_file.write_text('base = "scenarios/path_tracking.toml"\n[grid]\n"ego.speed_mps" = [8.0]\n')
    monkeypatch.chdir(workspace)
    argv = [a.format(f=f, fifo=fifo, sweep=sweep_file, ws=workspace) for a in args]
    try:
        code = cli.main(argv)
    except SystemExit as e:  # argparse's own errors exit from parse_args
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cosim: error: ") and message in err[0], err
    assert not (workspace / "results").exists()


def test_gui_without_a_display_is_bad_input(workspace, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    f = workspace / "scenarios" / "path_tracking.toml"
    assert cli.main(["run", str(f), "--gui", "--out", str(workspace / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--gui: no display" in err[0] and not (workspace / "out").exists()


def test_a_worker_parses_a_shared_network_once(workspace):
    """Three scenarios on urban_straight, run as one worker runs its tasks: the network is parsed once."""
    names = ("dynamic_obstacle.toml", "path_tracking.toml", "fars220.toml")
    network.clear_cache()
    out = workspace / "out"
    rows = [
        batch.Task(str(workspace / "scenarios" / f), f[:-5], "hoclf", str(out), batch.RunOptions(figures=False)).run()
        for f in names
    ]
    net = workspace / "networks" / "urban_straight" / "urban_straight.net.xml"
    digest = network.load_network(net).sha256
    assert network.PARSES[digest] == 1
    assert [r["status"] for r in rows] == ["ok"] * 3


def test_no_fcd_and_no_figures_change_nothing_but_those_files(workspace):
    f = str(workspace / "scenarios" / "fars220.toml")
    out = workspace / "out"
    assert cli.main(["run", f, "--controller", "hoclf-hocbf-brake", "--out", str(out)]) == 0
    folder = out / "fars220" / "hoclf-hocbf-brake"
    with_fcd = pd.read_csv(folder / "summary.csv").drop(columns=TIMING)
    assert (folder / "fcd.xml").exists()
    assert cli.main(["run", f, "--controller", "hoclf-hocbf-brake", "--out", str(out), "--no-fcd", "--no-figures"]) == 0
    assert not (folder / "fcd.xml").exists()  # no stale one from the run before
    assert not list(folder.glob("*.png"))
    pd.testing.assert_frame_equal(with_fcd, pd.read_csv(folder / "summary.csv").drop(columns=TIMING))


def test_run_keeps_the_folder_summary_and_report_consistent(workspace):
    """cosim run merges its rows into the folder's summary.csv and report.md: its rows, no stale ones."""
    out = workspace / "out"
    files = [str(workspace / "scenarios" / f) for f in ("path_tracking.toml", "fars310.toml")]
    assert cli.main(["batch", *files, "--out", str(out), "--jobs", "1", "--quiet", "--no-figures"]) == 0
    before = pd.read_csv(out / "summary.csv")
    f = workspace / "scenarios" / "fars310.toml"
    f.write_text(f.read_text().replace("speed_mps = 10.0", "speed_mps = 9.0", 1))  # a different run
    assert cli.main(["run", str(f), "--controller", "hoclf-hocbf", "--out", str(out), "--no-figures"]) == 0
    after = pd.read_csv(out / "summary.csv")
    assert len(after) == len(before) == 5
    pairs = lambda df: sorted(zip(df.scenario, df.controller, strict=True))  # noqa: E731
    assert pairs(after) == pairs(before)
    new = after[(after.scenario == "fars310") & (after.controller == "hoclf-hocbf")].iloc[0]
    old = before[(before.scenario == "fars310") & (before.controller == "hoclf-hocbf")].iloc[0]
    assert new.min_gap_m != old.min_gap_m  # the new run's row, not the stale one
    run = pd.read_csv(out / "fars310" / "hoclf-hocbf" / "summary.csv").iloc[0]
    assert new.min_gap_m == run.min_gap_m
    md = (out / "report.md").read_text()
    assert f"{new.min_gap_m:.3f}" in md and f"{old.min_gap_m:.3f}" not in md
    # a run folder removed by hand: the next merge drops its row (the summary names only runs it holds)
    shutil.rmtree(out / "path_tracking" / "hoclf")
    assert cli.main(["run", str(f), "--controller", "hoclf-hocbf", "--out", str(out), "--no-figures"]) == 0
    assert ("path_tracking", "hoclf") not in pairs(pd.read_csv(out / "summary.csv"))
    assert len(pd.read_csv(out / "summary.csv")) == 4


def test_merge_keeps_an_older_summary_and_says_when_it_replaces_one(tmp_path, capsys):
    """A summary.csv of an older cosim (without the newer columns) keeps its rows, those cells empty; a
    file that is no cosim summary is replaced with a line on stderr (its rows were dropped silently)."""
    from cosim import tables

    (tmp_path / "a" / "hoclf").mkdir(parents=True)
    (tmp_path / "a" / "hoclf" / "summary.csv").write_text("x\n")  # the ok row's run folder still holds one
    ok = {"scenario": "a", "controller": "hoclf", "collided": False, "min_gap_m": 1.5, "status": "ok"}
    older = pd.DataFrame([ok, {"scenario": "b", "controller": "hoclf", "status": "error: x"}])
    older.to_csv(tmp_path / "summary.csv", index=False)
    batch.merge_summary(tmp_path, [batch.status_row("c", "hoclf", "error: new")])
    merged = pd.read_csv(tmp_path / "summary.csv")
    assert list(merged.columns) == list(tables.SUMMARY_COLUMNS)
    assert list(zip(merged.scenario, merged.status, strict=True)) == [
        ("a", "ok"),
        ("b", "error: x"),
        ("c", "error: new"),
    ]
    assert merged.min_gap_m[0] == 1.5 and merged.min_ttc_s.isna().all() and capsys.readouterr().err == ""
    (tmp_path / "summary.csv").write_bytes(b"\xff\xfe\x00garbage")
    batch.merge_summary(tmp_path, [batch.status_row("c", "hoclf", "error: new")])
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: {tmp_path / 'summary.csv'}: not a cosim summary"), err
    assert err[0].endswith(": replaced by the new rows") and len(pd.read_csv(tmp_path / "summary.csv")) == 1


def test_bench_scaling_takes_the_best_of_interleaved_rounds(monkeypatch, tmp_path):
    """``--actors``: every count once a round, rounds interleaved, per count the best round, then the slope:
    one disturbed run (here N = 10 in round 1, +40 us) does not move the slope."""
    from cosim import bench

    calls: list[int] = []
    true_us = {0: 40.0, 10: 80.0, 20: 120.0}  # 4 us per road user

    def fake_stats(case, fcd, bridge):
        n = case.scene
        calls.append(n)
        disturbed = 40.0 if (n == 10 and len(calls) == 2) else 0.0
        v = true_us[n] + disturbed
        return {k: v for k in ("step_us_median", "sumo_step_us_median", "controller_us_median",
                               "piqp_us_median", "python_us_median")} | {"relaxed_ticks": len(calls)}  # fmt: skip

    monkeypatch.setattr(bench, "tick_stats", fake_stats)
    monkeypatch.setattr(bench, "isolated_sumo", lambda case, fcd, bridge: 1.0)
    monkeypatch.setattr(bench, "with_road_users", lambda base, n: n)  # the "scene" is the count
    out = bench.actor_scaling("hoclf-hocbf", [0, 10, 20], bench.Case(None, "hoclf-hocbf", 2, tmp_path), False,
                              None, None)  # fmt: skip
    assert calls == [0, 10, 20, 0, 10, 20]  # interleaved rounds
    assert out["step_us_median"] == [40.0, 80.0, 120.0]  # the best round per count
    assert out["slope_us_per_road_user"]["step_us"] == pytest.approx(4.0)
    assert out["relaxed_ticks"] == [1, 2, 3] and out["rounds"] == 2


def test_runs_into_one_folder_take_turns_merging_the_summary(tmp_path):
    """`cosim run` merges its rows under batch.folder_lock: while one process holds it, another process
    cannot take the folder's lock (asked without waiting); once released, it can."""
    import subprocess
    import sys

    out = tmp_path / "results"
    out.mkdir()
    probe = (  # another process asking for the folder's lock without waiting
        "import fcntl, os, sys\n"
        f"fd = os.open({str(out)!r}, os.O_RDONLY)\n"
        "try:\n"
        "    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
        "    print('free')\n"
        "except BlockingIOError:\n"
        "    print('held')\n"
    )

    def other_process_sees() -> str:
        return subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.strip()

    with batch.folder_lock(out):
        assert other_process_sees() == "held"
        batch.merge_summary(out, [batch.status_row("a", "hoclf", "error: first")])
    assert other_process_sees() == "free"
    assert list(pd.read_csv(out / "summary.csv")["scenario"]) == ["a"]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("scenario,controller,status\n", "not a cosim summary (no rows)"),
        (b"\xff\xfe\x00garbage", "not a cosim summary (UnicodeDecodeError"),
        ("a,b\n1,2\n3\n", "not a cosim summary (no scenario column)"),
        ("scenario,controller,status\na,hoclf,ok\n\nb,hoclf\n", "line 4: 2 cells, the header has 3"),
        ('x\n"unterminated\n', "not a cosim summary"),
        (None, "not a cosim summary (IsADirectoryError"),
    ],
)
def test_report_of_a_damaged_summary_is_one_line(workspace, capsys, content, message):
    folder = workspace / "results"
    folder.mkdir()
    summary = folder / "summary.csv"
    if content is None:
        summary.mkdir()
    elif isinstance(content, bytes):
        summary.write_bytes(content)
    else:
        summary.write_text(content)
    assert cli.main(["report", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {summary}: {message}"), err
    assert not (folder / "report.md").exists() and not (folder / "comparison.png").exists()


def test_a_write_the_file_system_refuses_is_one_line(workspace, capsys):
    """``report.md`` is a folder in the out folder: the runs finish, then one line naming it, exit 1."""
    out = workspace / "out"
    (out / "report.md").mkdir(parents=True)
    f = workspace / "scenarios" / "path_tracking.toml"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"cosim: error: {out / 'report.md'}: Is a directory"], err
    assert (pd.read_csv(out / "summary.csv").status == "ok").all()


@pytest.mark.parametrize("content", [b'garbage\n"unterminated\n', b"\xff\xfe\x00x", b"scenario,controller,status\n"])
def test_a_run_replaces_a_damaged_summary(workspace, content):
    out = workspace / "out"
    out.mkdir()
    (out / "summary.csv").write_bytes(content)
    f = workspace / "scenarios" / "path_tracking.toml"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf"]) == 0
    assert list(pd.read_csv(out / "summary.csv").status) == ["ok"]


def test_a_run_whose_log_cannot_be_kept_leaves_no_temporary_files(workspace, capsys):
    """``sumo.log`` is a folder in the run folder: that run fails (exit 1, one line on stderr naming it),
    and its temporary files go; the other controller's run is ok."""
    out = workspace / "out"
    (out / "path_tracking" / "hoclf" / "sumo.log").mkdir(parents=True)
    f = workspace / "scenarios" / "path_tracking.toml"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cosim: 1 of 2 runs failed (first path_tracking/hoclf: error: "), err
    assert not list(out.rglob(".*.part"))
    assert list(pd.read_csv(out / "summary.csv").status.str[:5]) == ["error", "ok"]


def test_an_unreachable_scheduler_leaves_nothing_written(workspace, capsys, monkeypatch):
    """--scheduler at an address where nothing listens: one line, exit 2, no output folder (a sweep's
    variant files are written only once the cluster is reached; a batch takes the same path, and the
    interrupt test below checks both). Dask tries for 10 s."""
    command = "sweep"
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sweep_file = workspace / "s.toml"
    sweep_file.write_text('base = "scenarios/path_tracking.toml"\n[grid]\n"ego.speed_mps" = [8.0, 9.0]\n')
    monkeypatch.chdir(workspace)
    target = str(sweep_file if command == "sweep" else workspace / "scenarios" / "path_tracking.toml")
    out = workspace / "out"
    assert cli.main([command, target, "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot connect" in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("speaks", ["garbage", "nothing"])
def test_a_scheduler_address_that_is_no_dask_scheduler_is_one_line(workspace, capsys, speaks):
    """--scheduler at a server that takes the connection and sends bytes that are not Dask's (Dask raised a
    MemoryError for a length read from them: a traceback), or that never speaks (the client waited as
    long as the server held the connection): one line, exit 2, within about 10 s, nothing written."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held: list[socket.socket] = []

    def serve() -> None:
        with contextlib.suppress(OSError):
            while True:
                conn, _ = server.accept()
                held.append(conn)
                if speaks == "garbage":
                    conn.sendall(b"HTTP/1.0 200 OK\r\n\r\n" + b"\xff" * 100_000)

    threading.Thread(target=serve, daemon=True).start()
    out = workspace / "out"
    t0 = time.monotonic()
    try:
        code = cli.main(
            ["batch", str(workspace / "scenarios" / "path_tracking.toml"), "--out", str(out), "--quiet",
             "--scheduler", f"tcp://127.0.0.1:{server.getsockname()[1]}"]
        )  # fmt: skip
    finally:
        server.close()
        for conn in held:
            conn.close()
    assert code == 2 and time.monotonic() - t0 < 20.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("cosim: error: --scheduler tcp://127.0.0.1:"), err
    assert "cannot connect (" in err[0] and "Traceback" not in err[0]
    assert not out.exists()


@pytest.mark.parametrize("command", ["batch", "sweep"])
def test_an_interrupt_before_the_cluster_answers_leaves_nothing_written(workspace, capsys, monkeypatch, command):
    """Ctrl-C (or SIGTERM) while the cluster starts: exit 130, no output folder, no runs.csv without its
    variant files."""
    from cosim import engine

    @contextlib.contextmanager
    def interrupted_start(settings):
        raise KeyboardInterrupt
        yield

    monkeypatch.setattr(engine, "connect", interrupted_start)
    sweep_file = workspace / "s.toml"
    sweep_file.write_text('base = "scenarios/path_tracking.toml"\n[grid]\n"ego.speed_mps" = [8.0, 9.0]\n')
    target = str(sweep_file if command == "sweep" else workspace / "scenarios" / "path_tracking.toml")
    out = workspace / "out"
    assert cli.main([command, target, "--out", str(out), "--quiet"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["cosim: interrupted"]
    assert not out.exists()


def test_frozen_collector_frees_the_cycles_made_inside():
    """``batch.older_objects_frozen``: a cycle made inside that outlives the young generations and dies
    there is freed on the way out. Left in the oldest generation, the next run's freeze hid it from the
    collector, and a batch worker grew by about 12 MB a run with figures until its memory limit killed it."""
    import gc
    import weakref

    class Node:
        pass

    with batch.older_objects_frozen():
        with batch.older_objects_frozen():  # nested: frozen and released once
            node = Node()
            node.self = node
            alive = weakref.ref(node)
            gc.collect(1)  # survives the young generations: now in the oldest
            del node
        assert gc.get_freeze_count() > 0  # still frozen: the outer use holds it
    assert alive() is None and gc.get_freeze_count() == 0


@pytest.mark.parametrize("front_m, inserted_on_ego", [(42.0, True), (70.0, False)])
def test_a_road_user_inserted_onto_the_ego_fails_its_run(workspace, capsys, front_m, inserted_on_ego):
    """At 10 m/s from 20 m the ego's front is near 40 m at t = 2 s: a 5 m car departing then with its front
    at 42 m covers 37-42 m, on the ego, and SUMO inserts it there. That contact is the scenario's, not the
    controller's: the run fails naming the actor (no tables written), rather than reporting a collision.
    The same car 28 m further on departs ahead of the ego, and its run is ok."""
    f = workspace / "scenarios" / "late_car.toml"
    f.write_text(MINIMAL_SCENARIO)
    car = [f"actors.bike.{k}={v}" for k, v in
           (("vclass", '"passenger"'), ("depart_pos_m", front_m), ("depart_s", 2.0), ("speed_mps", 10.0))]  # fmt: skip
    sets = [a for s in [*car, "duration_s=3.0"] for a in ("--set", s)]
    out = workspace / "out"
    code = cli.main(
        ["run", str(f), "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf-hocbf-brake", *sets]
    )
    row = pd.read_csv(out / "summary.csv").iloc[0]
    if inserted_on_ego:
        assert code == 1
        assert row.status.startswith(f"error: {f}: actors[0]: SUMO inserted 'bike' touching the ego at t = 2 s")
        assert not (out / "late_car" / "hoclf-hocbf-brake" / "timeseries.csv").exists()
    else:
        assert code == 0, capsys.readouterr().err
        assert row.status == "ok" and not row.collided and row.min_gap_m > 20.0


def test_a_failed_runs_folder_keeps_the_log_of_its_last_attempt(tmp_path):
    """A run tried twice (a worker died during the first attempt) leaves two partial logs: the folder of its
    error row keeps the newer as ``sumo.log``, whatever the files' names, and nothing of an earlier run's
    results nor any temporary file."""
    folder = tmp_path / "fars310" / "hoclf-hocbf"
    folder.mkdir(parents=True)
    (folder / "summary.csv").write_text("an earlier run's row\n")
    (folder / "timeseries.csv").write_text("t_s\n0.0\n")
    first, last = folder / ".sumo.log.9999.part", folder / ".sumo.log.1000.part"
    first.write_text("first attempt\n")
    last.write_text("second attempt\n")
    os.utime(first, (1_000_000_000, 1_000_000_000))
    os.utime(last, (1_000_000_100, 1_000_000_100))
    (folder / ".timeseries.csv.1000.part").write_text("half a file")
    batch.clean_failed_run(folder)
    assert sorted(p.name for p in folder.iterdir()) == ["sumo.log"]
    assert (folder / "sumo.log").read_text() == "second attempt\n"


def test_a_diverging_vehicle_model_fails_its_run_naming_why(workspace, capfd):
    """Linear tyres on a strongly oversteering car (critical speed 2 m/s) at 10 m/s, steering into a lane
    change: the model diverges. The run fails with one status naming the critical speed, before SUMO is
    given a NaN position, and PIQP never prints (QP data at its infinity is not solved: it would drop the
    row); the other controller's run of the same file, on the default car, is unaffected."""
    f = workspace / "scenarios" / "oversteer.toml"
    f.write_text(MINIMAL_SCENARIO + "[reference]\nlane_change = { start_m = 22.0, length_m = 15.0, to_lane = 3 }\n")
    sets = ["vehicle.tyre='linear'", "vehicle.cf_n_per_rad=1e7", "vehicle.cr_n_per_rad=1e3"]
    out = workspace / "out"
    args = ["run", str(f), "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf"]
    assert cli.main([*args, *[a for s in sets for a in ("--set", s)]]) == 1
    row = pd.read_csv(out / "summary.csv").iloc[0]
    assert row.status.startswith("error: the ego's state is not finite after t = "), row.status
    assert "above its critical speed, 2 m/s" in row.status and "the ego was at 10 m/s" in row.status
    printed = capfd.readouterr()
    assert "PIQP" not in printed.out + printed.err and "infinity" not in printed.out + printed.err
    assert not (out / "oversteer" / "hoclf" / "timeseries.csv").exists()
    assert cli.main([*args[:-1], "hoclf-hocbf"]) == 0  # default car: ok, and the failed row stays beside it
    rows = pd.read_csv(out / "summary.csv").set_index("controller").status
    assert rows["hoclf-hocbf"] == "ok" and rows["hoclf"].startswith("error: the ego's state is not finite")


def test_a_cluster_worker_of_two_threads_fails_its_runs_saying_so(workspace):
    """libsumo holds one simulation a process: a worker of two threads would run two at once in it (the
    runs failed with 'Vehicle ego is not known' and the like). Each run it gets fails, its row naming the
    worker's threads, and nothing of SUMO is touched."""
    from distributed import LocalCluster

    out = workspace / "out"
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=":0") as cluster:
        code = cli.main(
            ["batch", str(workspace / "scenarios" / "path_tracking.toml"), "--out", str(out), "--quiet",
             "--scheduler", cluster.scheduler_address]
        )  # fmt: skip
    assert code == 1
    status = pd.read_csv(out / "summary.csv").status
    assert len(status) == 2 and all(
        s.startswith("error: worker tcp://") and "has 2 threads; cosim runs one simulation a process" in s
        for s in status
    ), list(status)
