"""Files of a run and of a batch: CSV tables and matplotlib figures, each written atomically.

Every file is written under a temporary name in its own folder and renamed into place, so an
interrupted run never leaves a half-written file and a rerun replaces the old one whole.

Figures of a run (:func:`write_run`): ``trajectory.png`` (the network around the action, the paths,
footprints at labelled moments, the first contact and the minimum gap), ``distance.png`` (distances
over time with the contact, minimum-gap and script-trigger moments) and ``controls.png`` (inputs against
their limits, barrier values, QP trouble and lane use over time). Of a batch (:func:`write_report`):
``comparison.png`` and ``report.md``. Figures are drawn with few artists (collections, not one patch
per polygon) and without a layout pass, at :data:`DPI`: a batch writes three per run.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
import shapely

from cosim.errors import InputError
from cosim.network import NetworkData
from cosim.simulate import Record
from cosim.ssm import footprints
from cosim.tables import SUMMARY_COLUMNS, for_display


def _load_matplotlib() -> None:
    """Import matplotlib (Agg backend) and the names the figures use, on the first figure.

    About 0.6 s a process: a batch without figures (and its worker processes) never pays it.
    """
    global plt, PolyCollection, Line2D, Patch, FixedLocator, FuncFormatter, MaxNLocator, NullLocator, Bbox
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator, NullLocator
    from matplotlib.transforms import Bbox


class _Pyplot:
    """Stands in for ``matplotlib.pyplot`` until the first figure: any use imports it (and replaces this)."""

    def __getattr__(self, name: str):
        _load_matplotlib()
        return getattr(plt, name)


plt = _Pyplot()

SUMO_FILES = ("fcd.xml", "sumo.log", "actors.rou.xml")  # written by (or for) SUMO during the run
RUN_FIGURES = ("trajectory.png", "distance.png", "controls.png")
RUN_FILES = ("timeseries.csv", "actors.csv", "summary.csv", *RUN_FIGURES, *SUMO_FILES)
SAFETY_DISTANCE_M = 2.0  # the paper's socially acceptable lower bound (Fig. 7)
PNG_OPTIONS = {"compress_level": 1}
# matplotlib settings of every cosim figure: glyphs without hinting render about 30 % faster (a third of
# a run's figure time is text), and at this resolution they look the same
FIGURE_STYLE = {"text.hinting": "none"}
DPI = 90  # figure resolution [dots per inch]: savefig time grows with the pixel count

EGO_COLOUR, REFERENCE_COLOUR, CONTACT_COLOUR = "tab:red", "tab:blue", "red"
ACTOR_COLOURS = ("tab:purple", "tab:green", "tab:brown", "tab:olive", "tab:cyan", "tab:pink", "tab:gray")
# network fills (muted), in drawing order: kind -> (face colour, legend label)
LANE_STYLE = {
    "sidewalk": ("#e9dfc4", "sidewalk"),
    "bike": ("#eec3b8", "bike lane"),
    "car": ("#d6d6d6", "car lane"),
    "junction": ("#c4c4c4", "junction"),
}
OFF_PAVEMENT_COLOUR = "#eef3e6"  # the axes' background: outside every lane and junction
ONCOMING_HATCH = "////"
# per-tick flags of timeseries.csv -> (colour, label): QP trouble, then the ego's lane use
QP_FLAGS = {"relaxed": ("tab:orange", "QP relaxed"), "fallback": ("red", "fallback")}
# the yield rule's waiting (cosim.passing): the ticks whose timeseries names a road user in yield_to
YIELD_FLAGS = {"yielding": ("#8c6bb1", "yielding at a turn")}
USE_FLAGS = {
    "oncoming": ("#5b7fb5", "oncoming lane"),
    "bike_lane": ("#d9826c", "bike lane"),
    "sidewalk": ("#b8a36a", "sidewalk"),
    "off_pavement": ("#6f9a4f", "off pavement"),
}
SNAPSHOTS = 6  # evenly spaced labelled moments of the trajectory overview
SNAPSHOT_CLEARANCE_S = 0.6  # an evenly spaced moment this close to an event moment is left out [s]
ZOOM_BEFORE, ZOOM_AFTER = 4, 1  # moments of the zoom panel: steps before and after the event
ZOOM_HALF_WIDTH_M = 20.0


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


def exact_text(x: float) -> str:
    """A float as ``%.6g`` where that reads back as the same float, else its shortest exact text (``repr``):
    8.0 -> ``8``, 8.0000001 -> ``8.0000001``, 4.805003 -> ``4.805003`` (``%.6g`` gives 4.805)."""
    short = f"{x:.6g}"
    return short if float(short) == x else repr(x)


def _cells(col: pd.Series, exact: bool = False) -> list[str]:
    """The CSV text of each value of ``col``: floats as ``%.6g`` (``exact``: :func:`exact_text`), missing
    values as "", the rest as ``str`` (what pandas' ``to_csv(float_format="%.6g", na_rep="")`` writes)."""
    if exact:
        missing = col.isna().to_numpy().tolist()
        return [
            "" if m else exact_text(v) if isinstance(v, float) else str(v)
            for v, m in zip(col.tolist(), missing, strict=True)
        ]
    if col.dtype.kind == "f":
        values = col.to_numpy()
        text = [f"{x:.6g}" for x in values.tolist()]
        for i in np.flatnonzero(np.isnan(values)).tolist():
            text[i] = ""
        return text
    missing = col.isna().to_numpy().tolist()
    return ["" if m else str(v) for v, m in zip(col.tolist(), missing, strict=True)]


def write_csv(path: Path, df: pd.DataFrame, exact: Sequence[str] = ()) -> None:
    """``df`` as CSV without its index: for the frames cosim writes (string column names; numbers, booleans
    and strings) the bytes of pandas' ``to_csv(index=False, float_format="%.6g", na_rep="")`` (the same
    ``csv`` module and quoting), in about half its time: pandas formats every value through calls of its own.
    The floats of the columns named in ``exact`` (a sweep's swept values) are written so that they read
    back as the same floats (:func:`exact_text`)."""
    exact = set(exact)

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            out = csv.writer(f, lineterminator="\n")
            out.writerow([str(c) for c in df.columns])
            if len(df.columns):
                cols = (_cells(df.iloc[:, j], str(c) in exact) for j, c in enumerate(df.columns))
                out.writerows(zip(*cols, strict=True))

    atomic_write(path, write)


def write_figure(path: Path, fig: plt.Figure) -> None:
    """Save ``fig`` as a PNG at :data:`DPI` and close it.

    zlib level 1 (PIL's default is 6): 8 % larger files, a quarter of the encoding time (a tenth of savefig).
    """
    try:
        atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=DPI, format="png", pil_kwargs=PNG_OPTIONS))
    finally:
        plt.close(fig)


def figure_style():
    """A context in which cosim's figures are built and saved (:data:`FIGURE_STYLE`), leaving the caller's
    matplotlib settings alone."""
    return plt.rc_context(FIGURE_STYLE)


