"""``cosim bench``: time the co-simulation tick loop of one scenario and controller.

One JSON object per call. Per FCD mode (``fcd``: SUMO writes its FCD output, as ``cosim run`` does by
default; ``no_fcd``: without it), medians over every tick of ``repeat`` runs (the first run warms
caches and is included):

- ``step_us_median``: a whole tick (sense, constrain, PIQP, act, plant, moveToXY, SUMO step, record);
- ``sumo_step_us_median``: SUMO's step alone (``SumoBridge.step``), measured in the same ticks;
- ``piqp_us_median``: PIQP setup + solve of every QP of the tick;
- ``controller_us_median``: tracking HOCLF + barrier terms + QP assembly + PIQP;
- ``python_us_median``: per tick, the tick less SUMO's step less PIQP (the Python between them), and
  ``python_share``, that over the median tick;
- ``realtime_factor``: simulated seconds per wall-clock second of all ticks; ``realtime_factor_median_tick``:
  ``dt`` over the median tick, which scheduler pauses do not move;
- ``rows_us_per_tick``: building the tick's output rows after the loop, per tick;
- ``isolated_sumo_step_us_median``: the same scene in SUMO stepped on its own, as many steps, with no
  controller and nothing sent (:func:`cosim.simulate.sumo_alone`);
- ``isolated_piqp_us_median``: every QP of one run solved again in a tight loop, per tick;
- ``tick_over_isolated``: ``step_us_median`` over the sum of the two isolated medians;
- ``isolated_bridge_us_median``: the tick's other calls into SUMO, replayed alone on the loop's own ego
  trajectory (:func:`isolated_bridge`): reading the road users and placing the ego, SUMO's own work
  (getters, ``moveToXY``'s map matching) and the bridge's, which ``python_us_median`` counts;
- ``interleaved_sumo_step_us_median``, ``interleaved_piqp_us_median``: SUMO and PIQP taking turns with only
  a minimal loop between them (no sensing, rows, plant or recording), SUMO's step then the tick's QPs
  (:func:`interleaved`): what each costs when the other has just run on the same core (caches, branch
  predictors); ``tick_over_interleaved``: ``step_us_median`` over their sum.

``actors`` (with ``--actors N,...``): the cost of extra road users. The scaling scene is
dynamic_obstacle with N more bicyclists ahead of the ego, riding away from it
(:func:`with_road_users`: their barriers never bind), the sensing range raised to the whole road so
every one of them is in the QP (``relaxed_ticks`` per N shows the controller's decisions hardly
change). Per N the medians above and SUMO's isolated step, each the best of ``repeat`` interleaved
rounds (every N once a round), and the least-squares slope of each over N (``slope_us_per_road_user``).

``compiled``: the cosim modules that ran compiled (``setup.py``); [] when cosim runs as plain Python.

A comparison that runs the same scenario another way adds its own top-level key: ``bench(...,
comparisons={"name": fn})`` with ``fn(case: Case) -> dict``.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import platform
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from time import perf_counter_ns
from typing import NamedTuple

import numpy as np

import cosim
from cosim import batch, scene, simulate
from cosim.errors import InputError
from cosim.frames import front_from_cg
from cosim.overrides import Override
from cosim.qp import TracedQP
from cosim.scene import Scene
from cosim.sumo_bridge import ActorRoute, RunFiles, SumoBridge

SCALING_SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "dynamic_obstacle.toml"
SCALING_SENSING_RANGE_M = 500.0  # the whole 400 m road: every added road user is in the QP
SCALING_LANES = (1, 2, 3)  # of edge E0: bike lane, the ego's car lane, the overtaking lane
SCALING_SPAN_M = (70.0, 230.0)  # departure positions on E0 [m]; after 11 s at 13.8 m/s all still on it
SCALING_SPEED_MPS = 13.8
FCD_MODES = {"fcd": True, "no_fcd": False}
MIN_TICKS = 10  # of a benched run


class Case(NamedTuple):
    """What one bench call times: the scene, the controller, how many runs, and a folder for SUMO's files."""

    scene: Scene
    controller: str
    repeat: int
    tmp: Path


def _r(x: float) -> float:
    return round(float(x), 2)


