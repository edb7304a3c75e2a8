"""Runs: one scenario x controller into its folder, and batches of them on the engine (:mod:`cosim.engine`).

libsumo holds one simulation per process, so every worker process has its own
:class:`~cosim.sumo_bridge.SumoBridge` that starts libsumo once and reloads it for every later run. A run
that fails becomes a summary row whose ``status`` says why (``error: ...``, ``timeout: ...``,
``worker died: ...``, ``interrupted``); the other runs go on.
"""

from __future__ import annotations

import contextlib
import gc
import json
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from cosim import engine, metrics, provenance, report, scenario, simulate, tables, tomlfile
from cosim import scene as scenes
from cosim.errors import InputError, RunTimeout
from cosim.overrides import Override
from cosim.overrides import apply as apply_overrides
from cosim.sumo_bridge import RunFiles, SumoBridge, SumoError


@dataclass(frozen=True)
class RunOptions:
    """What a run writes beyond its summary row."""

    fcd: bool = True  # SUMO's fcd.xml (about two thirds of SUMO's step)
    figures: bool = True  # trajectory.png, distance.png, controls.png (about 0.4 s a run)
    lean: bool = False  # nothing per run: no folder, no tables, no SUMO files (a failed run keeps its sumo.log)


def prepare(path: str | Path, overrides: tuple[Override, ...] = ()) -> scenario.Scenario:
    """Load a scenario (with ``overrides``), rebuilding its network first when the network's sources
    changed (said on stderr once it is rebuilt: a netconvert error is the only line)."""
    sc = scenario.load(path, overrides)
    if sc.network.is_stale():
        sc.network.build()
        print(f"cosim: network {sc.network.name}: sources changed, rebuilt {sc.network.net_file}", file=sys.stderr)
        sc = scenario.load(path, overrides)
    return sc


SSM_FILE = "ssm.xml"  # SUMO's SSM device output, with [sumo] ssm_device = true


def run_folder(out: Path, scenario_name: str, controller: str) -> Path:
    return out / scenario_name / controller


def execute(
    scene: scenes.Scene,
    controller: str,
    out: Path,
    bridge: SumoBridge,
    options: RunOptions = RunOptions(),
    deadline: float | None = None,
    on_ticks: Callable[[int], None] | None = None,
) -> dict:
    """Run one scene with one controller and write its files; returns its summary row, never raises.

    ``deadline`` (``time.monotonic()``): past it the run stops with ``status = "timeout: ..."``. A run that
    fails leaves its folder with only its ``sumo.log`` (SUMO's messages: why it failed). ``on_ticks(k)``:
    told every few ticks how many have run, and the scenario's ticks when the loop is done (a progress bar)."""
    sc = scene.scenario
    folder = run_folder(out, sc.name, controller)
    names = {"log": "sumo.log", "routes": "actors.rou.xml"}  # report.SUMO_FILES
    if options.fcd and not options.lean:
        names["fcd"] = "fcd.xml"
    if sc.sumo.ssm_device and not options.lean:
        names["ssm"] = SSM_FILE
    sumo_files = [folder / n for n in names.values()]
    tmps = [report.part_name(f) for f in sumo_files]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        files = RunFiles(**{"fcd": None, **{key: str(tmp) for key, tmp in zip(names, tmps, strict=True)}})
        rec = simulate.run(scene, controller, bridge, files, deadline, on_ticks=on_ticks)
        if on_ticks is not None:
            on_ticks(sc.ticks)  # the tick loop is done: tables and figures next
        with older_objects_frozen():
            tab = metrics.tables(rec)
            metrics.check_insertions(rec, tab.actors)
            row = metrics.summarize(rec, tab)
            if options.lean:
                for tmp in tmps:
                    tmp.unlink(missing_ok=True)
                (folder / "sumo.log").unlink(missing_ok=True)  # of an earlier failed run of the same variant
                _remove_empty(folder, out)
                return row
            for tmp, final in zip(tmps, sumo_files, strict=True):
                os.replace(tmp, final)
            for stale in {"fcd.xml", SSM_FILE} - set(names.values()):  # not written this time: not left from before
                (folder / stale).unlink(missing_ok=True)
            write_provenance(folder, scene, controller, bridge.sumo_version())
            obstacles = json.dumps({k: [list(p) for p in v] for k, v in rec.static_shapes.items()})
            report.atomic_write(folder / "obstacles.json", lambda tmp: tmp.write_text(obstacles, encoding="utf-8"))
            report.write_run(folder, rec, tab.timeseries, tab.actors, row, figures=options.figures)
            return row
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM in this process (cosim run): a failed run's folder, then stop
        with contextlib.suppress(Exception):
            bridge.close()
            clean_failed_run(folder)
        raise
    except RunTimeout as e:
        status = f"timeout: {e}"
    except (InputError, SumoError, ValueError, OSError) as e:
        status = f"error: {str(e).splitlines()[0] if str(e) else type(e).__name__}"
    except Exception as e:  # a bug must not take the rest of a batch with it
        status = f"error: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
    try:
        bridge.close()
        clean_failed_run(folder)
    except Exception:  # the error row matters more than the clean-up (e.g. --out names a file)
        pass
    return status_row(sc.name, controller, status)


