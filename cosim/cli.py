"""Command line: ``cosim run | batch | sweep | replay | check | report | networks | bench``.

Exit status: 0 when every run finished, 1 when a run failed (its summary row says why), 2 for bad
input (one line on stderr naming the file and the field; nothing is written for that run).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import NoReturn

from cosim.errors import InputError

SUMMARY_VIEW = [
    "scenario",
    "controller",
    "collided",
    "min_gap_m",
    "min_center_distance_m",
    "t_min_s",
    "max_lateral_error_m",
    "final_goal_distance_m",
    "qp_failed_ticks",
    "status",
]


MAX_DELAY_MS = 60_000.0  # replay --delay-ms: a minute between steps at most
MAX_BENCH_ROAD_USERS = 1000  # bench --actors: 20x the 50; SUMO's step alone is about 0.5 ms a tick there


def _print_rows(rows: list[dict]) -> None:
    import pandas as pd

    from cosim.tables import for_display

    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.max_colwidth", 60):
        table = for_display(pd.DataFrame(rows)[SUMMARY_VIEW])
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep=""))


def _run_with_progress(sn, controller: str, out: Path, bridge, options) -> dict:
    """One run of ``cosim run``; on a terminal, a progress line once it takes longer than a second."""
    from tqdm import tqdm

    from cosim import batch

    sc = sn.scenario

    def ticks(k: int) -> None:
        bar.update(k - bar.n)
        if k >= sc.ticks:
            bar.set_postfix_str("tables and figures")

    with tqdm(total=sc.ticks, desc=f"{sc.name} {controller}", unit="tick", delay=1.0, leave=False, disable=None) as bar:
        return batch.execute(sn, controller, out, bridge, options, on_ticks=ticks)


def cmd_run(args: argparse.Namespace) -> int:
    from cosim import batch, scene
    from cosim.config import CONTROLLERS
    from cosim.engine import sigterm_interrupts
    from cosim.sumo_bridge import SumoBridge

    if args.controller is not None and args.controller not in CONTROLLERS:
        raise InputError(
            f"--controller: unknown controller {args.controller!r}, expected one of {', '.join(CONTROLLERS)}"
        )
    overrides = _overrides(args)
    out = _out_folder(args.out)
    if args.gui:
        _check_display()
    sc = batch.prepare(args.scenario, overrides)
    controllers = [args.controller] if args.controller else list(sc.controllers)
    sn = scene.build(sc)
    # --gui: the same run through TraCI, live in sumo-gui at the scenario's step (real time)
    bridge = SumoBridge("traci", "sumo-gui", 1000.0 * sc.dt_s) if args.gui else SumoBridge()
    options = batch.RunOptions(fcd=not args.no_fcd, figures=not args.no_figures)
    batch.make_out(out)
    for c in controllers:  # what a killed cosim run of these left (batch and sweep do this for their folder)
        batch.remove_stale_parts(batch.run_folder(out, sc.name, c))
    rows: list[dict] = []
    interrupted = False
    with sigterm_interrupts():  # SIGTERM (a batch system's stop) ends the run as Ctrl-C does
        try:
            for c in controllers:
                rows.append(_run_with_progress(sn, c, out, bridge, options))
        except KeyboardInterrupt:  # the run under way cleaned its folder (batch.execute); its row says so
            interrupted = True
    rows += [batch.status_row(sc.name, c, "interrupted") for c in controllers[len(rows) :]]
    from cosim.report import write_report

    # the files first, then the printing: a reader that closes standard output early (| head) must not
    # leave the folder's summary of the runs before
    with batch.folder_lock(out):  # another cosim run into the folder merges before or after, not during
        batch.merge_summary(out, rows)  # the folder's summary and report stay consistent
        # interrupted: as a batch, the summary of what finished and no report (it draws figures)
        md = None if interrupted else write_report(out)[1]
    _print_rows(rows)
    if interrupted:
        print(f"cosim: interrupted; wrote {out / 'summary.csv'}", file=sys.stderr)
        return 130
    print(f"wrote {out / sc.name}/, {out / 'summary.csv'} and {md}")
    return _failed_runs(rows, out)


def _out_folder(text: str) -> Path:
    """``--out``: a folder that exists or can be made; bad input before anything runs."""
    if not text.strip():
        raise InputError("--out: an empty path (give a folder, e.g. --out results)")
    out = Path(text)
    try:
        if out.is_symlink() and not out.exists():
            raise InputError(f"--out {out}: a symbolic link to nothing")
        for p in (out, *out.parents):  # the first that exists must be a folder
            if p.exists():
                if not p.is_dir():
                    raise InputError(f"--out {out}: {p} is a file, not a folder")
                break
    except OSError as e:  # a name too long
        raise InputError(f"--out {out}: not a usable folder ({e.strerror or e})") from None
    return out


def _check_display() -> None:
    """``--gui`` opens sumo-gui's window: on Linux it needs a display (else sumo-gui ends at once)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("--gui: no display (DISPLAY and WAYLAND_DISPLAY are unset): sumo-gui cannot open its window")