def _files(tmp: Path, tag: str, fcd: bool) -> RunFiles:
    return RunFiles(str(tmp / f"fcd_{tag}.xml") if fcd else None, str(tmp / f"log_{tag}"), str(tmp / f"rou_{tag}"))


def tick_stats(case: Case, fcd: bool, bridge: SumoBridge) -> dict:
    """The loop's medians over ``case.repeat`` runs (module docstring)."""
    cols: dict[str, list[float]] = {"step": [], "sumo": [], "piqp": [], "ctl": []}
    rows_s = 0.0
    relaxed = 0
    for i in range(case.repeat):
        rec = simulate.run(case.scene, case.controller, bridge, _files(case.tmp, f"run{i}", fcd))
        cols["step"] += [t.step_us for t in rec.ticks]
        cols["sumo"] += [t.sumo_step_us for t in rec.ticks]
        cols["piqp"] += [t.solve_us for t in rec.ticks]
        cols["ctl"] += [t.controller_us for t in rec.ticks]
        rows_s += rec.rows_s
        relaxed += sum(t.relaxed for t in rec.ticks)
    step, sumo, piqp = (np.asarray(cols[k]) for k in ("step", "sumo", "piqp"))
    python = step - sumo - piqp
    dt = case.scene.scenario.dt_s
    step_med = float(np.median(step))
    return {
        "ticks": len(step),
        "step_us_median": _r(step_med),
        "sumo_step_us_median": _r(np.median(sumo)),
        "piqp_us_median": _r(np.median(piqp)),
        "controller_us_median": _r(np.median(cols["ctl"])),
        "python_us_median": _r(np.median(python)),
        "python_share": round(float(np.median(python)) / step_med, 3),
        "realtime_factor": round(len(step) * dt / (step.sum() * 1e-6), 1),
        "realtime_factor_median_tick": round(dt / (step_med * 1e-6), 1),
        "rows_us_per_tick": _r(rows_s * 1e6 / len(step)),
        "relaxed_ticks": relaxed // case.repeat,  # per run
    }


def isolated_sumo(case: Case, fcd: bool, bridge: SumoBridge) -> float:
    """Median [us] of SUMO's step with the same scene and no controller, over ``repeat`` runs."""
    ticks = case.scene.scenario.ticks
    steps = [
        us
        for i in range(case.repeat)
        for us in simulate.sumo_alone(case.scene, bridge, _files(case.tmp, f"iso{i}", fcd), ticks)
    ]
    return float(np.median(steps))


class Traced(NamedTuple):
    """One run of a case, kept to be replayed piece by piece."""

    qps: list[list[TracedQP]]  # per tick, the QPs it solved
    placements: list[tuple[float, float, float, float, float]]  # per tick, place_ego's arguments


def traced_run(case: Case, bridge: SumoBridge) -> Traced:
    """The QPs of one run of the case, tick by tick, their workspaces no longer recording (to be solved
    again), and where each tick placed the ego (its next state's front bumper [m], yaw [rad], speed
    [m/s] and the acceleration [m/s^2] that took it there). A tick whose steer interval came out empty in
    ``Controller.step``'s test has no hard QP, only the relaxed one; a tick with non-finite QP data has
    none, as in the loop (where its ``piqp_us`` is 0)."""
    trace: list[list[TracedQP]] = []
    rec = simulate.run(case.scene, case.controller, bridge, _files(case.tmp, "trace", False), qp_trace=trace)
    for tick in trace:
        for traced in tick:
            traced.workspace.trace = None
    p, ticks = case.scene.params, rec.ticks
    placements = [
        (*front_from_cg(p, nxt.ego_x_m, nxt.ego_y_m, nxt.ego_psi_rad), nxt.ego_psi_rad, nxt.ego_v_mps, now.accel_mps2)
        for now, nxt in itertools.pairwise(ticks)
    ]
    return Traced(trace, placements)


def _solve_tick(qps: list[TracedQP]) -> float:
    """PIQP's setup + solve of one tick's QPs again [us]; a solve that ends otherwise than the traced one
    raises (its time would be of another path through PIQP)."""
    us = 0.0
    for traced in qps:
        sol = traced.solve_again()
        if sol.status != traced.status:
            raise RuntimeError(f"a traced QP solved again gave PIQP status {sol.status}, not {traced.status}")
        us += sol.solve_us
    return us


