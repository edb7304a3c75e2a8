"""``cosim replay``: a finished run again in SUMO, from its records, every vehicle where fcd.xml has it.

The run folder holds the records: ``fcd.xml`` (every vehicle's front bumper and angle at every step),
``actors.csv`` (each road user's size and class), ``provenance.json`` (the network's file),
``scenario.toml`` (the ego's size, the tick) and ``obstacles.json`` (the static obstacles' polygons).
Each step places every vehicle of that step's FCD record (``moveToXY``, exact position), then lets
SUMO step; in sumo-gui the view follows the ego. :func:`replay` returns the largest distance between
where SUMO then has a vehicle and where fcd.xml has it.
"""

from __future__ import annotations

import json
import math
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd

from cosim.config import VehicleParams
from cosim.errors import InputError
from cosim.sumo_bridge import EGO, SumoBridge

OBSTACLES_FILE = "obstacles.json"


def read_fcd(path: Path) -> list[tuple[float, dict[str, tuple[float, float, float]]]]:
    """(t [s], {vehicle: (x, y, angle)}) per FCD time step."""
    steps = []
    for ts in ET.parse(path).getroot().iter("timestep"):
        veh = {v.get("id"): (float(v.get("x")), float(v.get("y")), float(v.get("angle"))) for v in ts.iter("vehicle")}
        steps.append((float(ts.get("time")), veh))
    return steps


def _sizes(folder: Path) -> dict[str, tuple[float, float, str]]:
    """(length, width [m], vClass) of the ego and of every road user of the run."""
    scenario = tomllib.loads((folder / "scenario.toml").read_text(encoding="utf-8"))
    known = {f.name for f in VehicleParams.__dataclass_fields__.values()}
    p = VehicleParams(**{k: v for k, v in scenario.get("vehicle", {}).items() if k in known})
    sizes = {EGO: (p.length_m, p.width_m, "passenger")}
    ac = pd.read_csv(folder / "actors.csv")
    for row in ac[ac["kind"] != "static"].drop_duplicates("actor").itertuples():
        sizes[str(row.actor)] = (float(row.length_m), float(row.width_m), str(row.kind))
    return sizes


def replay(folder: Path, bridge: SumoBridge) -> float:
    """Replay the run in ``folder`` through ``bridge``; the largest replay-to-FCD distance [m]."""
    needed = ("fcd.xml", "actors.csv", "provenance.json", "scenario.toml")
    missing = [n for n in needed if not (folder / n).exists()]
    if missing:
        raise InputError(
            f"{folder}: not a run folder with its records (missing {', '.join(missing)}; rerun without --no-fcd)"
        )
    steps = read_fcd(folder / "fcd.xml")
    sizes = _sizes(folder)
    dt = round(steps[1][0] - steps[0][0], 6) if len(steps) > 1 else 0.01
    net_file = json.loads((folder / "provenance.json").read_text())["net_file"]
    bridge.start_replay(net_file, dt, str(folder / ".replay.log"))
    worst = 0.0
    try:
        obstacles = folder / OBSTACLES_FILE
        for oid, shape in (json.loads(obstacles.read_text()) if obstacles.exists() else {}).items():
            bridge.add_obstacle(oid, [tuple(p) for p in shape])
        present: set[str] = set()
        for k, (_, vehicles) in enumerate(steps):
            for vid in present - vehicles.keys():
                bridge.remove_recorded(vid)
            for vid, (x, y, angle) in vehicles.items():
                bridge.place_recorded(vid, x, y, angle, sizes.get(vid, (5.0, 1.8, "passenger")))
            present = set(vehicles)
            bridge.step()
            if k == 0:
                bridge.follow(EGO)
            got = bridge.front_positions()
            for vid, (x, y, _) in vehicles.items():
                gx, gy = got[vid]
                worst = max(worst, math.hypot(gx - x, gy - y))
    finally:
        bridge.close()
        (folder / ".replay.log").unlink(missing_ok=True)
    return worst
