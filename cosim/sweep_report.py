"""A sweep's rate tables, heatmaps and report, from its ``runs.csv`` rows.

Rates count the runs that finished (``status = ok``); ``failed`` counts the others. Per run:

- collision: ``collided`` (a footprint overlap at some tick);
- relaxed: ``relaxed_ticks > 0`` (the hard QP was infeasible or unsolved at some tick);
- relaxed moving: ``relaxed_ticks > relaxed_standing_ticks`` (... at some tick while the ego moved; a
  relaxed tick of a standing ego is a road user coming close while it cannot back away);
- fallback: ``fallback_ticks > 0`` (PIQP failed on the relaxed QP too: full braking);
- off-road: ``offroad_ticks > 0`` (more than 0.01 m^2 of the footprint off the car lanes and junctions);
- oncoming: ``oncoming_ticks > 0`` (in a car lane running against the reference path);
- stopped at the end: ``final_standing_s >= STOPPED_AT_END_S`` (the run ended with the ego standing: it
  waits, or it is stuck, short of its goal).

The collision rate has its 95 % Wilson score interval; ``min_gap_p05/p50/p95`` are quantiles of the
runs' ``min_gap_m`` (runs without road users have none).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cosim import report

Z95 = 1.959963984540054  # the normal quantile of a two-sided 95 % interval
STOPPED_AT_END_S = 1.0  # a run counts as stopped at the end after this long standing at its last tick [s]
FLAGS = {  # rate column -> the runs it counts, from their summary columns (numbers)
    "relaxed_rate": lambda r: r["relaxed_ticks"] > 0,
    "relaxed_moving_rate": lambda r: r["relaxed_ticks"] > r["relaxed_standing_ticks"],
    "fallback_rate": lambda r: r["fallback_ticks"] > 0,
    "offroad_rate": lambda r: r["offroad_ticks"] > 0,
    "oncoming_rate": lambda r: r["oncoming_ticks"] > 0,
    "stopped_at_end_rate": lambda r: r["final_standing_s"] >= STOPPED_AT_END_S,
}
FLAG_COLUMNS = ("relaxed_ticks", "relaxed_standing_ticks", "fallback_ticks", "offroad_ticks", "oncoming_ticks",
                "final_standing_s")  # fmt: skip
RATE_COLUMNS = (
    "controller", "axis", "value", "runs", "failed", "collisions", "collision_rate", "collision_ci_low",
    "collision_ci_high", *FLAGS, "min_gap_p05", "min_gap_p50", "min_gap_p95",
)  # fmt: skip
WORST = 5  # worst variants listed per controller


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials (NaN, NaN for n = 0: undefined)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    low = 0.0 if k == 0 else max(0.0, centre - half)  # exactly 0 (1) at k = 0 (n), not a rounding residue
    return low, 1.0 if k == n else min(1.0, centre + half)


def _collided(df: pd.DataFrame) -> pd.Series:
    return df["collided"].astype(str).str.lower().isin(["true", "1", "1.0"])


def _rates(controller: str, axis: str, value: object, g: pd.DataFrame) -> dict:
    ok = g[g["status"] == "ok"]
    n = len(ok)
    k = int(_collided(ok).sum())
    lo, hi = wilson(k, n)
    gaps = pd.to_numeric(ok["min_gap_m"], errors="coerce").to_numpy(float)
    gaps = gaps[np.isfinite(gaps)]  # a gap that is no number (an edited runs.csv) is left out, as a NaN is
    q = np.quantile(gaps, [0.05, 0.5, 0.95]) if len(gaps) else [math.nan] * 3
    row = {
        "controller": controller, "axis": axis, "value": value, "runs": n, "failed": len(g) - n,
        "collisions": k, "collision_rate": k / n if n else math.nan, "collision_ci_low": lo, "collision_ci_high": hi,
    }  # fmt: skip
    num = pd.DataFrame({c: pd.to_numeric(ok[c], errors="coerce") for c in FLAG_COLUMNS})
    for rate, counts in FLAGS.items():
        row[rate] = float(counts(num).mean()) if n else math.nan
    row.update(min_gap_p05=float(q[0]), min_gap_p50=float(q[1]), min_gap_p95=float(q[2]))
    return row


def rates(df: pd.DataFrame, grid_axes: list[str]) -> pd.DataFrame:
    """Per controller: every run (``axis = "all"``), then per value of each grid axis."""
    out = []
    for c, g in df.groupby("controller", sort=False):
        out.append(_rates(c, "all", "", g))
        for axis in grid_axes:
            for value, h in g.groupby(axis, sort=True):
                out.append(_rates(c, axis, value, h))
    return pd.DataFrame(out, columns=list(RATE_COLUMNS))


def heatmap_figure(df: pd.DataFrame, controller: str, x: str, y: str):
    """The smallest min gap of each (x, y) cell over its runs (colour), its collisions marked (count of runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[(df["controller"] == controller) & (df["status"] == "ok")].copy()
    ok["_gap"] = pd.to_numeric(ok["min_gap_m"], errors="coerce")
    ok["_hit"] = _collided(ok)
    xs, ys = sorted(ok[x].unique()), sorted(ok[y].unique())
    gap = np.full((len(ys), len(xs)), np.nan)
    hits = np.zeros((len(ys), len(xs)), dtype=int)
    runs = np.zeros((len(ys), len(xs)), dtype=int)
    for (vx, vy), g in ok.groupby([x, y]):
        i, j = ys.index(vy), xs.index(vx)
        gap[i, j] = g["_gap"].min()
        hits[i, j] = int(g["_hit"].sum())
        runs[i, j] = len(g)
    fig, ax = plt.subplots(figsize=(1.2 + 0.55 * max(len(xs), 4), 1.2 + 0.45 * max(len(ys), 3)))
    im = ax.imshow(gap, origin="lower", aspect="auto", cmap="viridis", vmin=0.0)
    fig.colorbar(im, ax=ax, label="smallest min gap [m]")
    for i in range(len(ys)):
        for j in range(len(xs)):
            if hits[i, j]:
                ax.text(j, i, f"x {hits[i, j]}/{runs[i, j]}", ha="center", va="center", color="red", fontsize=7,
                        fontweight="bold")  # fmt: skip
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs], fontsize=7,
                  rotation=45)  # fmt: skip
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys], fontsize=7)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"{controller}: red x = collisions / runs", fontsize=9)
    fig.tight_layout()
    return fig