def summary_frame(rows: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def write_run(folder: Path, rec: Record, ts: pd.DataFrame, ac: pd.DataFrame, row: dict, figures: bool = True) -> None:
    """timeseries.csv, actors.csv, summary.csv and (with ``figures``) the three figures of one run into
    ``folder``; without figures, none is left from an earlier run."""
    write_csv(folder / "timeseries.csv", ts)
    write_csv(folder / "actors.csv", ac)
    if figures:
        with figure_style():
            write_figure(folder / "trajectory.png", trajectory_figure(rec, ts, ac, row))
            write_figure(folder / "distance.png", distance_figure(rec, ac, row))
            write_figure(folder / "controls.png", controls_figure(rec, ts, ac, row))
    else:
        for name in RUN_FIGURES:
            (folder / name).unlink(missing_ok=True)
    write_csv(folder / "summary.csv", summary_frame([row]))  # last: its presence marks a complete run


# --- what happened when -----------------------------------------------------------------------------


class Events(NamedTuple):
    """The moments a run's figures mark. Times are tick labels [s]; NaN (and "") when there is none."""

    contact_t: float  # first tick with a footprint gap of 0 to any road user
    contact_actor: str
    contact_end_t: float  # last tick of that first contact (with the same road user)
    min_t: float  # tick of the minimum footprint gap
    min_actor: str
    min_gap_m: float


def run_events(ac: pd.DataFrame) -> Events:
    """First contact and minimum gap of a run from its actors table (``gap_m`` per tick and actor)."""
    nan = float("nan")
    if not len(ac):
        return Events(nan, "", nan, nan, "", nan)
    gap = ac["gap_m"].to_numpy()
    i = int(gap.argmin())
    min_t, min_actor = float(ac["t_s"].iloc[i]), str(ac["actor"].iloc[i])
    touching = gap <= 0.0
    if not touching.any():
        return Events(nan, "", nan, min_t, min_actor, float(gap[i]))
    j = int(touching.argmax())
    actor = str(ac["actor"].iloc[j])
    g = ac[ac["actor"] == actor]
    t, hit = g["t_s"].to_numpy(), g["gap_m"].to_numpy() <= 0.0
    k = int(np.searchsorted(t, ac["t_s"].iloc[j]))
    free = np.flatnonzero(~hit[k:])
    end = t[k + free[0] - 1] if len(free) else t[-1]
    return Events(float(t[k]), actor, float(end), min_t, min_actor, float(gap[i]))


def actor_colours(ac: pd.DataFrame) -> dict[str, str]:
    """One colour per road user and obstacle, in order of first appearance (the same in every figure)."""
    return {a: ACTOR_COLOURS[i % len(ACTOR_COLOURS)] for i, a in enumerate(pd.unique(ac["actor"]))}


def flag_runs(t: np.ndarray, flag: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """(start [s], duration [s]) of each run of consecutive true ticks; a tick lasts ``dt`` [s]."""
    f = np.asarray(flag, dtype=bool)
    if not f.any():
        return []
    edges = np.diff(np.concatenate([[0], f.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b] - t[a] + dt)) for a, b in zip(starts, stops, strict=True)]


def _ticks_at(t: np.ndarray, times: list[float]) -> list[float]:
    """The tick labels of ``t`` [s] nearest to ``times`` [s], unique and sorted."""
    if not len(t):
        return []
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    idx = np.where(np.abs(t[prev] - times) < np.abs(t[idx] - times), prev, idx)
    return sorted(set(t[idx].tolist()))


def snapshot_times(ts: pd.DataFrame, ev: Events, n: int = SNAPSHOTS) -> list[float]:
    """``n`` evenly spaced ticks [s] of the run (but those within :data:`SNAPSHOT_CLEARANCE_S` of an event),
    the minimum-gap tick and the first-contact tick."""
    t = ts["t_s"].to_numpy()
    events = [x for x in (ev.min_t, ev.contact_t) if np.isfinite(x)]
    even = t[np.linspace(0, len(t) - 1, n).round().astype(int)].tolist()
    return _ticks_at(t, [x for x in even if all(abs(x - e) > SNAPSHOT_CLEARANCE_S for e in events)] + events)


def zoom_step(ts: pd.DataFrame, t_event: float, length_m: float) -> float:
    """The zoom panel's time step [s]: the time the ego needs for about one footprint length near the
    event, in quarter seconds, between 0.5 and 2 s (so its footprints do not pile up when it is slow)."""
    near = ts.loc[(ts["t_s"] - t_event).abs() <= 2.0, "ego_v_mps"]
    v = float(near.mean()) if len(near) else float(ts["ego_v_mps"].mean())
    return float(np.clip(np.ceil(4.0 * length_m / max(v, 1e-3)) / 4.0, 0.5, 2.0))


def zoom_times(ts: pd.DataFrame, ev: Events, step_s: float) -> list[float]:
    """Ticks [s] every ``step_s`` around the first contact (else the minimum gap), and both events."""
    t = ts["t_s"].to_numpy()
    centre = ev.contact_t if np.isfinite(ev.contact_t) else ev.min_t
    steps = step_s * np.arange(-ZOOM_BEFORE, ZOOM_AFTER + 1)
    times = [x for x in (centre + steps).tolist() if t[0] - 1e-9 <= x <= t[-1] + 1e-9]
    times += [x for x in (ev.min_t, ev.contact_t) if np.isfinite(x)]
    return _ticks_at(t, times)


# --- geometry to matplotlib -------------------------------------------------------------------------


def _rings(geoms) -> list[np.ndarray]:
    """Exterior rings (K, 2) [m] of every polygon in ``geoms`` (holes are not drawn)."""
    parts = shapely.get_parts(np.asarray(geoms, dtype=object).ravel())
    polys = parts[(shapely.get_type_id(parts) == 3) & ~shapely.is_empty(parts)]
    return [shapely.get_coordinates(p.exterior) for p in polys]


def _corners(cx, cy, yaw, length, width) -> list[np.ndarray]:
    """Oriented rectangles as (5, 2) vertex arrays [m], one per row (all inputs (N,))."""
    polys = footprints(np.asarray(cx), np.asarray(cy), np.asarray(yaw), np.asarray(length), np.asarray(width))
    return list(shapely.get_coordinates(polys).reshape(-1, 5, 2))


_LAYERS: dict[str, dict[str, np.ndarray]] = {}  # network sha256 -> kind -> polygons


def network_layers(nd: NetworkData) -> dict[str, np.ndarray]:
    """The network's areas by kind (:data:`LANE_STYLE`): one polygon per lane; the junctions as one union.

    Computed once per network and process (keyed by the net's SHA-256)."""
    if nd.sha256 not in _LAYERS:
        areas = nd.lane_areas
        layers = {k: np.array([a.polygon for a in areas if a.kind == k], dtype=object) for k in LANE_STYLE}
        junction = shapely.union_all([*layers["junction"], *nd.junction_shapes])
        layers["junction"] = np.array([junction], dtype=object)
        _LAYERS[nd.sha256] = layers
    return _LAYERS[nd.sha256]


def _clip(polys: np.ndarray, box: shapely.Geometry) -> list[np.ndarray]:
    """The rings of ``polys`` within ``box``."""
    if not len(polys):
        return []
    near = polys[shapely.intersects(polys, box)]
    return _rings(shapely.intersection(near, box)) if len(near) else []


def draw_network(ax: plt.Axes, rec: Record, window: tuple[float, float, float, float]) -> None:
    """Car lanes, bike lanes, sidewalks and junctions within ``window`` (x0, y0, x1, y1) [m] as muted
    fills with faint lane edges; car lanes oncoming to the reference path hatched; the background is
    off pavement."""
    box = shapely.box(*window)
    ax.set_facecolor(OFF_PAVEMENT_COLOUR)
    for kind, polys in network_layers(rec.scene.network).items():
        face = LANE_STYLE[kind][0]
        edge = "none" if kind == "junction" else "#8c8c8c"
        ax.add_collection(PolyCollection(_clip(polys, box), facecolors=face, edgecolors=edge, linewidths=0.4, zorder=0))
    oncoming = _clip(np.array([rec.scene.lane_use.areas["oncoming"]], dtype=object), box)
    ax.add_collection(
        PolyCollection(
            oncoming, facecolors="none", edgecolors="#9aa9c0", linewidths=0.0, hatch=ONCOMING_HATCH, zorder=0.5
        )
    )


class KeyEntry(NamedTuple):
    """One entry of a figure key: a short line (Line2D style), a marker, or a filled box, and its label."""

    label: str
    line: dict | None = None  # Line2D keywords: a short line, or a marker when it sets ls=""
    box: dict | None = None  # facecolors, edgecolors, hatch: a small filled box


def draw_key(fig: plt.Figure, entries: list[KeyEntry], x: float, top: float, fontsize: float = 7) -> None:
    """``entries`` as a column of handles and labels from (x, top) in figure fraction downwards: figure-level
    lines, one box collection per hatch and texts, cheaper to draw than a matplotlib legend (no layout)."""
    row = 1.5 * fontsize / (fig.get_figheight() * 72.0)  # a text line [figure fraction]
    w = 2.2 * fontsize / (fig.get_figwidth() * 72.0)  # handle width [figure fraction]
    y = top
    boxes: dict[str, list] = {}
    for e in entries:
        n = e.label.count("\n") + 1
        yc = y - 0.5 * row
        if e.box is not None:
            rect = [(x, yc - 0.3 * row), (x + w, yc - 0.3 * row), (x + w, yc + 0.3 * row), (x, yc + 0.3 * row)]
            boxes.setdefault(e.box.get("hatch") or "", []).append((rect, e.box))
        elif e.line is not None and e.line.get("ls") == "":
            fig.add_artist(Line2D([x + 0.5 * w], [yc], transform=fig.transFigure, **e.line))
        elif e.line is not None:
            fig.add_artist(Line2D([x, x + w], [yc, yc], transform=fig.transFigure, **e.line))
        fig.text(
            x + 1.3 * w, yc + (0.4 * row if n > 1 else 0.0), e.label, fontsize=fontsize, va="top" if n > 1 else "center"
        )
        y -= row * n
    for hatch, items in boxes.items():
        fig.add_artist(
            PolyCollection(
                [r for r, _ in items],
                transform=fig.transFigure,
                hatch=hatch or None,
                facecolors=[b["facecolors"] for _, b in items],
                linewidths=0.6,
                edgecolors=[b["edgecolors"] for _, b in items],
            )
        )


def network_key() -> list[KeyEntry]:
    """Key entries of :func:`draw_network`."""
    out = [KeyEntry(label, box=dict(facecolors=face, edgecolors="#8c8c8c")) for face, label in LANE_STYLE.values()]
    out.append(
        KeyEntry(
            "oncoming car lane", box=dict(facecolors=LANE_STYLE["car"][0], edgecolors="#9aa9c0", hatch=ONCOMING_HATCH)
        )
    )
    out.append(KeyEntry("off pavement", box=dict(facecolors=OFF_PAVEMENT_COLOUR, edgecolors="#8c8c8c")))
    return out


# --- trajectory.png ---------------------------------------------------------------------------------


class RunView(NamedTuple):
    """What the trajectory figure's helpers draw from: one run's record and tables, its events, colours."""

    rec: Record
    ts: pd.DataFrame
    ac: pd.DataFrame
    row: dict
    ev: Events
    colours: dict[str, str]


def _window(rv: RunView, pad: float = 6.0) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) [m]: the ego's driven path, every road user's positions and the obstacles, padded."""
    xs = [rv.ts["ego_x_m"].to_numpy(), rv.ac["x_m"].to_numpy()]
    ys = [rv.ts["ego_y_m"].to_numpy(), rv.ac["y_m"].to_numpy()]
    for shape in rv.rec.static_shapes.values():
        xy = np.asarray(shape)
        xs.append(xy[:, 0])
        ys.append(xy[:, 1])
    x, y = np.concatenate(xs), np.concatenate(ys)
    return x.min() - pad, y.min() - pad, x.max() + pad, y.max() + pad


def _fit(ax: plt.Axes, window: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """``window`` (x0, y0, x1, y1) [m] widened in x or in y (never narrowed) to the axes' shape at 1:1."""
    x0, y0, x1, y1 = window
    pos = ax.get_position()
    box = pos.width * ax.figure.get_figwidth() / (pos.height * ax.figure.get_figheight())  # width / height
    w, h = x1 - x0, y1 - y0
    if w / h < box:
        cx, w = 0.5 * (x0 + x1), h * box
        return cx - 0.5 * w, y0, cx + 0.5 * w, y1
    cy, h = 0.5 * (y0 + y1), w / box
    return x0, cy - 0.5 * h, x1, cy + 0.5 * h