def _failed_runs(rows: list[dict], out: Path) -> int:
    """Exit status 1 and a line on stderr when a run did not finish ok (its row says why), else 0."""
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        first = f"{failed[0]['scenario']}/{failed[0]['controller']}: {failed[0]['status']}"
        print(f"cosim: {len(failed)} of {len(rows)} runs failed (first {first}; every status in {out / 'summary.csv'})",
              file=sys.stderr)  # fmt: skip
    return 1 if failed else 0


def _overrides(args: argparse.Namespace) -> tuple:
    from cosim.overrides import parse_assignment

    return tuple(parse_assignment(a) for a in args.set or ())


def _settings(args: argparse.Namespace):
    """The engine's settings from --workers, --scheduler, --time-budget-s, --quiet (batch and sweep)."""
    from cosim import engine

    budget = args.time_budget_s
    if args.workers is not None and args.workers < 1:  # left out: one per core (the engine's 0)
        raise InputError(f"--workers: expected at least 1, got {args.workers}")
    if args.scheduler is not None and not args.scheduler.strip():  # else a local cluster, silently
        raise InputError("--scheduler: expected an address or a scheduler file, got an empty string")
    return engine.Settings(
        workers=args.workers or 0,
        scheduler=args.scheduler,
        time_budget_s=engine.DEFAULT_TIME_BUDGET_S if budget is None else budget,
        memory_limit=args.memory_limit,
        progress=not args.quiet,
    )


def cmd_batch(args: argparse.Namespace) -> int:
    from cosim import batch

    files = batch.scenario_files(args.paths or ["scenarios"])
    if not files:
        raise InputError(f"{', '.join(args.paths or ['scenarios'])}: no scenario files (*.toml)")
    out = _out_folder(args.out)
    settings = _settings(args)
    options = batch.RunOptions(fcd=not args.no_fcd, figures=not args.no_figures)
    rows, interrupted = batch.run_batch(files, out, settings, options=options, overrides=_overrides(args))
    _print_rows(rows)
    if interrupted:  # the summary of what finished is written; no report (it draws figures)
        print(f"cosim: interrupted; wrote {out / 'summary.csv'}", file=sys.stderr)
        return 130
    from cosim.report import write_report

    _, md = write_report(out)
    print(f"wrote {out / 'summary.csv'} and {md}")
    return _failed_runs(rows, out)


def cmd_sweep(args: argparse.Namespace) -> int:
    """A sweep file: its variants x controllers on the engine, runs.csv, rates.csv, heatmaps, report.md."""
    import pandas as pd

    from cosim import engine, sweep, sweep_report

    spec = sweep.load_spec(args.spec)
    out = _out_folder(args.out) if args.out is not None else sweep.default_out(spec.path)
    settings = _settings(args)
    if args.time_budget_s is None and spec.time_budget_s is not None:
        settings = engine.Settings(settings.workers, settings.scheduler, spec.time_budget_s, settings.memory_limit,
                                   settings.progress)  # fmt: skip
    pl = sweep.plan(spec, out, _overrides(args), progress=settings.progress)
    res = sweep.run(pl, settings, keep_runs=args.keep_runs)
    df = pd.DataFrame(res.rows, columns=sweep.columns(spec))
    ok = int((df["status"] == "ok").sum())
    print(
        f"{len(df)} runs ({res.ran} now, {len(df) - res.ran} from before), {ok} ok, {res.wall_s:.1f} s "
        f"(cluster start {res.start_s:.1f} s, runs {res.run_s:.1f} s on {res.workers} "
        f"worker{'s' if res.workers != 1 else ''})"
    )
    if res.interrupted:
        print(f"cosim: interrupted; wrote {out / 'runs.csv'} (unfinished runs marked interrupted)", file=sys.stderr)
        return 130
    grid_axes = tuple(p for p, _ in spec.grid)
    info = sweep_report.SweepInfo(
        spec.path.stem, spec.description, grid_axes, tuple(spec.axes), spec.heatmap, res.wall_s, res.workers
    )
    sweep_report.write_report(out, df, info)
    rt = pd.read_csv(out / "rates.csv")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        cols = ["controller", "runs", "failed", "collisions", "collision_rate", "collision_ci_low", "collision_ci_high",
                "min_gap_p05", "min_gap_p50"]  # fmt: skip
        print(rt[rt["axis"] == "all"][cols].to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep=""))
    print(f"wrote {out / 'runs.csv'}, {out / 'rates.csv'} and {out / 'report.md'}")
    return 0 if ok == len(df) else 1