def isolated_piqp(case: Case, trace: list[list[TracedQP]]) -> float:
    """Median per tick [us] of PIQP solving the QPs of one run again, one after another in a tight loop
    (each QP ``repeat`` times; the same workspaces, so the same setup + solve as in the loop)."""
    return float(np.median([_solve_tick(qps) for _ in range(case.repeat) for qps in trace]))


def isolated_bridge(case: Case, fcd: bool, bridge: SumoBridge, placements: list[tuple]) -> float:
    """Median per tick [us] of the tick's calls into SUMO besides its step, replayed with nothing else
    between them: the scene in SUMO alone, as :func:`isolated_sumo` steps it, and after step ``k`` the
    road users read (``SumoBridge.actors``) and the ego placed where the loop's run placed it at tick
    ``k`` (``SumoBridge.place_ego``), these two timed, over ``repeat`` runs. Past the run's last placement
    the ego is left to SUMO."""
    calls: list[float] = []

    def sense_and_place(k: int) -> None:
        if k < len(placements):
            t0 = perf_counter_ns()
            bridge.actors()
            bridge.place_ego(*placements[k])
            calls.append((perf_counter_ns() - t0) * 1e-3)

    for i in range(case.repeat):
        files = _files(case.tmp, f"bridge{i}", fcd)
        simulate.sumo_alone(case.scene, bridge, files, case.scene.scenario.ticks, after_step=sense_and_place)
    return float(np.median(calls))


def interleaved(case: Case, fcd: bool, bridge: SumoBridge, trace: list[list[TracedQP]]) -> tuple[float, float]:
    """SUMO and PIQP taking turns with only this function's minimal loop between them (no sensing, rows,
    plant or recording): the scene in SUMO alone, as :func:`isolated_sumo` steps it, and after step ``k``
    the QPs the loop solved at tick ``k`` (none past the run's last tick). Medians [us] of the step and of
    a tick's solves over ``repeat`` runs: what the two cost when they share the core with each other only,
    between their isolated times and their times in the loop."""
    steps: list[float] = []
    solves: list[float] = []

    def solve_tick(k: int) -> None:
        if k < len(trace):
            solves.append(_solve_tick(trace[k]))

    for i in range(case.repeat):
        files = _files(case.tmp, f"mix{i}", fcd)
        steps += simulate.sumo_alone(case.scene, bridge, files, case.scene.scenario.ticks, after_step=solve_tick)
    return float(np.median(steps)), float(np.median(solves))


