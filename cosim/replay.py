"""``cosim replay``: a finished run again in SUMO, from its records, every vehicle where fcd.xml has it.

The run folder holds the records: ``fcd.xml`` (every vehicle's front bumper and angle at every step;
its time steps give the step length), ``actors.csv`` (the size and class SUMO gave each road user that
came within sensing range), ``provenance.json`` (the network's file), ``scenario.toml`` (the ego's size,
and every road user's class, whose size stands in where ``actors.csv`` has none) and ``obstacles.json``
(the static obstacles' polygons).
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
from typing import NamedTuple
from xml.sax import SAXParseException

import pandas as pd

from cosim.config import VehicleParams
from cosim.errors import InputError
from cosim.network import load_network
from cosim.scenario import VCLASS_SIZE_M
from cosim.sumo_bridge import EGO, SumoBridge, SumoError

OBSTACLES_FILE = "obstacles.json"
MIN_STEP_S = 0.001  # SUMO's smallest step length
MAX_ANGLE_DEG = 360.0  # SUMO writes angles in [0, 360); with 1e300 the replay ran on for 10 min and more
MAX_SIZE_M = 100.0  # a road user's length or width: above it, or not above 0, the record is damaged


def read_fcd(path: Path) -> list[tuple[float, dict[str, tuple[float, float, float]]]]:
    """(t [s], {vehicle: (x, y, angle)}) per FCD time step."""
    steps = []
    for ts in ET.parse(path).getroot().iter("timestep"):
        veh = {v.get("id"): (float(v.get("x")), float(v.get("y")), float(v.get("angle"))) for v in ts.iter("vehicle")}
        steps.append((float(ts.get("time")), veh))
    return steps


def _ego_size(path: Path) -> tuple[float, float, str]:
    """The ego's (length, width [m], vClass) from the run's ``scenario.toml``."""
    scenario = tomllib.loads(path.read_text(encoding="utf-8"))
    known = {f.name for f in VehicleParams.__dataclass_fields__.values()}
    p = VehicleParams(**{k: v for k, v in scenario.get("vehicle", {}).items() if k in known})
    missing = [k for k in ("network", "ego") if k not in scenario]  # every scenario file has them
    if missing:  # an emptied file gave the default car, silently
        raise ValueError(f"not the run's scenario file: no {missing[0]}")
    return p.length_m, p.width_m, "passenger"


def _scenario_road_user_sizes(path: Path) -> dict[str, tuple[float, float, str]]:
    """(length, width [m], vClass) of every road user of the run's ``scenario.toml``, by its class: what
    SUMO gives a vehicle of that class (``actors.csv`` has SUMO's own, but only of those that came within
    sensing range)."""
    scenario = tomllib.loads(path.read_text(encoding="utf-8"))
    return {str(a["id"]): (*VCLASS_SIZE_M[a["vclass"]], a["vclass"]) for a in scenario.get("actors", [])}


def _scenario_obstacle_ids(path: Path) -> list[str]:
    """The ids of the static obstacles of the run's ``scenario.toml`` (``obstacles.json`` has their polygons)."""
    return [str(o["id"]) for o in tomllib.loads(path.read_text(encoding="utf-8")).get("obstacles", [])]


def _road_user_sizes(path: Path) -> dict[str, tuple[float, float, str]]:
    """(length, width [m], vClass) of every road user of the run's ``actors.csv``."""
    ac = pd.read_csv(path)
    return _checked_sizes({
        str(row.actor): (float(row.length_m), float(row.width_m), str(row.kind))
        for row in ac[ac["kind"] != "static"].drop_duplicates("actor").itertuples()
    })  # fmt: skip


class Records(NamedTuple):
    """What a replay reads from a run folder, checked before SUMO starts."""

    steps: list[tuple[float, dict[str, tuple[float, float, float]]]]  # read_fcd's
    sizes: dict[str, tuple[float, float, str]]  # vehicle id -> (length, width [m], vClass)
    net_file: str  # the network the run ran on (provenance.json)
    obstacles: dict[str, list[tuple[float, float]]]  # static obstacles' polygons [m]


# what reading a damaged record raises (parsers, missing keys and columns, wrong types, a bad vehicle size)
RECORD_ERRORS = (
    OSError,
    ValueError,
    KeyError,
    TypeError,
    AttributeError,
    IndexError,
    ET.ParseError,
    SAXParseException,
    InputError,
)


def _record(folder: Path, name: str, read):
    """``read(folder / name)``; a damaged file is an :class:`InputError` naming it."""
    try:
        return read(folder / name)
    except RECORD_ERRORS as e:
        first = str(e).splitlines()[0] if str(e) else ""
        raise InputError(f"{folder / name}: a damaged record ({type(e).__name__}: {first})") from None


def _net_file(path: Path) -> str:
    net = json.loads(path.read_text(encoding="utf-8"))["net_file"]
    if not isinstance(net, str) or not Path(net).is_file():
        raise ValueError(f"net_file {net!r} is no file here (a results folder moved from where it ran?)")
    _, root = next(ET.iterparse(net, events=("start",)))  # the first element, before SUMO reads it all
    if root.tag != "net":
        raise ValueError(f"net_file {net!r} is not a SUMO network (its root is <{root.tag}>)")
    # parsed whole (and its shapes checked) before SUMO reads it: SUMO crashed on a network without edges
    # and printed its own lines for a truncated one
    try:
        edges = load_network(net).net.getEdges()
    except (KeyError, ValueError, TypeError, AttributeError, IndexError, SAXParseException) as e:
        raise ValueError(f"net_file {net!r} does not read as a SUMO network ({type(e).__name__}: {e})") from None
    if not any(not e.getID().startswith(":") for e in edges):
        raise ValueError(f"net_file {net!r} has no edge")
    return net