def _frame(ax: plt.Axes, window: tuple[float, float, float, float], title: str) -> None:
    """Limits [m] at 1:1, axis labels, few ticks (each costs about a millisecond to draw), the title."""
    ax.set_xlim(window[0], window[2])
    ax.set_ylim(window[1], window[3])
    ax.set_aspect("equal", adjustable="datalim")  # the limits fit the axes already (_fit)
    ax.set_xlabel("x [m] (SUMO network)", fontsize=8, labelpad=1)
    ax.set_ylabel("y [m]", fontsize=8, labelpad=1)
    ax.tick_params(labelsize=7)
    ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))
    ax.yaxis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]))
    _title(ax, title, fontsize=8)


def _title(ax: plt.Axes, text: str, **style) -> None:
    """A title at the top left of ``ax``: plain text, which skips set_title's layout pass over the axes."""
    ax.text(0.0, 1.01, text, transform=ax.transAxes, ha="left", va="bottom", **style)


def _draw_paths(ax: plt.Axes, rv: RunView) -> None:
    """Reference path, driven ego path (under it a band where it left its own car lanes), the road users'
    route centre lines (dashed) and driven paths, the static obstacles."""
    rec, ts = rv.rec, rv.ts
    ref = rec.scene.reference_xy
    ax.plot(ref[:, 0], ref[:, 1], "--", color=REFERENCE_COLOUR, lw=1.0, zorder=2)
    x, y = ts["ego_x_m"].to_numpy(), ts["ego_y_m"].to_numpy()
    away = np.zeros(len(ts), dtype=bool)
    for name in (n for n in USE_FLAGS if n in ts):
        away |= ts[name].to_numpy(dtype=bool)
    if away.any():
        ax.plot(
            np.where(away, x, np.nan),
            np.where(away, y, np.nan),
            color="orange",
            lw=6,
            alpha=0.5,
            solid_capstyle="butt",
            zorder=2,
        )
    ax.plot(x, y, "-", color=EGO_COLOUR, lw=1.4, zorder=3)
    for aid, pts in rec.scene.actor_paths.items():
        ax.plot(pts[:, 0], pts[:, 1], "--", color=rv.colours.get(aid, "k"), lw=0.8, alpha=0.6, zorder=2)
    for aid, g in rv.ac[rv.ac["kind"] != "static"].groupby("actor", sort=False):
        ax.plot(g["x_m"], g["y_m"], "-", color=rv.colours[aid], lw=1.2, zorder=3)
    shapes = list(rec.static_shapes.items())
    if shapes:
        faces = [rv.colours.get(i, "tab:orange") for i, _ in shapes]
        polys = [np.asarray(s) for _, s in shapes]
        ax.add_collection(PolyCollection(polys, facecolors=faces, edgecolors="k", linewidths=0.5, alpha=0.8, zorder=3))
        for sid, s in zip(rec.static_shapes, polys, strict=True):
            ax.text(*s.mean(axis=0), sid, fontsize=6, ha="center", va="center", zorder=6, clip_on=True)


def _key(t) -> np.ndarray:
    """Tick labels [s] rounded for exact matching between the tables."""
    return np.round(np.asarray(t, dtype=float), 6)


def _label_side(
    ax: plt.Axes, xy: np.ndarray, yaw: np.ndarray, width: np.ndarray, side: float, texts: list[str], colours: list
) -> None:
    """Label footprints (centres ``xy`` (N, 2) [m], ``yaw`` [rad], ``width`` [m]) beside them: ``side`` +1 to
    the left of their heading, -1 to the right; the offset clears half the footprint and half the text.
    Plain texts at data positions (cheaper than annotations with offsets); the axes' limits must be final."""
    x0, x1 = ax.get_xlim()
    ppm = ax.get_position().width * ax.figure.get_figwidth() * 72.0 / (x1 - x0)  # scale [pt/m]
    nx, ny = -np.sin(yaw) * side, np.cos(yaw) * side
    dist = 0.5 * np.asarray(width) + (4.0 + 7.0 * np.abs(nx)) / ppm  # [m]
    for (x, y), dx, dy, d, text, c in zip(xy, nx, ny, dist, texts, colours, strict=True):
        ax.text(x + dx * d, y + dy * d, text, fontsize=6, color=c, ha="center", va="center", zorder=6, clip_on=True)