_frozen_depth = [0]  # older_objects_frozen contexts open in this process (freezing is process-wide)


@contextlib.contextmanager
def older_objects_frozen() -> Iterator[None]:
    """Python's cyclic garbage collector leaves alone the objects that exist on entry (the run's record,
    the parsed networks, the imported modules) until the exit: the tables and figures make many
    short-lived cycles, and every full collection among them would traverse those tens of thousands of
    objects again. Nested uses freeze and unfreeze once.

    On the way out, one full collection of what was made inside (the frozen objects are not traversed)
    frees every cycle left: the figures' cycles outlive the young generations and die in the oldest,
    whose collections Python runs rarely. Left there, the next freeze would move them out of the
    collector's reach with the rest, and a worker's memory grew by about 12 MB a run with figures."""
    if _frozen_depth[0] == 0:
        gc.freeze()
    _frozen_depth[0] += 1
    try:
        yield
    finally:
        _frozen_depth[0] -= 1
        if _frozen_depth[0] == 0:
            gc.collect()
            gc.unfreeze()


def status_row(scenario_name: str, controller: str, status: str) -> dict:
    """The summary row of a run that did not finish: every metric empty, ``status`` as given."""
    return {**metrics.failed_row(scenario_name, controller, ""), "status": status}


def clean_failed_run(folder: Path) -> None:
    """A failed run's folder: no results of an earlier run beside its error row, no temporary files (of
    this process or of a worker that died); SUMO's log of the run is kept as ``sumo.log``."""
    if not folder.is_dir():
        return
    for name in (*report.RUN_FILES, *provenance.FILES, SSM_FILE, "obstacles.json"):
        if name != "sumo.log":
            (folder / name).unlink(missing_ok=True)
    logs = sorted(folder.glob(".sumo.log.*.part"), key=lambda p: p.stat().st_mtime)
    if logs:
        with contextlib.suppress(OSError):  # (sumo.log a folder: the log goes with the other parts)
            os.replace(logs[-1], folder / "sumo.log")
    for tmp in folder.glob(".*.part"):
        tmp.unlink(missing_ok=True)


def _remove_empty(folder: Path, out: Path) -> None:
    """Remove ``folder`` and its parents up to ``out`` while they are empty (a lean run leaves nothing)."""
    out = out.resolve()
    p = folder.resolve()
    while p != out and out in p.parents:
        try:
            p.rmdir()
        except OSError:  # not empty (another run's folder, a kept log)
            return
        p = p.parent