def cmd_replay(args: argparse.Namespace) -> int:
    """A finished run again in SUMO (sumo-gui with --gui), from its fcd.xml."""
    from cosim.replay import replay
    from cosim.sumo_bridge import SumoBridge

    folder = Path(args.run_dir)
    if not folder.is_dir():
        raise InputError(f"{folder}: {'not a folder (give a run folder)' if folder.exists() else 'no such run folder'}")
    if not 0.0 <= args.delay_ms <= MAX_DELAY_MS:  # also NaN
        raise InputError(f"--delay-ms: expected 0 to {MAX_DELAY_MS:g} ms between steps, got {args.delay_ms}")
    if args.gui:
        _check_display()
    bridge = SumoBridge("traci", "sumo-gui", args.delay_ms) if args.gui else SumoBridge()
    worst = replay(folder, bridge)
    print(f"replayed {folder}: every vehicle within {worst:.3f} m of fcd.xml")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """Validate scenario and sweep files without running them: one line per file, exit 2 if any is bad."""
    from cosim import batch, scene, sweep

    default = ["scenarios", *(["scenarios/sweeps"] if Path("scenarios/sweeps").is_dir() else [])]
    files = batch.scenario_files(args.paths or default)
    if not files:
        raise InputError(f"{', '.join(args.paths or default)}: no scenario files (*.toml)")
    bad = 0
    for f in files:
        try:
            if sweep.is_sweep_file(f):  # the spec and every variant, as `cosim sweep` would write them
                spec = sweep.load_spec(f)
                pl = sweep.plan(spec, None, progress=True, scenes=True)
                n = len(pl.variants)
                print(f"ok     {f} (a sweep: {n} variant{'' if n == 1 else 's'})")
                continue
            scene.build(batch.prepare(f))
            print(f"ok     {f}")
        except InputError as e:
            bad += 1
            print(f"cosim: error: {e}", file=sys.stderr)
    kind = "scenario and sweep files" if any(map(sweep.is_sweep_file, files)) else "scenario files"
    print(f"{len(files) - bad} of {len(files)} {kind} are valid")
    return 2 if bad else 0


def cmd_report(args: argparse.Namespace) -> int:
    import pandas as pd

    from cosim.report import report_columns, write_report
    from cosim.tables import for_display

    folder = Path(args.dir)
    if folder.is_file() and folder.name == "summary.csv":  # the summary itself: its folder is meant
        folder = folder.parent
    elif folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: not a folder (give the results folder that holds summary.csv)")
    try:
        df, out = write_report(folder)
    except FileNotFoundError as e:
        raise InputError(str(e)) from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, KeyError) as e:
        raise InputError(f"{folder}: summary.csv is not a cosim summary ({type(e).__name__}: {e})") from None
    if args.markdown:  # one table of every run, as the README's measured tables are made
        from cosim.report import markdown_table

        print(markdown_table(df, ["scenario", "controller", *report_columns(df), "status"]))
        return 0
    cols = ["controller", *report_columns(df)]
    with pd.option_context("display.width", 250, "display.max_columns", len(cols)):
        for name, g in for_display(df).groupby("scenario", sort=False):
            print(f"== {name}")
            print(g[cols].to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep=""))
    print(f"wrote {out} and {folder / 'comparison.png'}")
    return 0