def _draw_moments(ax: plt.Axes, rv: RunView, times: list[float]) -> None:
    """Footprints of the ego and of every road user (within sensing range) at ``times`` [s], each labelled
    with its time [s] (two decimals at the event ticks): the ego's on its left, the road users' on their
    right. Two PolyCollections; call with the axes' limits final."""
    keys, p = _key(times), rv.rec.params
    snap = rv.ts[np.isin(_key(rv.ts["t_s"]), keys)]
    n = len(snap)
    ego = _corners(
        snap["ego_cx_m"], snap["ego_cy_m"], snap["ego_psi_rad"], np.full(n, p.length_m), np.full(n, p.width_m)
    )
    ax.add_collection(PolyCollection(ego, facecolors=(1, 0, 0, 0.12), edgecolors=EGO_COLOUR, linewidths=0.9, zorder=4))
    moving = rv.ac[(rv.ac["kind"] != "static") & np.isin(_key(rv.ac["t_s"]), keys)]
    act = _corners(moving["x_m"], moving["y_m"], moving["heading_rad"], moving["length_m"], moving["width_m"])
    cols = [rv.colours[a] for a in moving["actor"]]
    ax.add_collection(PolyCollection(act, facecolors="none", edgecolors=cols, linewidths=0.9, zorder=4))
    events = set(_key([e for e in (rv.ev.contact_t, rv.ev.min_t) if np.isfinite(e)]).tolist())

    def labels(t: pd.Series) -> list[str]:
        return [f"{v:.2f}" if round(v, 6) in events else f"{v:.1f}" for v in t]

    _label_side(
        ax,
        snap[["ego_cx_m", "ego_cy_m"]].to_numpy(),
        snap["ego_psi_rad"].to_numpy(),
        np.full(n, p.width_m),
        1.0,
        labels(snap["t_s"]),
        [EGO_COLOUR] * n,
    )
    _label_side(
        ax,
        moving[["x_m", "y_m"]].to_numpy(),
        moving["heading_rad"].to_numpy(),
        moving["width_m"].to_numpy(),
        -1.0,
        labels(moving["t_s"]),
        cols,
    )


def _footprints_at(rv: RunView, t: float, actor: str) -> tuple[shapely.Geometry, shapely.Geometry]:
    """(ego, actor) footprint polygons at tick ``t`` [s] (the obstacle's shape for a static one)."""
    e = rv.ts[_key(rv.ts["t_s"]) == round(t, 6)].iloc[0]
    a = rv.ac[(_key(rv.ac["t_s"]) == round(t, 6)) & (rv.ac["actor"] == actor)].iloc[0]
    p = rv.rec.params
    ego = footprints(*(np.array([v]) for v in (e.ego_cx_m, e.ego_cy_m, e.ego_psi_rad, p.length_m, p.width_m)))[0]
    if a["kind"] == "static" and actor in rv.rec.static_shapes:
        return ego, shapely.Polygon(rv.rec.static_shapes[actor])
    return ego, footprints(*(np.array([a[c]]) for c in ("x_m", "y_m", "heading_rad", "length_m", "width_m")))[0]


def event_point(rv: RunView) -> tuple[float, float] | None:
    """Where the first contact happened (else the middle of the minimum gap) [m]; None without road users."""
    ev = rv.ev
    if np.isfinite(ev.contact_t):
        ego, other = _footprints_at(rv, ev.contact_t, ev.contact_actor)
    elif np.isfinite(ev.min_t):
        ego, other = _footprints_at(rv, ev.min_t, ev.min_actor)
    else:
        return None
    return tuple(shapely.get_coordinates(shapely.shortest_line(ego, other)).mean(axis=0))