def with_road_users(sn: Scene, n: int) -> Scene:
    """The scaling scene: ``sn`` (dynamic_obstacle) with ``n`` bicyclists ahead on the ego's edge (bike
    lane and both car lanes, 50 m or more ahead of the ego at the start), riding east at 13.8 m/s, faster
    than the ego's 12 m/s: they pull away, so their barriers never bind (oncoming ones, even 7 m beside
    the path, made the braking-free HOCBF swerve); the sensing range covers the whole road."""
    per_lane = -(-n // len(SCALING_LANES))  # ceil
    spacing_m = SCALING_SPAN_M[1] - SCALING_SPAN_M[0]
    extra = [
        ActorRoute(
            f"bench_{i}", "bicycle", ("E0",), SCALING_LANES[i % len(SCALING_LANES)],
            SCALING_SPAN_M[0] + spacing_m * (i // len(SCALING_LANES)) / max(per_lane, 1), 0.0, SCALING_SPEED_MPS,
        )
        for i in range(n)
    ]  # fmt: skip
    sc = sn.scenario
    gains = dataclasses.replace(sc.gains, sensing_range_m=SCALING_SENSING_RANGE_M)
    return dataclasses.replace(
        sn, scenario=dataclasses.replace(sc, gains=gains), actor_routes=(*sn.actor_routes, *extra)
    )


def actor_scaling(
    controller: str, counts: Sequence[int], case: Case, fcd: bool, bridge: SumoBridge, base: Scene
) -> dict:
    """Per count of added road users, the loop's medians; the least-squares slope of each over the count.
    ``case`` gives the rounds and the folder; ``base``: the scaling scene before any is added.

    The counts are run in ``case.repeat`` interleaved rounds, one run of every count a round, and each
    median of a count is the best of its rounds: a disturbed run, or the machine's speed drifting while
    the counts run one after the other, moves one point of one round rather than the slope.
    ``relaxed_ticks``: the first round's."""
    scenes = [with_road_users(base, n) for n in counts]
    rounds = []
    for _ in range(case.repeat):
        per_n = []
        for sn in scenes:
            at_n = Case(sn, controller, 1, case.tmp)
            stats = tick_stats(at_n, fcd, bridge)
            stats["isolated_sumo_step_us_median"] = _r(isolated_sumo(at_n, fcd, bridge))
            per_n.append(stats)
        rounds.append(per_n)
    keys = ("step_us_median", "sumo_step_us_median", "controller_us_median", "piqp_us_median", "python_us_median",
            "isolated_sumo_step_us_median")  # fmt: skip
    out: dict = {"added_road_users": list(counts), "rounds": case.repeat}
    out.update({k: [min(r[i][k] for r in rounds) for i in range(len(counts))] for k in keys})
    out["relaxed_ticks"] = [s["relaxed_ticks"] for s in rounds[0]]
    if len(counts) > 1:
        out["slope_us_per_road_user"] = {
            k.removesuffix("_median"): round(float(np.polyfit(counts, out[k], 1)[0]), 3) for k in keys
        }
    return out


def bench(
    scenario_path: str,
    controller: str,
    repeat: int = 3,
    modes: Sequence[str] = tuple(FCD_MODES),
    actors: Sequence[int] = (),
    comparisons: Mapping[str, Callable[[Case], dict]] | None = None,
    overrides: Sequence[Override] = (),
) -> dict:
    """The JSON object of the module docstring, for FCD ``modes`` (``fcd``, ``no_fcd``); ``overrides``
    (``--set``) apply to the scenario and to the scaling scene of ``actors``."""
    sc = batch.prepare(scenario_path, tuple(overrides))
    if sc.ticks < MIN_TICKS:  # the isolated replays and the medians need ticks to be of
        raise InputError(f"{scenario_path}: duration_s: cosim bench needs at least {MIN_TICKS} ticks, got {sc.ticks}")
    # the scaling scene too, before anything is timed: an override it cannot take fails now, not after minutes
    scaling = scene.build(batch.prepare(SCALING_SCENARIO, tuple(overrides))) if actors else None
    bridge = SumoBridge()
    if repeat < 1:
        raise ValueError(f"repeat: at least 1 run, got {repeat}")
    result: dict = {"scenario": sc.name, "controller": controller, "dt_s": sc.dt_s, "runs": repeat}
    with tempfile.TemporaryDirectory(prefix="cosim-bench-") as tmp:
        case = Case(scene.build(sc), controller, repeat, Path(tmp))
        traced = traced_run(case, bridge)
        trace = traced.qps
        piqp_alone = isolated_piqp(case, trace)
        for mode in modes:
            fcd = FCD_MODES[mode]
            stats = tick_stats(case, fcd, bridge)
            sumo_alone = isolated_sumo(case, fcd, bridge)
            stats["isolated_sumo_step_us_median"] = _r(sumo_alone)
            stats["isolated_piqp_us_median"] = _r(piqp_alone)
            stats["tick_over_isolated"] = round(stats["step_us_median"] / (sumo_alone + piqp_alone), 2)
            stats["isolated_bridge_us_median"] = _r(isolated_bridge(case, fcd, bridge, traced.placements))
            sumo_mixed, piqp_mixed = interleaved(case, fcd, bridge, trace)
            stats["interleaved_sumo_step_us_median"] = _r(sumo_mixed)
            stats["interleaved_piqp_us_median"] = _r(piqp_mixed)
            stats["tick_over_interleaved"] = round(stats["step_us_median"] / (sumo_mixed + piqp_mixed), 2)
            result[mode] = stats
        if actors:
            result["actors"] = {
                mode: actor_scaling(controller, actors, case, FCD_MODES[mode], bridge, scaling) for mode in modes
            }
        for name, fn in (comparisons or {}).items():
            result[name] = fn(case)
    result["machine"] = {"python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
                         "cores": os.cpu_count()}  # fmt: skip
    result["compiled"] = cosim.compiled_modules()  # setup.py's Cython build, or [] for plain Python
    return result