def make_out(out: Path) -> None:
    """Make the output folder ``out`` (``--out``) once the input is known to be good; :class:`InputError`
    when the file system refuses (a parent that cannot hold a folder, no permission)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"--out {out}: cannot make the folder ({e.strerror or e})") from None


def remove_stale_parts(out: Path) -> int:
    """Remove the temporary files (``.*.part``) a killed run or batch left under ``out``; returns how many."""
    if not out.is_dir():
        return 0
    n = 0
    for tmp in out.rglob(".*.part"):
        with contextlib.suppress(OSError):
            tmp.unlink()
            n += 1
    return n


def write_provenance(folder: Path, scene: scenes.Scene, controller: str, sumo_version: str) -> None:
    """``provenance.json`` (what produced the run) and ``scenario.toml`` (the scenario file as read, with
    its ``--set`` overrides applied)."""
    info = provenance.record(scene, controller, sumo_version)
    if scene.scenario.overrides:
        info["overrides"] = {p: v for p, v in scene.scenario.overrides}
    text = json.dumps(info, indent=2) + "\n"
    report.atomic_write(folder / "provenance.json", lambda tmp: tmp.write_text(text, encoding="utf-8"))
    sc = scene.scenario
    if sc.overrides:
        source = tomlfile.dumps(apply_overrides(scenario.read_raw(sc.path), sc.overrides)).encode()
    else:
        source = sc.path.read_bytes()
    report.atomic_write(folder / "scenario.toml", lambda tmp: tmp.write_bytes(source))


# --- tasks on the engine's workers ----------------------------------------------------------------

_bridge: SumoBridge | None = None  # this process's SUMO (libsumo: one simulation per process)
_last_scene: tuple[tuple, scenes.Scene] | None = None  # (file, mtime, overrides) of the last scene built here


@dataclass(frozen=True)
class Task:
    """One scenario file x controller, run on a worker (:mod:`cosim.engine`) into ``out``."""

    path: str  # scenario file
    name: str  # scenario name (for the summary row of a failed run)
    controller: str
    out: str = "results"
    options: RunOptions = RunOptions()
    overrides: tuple[Override, ...] = ()
    networks: str | None = None  # the folder its network is looked for in first (a sweep's variants)

    def run(self, deadline: float | None = None) -> dict:
        """The run's summary row; never raises."""
        global _bridge
        if _bridge is None:
            _bridge = SumoBridge()
        try:
            scene = _scene(self.path, self.overrides, self.networks)
        except InputError as e:
            return metrics.failed_row(self.name, self.controller, str(e))
        except Exception as e:  # a bug must not take the rest of a batch with it
            return metrics.failed_row(self.name, self.controller, f"{type(e).__name__}: {e}")
        return execute(scene, self.controller, Path(self.out), _bridge, self.options, deadline)

    def failed(self, status: str) -> dict:
        return status_row(self.name, self.controller, status)

    def cleanup(self) -> None:
        """After a worker died in this run (or it was stopped): its temporary files go, its log stays."""
        with contextlib.suppress(OSError):
            folder = run_folder(Path(self.out), self.name, self.controller)
            clean_failed_run(folder)
            _remove_empty(folder, Path(self.out))


def _scene(path: str, overrides: tuple[Override, ...] = (), networks: str | None = None) -> scenes.Scene:
    """The scene of a scenario file; a worker's tasks of one scenario (its controllers) share one."""
    global _last_scene
    key = (str(Path(path).resolve()), Path(path).stat().st_mtime_ns, repr(overrides), networks)
    if _last_scene is None or _last_scene[0] != key:
        search = Path(networks) if networks is not None else None
        _last_scene = (key, scenes.build(scenario.load(path, overrides, search)))
    return _last_scene[1]


def scenario_files(paths: list[str]) -> list[Path]:
    """Scenario files named by ``paths``: files as given, folders by their ``*.toml`` in name order."""
    files: list[Path] = []
    for p in map(Path, paths):
        try:
            if p.is_dir():
                files.extend(sorted(p.glob("*.toml")))
            elif p.exists():
                files.append(p)
            else:
                raise InputError(f"{p}: no such scenario file or folder")
        except OSError as e:  # a name too long, a loop of links
            raise InputError(f"{p}: cannot read ({e.strerror or e})") from None
    return files