def _text_place(ax: plt.Axes, xy) -> dict:
    """Where an event's text goes (axes fraction): beside the event, towards the emptier halves of the axes."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    fx, fy = (xy[0] - x0) / (x1 - x0), (xy[1] - y0) / (y1 - y0)
    right, up = fx < 0.5, fy < 0.5
    ty = float(np.clip(fy + (0.35 if up else -0.35), 0.04, 0.96))
    return dict(
        xytext=(fx + (0.06 if right else -0.06), ty),
        textcoords="axes fraction",
        ha="left" if right else "right",
        va="bottom" if up else "top",
    )


def _mark_events(ax: plt.Axes, rv: RunView) -> None:
    """The first contact (red footprints, a red cross, "first contact t = ...") or, without one, the
    minimum gap (the shortest line between the footprints, "min gap ... m"). Call with the limits final."""
    ev = rv.ev
    if np.isfinite(ev.contact_t):
        ego, other = _footprints_at(rv, ev.contact_t, ev.contact_actor)
        ax.add_collection(
            PolyCollection(
                _rings([ego, other]), facecolors=(1, 0, 0, 0.35), edgecolors=CONTACT_COLOUR, linewidths=1.8, zorder=5
            )
        )
        where = shapely.get_coordinates(shapely.shortest_line(ego, other)).mean(axis=0)
        ax.plot(*where, "X", color=CONTACT_COLOUR, mec="k", mew=0.6, ms=11, zorder=7)
        text = f"first contact t = {ev.contact_t:.2f} s\n{ev.contact_actor}, in contact until {ev.contact_end_t:.2f} s"
        v = pd.to_numeric(rv.row.get("impact_speed_mps", np.nan), errors="coerce")
        if np.isfinite(v):
            text += f"\nimpact speed {v:.1f} m/s"
        ax.annotate(
            text,
            where,
            fontsize=8,
            color=CONTACT_COLOUR,
            fontweight="bold",
            zorder=8,
            arrowprops=dict(arrowstyle="->", color=CONTACT_COLOUR, lw=1.2),
            bbox=dict(boxstyle="round", fc="white", ec=CONTACT_COLOUR, alpha=0.9),
            **_text_place(ax, where),
        )
    elif np.isfinite(ev.min_t):
        ego, other = _footprints_at(rv, ev.min_t, ev.min_actor)
        line = shapely.get_coordinates(shapely.shortest_line(ego, other))
        ax.plot(line[:, 0], line[:, 1], "-", color="k", lw=1.4, marker="|", ms=6, zorder=7)
        mid = line.mean(axis=0)
        ax.annotate(
            f"min gap {ev.min_gap_m:.2f} m\nt = {ev.min_t:.2f} s ({ev.min_actor})",
            mid,
            fontsize=8,
            zorder=8,
            arrowprops=dict(arrowstyle="->", color="k"),
            bbox=dict(boxstyle="round", fc="white", alpha=0.9),
            **_text_place(ax, mid),
        )


def _map_panel(
    ax: plt.Axes, rv: RunView, window: tuple[float, float, float, float], times: list[float], title: str
) -> None:
    """One map panel: limits first (widened to the axes' shape), then the network within them, the paths,
    the footprints at ``times`` [s] and the event."""
    window = _fit(ax, window)
    _frame(ax, window, title)
    draw_network(ax, rv.rec, window)
    _draw_paths(ax, rv)
    _draw_moments(ax, rv, times)
    _mark_events(ax, rv)
    if rv.rec.scene.scenario.reference.tracking == "goal":
        ax.plot(*rv.rec.goal, "*", color="gold", mec="k", ms=13, zorder=6)


def _trajectory_layout(
    window: tuple[float, float, float, float], zoom: bool
) -> tuple[plt.Figure, list[plt.Axes], Bbox]:
    """The figure, its map axes ([overview] or [overview, zoom]; wide overviews on top) and the key's place
    (figure fraction; figure artists, not an axes: an axes costs several milliseconds to create)."""
    aspect = (window[2] - window[0]) / max(window[3] - window[1], 1e-9)
    if aspect >= 1.8:
        h_over = float(np.clip(10.0 / aspect, 1.8, 5.0))
        h_low = 4.2 if zoom else 1.1
        height = h_over + h_low + 1.5
        fig = plt.figure(figsize=(11, height), dpi=DPI)
        gs = fig.add_gridspec(
            2,
            2,
            height_ratios=[h_over, h_low],
            width_ratios=[1.5, 1] if zoom else [0.02, 1],
            left=0.06,
            right=0.98,
            bottom=0.45 / height,
            top=1 - 0.8 / height,
            hspace=0.9 / ((h_over + h_low) / 2),
            wspace=0.08,
        )
        axes = [fig.add_subplot(gs[0, :])] + ([fig.add_subplot(gs[1, 0])] if zoom else [])
        return fig, axes, gs[1, 1].get_position(fig)
    fig = plt.figure(figsize=(12, 7.5), dpi=DPI)
    gs = fig.add_gridspec(
        2,
        2,
        width_ratios=[1.45, 1],
        height_ratios=[1.5, 1],
        left=0.06,
        right=0.98,
        bottom=0.07,
        top=0.89,
        wspace=0.12,
        hspace=0.22,
    )
    axes = [fig.add_subplot(gs[:, 0])] + ([fig.add_subplot(gs[0, 1])] if zoom else [])
    return fig, axes, (gs[1, 1] if zoom else gs[:, 1]).get_position(fig)


def _status(ev: Events) -> str:
    """One line: the collision, or the minimum gap."""
    if np.isfinite(ev.contact_t):
        return f"COLLISION with {ev.contact_actor} at t = {ev.contact_t:.2f} s"
    if np.isfinite(ev.min_gap_m):
        return f"no contact, min gap {ev.min_gap_m:.2f} m to {ev.min_actor} at t = {ev.min_t:.2f} s"
    return "no road users"


def _lane_use_line(rec: Record, ts: pd.DataFrame) -> str:
    """How long the ego's footprint was in each lane-use class [s], and the QP's trouble [ticks]."""
    dt = rec.scene.scenario.dt_s
    use = ", ".join(f"{label} {ts[c].sum() * dt:.2f} s" for c, (_, label) in USE_FLAGS.items() if c in ts)
    qp = ", ".join(f"{label} {int(ts[c].sum())}" for c, (_, label) in QP_FLAGS.items() if c in ts)
    return f"ego footprint in: {use}  |  ticks: {qp}"


def _trajectory_key(fig: plt.Figure, where: Bbox, rv: RunView) -> None:
    """The trajectory figure's key in its own place ``where`` (figure fraction; it covers no data): paths
    and marks on the left, the network on the right."""
    rec, ev = rv.rec, rv.ev
    paths = [
        KeyEntry("ego reference", line=dict(ls="--", color=REFERENCE_COLOUR)),
        KeyEntry(f"ego driven ({rec.controller})", line=dict(color=EGO_COLOUR, lw=1.4)),
        KeyEntry("ego outside its own lanes", line=dict(color="orange", lw=6, alpha=0.5, solid_capstyle="butt")),
        KeyEntry("ego footprint, t [s] on its left", box=dict(facecolors=(1, 0, 0, 0.12), edgecolors=EGO_COLOUR)),
    ]
    for aid, c in rv.colours.items():
        if aid in rec.static_shapes:
            paths.append(KeyEntry(f"{aid} (static obstacle)", box=dict(facecolors=c, edgecolors="k")))
        else:
            paths.append(KeyEntry(f"{aid}: driven, route dashed,\nfootprint, t [s] on its right", line=dict(color=c)))
    if np.isfinite(ev.contact_t):
        paths.append(KeyEntry("first contact", line=dict(ls="", marker="X", color=CONTACT_COLOUR, mec="k", ms=9)))
    elif np.isfinite(ev.min_t):
        paths.append(KeyEntry("minimum gap", line=dict(color="k", marker="|")))
    if rec.scene.scenario.reference.tracking == "goal":
        paths.append(KeyEntry("goal", line=dict(ls="", marker="*", color="gold", mec="k", ms=11)))
    draw_key(fig, paths, where.x0 + 0.02 * where.width, where.y1)
    draw_key(fig, network_key(), where.x0 + 0.68 * where.width, where.y1)


def trajectory_figure(rec: Record, ts: pd.DataFrame, ac: pd.DataFrame, row: dict) -> plt.Figure:
    """The network around the action (lane kinds as fills), reference and driven paths, the road users'
    paths, footprints of the ego and of every road user at labelled moments (overview: evenly spaced and
    the events), the first contact or the minimum gap, and, when there are road users, a zoom on the closest
    approach with footprints at a step that keeps them apart (:func:`zoom_step`). Network coordinates [m],
    equal aspect."""
    rv = RunView(rec, ts, ac, row, run_events(ac), actor_colours(ac))
    window = _window(rv)
    centre = event_point(rv)
    fig, axes, key = _trajectory_layout(window, centre is not None)
    _map_panel(axes[0], rv, window, snapshot_times(ts, rv.ev), "overview: evenly spaced moments and the event")
    if centre is not None:
        hw, hh = ZOOM_HALF_WIDTH_M, 0.6 * ZOOM_HALF_WIDTH_M
        zoom = (centre[0] - hw, centre[1] - hh, centre[0] + hw, centre[1] + hh)
        step = zoom_step(ts, rv.ev.contact_t if np.isfinite(rv.ev.contact_t) else rv.ev.min_t, rec.params.length_m)
        _map_panel(axes[1], rv, zoom, zoom_times(ts, rv.ev, step), f"closest approach: every {step:g} s")
    _trajectory_key(fig, key, rv)
    fig.suptitle(
        f"{rec.scene.scenario.name} / {rec.controller}: {_status(rv.ev)}\n{_lane_use_line(rec, ts)}", fontsize=10
    )
    return fig


# --- distance.png -----------------------------------------------------------------------------------


def _vline(ax: plt.Axes, t: float, text: str, **style) -> None:
    """A vertical line at ``t`` [s] labelled at the top of the axes."""
    ax.axvline(t, **style)
    ax.text(
        t,
        0.98,
        text,
        transform=ax.get_xaxis_transform(),
        rotation=90,
        va="top",
        ha="left",
        fontsize=7,
        color=style.get("color", "k"),
        bbox=dict(fc="white", ec="none", alpha=0.75, pad=1.0),
    )


def _script_label(actor: str, index: int) -> str:
    """'bike step 2': the actor's second ``[[actors.script]]`` entry (``index`` counts from 0)."""
    return f"{actor} step {index + 1}"


def distance_figure(rec: Record, ac: pd.DataFrame, row: dict) -> plt.Figure:
    """Centre distance, footprint gap and barrier radius to each road user over time [m], the 2 m line, and
    vertical lines at the first contact, the minimum gap and each crash-script step (paper Fig. 7)."""
    ev = run_events(ac)
    colours = actor_colours(ac)
    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=DPI)
    fig.subplots_adjust(left=0.08, right=0.72, bottom=0.12, top=0.9)
    for aid, g in ac.groupby("actor", sort=False):
        c = colours[aid]
        ax.plot(g["t_s"], g["center_distance_m"], "-", color=c, lw=1.4, label=f"{aid}: centre distance")
        ax.plot(g["t_s"], g["gap_m"], ":", color=c, lw=1.4, label=f"{aid}: footprint gap")
        ax.plot(g["t_s"], g["barrier_radius_m"], "--", color=c, lw=0.8, alpha=0.7, label=f"{aid}: barrier radius")
    ax.axhline(SAFETY_DISTANCE_M, color="k", lw=0.8, ls="-.", label=f"{SAFETY_DISTANCE_M:g} m")
    ax.axhline(0.0, color="tab:red", lw=0.8)
    for t, actor, index in rec.script_log:
        _vline(ax, t, f"{_script_label(actor, index)} ({t:.2f} s)", color="0.45", lw=0.9, ls=":")
    if np.isfinite(ev.contact_t):
        end = ev.contact_end_t + rec.scene.scenario.dt_s
        ax.axvspan(ev.contact_t, end, color=CONTACT_COLOUR, alpha=0.15, lw=0, label=f"in contact ({ev.contact_actor})")
        _vline(
            ax, ev.contact_t, f"first contact {ev.contact_t:.2f} s ({ev.contact_actor})", color=CONTACT_COLOUR, lw=1.2
        )
    elif np.isfinite(ev.min_t):
        _vline(ax, ev.min_t, f"min gap {ev.min_gap_m:.2f} m at {ev.min_t:.2f} s", color="k", lw=1.0, ls="--")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    _title(ax, f"{rec.scene.scenario.name} / {rec.controller}: {_status(ev)}", fontsize=9)
    top = float(ac["center_distance_m"].quantile(0.9)) if len(ac) else 10.0
    ax.set_ylim(-0.5, float(np.clip(top, 10.0, 30.0)))
    if rec.ticks:  # the whole run, as controls.png (a road user has rows only while sensed)
        ax.set_xlim(rec.ticks[0].t_s, rec.ticks[-1].t_s + rec.scene.scenario.dt_s)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.grid(alpha=0.3)
    return fig


