"""What a cosim run may leave in its output folder, and what its CSV cells may hold (README: Outputs).

Shared by the suite's fuzz test and the outside campaign.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

TOP_FILES = {"summary.csv", "report.md", "comparison.png"}
RUN_FILES = {
    "timeseries.csv", "actors.csv", "summary.csv", "trajectory.png", "distance.png", "controls.png",
    "fcd.xml", "sumo.log", "actors.rou.xml", "provenance.json", "scenario.toml", "obstacles.json", "ssm.xml",
}  # fmt: skip
# columns README's Outputs allows to be empty (a failed run's summary row: every metric)
EMPTY_OK = {
    "timeseries.csv": {"slack", "yield_to"},
    "actors.csv": {"ttc_s"},
    "summary.csv": {
        "min_center_distance_m", "min_gap_m", "t_min_s", "closest_actor", "min_h_solved", "min_ttc_s", "pet_s",
        "t_first_contact_s", "impact_speed_mps",
    },
}  # fmt: skip
NOT_NUMBERS = {"nan", "inf", "-inf", "+inf", "infinity", "-infinity"}


def csv_problems(path: Path) -> list[str]:
    problems = []
    with path.open(newline="", encoding="utf-8") as f:
        rows = csv.reader(f)
        header = next(rows, [])
        ok = EMPTY_OK.get(path.name, set())
        for r, row in enumerate(rows, 2):
            if len(row) != len(header):
                problems.append(f"{path.name}:{r}: {len(row)} cells, {len(header)} columns")
            failed = path.name == "summary.csv" and row[header.index("status")].startswith("error")
            for col, cell in zip(header, row, strict=False):
                if cell.strip().lower() in NOT_NUMBERS:
                    problems.append(f"{path.name}:{r}:{col}={cell}")
                elif cell == "" and col not in ok and not failed:
                    problems.append(f"{path.name}:{r}:{col} empty")
    return problems


def empty_columns(path: Path) -> set[str]:
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        return set()
    return {c for i, c in enumerate(rows[0]) if any(i < len(r) and r[i] == "" for r in rows[1:])}


def inspect_output(out: Path) -> tuple[list[str], list[str]]:
    """Stray files, and NaN, inf or undocumented empty cells (CSV, JSON, XML), under a run's output folder."""
    stray, bad = [], []
    if not out.exists():
        return stray, bad
    for p in out.rglob("*"):
        if p.is_dir():
            continue
        rel = p.relative_to(out)
        allowed = TOP_FILES if len(rel.parts) == 1 else RUN_FILES if len(rel.parts) == 3 else set()
        if p.name not in allowed:
            stray.append(str(rel))
        if p.suffix == ".csv":
            bad += [f"{rel.parent}/{x}" for x in csv_problems(p)]
        elif p.suffix == ".json":
            bad += [f"{rel}: {x}" for x in json_problems(p)]
        elif p.suffix == ".xml" and XML_NOT_NUMBER.search(p.read_text(encoding="utf-8", errors="replace")):
            bad.append(f"{rel}: an attribute is nan or inf")
    return stray, bad


XML_NOT_NUMBER = re.compile(r'="[-+]?(nan|inf|infinity)"', re.IGNORECASE)


def json_problems(path: Path) -> list[str]:
    """JSON that is not JSON: NaN or Infinity (Python writes them; JSON has no such numbers)."""
    found: list[str] = []
    try:
        json.loads(path.read_text(encoding="utf-8"), parse_constant=found.append)
    except ValueError as e:
        return [f"not JSON ({e})"]
    return [f"{c} in it" for c in found]