def plan(
    files: list[Path], out: Path, only: str | None = None, options: RunOptions = RunOptions(),
    overrides: tuple[Override, ...] = (),
) -> tuple[list[Task], list[dict | None]]:  # fmt: skip
    """Tasks in a stable order and, in the same order, the failed rows of scenarios that did not load."""
    tasks: list[Task] = []
    rows: list[dict | None] = []
    names: dict[str, Path] = {}
    for f in files:
        path = str(f.resolve())  # workers may run elsewhere (another folder, another machine)
        try:
            sc = prepare(f, overrides)
            if sc.name in names:  # two runs writing into one folder would overwrite each other
                raise InputError(f"{f}: name: {sc.name!r} is also the name of {names[sc.name]}")
            names[sc.name] = f
        except InputError as e:
            tasks.append(Task(path, f.stem, only or "-", str(out.resolve()), options, overrides))
            rows.append(metrics.failed_row(f.stem, only or "-", str(e)))
            continue
        for c in (only,) if only else sc.controllers:
            tasks.append(Task(path, sc.name, c, str(out.resolve()), options, overrides))
            rows.append(None)
    return tasks, rows


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (``flock`` on the directory itself: no lock file is left) while
    ``cosim run`` reads, merges and writes its summary and report, so that runs into one folder at the same
    time take turns instead of one losing the other's rows. Where there is no ``flock`` (another OS, a file
    system without it), a warning on stderr and no lock. A batch writes its summary whole, without it."""
    fd = -1
    try:
        import fcntl  # POSIX

        fd = os.open(folder, os.O_RDONLY)
        fcntl.flock(fd, fcntl.LOCK_EX)
    except (ImportError, OSError) as e:
        print(f"cosim: {folder}: no lock for the summary ({e}): runs into it at once may lose rows", file=sys.stderr)
    try:
        yield
    finally:
        if fd >= 0:
            os.close(fd)  # releases the lock


def merge_summary(out: Path, rows: list[dict]) -> None:
    """Merge ``rows`` into ``out/summary.csv``: they replace the rows of the same scenario and controller;
    rows whose run folder no longer holds a summary (and is not a failed run's row) are dropped. A file
    that is not a cosim summary is replaced, with a line on stderr saying so."""
    import pandas as pd

    new = report.summary_frame(rows)
    path = out / "summary.csv"
    old = None
    if path.exists():
        try:
            old = report.read_summary(path)
        except InputError as e:  # not a CSV, not UTF-8, no rows or no key columns: said, then replaced
            print(f"cosim: {e}: replaced by the new rows", file=sys.stderr)
    if old is not None:
        # a summary of an older cosim lacks the newer columns: its rows stay, those cells empty
        old = old.reindex(columns=list(tables.SUMMARY_COLUMNS))
        keys = set(zip(new["scenario"], new["controller"], strict=True))
        keep = [
            (s, c) not in keys and (str(st) != "ok" or (run_folder(out, s, c) / "summary.csv").exists())
            for s, c, st in zip(old["scenario"], old["controller"], old["status"], strict=True)
        ]
        new = pd.concat([old.loc[keep], new], ignore_index=True)
    report.write_csv(path, new)


def run_batch(
    files: list[Path], out: Path, settings: engine.Settings, only: str | None = None,
    options: RunOptions = RunOptions(), overrides: tuple[Override, ...] = (),
) -> tuple[list[dict], bool]:  # fmt: skip
    """Every scenario x controller of ``files`` into ``out`` on the engine; writes ``out/summary.csv``
    (also when interrupted: the runs that did not finish say so). Returns the summary rows in task
    order and whether the batch was interrupted. A file that does not load is its row (the others run);
    when none loads, :class:`InputError` before anything is written."""
    tasks, rows = plan(files, out, only, options, overrides)
    if all(r is not None for r in rows):  # no file loads (or takes the overrides): bad input, nothing written
        more = f" (none of the {len(rows)} scenario files loads)" if len(rows) > 1 else ""
        raise InputError(str(rows[0]["status"]).removeprefix("error: ") + more)
    todo = [i for i, r in enumerate(rows) if r is None]

    def before_runs() -> None:  # once the cluster is reached: an unreachable one leaves no folder
        make_out(out)
        remove_stale_parts(out)

    outcome = engine.run([tasks[i] for i in todo], settings, before_runs=before_runs)
    for j, i in enumerate(todo):
        rows[i] = outcome.rows[j]
    done = [r for r in rows if r is not None]
    report.write_csv(out / "summary.csv", report.summary_frame(done))
    return done, outcome.interrupted