# --- controls.png -----------------------------------------------------------------------------------


def _limit_lines(ax: plt.Axes, value: float) -> None:
    """Dashed lines at ±``value``, and the y ticks at -value, 0, +value: the tick labels give the limit (three
    ticks, no legend: each tick and text costs about a millisecond to draw)."""
    ax.axhline(value, color="k", lw=0.8, ls="--")
    ax.axhline(-value, color="k", lw=0.8, ls="--")
    ax.yaxis.set_major_locator(FixedLocator([-value, 0.0, value]))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    ax.set_ylim(-1.15 * value, 1.15 * value)


def _shade_qp(ax: plt.Axes, t: np.ndarray, ts: pd.DataFrame) -> None:
    """Light vertical bands where the QP was relaxed or the fallback ran."""
    for name, (colour, _) in ((n, v) for n, v in QP_FLAGS.items() if n in ts):
        mask = ts[name].to_numpy(dtype=bool)
        if mask.any():
            ax.fill_between(t, 0, 1, where=mask, transform=ax.get_xaxis_transform(), color=colour, alpha=0.18, lw=0)


def _panel_steer(ax: plt.Axes, rec: Record, t: np.ndarray, ts: pd.DataFrame) -> None:
    """The applied front steer [rad] against ±steer_max_rad."""
    ax.set_label("steer")
    lim = rec.scene.scenario.limits
    ax.plot(t, ts["steer_rad"], color="tab:blue", lw=1.0)
    _limit_lines(ax, lim.steer_max_rad)
    ax.set_ylabel("steer [rad]\n(--- limit)")


def _panel_steer_rate(ax: plt.Axes, rec: Record, t: np.ndarray, ts: pd.DataFrame) -> None:
    """Steer rate [rad/s]: np.diff of the applied steer over dt, from 0 before the first tick (as the
    summary's max_steer_rate_radps), against ±steer_rate_max_radps."""
    ax.set_label("steer_rate")
    lim, dt = rec.scene.scenario.limits, rec.scene.scenario.dt_s
    rate = np.diff(ts["steer_rad"].to_numpy(), prepend=0.0) / dt
    ax.plot(t, rate, color="tab:blue", lw=1.0)
    _limit_lines(ax, lim.steer_rate_max_radps)
    ax.set_ylabel("steer rate [rad/s]\n(--- limit)")


def _panel_lat_accel(ax: plt.Axes, rec: Record, t: np.ndarray, ts: pd.DataFrame) -> None:
    """Lateral acceleration v (beta' + r) [m/s^2] against ±mu g."""
    ax.set_label("lat_accel")
    lim = rec.scene.scenario.limits
    ax.plot(t, ts["lat_accel_mps2"], color="tab:blue", lw=1.0)
    _limit_lines(ax, lim.lat_accel_max_mps2)
    ax.set_ylabel("lat. accel. [m/s²]\n(--- ±μg)")


def _panel_speed(ax: plt.Axes, rec: Record, t: np.ndarray, ts: pd.DataFrame) -> None:
    """Speed (left axis) and longitudinal acceleration (right axis, its limits dashed); a constant-speed
    run (acceleration 0 throughout) gets no acceleration axis."""
    ax.set_label("speed")
    lim = rec.scene.scenario.limits
    ax.plot(t, ts["ego_v_mps"], color="tab:blue", lw=1.2)
    ax.set_ylabel("speed\n[m/s]", color="tab:blue")
    ax.set_ylim(bottom=0.0, top=max(1.0, float(ts["ego_v_mps"].max()) * 1.15))
    if not ts["accel_mps2"].any():
        ax.text(
            0.01,
            0.06,
            "acceleration 0 throughout (constant-speed plant)",
            transform=ax.transAxes,
            fontsize=7,
            color="tab:green",
        )
        return
    tw = ax.twinx()
    tw.set_label("accel")
    tw.plot(t, ts["accel_mps2"], color="tab:green", lw=1.0)
    for v in (-lim.decel_limit_mps2, lim.accel_limit_mps2):
        tw.axhline(v, color="tab:green", lw=0.7, ls="--")
    tw.set_ylim(-lim.decel_limit_mps2 - 0.8, lim.accel_limit_mps2 + 0.8)
    tw.set_ylabel("accel [m/s²]\n(--- limits)", color="tab:green", fontsize=8)
    tw.tick_params(labelsize=7, colors="tab:green")
    tw.yaxis.set_major_locator(FixedLocator([-lim.decel_limit_mps2, 0.0, lim.accel_limit_mps2]))


def _panel_friction(ax: plt.Axes, rec: Record, t: np.ndarray, ts: pd.DataFrame) -> None:
    """Friction use per axle [-] (timeseries columns front_friction_use, rear_friction_use), 1 = saturated."""
    ax.set_label("friction")
    for col, c, label in (("front_friction_use", "tab:blue", "front"), ("rear_friction_use", "tab:purple", "rear")):
        ax.plot(t, ts[col], color=c, lw=1.0, label=f"{label} axle")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="1 (saturated)")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("friction use\n[-]")
    ax.legend(fontsize=7, loc="upper right", ncol=3, framealpha=0.8)


def _panel_barrier(ax: plt.Axes, ac: pd.DataFrame, colours: dict[str, str]) -> None:
    """Barrier value h = |p_ego - p_actor|^2 - radius^2 [m^2] per road user, symmetric-log scale."""
    ax.set_label("barrier")
    groups = list(ac.groupby("actor", sort=False))
    for aid, g in groups:
        ax.plot(g["t_s"], g["h"], color=colours[aid], lw=1.0, label=aid)
    ax.axhline(0.0, color="tab:red", lw=0.9)
    ax.set_yscale("symlog", linthresh=10.0)
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))  # plain numbers: no mathtext to parse
    if len(groups) > 1:
        ax.set_ylabel("barrier h\n[m², symlog]")
        ax.legend(fontsize=7, loc="upper right", ncol=len(groups), framealpha=0.8)
    else:
        ax.set_ylabel(f"barrier h ({groups[0][0]})\n[m², symlog]", color=colours[groups[0][0]])


def _panel_flags(ax: plt.Axes, rec: Record, t: np.ndarray, ts: pd.DataFrame) -> None:
    """One row per flag: the ticks where the QP was relaxed / fell back, the ego yielded at a turn, and
    its lane use."""
    ax.set_label("flags")
    dt = rec.scene.scenario.dt_s
    flags = {**QP_FLAGS, **YIELD_FLAGS, **USE_FLAGS}
    values = {n: ts[n].to_numpy(dtype=bool) for n in flags if n in ts}
    if "yield_to" in ts:
        values["yielding"] = ts["yield_to"].to_numpy() != ""
    for i, (name, (colour, _)) in enumerate(flags.items()):
        if name in values:
            ax.broken_barh(flag_runs(t, values[name], dt), (i - 0.4, 0.8), facecolors=colour)
    labels = [f"{label} ({int(values[n].sum())} ticks)" if n in values else label for n, (_, label) in flags.items()]
    ax.set_yticks(range(len(flags)), labels, fontsize=7)
    ax.set_ylim(len(flags) - 0.5, -0.5)
    ax.grid(axis="x", alpha=0.3)


def _controls_axes(rows: int) -> tuple[plt.Figure, list[plt.Axes]]:
    """``rows`` stacked axes, the last (the flag strip) a little taller. Not shared: a shared x axis shares
    its locator, and the inner panels get none (their vertical grid is drawn by :func:`_time_grid`)."""
    height = 1.2 * rows + 0.9
    fig, axes = plt.subplots(rows, 1, figsize=(9, height), height_ratios=[1.0] * (rows - 1) + [1.1], dpi=DPI)
    fig.subplots_adjust(left=0.17, right=0.9, bottom=0.5 / height, top=1 - 0.45 / height, hspace=0.12)
    return fig, list(axes)