def _obstacles(path: Path) -> dict[str, list[tuple[float, float]]]:
    raw = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
    out = {str(oid): [(float(x), float(y)) for x, y in shape] for oid, shape in raw.items()}
    if any(len(shape) < 3 or not all(map(math.isfinite, sum(shape, ()))) for shape in out.values()):
        raise ValueError("an obstacle's polygon needs 3 or more finite points")
    return out


def _steps(path: Path) -> list[tuple[float, dict[str, tuple[float, float, float]]]]:
    steps = read_fcd(path)
    times = [t for t, _ in steps]
    if not steps or any(b - a < MIN_STEP_S for a, b in zip(times, times[1:], strict=False)):
        raise ValueError(f"expected time steps in increasing time, {MIN_STEP_S} s apart or more (SUMO's grid)")
    if not all(map(math.isfinite, times)):
        raise ValueError("a time step's time is not a finite number")
    if not all(math.isfinite(c) for _, veh in steps for xya in veh.values() for c in xya):
        raise ValueError("a vehicle's x, y or angle is not a finite number")
    if any(abs(angle) > MAX_ANGLE_DEG for _, veh in steps for _, _, angle in veh.values()):
        raise ValueError(f"a vehicle's angle is beyond +-{MAX_ANGLE_DEG:g} degrees")
    return steps


def _checked_sizes(sizes: dict[str, tuple[float, float, str]]) -> dict[str, tuple[float, float, str]]:
    """``sizes`` (vehicle -> length, width [m], vClass) if each is a size and class a run can have."""
    for vid, (length, width, vclass) in sizes.items():
        if vclass not in VCLASS_SIZE_M:
            raise ValueError(f"{vid}: vClass {vclass!r} is none of {', '.join(VCLASS_SIZE_M)}")
        if not (0.0 < length <= MAX_SIZE_M and 0.0 < width <= MAX_SIZE_M):
            raise ValueError(f"{vid}: a size of {length!r} x {width!r} m (expected above 0, at most {MAX_SIZE_M:g})")
    return sizes


def read_records(folder: Path) -> Records:
    """The run folder's records (module docstring); raises :class:`InputError` naming a missing or
    damaged file."""
    needed = ("fcd.xml", "actors.csv", "provenance.json", "scenario.toml")
    missing = [n for n in needed if not (folder / n).exists()]
    if len(missing) == len(needed):
        raise InputError(
            f"{folder}: not a run folder (cosim run and batch write one a run: <out>/<scenario>/<controller>/)"
        )
    if missing:
        hint = "; rerun without --no-fcd" if missing == ["fcd.xml"] else ""
        raise InputError(f"{folder}: not a run folder with its records (missing {', '.join(missing)}{hint})")
    steps = _record(folder, "fcd.xml", _steps)
    sizes = {
        EGO: _record(folder, "scenario.toml", _ego_size),
        **_record(folder, "scenario.toml", _scenario_road_user_sizes),
        **_record(folder, "actors.csv", _road_user_sizes),
    }
    unknown = sorted({vid for _, veh in steps for vid in veh} - sizes.keys())
    if unknown:
        raise InputError(f"{folder / 'fcd.xml'}: a damaged record (vehicle {unknown[0]!r} is not in scenario.toml)")
    obstacle_ids = _record(folder, "scenario.toml", _scenario_obstacle_ids)
    if obstacle_ids and not (folder / OBSTACLES_FILE).exists():  # the replay would leave them out, silently
        raise InputError(
            f"{folder}: not a run folder with its records (missing {OBSTACLES_FILE}, the polygons of the "
            f"{len(obstacle_ids)} obstacle(s) scenario.toml has)"
        )
    obstacles = _record(folder, OBSTACLES_FILE, _obstacles)
    if sorted(obstacles) != sorted(obstacle_ids):  # another run's, or emptied: the replay would differ, silently
        raise InputError(
            f"{folder / OBSTACLES_FILE}: a damaged record (obstacles {sorted(obstacles)}, but scenario.toml has "
            f"{sorted(obstacle_ids)})"
        )
    return Records(steps, sizes, _record(folder, "provenance.json", _net_file), obstacles)


def replay(folder: Path, bridge: SumoBridge) -> float:
    """Replay the run in ``folder`` through ``bridge``; the largest replay-to-FCD distance [m]."""
    steps, sizes, net_file, obstacles = read_records(folder)
    dt = round(steps[1][0] - steps[0][0], 6) if len(steps) > 1 else 0.01
    worst = 0.0
    try:
        try:
            bridge.start_replay(net_file, dt, str(folder / ".replay.log"))
        except SumoError as e:
            raise InputError(f"{folder}: the replay did not start: {e}") from None  # the records were read
        for oid, shape in obstacles.items():
            bridge.add_obstacle(oid, shape)
        present: set[str] = set()
        for k, (_, vehicles) in enumerate(steps):
            for vid in present - vehicles.keys():
                bridge.remove_recorded(vid)
            for vid, (x, y, angle) in vehicles.items():
                bridge.place_recorded(vid, x, y, angle, sizes[vid])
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