def worst(df: pd.DataFrame, controller: str, n: int = WORST) -> pd.DataFrame:
    """The ``n`` worst finished runs of ``controller``: collisions first, then the smallest min gap."""
    ok = df[(df["controller"] == controller) & (df["status"] == "ok")].copy()
    ok["_hit"] = _collided(ok)
    ok["_gap"] = pd.to_numeric(ok["min_gap_m"], errors="coerce").fillna(math.inf)
    return ok.sort_values(["_hit", "_gap", "variant"], ascending=[False, True, True]).head(n)


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1 else f"{v:.3f}".rstrip("0").rstrip(".")
    return str(v)


def _table(df: pd.DataFrame, cols: list[str], exact: Sequence[str] = ()) -> str:
    """A markdown table of ``cols``; the floats of the columns in ``exact`` (swept values) as
    :func:`cosim.report.exact_text`, so that two values differ in the table where they differ in the runs."""
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for rec in df[cols].to_dict("records"):
        cells = (
            report.exact_text(rec[c]) if c in exact and isinstance(rec[c], float) and rec[c] == rec[c] else _fmt(rec[c])
            for c in cols
        )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


@dataclass(frozen=True)
class SweepInfo:
    """What the report says about the sweep besides its rows."""

    title: str  # the sweep file's stem
    description: str
    grid_axes: tuple[str, ...]  # [grid]'s dotted paths: the rate tables' axes
    axes: tuple[str, ...]  # [grid]'s and [random]'s dotted paths: the worst variants' columns
    heatmap: tuple[str, str] | None  # the sweep file's heatmap axes; None: the grid's first two
    wall_s: float  # the sweep's wall time [s]
    workers: int  # worker threads it ran on