def _time_grid(axes: list[plt.Axes], x0: float, x1: float) -> None:
    """One time axis [s] for all panels: the same limits; tick labels and marks on the last panel only,
    a plain line collection for the grid of the others (cheaper than ticks)."""
    last = axes[-1]
    last.set_xlim(x0, x1)
    ticks = [v for v in last.xaxis.get_major_locator().tick_values(x0, x1) if x0 <= v <= x1]
    for ax in axes[:-1]:
        ax.set_xlim(x0, x1)
        ax.xaxis.set_major_locator(NullLocator())
        ax.vlines(ticks, 0, 1, transform=ax.get_xaxis_transform(), color="0.8", lw=0.6, zorder=0)
    last.set_xlabel("t [s]")


def _event_lines(axes: list[plt.Axes], rec: Record, ev: Events) -> None:
    """The crash-script steps (dotted grey, labelled in the top panel) and the first contact (red)."""
    for ax in axes:
        for t, _, _ in rec.script_log:
            ax.axvline(t, color="0.45", lw=0.8, ls=":")
        if np.isfinite(ev.contact_t):
            ax.axvline(ev.contact_t, color=CONTACT_COLOUR, lw=1.2)
    top = axes[0]
    for t, actor, index in rec.script_log:
        top.text(
            t,
            0.9,
            _script_label(actor, index),
            transform=top.get_xaxis_transform(),
            fontsize=6.5,
            color="0.3",
            ha="left",
            va="top",
            rotation=90,
            bbox=dict(fc="white", ec="none", alpha=0.7, pad=0.5),
        )
    if np.isfinite(ev.contact_t):
        top.text(
            ev.contact_t,
            1.0,
            f"first contact {ev.contact_t:.2f} s",
            transform=top.get_xaxis_transform(),
            fontsize=7,
            color=CONTACT_COLOUR,
            ha="left",
            va="bottom",
            fontweight="bold",
        )


def controls_figure(rec: Record, ts: pd.DataFrame, ac: pd.DataFrame, row: dict) -> plt.Figure:
    """Stacked over one time axis t [s]: steer, steer rate, lateral acceleration (each with its limits), speed
    and acceleration, friction use per axle (when the timeseries has it), barrier values h per road user,
    and a strip of flagged ticks (QP relaxed, fallback, yielding at a turn, lane use). Relaxed / fallback
    ticks are shaded in every panel; the first contact is a red line, the crash-script steps dotted grey
    lines."""
    t = ts["t_s"].to_numpy()
    panels: list[Callable[[plt.Axes], None]] = [
        lambda ax: _panel_steer(ax, rec, t, ts),
        lambda ax: _panel_steer_rate(ax, rec, t, ts),
        lambda ax: _panel_lat_accel(ax, rec, t, ts),
        lambda ax: _panel_speed(ax, rec, t, ts),
    ]
    if {"front_friction_use", "rear_friction_use"} <= set(ts.columns):
        panels.append(lambda ax: _panel_friction(ax, rec, t, ts))
    if len(ac):
        colours = actor_colours(ac)
        panels.append(lambda ax: _panel_barrier(ax, ac, colours))
    fig, axes = _controls_axes(len(panels) + 1)
    for ax, draw in zip(axes[:-1], panels, strict=True):
        ax.yaxis.set_major_locator(MaxNLocator(nbins=3, steps=[1, 2, 2.5, 5, 10]))  # few ticks: each costs
        draw(ax)  # (limit panels fix their ticks at the limits; the symlog one gets its scale's locator)
        _shade_qp(ax, t, ts)
        ax.grid(axis="y", alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.yaxis.label.set_size(8)
    _panel_flags(axes[-1], rec, t, ts)
    _time_grid(axes, t[0], t[-1] + rec.scene.scenario.dt_s)
    _event_lines(axes, rec, run_events(ac))
    fig.text(
        0.5,
        1 - 0.12 / fig.get_figheight(),
        f"{rec.scene.scenario.name} / {rec.controller}: inputs and their "
        "limits, barriers, flagged ticks (shaded: QP relaxed / fallback)",
        fontsize=9,
        ha="center",
        va="top",
    )
    return fig


# --- cosim report: a results folder -> tables, a comparison figure, report.md --------------------

# the columns that show where a controller cheats: contact and gaps, QP trouble, lane use, limits, tracking
REPORT_COLUMNS = [
    "collided",
    "min_gap_m",
    "min_center_distance_m",
    "relaxed_ticks",
    "relaxed_standing_ticks",
    "qp_failed_ticks",
    "final_standing_s",
    "oncoming_ticks",
    "bike_lane_ticks",
    "sidewalk_ticks",
    "off_pavement_ticks",
    "max_lat_accel_mps2",
    "max_lateral_error_m",
    "fallback_ticks",
    "max_front_friction_use",
    "max_rear_friction_use",
    "min_ttc_s",
    "pet_s",
    "impact_speed_mps",
]
LANE_USE_TICKS = {  # summary column -> the timeseries flag of the same colour
    "oncoming_ticks": "oncoming",
    "bike_lane_ticks": "bike_lane",
    "sidewalk_ticks": "sidewalk",
    "off_pavement_ticks": "off_pavement",
}


def report_columns(df: pd.DataFrame) -> list[str]:
    """:data:`REPORT_COLUMNS` that ``df`` has (a summary written by an older cosim may lack some)."""
    return [c for c in REPORT_COLUMNS if c in df]


def load_summary(folder: Path) -> pd.DataFrame:
    """``folder/summary.csv`` of a batch, or the per-run summaries below ``folder`` when there is none."""
    top = folder / "summary.csv"
    if top.exists():
        return read_summary(top)
    runs = sorted(folder.glob("*/*/summary.csv"))
    if not runs:
        raise FileNotFoundError(f"{folder}: no summary.csv (run `cosim batch --out {folder}` first)")
    return pd.concat([read_summary(p) for p in runs], ignore_index=True)


def read_summary(path: Path) -> pd.DataFrame:
    """A summary.csv with a row or more and the scenario, controller and status columns (an older
    summary may lack newer columns); else :class:`InputError` naming it."""
    try:
        df = pd.read_csv(path)
    except (ValueError, OSError) as e:  # pandas' parser errors, not UTF-8, a folder
        first = (str(e).strip().splitlines() or [""])[0]
        raise InputError(f"{path}: not a cosim summary ({type(e).__name__}: {first})") from None
    missing = [c for c in ("scenario", "controller", "status") if c not in df.columns]  # what every row has
    if missing or df.empty:
        raise InputError(f"{path}: not a cosim summary ({f'no {missing[0]} column' if missing else 'no rows'})")
    ragged = _ragged_row(path)
    if ragged is not None:  # pandas fills a short row's missing cells with NaN: it would read as a run
        line, cells, width = ragged
        raise InputError(f"{path}: line {line}: {cells} cells, the header has {width} (not a cosim summary row)")
    return df


def _ragged_row(path: Path) -> tuple[int, int, int] | None:
    """The first row of the CSV file ``path`` whose number of cells is not the header's: (its line,
    its cells, the header's), or None. Blank lines are skipped, as pandas skips them."""
    with open(path, newline="", encoding="utf-8", errors="replace") as f:
        rows = csv.reader(f)
        width = len(next(rows, []))
        for row in rows:
            if row and len(row) != width:
                return rows.line_num, len(row), width
    return None


def _bars(ax: plt.Axes, x: np.ndarray, bottom: np.ndarray, height: np.ndarray, width: float, colours) -> None:
    """Vertical bars as one PolyCollection (``x`` centres, ``bottom`` and ``height`` (N,) in data units;
    ``colours`` one colour or one per bar); bars of height 0 are left out."""
    keep = np.asarray(height) != 0
    x, b, h = np.asarray(x)[keep], np.asarray(bottom)[keep], np.asarray(height)[keep]
    if not len(x):
        return
    cols = [c for c, k in zip(colours, keep, strict=True) if k] if isinstance(colours, list) else colours
    hw = 0.5 * width
    rects = np.stack([np.stack(p, axis=1) for p in ((x - hw, b), (x + hw, b), (x + hw, b + h), (x - hw, b + h))], 1)
    ax.add_collection(PolyCollection(list(rects), facecolors=cols, edgecolors="none"))


def _comparison_runs(df: pd.DataFrame) -> tuple[list[str], list[str], pd.DataFrame]:
    """Scenarios and controllers in order of appearance, and one row per run with its bar position ``x``."""
    scenarios, controllers = list(pd.unique(df["scenario"])), list(pd.unique(df["controller"]))
    n = max(len(controllers), 1)
    runs = df.drop_duplicates(["scenario", "controller"]).reset_index(drop=True)
    i = runs["scenario"].map({s: k for k, s in enumerate(scenarios)}).to_numpy()
    j = runs["controller"].map({c: k for k, c in enumerate(controllers)}).to_numpy()
    runs["x"] = i + (j - (n - 1) / 2) * (0.8 / n)
    return scenarios, controllers, runs


def comparison_figure(df: pd.DataFrame) -> plt.Figure:
    """Per scenario and controller (one bar each, at the same place in both panels): the minimum footprint
    gap [m], a collision as a red bar below 0, the 2 m line; below it, the ticks the ego's footprint spent
    in oncoming lanes, bike lanes, on sidewalks and off pavement, stacked, so that leaving the road to keep
    a gap shows next to the gap it bought."""
    scenarios, controllers, runs = _comparison_runs(df)
    width = 0.8 / max(len(controllers), 1) * 0.9
    fig_w = max(9.0, 0.3 * len(runs) + 3.2)
    fig, (top, low) = plt.subplots(2, 1, figsize=(fig_w, 7.0), dpi=DPI)
    fig.subplots_adjust(left=0.8 / fig_w, right=1 - 2.0 / fig_w, bottom=1.45 / 7.0, top=0.93, hspace=0.1)
    colours = {c: f"C{k}" for k, c in enumerate(controllers)}
    _comparison_gaps(top, runs, width, colours)
    _comparison_lane_use(low, runs, width)
    for ax in (top, low):
        ax.set_xlim(-0.5, len(scenarios) - 0.5)
        ax.vlines(np.arange(1, len(scenarios)) - 0.5, 0, 1, transform=ax.get_xaxis_transform(), color="0.7", lw=0.6)
    top.set_xticks([])
    low.set_xticks(runs["x"].to_numpy(), runs["controller"].tolist(), rotation=90, fontsize=6)
    for k, sc in enumerate(scenarios):
        low.text(k, -0.36, sc, transform=low.get_xaxis_transform(), rotation=25, ha="right", va="top", fontsize=8)
    handles = [Patch(color=colours[c], label=c) for c in controllers]
    handles += [
        Patch(color=CONTACT_COLOUR, label="collision (bar below 0)"),
        Line2D([], [], color="k", ls="-.", lw=0.8, label=f"{SAFETY_DISTANCE_M:g} m"),
    ]
    top.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    low.legend(
        handles=[Patch(color=c, label=label) for c, label in USE_FLAGS.values()],
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        frameon=False,
        title="ego footprint in",
        title_fontsize=7,
    )
    _title(top, "Controllers compared: gap and collisions (top), where the ego drove for it (bottom)", fontsize=10)
    return fig


def _comparison_gaps(ax: plt.Axes, runs: pd.DataFrame, width: float, colours: dict[str, str]) -> None:
    """Minimum gap bars [m]; collisions red below 0; failed runs "error", runs without road users "n/a"."""
    ok = (runs["status"].astype(str) == "ok").to_numpy() if "status" in runs else np.ones(len(runs), bool)
    hit = np.array([_collided(v) for v in runs["collided"]]) & ok
    gap = pd.to_numeric(runs["min_gap_m"], errors="coerce").to_numpy()
    x = runs["x"].to_numpy()
    show = ok & ~hit & np.isfinite(gap)
    _bars(ax, x[show], np.zeros(show.sum()), gap[show], width, [colours[c] for c in runs["controller"][show]])
    _bars(ax, x[hit], np.zeros(hit.sum()), np.full(hit.sum(), -1.0), width, CONTACT_COLOUR)
    for xi, text in [(xi, "error") for xi in x[~ok]] + [
        (xi, "no road users") for xi in x[ok & ~hit & ~np.isfinite(gap)]
    ]:
        ax.text(xi, 0.05, text, rotation=90, fontsize=6, ha="center", va="bottom", color="0.4")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axhline(SAFETY_DISTANCE_M, color="k", lw=0.8, ls="-.")
    top = np.nanmax(gap[show]) if show.any() else SAFETY_DISTANCE_M
    ax.set_ylim(-1.2, max(float(top), SAFETY_DISTANCE_M) * 1.1 + 0.2)
    ax.set_ylabel("minimum footprint gap [m]")
    ax.grid(axis="y", alpha=0.3)


def _comparison_lane_use(ax: plt.Axes, runs: pd.DataFrame, width: float) -> None:
    """The lane-use tick counts of every run, stacked (a tick can count in more than one class)."""
    x, base = runs["x"].to_numpy(), np.zeros(len(runs))
    for col, flag in LANE_USE_TICKS.items():
        v = pd.to_numeric(runs[col], errors="coerce").to_numpy(float) if col in runs else np.zeros(len(runs))
        v = np.where(np.isfinite(v), v, 0.0)  # a count that is no number (a damaged summary): no bar
        _bars(ax, x, base, v, width, USE_FLAGS[flag][0])
        base = base + v
    ax.set_ylim(0.0, max(float(base.max()) if len(base) else 0.0, 10.0) * 1.08)
    ax.set_ylabel("ticks (stacked)")
    ax.grid(axis="y", alpha=0.3)


def _collided(v: object) -> bool:
    """A summary's ``collided`` value as read back from CSV: True, "True", 1."""
    return v is True or v is np.True_ or str(v).strip().lower() in ("true", "1", "1.0")


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return "" if np.isnan(v) else f"{v:.3f}"
    return str(v)


def markdown_table(df: pd.DataFrame, cols: list[str]) -> str:
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for _, r in for_display(df).iterrows()]
    return "\n".join(lines)


