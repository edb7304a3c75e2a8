"""Runs: one scenario x controller into its folder, and batches of them in worker processes.

libsumo holds one simulation per process, so a batch uses a pool of worker processes, each with its own
:class:`~cosim.sumo_bridge.SumoBridge` that starts libsumo once and reloads it for every later run. A run
that fails becomes a summary row whose ``status`` holds the error; the other runs go on.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from cosim import metrics, provenance, report, scenario, simulate, tables
from cosim import scene as scenes
from cosim.errors import InputError
from cosim.sumo_bridge import RunFiles, SumoBridge, SumoError


@dataclass(frozen=True)
class Task:
    path: str  # scenario file
    name: str  # scenario name (for the summary row of a failed run)
    controller: str


@dataclass(frozen=True)
class RunOptions:
    """What a run writes beyond its tables."""

    fcd: bool = True  # SUMO's fcd.xml (about half of SUMO's step)
    figures: bool = True  # trajectory.png, distance.png, controls.png (about 0.4 s a run)


def prepare(path: str | Path) -> scenario.Scenario:
    """Load a scenario, rebuilding its network first when the network's sources changed (said on stderr)."""
    sc = scenario.load(path)
    if sc.network.is_stale():
        print(f"cosim: network {sc.network.name}: sources changed, rebuilding {sc.network.net_file}", file=sys.stderr)
        sc.network.build()
        sc = scenario.load(path)
    return sc


SSM_FILE = "ssm.xml"  # SUMO's SSM device output, with [sumo] ssm_device = true


def run_folder(out: Path, scenario_name: str, controller: str) -> Path:
    return out / scenario_name / controller


def execute(
    scene: scenes.Scene, controller: str, out: Path, bridge: SumoBridge, options: RunOptions = RunOptions()
) -> dict:
    """Run one scene with one controller and write its files; returns its summary row, never raises."""
    sc = scene.scenario
    folder = run_folder(out, sc.name, controller)
    names = {"log": "sumo.log", "routes": "actors.rou.xml"}  # report.SUMO_FILES
    if options.fcd:
        names["fcd"] = "fcd.xml"
    if sc.sumo.ssm_device:
        names["ssm"] = SSM_FILE
    sumo_files = [folder / n for n in names.values()]
    tmps = [report.part_name(f) for f in sumo_files]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        files = RunFiles(**{"fcd": None, **{key: str(tmp) for key, tmp in zip(names, tmps, strict=True)}})
        rec = simulate.run(scene, controller, bridge, files)
        tab = metrics.tables(rec)
        row = metrics.summarize(rec, tab)
        for tmp, final in zip(tmps, sumo_files, strict=True):
            os.replace(tmp, final)
        for stale in {"fcd.xml", SSM_FILE} - set(names.values()):  # not written this time: not left from before
            (folder / stale).unlink(missing_ok=True)
        write_provenance(folder, scene, controller, bridge.sumo_version())
        obstacles = json.dumps({k: [list(p) for p in v] for k, v in rec.static_shapes.items()})
        report.atomic_write(folder / "obstacles.json", lambda tmp: tmp.write_text(obstacles, encoding="utf-8"))
        report.write_run(folder, rec, tab.timeseries, tab.actors, row, figures=options.figures)
        return row
    except (InputError, SumoError, ValueError, OSError) as e:
        error = str(e)
    except Exception as e:  # a bug must not take the rest of a batch with it
        error = f"{type(e).__name__}: {e}"
    try:
        bridge.close()
        for name in (
            *report.RUN_FILES,
            *provenance.FILES,
            SSM_FILE,
            "obstacles.json",
        ):  # no stale results next to an error row
            (folder / name).unlink(missing_ok=True)
        for tmp in tmps:
            tmp.unlink(missing_ok=True)
    except Exception:  # the error row matters more than the clean-up (e.g. --out names a file)
        pass
    return metrics.failed_row(sc.name, controller, error.splitlines()[0] if error else "unknown error")


def write_provenance(folder: Path, scene: scenes.Scene, controller: str, sumo_version: str) -> None:
    """``provenance.json`` (what produced the run) and ``scenario.toml`` (the scenario file as read)."""
    info = provenance.record(scene, controller, sumo_version)
    text = json.dumps(info, indent=2) + "\n"
    report.atomic_write(folder / "provenance.json", lambda tmp: tmp.write_text(text, encoding="utf-8"))
    source = scene.scenario.path.read_bytes()
    report.atomic_write(folder / "scenario.toml", lambda tmp: tmp.write_bytes(source))


# --- worker processes -----------------------------------------------------------------------------

_bridge: SumoBridge | None = None  # this process's SUMO (libsumo: one simulation per process)
_last_scene: tuple[tuple[str, int], scenes.Scene] | None = None  # (file, mtime) of the last scene built here


def _worker_run(task: Task, out: str, options: RunOptions) -> dict:
    global _bridge
    if _bridge is None:
        _bridge = SumoBridge()
    try:
        scene = _scene(task.path)
    except InputError as e:
        return metrics.failed_row(task.name, task.controller, str(e))
    except Exception as e:  # a bug must not take the rest of a batch with it
        return metrics.failed_row(task.name, task.controller, f"{type(e).__name__}: {e}")
    return execute(scene, task.controller, Path(out), _bridge, options)


