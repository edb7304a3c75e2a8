"""``cosim bench``: time the co-simulation tick loop of one scenario and controller.

Medians over every tick of ``repeat`` runs (the first run warms caches and is included):
- ``controller_us_median``: tracking HOCLF + barrier terms + QP assembly + PIQP, per tick;
- ``step_us_median``: a whole co-simulation tick (read actors, control, integrate, moveToXY, SUMO step);
- ``sumo_step_us_median``: ``libsumo.simulationStep`` alone, measured in the same ticks;
- ``realtime_factor``: simulated seconds per wall-clock second of the tick loops (all ticks);
- ``realtime_factor_median_tick``: ``dt`` over the median tick, which scheduler pauses do not move.
"""

from __future__ import annotations

import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from cosim import batch, scene, simulate
from cosim.sumo_bridge import RunFiles, SumoBridge


def bench(scenario_path: str, controller: str, repeat: int = 3) -> dict:
    sc = batch.prepare(scenario_path)
    sn = scene.build(sc)
    bridge = SumoBridge()
    ctl, step, sumo, solve = [], [], [], []
    sim_s = wall_s = 0.0
    with tempfile.TemporaryDirectory(prefix="cosim-bench-") as tmp:
        for i in range(max(repeat, 1)):
            t0 = time.perf_counter()
            files = RunFiles(*(str(Path(tmp) / f"{n}{i}") for n in ("fcd", "log", "rou")))
            rec = simulate.run(sn, controller, bridge, files)
            wall = time.perf_counter() - t0
            ctl += [t.controller_us for t in rec.ticks]
            step += [t.step_us for t in rec.ticks]
            sumo += [t.sumo_step_us for t in rec.ticks]
            solve += [t.solve_us for t in rec.ticks]
            loop_s = sum(t.step_us for t in rec.ticks) * 1e-6
            sim_s += len(rec.ticks) * sc.dt_s
            wall_s += loop_s
            del wall  # start-up and file writing are not part of the tick loop
    return {
        "scenario": sc.name,
        "controller": controller,
        "dt_s": sc.dt_s,
        "runs": max(repeat, 1),
        "ticks": len(step),
        "controller_us_median": round(float(np.median(ctl)), 2),
        "piqp_us_median": round(float(np.median(solve)), 2),
        "step_us_median": round(float(np.median(step)), 2),
        "sumo_step_us_median": round(float(np.median(sumo)), 2),
        "realtime_factor": round(sim_s / wall_s, 1),
        # the same at the median tick: robust to the scheduler pauses of a shared machine
        "realtime_factor_median_tick": round(sc.dt_s / (float(np.median(step)) * 1e-6), 1),
        "python": platform.python_version(),
    }