def markdown(df: pd.DataFrame, rt: pd.DataFrame, out: Path, heatmaps: dict[str, str], info: SweepInfo) -> str:
    """report.md: the rate tables, the heatmaps and the worst variants with their ``cosim run`` commands.

    ``rt``: :func:`rates` of ``df``; ``heatmaps``: controller -> its figure's file name in ``out``."""
    n_var = df["variant"].nunique()
    lines = [f"# Sweep {info.title}", ""]
    if info.description:
        lines += [info.description, ""]
    wall = f"{info.wall_s:.1f} s wall time on {info.workers} worker{'s' if info.workers != 1 else ''}"
    lines += [f"{len(df)} runs ({n_var} variants x controllers), {wall}.", ""]
    lines += _rate_sections(rt)
    if heatmaps:
        lines += ["## Heatmaps", ""] + [f"![{c}]({f})" for c, f in heatmaps.items()] + [""]
    lines += ["## Worst variants", ""]
    for c in df["controller"].unique():
        w = worst(df, c)
        lines += [f"### {c}", "", _table(w, ["variant", *info.axes, "collided", "min_gap_m"], info.axes), ""]
        for vid in w["variant"]:
            lines.append(f"- `cosim run {out / 'variants' / f'{vid}.toml'} --controller {c}`")
        lines.append("")
    failed = df[df["status"] != "ok"]
    if len(failed):
        lines += ["## Runs that did not finish", "", _table(failed, ["variant", "controller", "status"]), ""]
    return "\n".join(lines)


def _rate_sections(rt: pd.DataFrame) -> list[str]:
    """report.md's rate tables (lines): every run, then by each grid axis; the collision rate with its CI."""
    ci = rt.assign(collision_rate_95ci=[f"{_fmt(a)} [{_fmt(b)}, {_fmt(c)}]" for a, b, c in zip(
        rt["collision_rate"], rt["collision_ci_low"], rt["collision_ci_high"], strict=True)])  # fmt: skip
    cols = ["controller", "runs", "failed", "collisions", "collision_rate_95ci", *FLAGS, "min_gap_p05", "min_gap_p50",
            "min_gap_p95"]  # fmt: skip
    lines = ["## Rates", "", _table(ci[ci["axis"] == "all"], cols), ""]
    for axis in rt["axis"].unique():
        if axis == "all":
            continue
        lines += [f"### By {axis}", "", _table(ci[ci["axis"] == axis], ["value", *cols], ["value"]), ""]
    return lines


def write_report(out: Path, df: pd.DataFrame, info: SweepInfo) -> None:
    """rates.csv, heatmap_<controller>.png (when two axes are given or the grid has two) and report.md."""
    rt = rates(df, list(info.grid_axes))
    report.write_csv(out / "rates.csv", rt, exact=["value"])
    heatmaps: dict[str, str] = {}
    pair = info.heatmap or (tuple(info.grid_axes[:2]) if len(info.grid_axes) >= 2 else None)
    for old in out.glob("heatmap_*.png"):
        old.unlink()
    if pair:
        for c in df["controller"].unique():
            if ((df["controller"] == c) & (df["status"] == "ok")).any():
                name = f"heatmap_{c}.png"
                with report.figure_style():
                    report.write_figure(out / name, heatmap_figure(df, c, *pair))
                heatmaps[c] = name
    text = markdown(df, rt, out, heatmaps, info)
    report.atomic_write(out / "report.md", lambda tmp: tmp.write_text(text, encoding="utf-8"))