def cmd_networks(args: argparse.Namespace) -> int:
    from cosim.network import Network, all_networks

    base = Path(args.dir)
    if not base.is_dir():
        raise InputError(f"{base}: no such networks folder")
    if args.name is not None and (Path(args.name).name != args.name or args.name in ("", ".", "..")):
        raise InputError(f"networks {args.action} {args.name}: NAME is a folder of {base}, not a path (see --dir)")
    if args.name is not None and len(args.name.encode()) > 255:  # the OS refuses it: "File name too long"
        raise InputError(f"networks {args.action}: NAME is at most 255 bytes, got {len(args.name.encode())}")
    nets = [Network(args.name, base / args.name)] if args.name else all_networks(base)
    if not nets:  # a folder of none: say so, rather than print nothing
        print(f"{base}: no network folders (a network is a folder <name>/ with <name>.net.xml or its sources)")
        return 0
    failed = []  # building every network: one that fails is its line, and the others are built
    for n in nets:
        if not n.folder.is_dir():
            raise InputError(f"{n.folder}: no such network folder")
        if args.action == "build" and not n.sources() and n.net_file.exists():
            print(f"{n.name}: a .net.xml only, its own source: nothing to build ({n.net_file})")
        elif args.action == "build":
            try:
                n.build()
            except InputError as e:
                if args.name:
                    raise
                print(f"cosim: error: {e}", file=sys.stderr)
                failed.append(n.name)
                continue
            print(f"built {n.net_file}")
        elif not n.sources() and not n.net_file.exists():  # a folder of something else
            print(f"{n.name}: no {n.name}.net.xml and no sources (not a network folder: {n.folder})")
        else:
            state = f"stale: changed {', '.join(n.changed_files())}" if n.is_stale() else "up to date"
            print(f"{n.name}: {state} ({n.net_file})")
    return 2 if failed else 0


def cmd_bench(args: argparse.Namespace) -> int:
    from cosim.bench import SCALING_SCENARIO, bench
    from cosim.config import CONTROLLERS
    from cosim.sumo_bridge import SumoError

    if args.controller not in CONTROLLERS:
        raise InputError(
            f"--controller: unknown controller {args.controller!r}, expected one of {', '.join(CONTROLLERS)}"
        )
    if args.repeat < 1:
        raise InputError(f"--repeat: expected at least 1 run, got {args.repeat}")
    if args.peer_ticks < 0:
        raise InputError(f"--peer-ticks: expected 0 (all) or more ticks, got {args.peer_ticks}")
    if args.scenario is None:  # the shipped benchmark scene, wherever cosim runs from
        args.scenario = str(SCALING_SCENARIO)
    modes = [m for m, on in (("fcd", args.fcd), ("no_fcd", args.no_fcd)) if on] or ["fcd", "no_fcd"]
    try:
        actors = [int(n) for n in args.actors.split(",")] if args.actors else []
    except ValueError:
        raise InputError(f"--actors: expected counts like 0,10,20, got {args.actors!r}") from None
    if any(not 0 <= n <= MAX_BENCH_ROAD_USERS for n in actors):
        raise InputError(f"--actors: counts must be 0..{MAX_BENCH_ROAD_USERS}, got {args.actors!r}")
    if len(set(actors)) < len(actors):  # a count twice: with 5,5 the slope was fitted to no spread at all
        raise InputError(f"--actors: each count once, got {args.actors!r}")
    if args.peer and args.set:
        raise InputError("--set: not with --peer (the peer runs the scenario file as it is)")
    if args.peer and actors:
        raise InputError("--actors: not with --peer (the peer runs the scenario file's road users)")
    if args.peer and args.fcd and args.no_fcd:
        raise InputError("--fcd and --no-fcd: --peer runs one of them (default: with FCD)")
    try:
        if args.peer:
            from cosim.peer import compare  # the optional extra (cvxpy): imported only here

            fcd = not args.no_fcd
            result = compare(args.scenario, args.controller, args.peer_ticks, args.repeat, args.peer_solver, fcd)
        else:
            result = bench(args.scenario, args.controller, args.repeat, modes, actors, overrides=_overrides(args))
    except ImportError as e:
        print(f'cosim: bench --peer needs the peer extra (pip install -e ".[peer]"): {e}', file=sys.stderr)
        return 1
    except (SumoError, ValueError, RuntimeError) as e:
        print(f"cosim: bench failed: {str(e).splitlines()[0]}", file=sys.stderr)
        return 1
    try:
        text = json.dumps(result, indent=None, allow_nan=False)  # NaN is no JSON: say so, not print it
    except ValueError as e:
        print(f"cosim: bench failed: {e} (a measure had no ticks)", file=sys.stderr)
        return 1
    print(text)
    return 0