COLUMN_NOTES = (
    "Columns: `collided` any footprint overlap; `min_gap_m` footprint to footprint, `min_center_distance_m` "
    "centre to centre [m]; `relaxed_ticks` / `qp_failed_ticks` ticks whose hard QP was relaxed / not solved, "
    "`relaxed_standing_ticks` the relaxed ones with the ego standing (it cannot back away); `final_standing_s` "
    "how long the ego had stood when the run ended (it waits, or it is stuck); "
    "`oncoming_ticks`, `bike_lane_ticks`, `sidewalk_ticks`, `off_pavement_ticks` ticks with more than 0.01 m² of "
    "the ego's footprint in an oncoming car lane, a bike lane, on a sidewalk, beyond all pavement (a gap bought "
    "there is no gap); `max_lat_accel_mps2` against μg; `max_lateral_error_m` from the reference path."
)


def write_report(folder: Path) -> tuple[pd.DataFrame, Path]:
    """``folder/comparison.png`` and ``folder/report.md``: per scenario a table of :func:`report_columns`
    and every run's figures inline (``![...](scenario/controller/figure.png)``)."""
    df = load_summary(folder)
    with figure_style():
        write_figure(folder / "comparison.png", comparison_figure(df))
    cols = ["controller", *report_columns(df), "status"]
    parts = ["# cosim report", "", f"Results in `{folder}`: {len(df)} runs.", "", COLUMN_NOTES, ""]
    parts += ["![comparison: min gap and collisions, lane use](comparison.png)", ""]
    for name, g in df.groupby("scenario", sort=False):
        parts += [f"## {name}", "", markdown_table(g, cols), ""]
        for c in g["controller"]:
            run = Path(str(name)) / str(c)
            figs = [f for f in RUN_FIGURES if (folder / run / f).exists()]
            if figs:
                parts += [f"### {name} / {c}", ""]
                for f in figs:
                    parts += [f"![{name} / {c}: {f.removesuffix('.png')}]({(run / f).as_posix()})", ""]
    out = folder / "report.md"
    atomic_write(out, lambda tmp: tmp.write_text("\n".join(parts), encoding="utf-8"))
    return df, out