def _scene(path: str) -> scenes.Scene:
    """The scene of a scenario file; a worker's tasks of one scenario (its controllers) share one."""
    global _last_scene
    key = (str(Path(path).resolve()), Path(path).stat().st_mtime_ns)
    if _last_scene is None or _last_scene[0] != key:
        _last_scene = (key, scenes.build(scenario.load(path)))
    return _last_scene[1]


def scenario_files(paths: list[str]) -> list[Path]:
    """Scenario files named by ``paths``: files as given, folders by their ``*.toml`` in name order."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files.extend(sorted(p.glob("*.toml")))
        elif p.exists():
            files.append(p)
        else:
            raise InputError(f"{p}: no such scenario file or folder")
    return files


def plan(files: list[Path], only: str | None = None) -> tuple[list[Task], list[dict | None]]:
    """Tasks in a stable order and, in the same order, the failed rows of scenarios that did not load."""
    tasks: list[Task] = []
    rows: list[dict | None] = []
    names: dict[str, Path] = {}
    for f in files:
        try:
            sc = prepare(f)
            if sc.name in names:  # two runs writing into one folder would overwrite each other
                raise InputError(f"{f}: name: {sc.name!r} is also the name of {names[sc.name]}")
            names[sc.name] = f
        except InputError as e:
            tasks.append(Task(str(f), f.stem, only or "-"))
            rows.append(metrics.failed_row(f.stem, only or "-", str(e)))
            continue
        for c in (only,) if only else sc.controllers:
            tasks.append(Task(str(f), sc.name, c))
            rows.append(None)
    return tasks, rows


def _run_pool(tasks: list[Task], todo: list[int], out: Path, jobs: int, tick, options: RunOptions) -> dict[int, dict]:
    """Run tasks ``todo`` in worker processes; a worker that dies (SUMO or a solver crashing the process)
    breaks the pool, so the unfinished tasks run again, each alone, and only the one that dies alone
    becomes an error row."""
    ctx = multiprocessing.get_context("spawn")
    done: dict[int, dict] = {}
    broken: list[int] = []
    with cf.ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx) as pool:
        futures = {pool.submit(_worker_run, tasks[i], str(out), options): i for i in todo}
        for fut in cf.as_completed(futures):
            i = futures[fut]
            try:
                done[i] = fut.result()
                tick()
            except cf.process.BrokenProcessPool:
                broken.append(i)
            except Exception as e:  # anything else a worker raised: that run's row, the batch goes on
                done[i] = metrics.failed_row(tasks[i].name, tasks[i].controller, f"{type(e).__name__}: {e}")
                tick()
    for i in sorted(broken):
        with cf.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
            try:
                done[i] = pool.submit(_worker_run, tasks[i], str(out), options).result()
            except cf.process.BrokenProcessPool as e:
                done[i] = metrics.failed_row(tasks[i].name, tasks[i].controller, f"worker process died: {e}")
            except Exception as e:
                done[i] = metrics.failed_row(tasks[i].name, tasks[i].controller, f"{type(e).__name__}: {e}")
        tick()
    return done


def merge_summary(out: Path, rows: list[dict]) -> None:
    """Merge ``rows`` into ``out/summary.csv``: they replace the rows of the same scenario and controller;
    rows whose run folder no longer holds a summary (and is not an error row) are dropped."""
    import pandas as pd

    new = report.summary_frame(rows)
    path = out / "summary.csv"
    if path.exists():
        try:
            old = pd.read_csv(path)
        except (pd.errors.ParserError, pd.errors.EmptyDataError):
            old = new.iloc[0:0]
        if set(tables.SUMMARY_COLUMNS) <= set(old.columns):
            keys = set(zip(new["scenario"], new["controller"], strict=True))
            keep = [
                (s, c) not in keys and (str(st).startswith("error") or (run_folder(out, s, c) / "summary.csv").exists())
                for s, c, st in zip(old["scenario"], old["controller"], old["status"], strict=True)
            ]
            new = pd.concat([old[keep][list(tables.SUMMARY_COLUMNS)], new], ignore_index=True)
    report.write_csv(path, new)


def run_batch(
    files: list[Path], out: Path, jobs: int, only: str | None = None, progress: bool = True,
    options: RunOptions = RunOptions(),
) -> list[dict]:  # fmt: skip
    """Every scenario x controller of ``files`` into ``out``; returns the summary rows in task order."""
    tasks, rows = plan(files, only)
    todo = [i for i, r in enumerate(rows) if r is None]
    bar = tqdm(total=len(todo), desc="runs", unit="run", disable=not progress, file=sys.stderr)
    if jobs <= 1 or len(todo) <= 1:
        for i in todo:
            rows[i] = _worker_run(tasks[i], str(out), options)
            bar.update()
    else:
        for i, row in _run_pool(tasks, todo, out, jobs, bar.update, options).items():
            rows[i] = row
    bar.close()
    done = [r for r in rows if r is not None]
    report.write_csv(out / "summary.csv", report.summary_frame(done))
    return done