def _add_outputs(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-fcd", action="store_true", help="no fcd.xml (SUMO's FCD output: two thirds of its step)")
    p.add_argument("--no-figures", action="store_true", help="no PNG figures (about 0.4 s a run)")


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set", action="append", metavar="PATH=VALUE",
        help="override a scenario value by its dotted path, e.g. ego.speed_mps=12 or actors.bike.speed_mps=5 "
        "(repeatable; VALUE is a TOML value, else a string)",
    )  # fmt: skip


def _add_engine(p: argparse.ArgumentParser) -> None:
    from cosim.engine import DEFAULT_MEMORY_LIMIT, DEFAULT_TIME_BUDGET_S

    p.add_argument(
        "--workers",
        "--jobs",
        type=int,
        default=None,
        help="local worker processes (default: cores, fewer if the memory holds fewer at --memory-limit)",
    )
    p.add_argument("--scheduler", default=None, help="an existing Dask cluster: its address or scheduler file")
    p.add_argument(
        "--time-budget-s", type=float, default=None,
        help=f"wall time of one run before it is stopped as a timeout (default {DEFAULT_TIME_BUDGET_S:g})",
    )  # fmt: skip
    p.add_argument(
        "--memory-limit", default=DEFAULT_MEMORY_LIMIT,
        help=f"memory of each local worker process; Dask restarts one at 95 %% (default {DEFAULT_MEMORY_LIMIT})",
    )  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _run_command(sub: argparse._SubParsersAction) -> None:
    """``cosim run``."""
    r = sub.add_parser("run", help="run one scenario (every controller it lists, or --controller)")
    r.add_argument("scenario", help="a scenario file (TOML, see README: Writing a scenario)")
    r.add_argument(
        "--controller", default=None,
        help="only this controller: hoclf, hoclf-hocbf or hoclf-hocbf-brake (default: every one the file lists)",
    )  # fmt: skip
    r.add_argument(
        "--out", default="results",
        help="output folder; the run goes to OUT/<scenario>/<controller>/, summary.csv and report.md are merged "
        "(default: results)",
    )  # fmt: skip
    _add_outputs(r)
    r.add_argument(
        "--gui", action="store_true",
        help="watch the run live in sumo-gui at the scenario's step in real time (SUMO through TraCI; same summary)",
    )  # fmt: skip
    _add_set(r)
    r.set_defaults(func=cmd_run)


def _batch_command(sub: argparse._SubParsersAction) -> None:
    """``cosim batch``."""
    b = sub.add_parser("batch", help="run scenarios x controllers in worker processes")
    b.add_argument("paths", nargs="*", help="scenario files or folders (default: scenarios/)")
    b.add_argument(
        "--out",
        default="results",
        help="output folder: OUT/summary.csv, OUT/report.md, a folder per run (default: results)",
    )
    _add_engine(b)
    _add_outputs(b)
    _add_set(b)
    b.set_defaults(func=cmd_batch)


def _sweep_command(sub: argparse._SubParsersAction) -> None:
    """``cosim sweep``."""
    sw = sub.add_parser("sweep", help="a sweep file: variants x controllers on Dask, rates, heatmaps, report")
    sw.add_argument("spec", help="a sweep file (TOML: base, [grid], [random], ...)")
    sw.add_argument("--out", default=None, help="default: results/sweeps/<sweep file name>/")
    sw.add_argument("--keep-runs", action="store_true", help="keep every run's folder (tables, FCD, figures)")
    _add_engine(sw)
    _add_set(sw)
    sw.set_defaults(func=cmd_sweep)


def _replay_command(sub: argparse._SubParsersAction) -> None:
    """``cosim replay``."""
    rpl = sub.add_parser("replay", help="replay a finished run in SUMO from its fcd.xml (sumo-gui with --gui)")
    rpl.add_argument("run_dir", help="a run folder: DIR/<scenario>/<controller>/")
    rpl.add_argument("--gui", action="store_true", help="in sumo-gui, the view following the ego")
    rpl.add_argument("--delay-ms", type=float, default=10.0, help="sumo-gui's pause between steps [ms] (default 10)")
    rpl.set_defaults(func=cmd_replay)


def _check_command(sub: argparse._SubParsersAction) -> None:
    """``cosim check``."""
    c = sub.add_parser("check", help="validate scenario and sweep files without running (exit 0, or 2, one line each)")
    c.add_argument(
        "paths", nargs="*", help="scenario or sweep files or folders (default: scenarios/, scenarios/sweeps/)"
    )
    c.set_defaults(func=cmd_check)


def _report_command(sub: argparse._SubParsersAction) -> None:
    """``cosim report``."""
    rp = sub.add_parser("report", help="tables, a comparison figure and report.md for a results folder")
    rp.add_argument("dir", nargs="?", default="results", help="a results folder with summary.csv (default: results)")
    rp.add_argument("--markdown", action="store_true", help="print one markdown table of every run instead")
    rp.set_defaults(func=cmd_report)


def _networks_command(sub: argparse._SubParsersAction) -> None:
    """``cosim networks``."""
    n = sub.add_parser("networks", help="list networks, or rebuild them with netconvert")
    n.add_argument(
        "action", choices=["build", "list"], help="list: which networks are stale and why; build: netconvert"
    )
    n.add_argument("name", nargs="?", help="only this network (default: every network of --dir)")
    n.add_argument("--dir", default="networks", help="the folder of network folders (default: networks)")
    n.set_defaults(func=cmd_networks)


def _bench_command(sub: argparse._SubParsersAction) -> None:
    """``cosim bench``."""
    m = sub.add_parser("bench", help="time the tick loop, with and without FCD; prints one JSON object")
    m.add_argument(
        "--scenario",
        default=None,
        help="a scenario file (default: scenarios/dynamic_obstacle.toml of cosim's checkout, from any folder)",
    )
    m.add_argument("--controller", default="hoclf-hocbf", help="default: hoclf-hocbf")
    m.add_argument(
        "--repeat", type=int, default=3,
        help="runs per mode, the medians over all their ticks; with --actors, rounds of every count, the best "
        "round per count (default 3)",
    )  # fmt: skip
    m.add_argument("--fcd", action="store_true", help="only with SUMO's FCD output (default: with and without)")
    m.add_argument("--no-fcd", action="store_true", help="only without SUMO's FCD output")
    m.add_argument(
        "--actors", default="",
        help="N,N,...: bicyclists added to dynamic_obstacle; the cost per road user [us/tick] by least squares "
        "(default: none)",
    )  # fmt: skip
    m.add_argument(
        "--peer",
        action="store_true",
        help="also run it through TraCI + cvxpy (rebuilt, parametrised): medians, ratios, deviations; with "
        "SUMO's FCD output in every run unless --no-fcd",
    )
    m.add_argument("--peer-ticks", type=int, default=0, help="with --peer: measure the first N ticks (0: all)")
    m.add_argument("--peer-solver", default=None, help="with --peer: cvxpy's solver (default: PIQP if installed)")
    _add_set(m)
    m.set_defaults(func=cmd_bench)


class _Parser(argparse.ArgumentParser):
    """argparse with a usage mistake as one line on stderr, exit 2 (as every bad input); ``--help``
    still shows the usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"cosim: error: {message} (see {self.prog} --help)\n")


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog="cosim", description="SUMO co-simulation of a HOCLF-HOCBF-QP ego vehicle")
    sub = p.add_subparsers(dest="command", required=True)
    _run_command(sub)
    _batch_command(sub)
    _sweep_command(sub)
    _replay_command(sub)
    _check_command(sub)
    _report_command(sub)
    _networks_command(sub)
    _bench_command(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        code = args.func(args)
        sys.stdout.flush()  # a reader that closed standard output shows here, not at the interpreter's exit
        return code
    except InputError as e:
        print(f"cosim: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("cosim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # standard output's reader closed it (`| head`): say so, and print nothing more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print("cosim: error: standard output: Broken pipe (its reader closed it)", file=sys.stderr)
        return 1
    except OSError as e:  # the file system refused a write (a folder where a file goes, a full disk): not a bug
        target = e.filename2 or e.filename or ""  # a rename names the file it was to replace second
        print(f"cosim: error: {target}: {e.strerror or e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
