"""Files of a run and of a batch: CSV tables and matplotlib figures, each written atomically.

Every file is written under a temporary name in its own folder and renamed into place, so an
interrupted run never leaves a half-written file and a rerun replaces the old one whole.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.patches import Polygon as MplPolygon  # noqa: E402

from cosim.simulate import Record  # noqa: E402
from cosim.ssm import footprints  # noqa: E402
from cosim.tables import SUMMARY_COLUMNS  # noqa: E402

SUMO_FILES = ("fcd.xml", "sumo.log", "actors.rou.xml")  # written by (or for) SUMO during the run
RUN_FILES = ("timeseries.csv", "actors.csv", "summary.csv", "trajectory.png", "distance.png", *SUMO_FILES)
SAFETY_DISTANCE_M = 2.0  # the paper's socially acceptable lower bound (Fig. 7)


def part_name(path: Path) -> Path:
    """The temporary name a file is written under before it is renamed to ``path``."""
    return path.with_name(f".{path.name}.{os.getpid()}.part")


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp)`` and rename ``tmp`` to ``path``; on failure nothing is left behind."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = part_name(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_csv(path: Path, df: pd.DataFrame) -> None:
    atomic_write(path, lambda tmp: df.to_csv(tmp, index=False, float_format="%.6g"))


def write_figure(path: Path, fig: plt.Figure) -> None:
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)


def summary_frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def write_run(folder: Path, rec: Record, ts: pd.DataFrame, ac: pd.DataFrame, row: dict) -> None:
    """timeseries.csv, actors.csv, summary.csv and both figures of one run into ``folder``."""
    write_csv(folder / "timeseries.csv", ts)
    write_csv(folder / "actors.csv", ac)
    write_figure(folder / "trajectory.png", trajectory_figure(rec, ts, ac, row))
    write_figure(folder / "distance.png", distance_figure(rec, ac, row))
    write_csv(folder / "summary.csv", summary_frame([row]))  # last: its presence marks a complete run


def _snapshot_times(ts: pd.DataFrame, row: dict, n: int = 6) -> list[float]:
    t = ts["t_s"].to_numpy()
    idx = np.linspace(0, len(t) - 1, n).round().astype(int)
    times = set(t[idx].tolist())
    if np.isfinite(row.get("t_min_s", np.nan)):
        times.add(float(row["t_min_s"]))
    return sorted(times)


def trajectory_figure(rec: Record, ts: pd.DataFrame, ac: pd.DataFrame, row: dict) -> plt.Figure:
    """Reference and driven path, actor paths, obstacles and footprint snapshots (paper Fig. 3-10)."""
    xs = np.concatenate([ts["ego_x_m"].to_numpy(), ac["x_m"].to_numpy()])
    ys = np.concatenate([ts["ego_y_m"].to_numpy(), ac["y_m"].to_numpy()])
    pad = 6.0
    xr, yr = np.ptp(xs) + 2 * pad, np.ptp(ys) + 2 * pad
    fig, ax = plt.subplots(figsize=(11, float(np.clip(11 * yr / xr + 1.2, 3.2, 9.0))))
    ax.plot(
        rec.scene.reference_xy[:, 0],
        rec.scene.reference_xy[:, 1],
        "--",
        color="tab:blue",
        lw=1.2,
        label="ego reference",
    )
    ax.plot(ts["ego_x_m"], ts["ego_y_m"], "-", color="tab:red", lw=1.5, label=f"ego ({rec.controller})")
    for aid, pts in rec.scene.actor_paths.items():
        ax.plot(pts[:, 0], pts[:, 1], "--", color="tab:green", lw=1.0, label=f"{aid} reference")
    for aid, g in ac[ac["kind"] != "static"].groupby("actor", sort=False):
        ax.plot(g["x_m"], g["y_m"], "-", color="tab:purple", lw=1.2, label=f"{aid} driven")
    for sid, shape in rec.static_shapes.items():
        ax.add_patch(MplPolygon(np.asarray(shape), closed=True, fc="tab:orange", ec="k", lw=0.5, alpha=0.8))
        ax.annotate(sid, np.asarray(shape).mean(axis=0), fontsize=7, ha="center")
    _draw_footprints(ax, rec, ts, ac, _snapshot_times(ts, row))
    if rec.scene.scenario.reference.tracking == "goal":
        ax.plot(*rec.goal, "o", color="tab:green", ms=8, label="goal")
    ax.set_xlim(xs.min() - pad, xs.max() + pad)
    ax.set_ylim(ys.min() - pad, ys.max() + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m] (SUMO network)")
    ax.set_ylabel("y [m]")
    status = "COLLISION" if row.get("collided") else f"min gap {row.get('min_gap_m', float('nan')):.2f} m"
    ax.set_title(f"{rec.scene.scenario.name} / {rec.controller}: {status}")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _draw_footprints(ax: plt.Axes, rec: Record, ts: pd.DataFrame, ac: pd.DataFrame, times: list[float]) -> None:
    """The ego's (labelled with the time) and the road users' footprints at ``times`` [s]."""
    snap = ts[ts["t_s"].isin(times)]
    p = rec.params
    ego = footprints(
        snap["ego_cx_m"].to_numpy(),
        snap["ego_cy_m"].to_numpy(),
        snap["ego_psi_rad"].to_numpy(),
        np.full(len(snap), p.length_m),
        np.full(len(snap), p.width_m),
    )
    for poly, t in zip(ego, snap["t_s"], strict=True):
        xy = np.asarray(poly.exterior.coords)
        ax.add_patch(MplPolygon(xy, closed=True, fc="none", ec="tab:red", lw=0.8))
        ax.annotate(f"{t:.1f}s", xy.mean(axis=0), fontsize=6, color="tab:red", ha="center")
    moving = ac[(ac["kind"] != "static") & ac["t_s"].isin(times)]
    if len(moving):
        act = footprints(
            moving["x_m"].to_numpy(),
            moving["y_m"].to_numpy(),
            moving["heading_rad"].to_numpy(),
            moving["length_m"].to_numpy(),
            moving["width_m"].to_numpy(),
        )
        for poly in act:
            ax.add_patch(MplPolygon(np.asarray(poly.exterior.coords), closed=True, fc="none", ec="tab:purple", lw=0.8))


def distance_figure(rec: Record, ac: pd.DataFrame, row: dict) -> plt.Figure:
    """Centre distance and footprint gap to each actor over time, barrier radius and the 2 m line (Fig. 7)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for aid, g in ac.groupby("actor", sort=False):
        line = ax.plot(g["t_s"], g["center_distance_m"], "-", lw=1.4, label=f"{aid}: centre distance")[0]
        ax.plot(g["t_s"], g["gap_m"], ":", color=line.get_color(), lw=1.2, label=f"{aid}: footprint gap")
        ax.plot(
            g["t_s"],
            g["barrier_radius_m"],
            "--",
            color=line.get_color(),
            lw=0.8,
            alpha=0.7,
            label=f"{aid}: barrier radius",
        )
    ax.axhline(SAFETY_DISTANCE_M, color="k", lw=0.8, ls="-.", label="2 m")
    ax.axhline(0.0, color="tab:red", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title(f"{rec.scene.scenario.name} / {rec.controller}")
    ax.set_ylim(bottom=-0.5)
    top = ac["center_distance_m"].quantile(0.9) if len(ac) else 10.0
    ax.set_ylim(top=max(float(top), 10.0))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


# --- cosim report: a results folder -> tables, a comparison figure, report.md --------------------

REPORT_COLUMNS = ["collided", "min_gap_m", "min_center_distance_m", "t_min_s", "max_lateral_error_m"]


def load_summary(folder: Path) -> pd.DataFrame:
    """``folder/summary.csv`` of a batch, or the per-run summaries below ``folder`` when there is none."""
    top = folder / "summary.csv"
    if top.exists():
        return pd.read_csv(top)
    runs = sorted(folder.glob("*/*/summary.csv"))
    if not runs:
        raise FileNotFoundError(f"{folder}: no summary.csv (run `cosim batch --out {folder}` first)")
    return pd.concat([pd.read_csv(p) for p in runs], ignore_index=True)


def comparison_figure(df: pd.DataFrame) -> plt.Figure:
    """Minimum footprint gap per scenario, one bar per controller, with the 0 m and 2 m lines."""
    ok = df[df["status"] == "ok"]
    table = ok.pivot_table(index="scenario", columns="controller", values="min_gap_m", aggfunc="min", sort=False)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(table)), 4))
    n = max(len(table.columns), 1)
    x = np.arange(len(table))
    for j, c in enumerate(table.columns):
        vals = table[c].to_numpy()
        ax.bar(x + (j - (n - 1) / 2) * 0.8 / n, np.nan_to_num(vals, nan=0.0), 0.8 / n, label=c)
        for xi, v in zip(x, vals, strict=True):
            if np.isfinite(v) and v <= 0.0:
                ax.annotate("collision", (xi + (j - (n - 1) / 2) * 0.8 / n, 0.05), rotation=90, fontsize=7,
                            ha="center", va="bottom", color="tab:red")  # fmt: skip
    ax.axhline(0.0, color="tab:red", lw=1.0)
    ax.axhline(SAFETY_DISTANCE_M, color="k", lw=0.8, ls="-.", label="2 m")
    ax.set_xticks(x, table.index, rotation=20, ha="right")
    ax.set_ylabel("minimum footprint gap [m]")
    ax.set_title("Controllers compared across scenarios")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return "" if np.isnan(v) else f"{v:.3f}"
    return str(v)


def markdown_table(df: pd.DataFrame, cols: list[str]) -> str:
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for _, r in df.iterrows()]
    return "\n".join(lines)


def write_report(folder: Path) -> tuple[pd.DataFrame, Path]:
    """``folder/comparison.png`` and ``folder/report.md`` (tables and links to every run's figures)."""
    df = load_summary(folder)
    write_figure(folder / "comparison.png", comparison_figure(df))
    cols = ["scenario", "controller", *REPORT_COLUMNS, "qp_failed_ticks", "status"]
    parts = ["# cosim report", "", f"Results in `{folder}`: {len(df)} runs.", "", "![comparison](comparison.png)", ""]
    for name, g in df.groupby("scenario", sort=False):
        parts += [f"## {name}", "", markdown_table(g, cols), ""]
        for c in g["controller"]:
            run = Path(str(name)) / str(c)
            figs = [f"[{f}]({run / f})" for f in ("trajectory.png", "distance.png") if (folder / run / f).exists()]
            if figs:
                parts.append(f"- {c}: " + ", ".join(figs))
        parts.append("")
    out = folder / "report.md"
    atomic_write(out, lambda tmp: tmp.write_text("\n".join(parts), encoding="utf-8"))
    return df, out
