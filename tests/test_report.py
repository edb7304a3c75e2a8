"""Run figures and the batch report: files, what the figures draw, report.md's tables and inline images.

Two runs of fars310 through ``cosim run``: ``hoclf`` hits the bicyclist, ``hoclf-hocbf-brake`` does not.
The figure objects are rebuilt from what the run handed to ``report.write_run`` (captured), so no run is
simulated twice.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pandas as pd
import pytest
from conftest import SCENARIOS
from matplotlib.collections import PolyCollection

from cosim import cli, report, tables

COLLIDES, AVOIDS = "hoclf", "hoclf-hocbf-brake"


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, dict]:
    """The results folder of both runs and, per controller, the (rec, ts, ac, row) they wrote."""
    out = tmp_path_factory.mktemp("report")
    seen: dict[str, tuple] = {}
    write_run = report.write_run

    def capture(folder, rec, ts, ac, row, figures=True):
        seen[rec.controller] = (rec, ts, ac, row)
        write_run(folder, rec, ts, ac, row, figures)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(report, "write_run", capture)
        for c in (COLLIDES, AVOIDS):
            assert cli.main(["run", str(SCENARIOS / "fars310.toml"), "--controller", c, "--out", str(out)]) == 0
    assert seen[COLLIDES][3]["collided"] and not seen[AVOIDS][3]["collided"]
    return out, seen


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) [px] from a PNG's signature and IHDR chunk; fails on anything else."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", path
    return struct.unpack(">II", head[16:24])


def texts(fig) -> list[str]:
    """Every text of a figure: its axes' texts and annotations, figure texts, legend entries."""
    out = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        out += [t.get_text() for t in ax.texts]
        if ax.get_legend():
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    return out


def test_every_figure_is_a_png_of_sensible_size(runs):
    out, _ = runs
    for c in (COLLIDES, AVOIDS):
        for name in report.RUN_FIGURES:
            f = out / "fars310" / c / name
            w, h = png_size(f)
            assert 500 <= w <= 1400 and 300 <= h <= 1200, (f, w, h)
            assert f.stat().st_size > 10_000
    assert "controls.png" in report.RUN_FILES  # a failed run removes it too


def collections_by_face(ax, colour: str) -> list[PolyCollection]:
    """The non-empty polygon collections of ``ax`` filled with ``colour``."""
    rgba = mcolors.to_rgba(colour)
    out = []
    for c in ax.collections:
        face = c.get_facecolor()
        if isinstance(c, PolyCollection) and len(c.get_paths()) and len(face) and np.allclose(face[0], rgba):
            out.append(c)
    return out


def panel(fig, name: str):
    """The axes of ``controls.png`` whose label is ``name``."""
    (ax,) = [a for a in fig.axes if a.get_label() == name]
    return ax


@pytest.mark.parametrize("controller", [COLLIDES, AVOIDS])
def test_trajectory_draws_the_network_and_the_event(runs, controller):
    rec, ts, ac, row = runs[1][controller]
    fig = report.trajectory_figure(rec, ts, ac, row)
    try:
        overview, zoom = fig.axes  # the key is figure artists, not an axes
        for ax in (overview, zoom):
            for kind in ("car", "bike", "sidewalk", "junction"):  # the driveway network has all four
                assert collections_by_face(ax, report.LANE_STYLE[kind][0]), (kind, ax)
            assert any(c.get_hatch() for c in ax.collections)  # the oncoming lanes
            assert ax.get_aspect() == 1.0
        words = texts(fig)
        contact = [t for t in words if "first contact" in t]
        if row["collided"]:
            ev = report.run_events(ac)
            assert any(f"first contact t = {ev.contact_t:.2f} s" in t for t in contact)
            assert "COLLISION" in fig._suptitle.get_text()
            # the ego and the bicyclist are both drawn and labelled at the contact moment, in both panels
            assert words.count(f"{ev.contact_t:.2f}") >= 4
        else:
            assert not contact
            assert any(t.startswith(f"min gap {row['min_gap_m']:.2f} m") for t in words)
    finally:
        report.plt.close(fig)


def test_overview_moments_are_evenly_spaced_plus_the_events(runs):
    rec, ts, ac, row = runs[1][COLLIDES]
    ev = report.run_events(ac)
    times = report.snapshot_times(ts, ev)
    assert ev.contact_t in times and ev.min_t in times and times[0] == 0.0 and times[-1] == ts.t_s.iloc[-1]
    assert 6 <= len(times) <= 8
    step = report.zoom_step(ts, ev.contact_t, rec.params.length_m)
    zoom = report.zoom_times(ts, ev, step)
    assert ev.contact_t in zoom and np.all(np.diff(zoom) > 0)


def test_distance_marks_contact_and_script_steps(runs):
    rec, ts, ac, row = runs[1][COLLIDES]
    assert [(a, i) for _, a, i in rec.script_log] == [("bike", 0), ("bike", 1)]
    fig = report.distance_figure(rec, ac, row)
    try:
        words = texts(fig)
        assert any(t.startswith("bike step 1") for t in words) and any(t.startswith("bike step 2") for t in words)
        assert any(t.startswith("first contact") for t in words)
        assert fig.axes[0].get_xlim()[1] >= ts.t_s.iloc[-1]  # the whole run, not only while the bike is sensed
    finally:
        report.plt.close(fig)
    rec, ts, ac, row = runs[1][AVOIDS]
    fig = report.distance_figure(rec, ac, row)
    try:
        words = texts(fig)
        assert any(t.startswith(f"min gap {row['min_gap_m']:.2f} m") for t in words)
        assert not any("first contact" in t for t in words)
    finally:
        report.plt.close(fig)


def ylabels(fig) -> list[str]:
    return [ax.get_ylabel() for ax in fig.axes]


def test_controls_panels_limits_and_flags(runs):
    rec, ts, ac, row = runs[1][AVOIDS]
    lim = rec.scene.scenario.limits
    fig = report.controls_figure(rec, ts, ac, row)
    try:
        labels = ylabels(fig)
        for word in ("steer [rad]", "steer rate", "lat. accel.", "speed", "accel [m/s²]", "barrier h (bike)"):
            assert any(word in t for t in labels), (word, labels)
        assert any("friction use" in t for t in labels)  # both axles under the plant's tyre model
        steer = panel(fig, "steer")
        levels = {round(float(line.get_ydata()[0]), 6) for line in steer.get_lines() if len(set(line.get_ydata())) == 1}
        assert {lim.steer_max_rad, -lim.steer_max_rad} <= levels
        flags = panel(fig, "flags")  # the strip of flagged ticks
        names = [t.get_text() for t in flags.get_yticklabels()]
        assert [n.split(" (")[0] for n in names] == [
            "QP relaxed",
            "fallback",
            "yielding at a turn",
            "oncoming lane",
            "bike lane",
            "sidewalk",
            "off pavement",
        ]
    finally:
        report.plt.close(fig)


def test_controls_shades_lane_use_and_relaxed_ticks(runs):
    rec, ts, ac, row = runs[1][COLLIDES]
    ts2 = ts.copy()
    ts2.loc[100:149, "relaxed"] = True
    ts2.loc[300:399, "sidewalk"] = True
    ts2.loc[200:229, "yield_to"] = "bike"  # yield_to names the road user waited for, else ""
    fig = report.controls_figure(rec, ts2, ac, row)
    try:
        strip = panel(fig, "flags")
        rows = [b for b in strip.collections if len(b.get_paths())]  # the flag rows with any ticks
        assert len(rows) == 3 and all(len(r.get_paths()) == 1 for r in rows)
        labels = [t.get_text() for t in strip.get_yticklabels()]
        assert {"QP relaxed (50 ticks)", "yielding at a turn (30 ticks)", "sidewalk (100 ticks)"} <= set(labels)
    finally:
        report.plt.close(fig)


def test_flag_runs_and_events():
    t = np.arange(10) * 0.1
    runs_ = report.flag_runs(t, np.array([0, 1, 1, 0, 0, 1, 0, 0, 1, 1], bool), 0.1)
    assert np.allclose(runs_, [(0.1, 0.2), (0.5, 0.1), (0.8, 0.2)])
    ac = pd.DataFrame(
        {
            "t_s": [0.0, 0.0, 0.1, 0.1, 0.2, 0.2, 0.3, 0.3],
            "actor": ["a", "b"] * 4,
            "gap_m": [3.0, 2.0, 1.0, 0.0, 0.5, 0.0, 0.0, 0.4],
        }
    )
    ev = report.run_events(ac)
    assert (ev.contact_t, ev.contact_actor, ev.contact_end_t) == (0.1, "b", 0.2)
    assert (ev.min_t, ev.min_actor, ev.min_gap_m) == (0.1, "b", 0.0)
    assert np.isnan(report.run_events(ac.assign(gap_m=ac.gap_m + 1)).contact_t)


def test_comparison_shows_gap_collisions_and_lane_use(runs):
    df = report.load_summary(runs[0])
    assert set(df.controller) == {COLLIDES, AVOIDS}
    df = pd.concat([df, df.assign(scenario="other", oncoming_ticks=[0, 120], off_pavement_ticks=[0, 30])])
    fig = report.comparison_figure(df)
    try:
        gaps, use = fig.axes
        red = collections_by_face(gaps, report.CONTACT_COLOUR)
        assert len(red) == 1 and len(red[0].get_paths()) == 2  # hoclf collides in both scenarios
        assert collections_by_face(use, report.USE_FLAGS["oncoming"][0])
        assert collections_by_face(use, report.USE_FLAGS["off_pavement"][0])
        assert [t.get_text() for t in use.get_xticklabels()] == [COLLIDES, AVOIDS] * 2
        # stacked: the "other" run's 120 oncoming and 30 off-pavement ticks reach 150 (and its own others on top)
        tops = [v[:, 1].max() for c in use.collections if isinstance(c, PolyCollection) for v in
                (p.vertices for p in c.get_paths())]  # fmt: skip
        assert max(tops) >= 150.0
    finally:
        report.plt.close(fig)
    # a damaged summary's counts (no number, infinite) draw no bar rather than fail the axis limits
    damaged = df.assign(oncoming_ticks=[math.inf, "x", 0, 120], sidewalk_ticks=-math.inf)
    report.plt.close(report.comparison_figure(damaged))


def test_report_has_the_columns_and_inline_figures(runs, capsys):
    out, _ = runs
    assert cli.main(["report", str(out)]) == 0
    printed = capsys.readouterr().out
    md = (out / "report.md").read_text()
    for col in report.REPORT_COLUMNS:
        assert col in md and col in printed
    for c in (COLLIDES, AVOIDS):
        for name in report.RUN_FIGURES:
            assert f"![fars310 / {c}: {name.removesuffix('.png')}](fars310/{c}/{name})" in md
    assert "![comparison" in md and (out / "comparison.png").stat().st_size > 10_000
    # a summary of an older cosim without some columns still reports what it has
    df = report.load_summary(out).drop(columns=["min_ttc_s", "fallback_ticks"])
    df.to_csv(out / "summary.csv", index=False)
    assert cli.main(["report", str(out)]) == 0
    md = (out / "report.md").read_text()
    assert "min_ttc_s" not in md and "fallback_ticks" not in md and "min_gap_m" in md


def test_tables_of_an_interrupted_run_show_counts_and_empty_cells(runs, tmp_path, capsys):
    """A run that did not finish leaves its metrics empty: the printed and Markdown tables show empty
    cells (not NaN) and the other runs' counts as whole numbers (the empty cells make the column float)."""
    out, seen = runs
    df = pd.read_csv(out / "summary.csv")
    stopped = {"scenario": "fars310", "controller": "hoclf-hocbf", "status": "interrupted"}
    pd.concat([df, pd.DataFrame([stopped])]).to_csv(tmp_path / "summary.csv", index=False)
    assert cli.main(["report", str(tmp_path)]) == 0
    printed, md = capsys.readouterr().out, (tmp_path / "report.md").read_text()
    assert "NaN" not in printed and "nan" not in md and "<NA>" not in printed
    cols = ["controller", *report.report_columns(df), "status"]
    cells = {r.split(" | ")[0].strip("| "): r.strip("|").split("|") for r in md.splitlines() if r.startswith("| ")}
    row = dict(zip(cols, (c.strip() for c in cells[AVOIDS]), strict=True))
    ints = [c for c in cols if c in tables.SUMMARY_INT_COLUMNS]
    assert len(ints) >= 5 and all(row[c] == str(seen[AVOIDS][3][c]) for c in ints), row
    stopped_row = dict(zip(cols, (c.strip() for c in cells["hoclf-hocbf"]), strict=True))
    assert stopped_row["status"] == "interrupted" and all(stopped_row[c] == "" for c in cols[1:-1]), stopped_row
    printed_row = next(ln for ln in printed.splitlines() if ln.strip().startswith(AVOIDS)).split()
    assert ".000" not in " ".join(printed_row[cols.index(c)] for c in ints)  # whole numbers there too


def test_csv_files_are_the_bytes_pandas_writes(runs, tmp_path):
    """write_csv formats itself: the same bytes as pandas' to_csv(float_format="%.6g") on the run's tables
    and on odd values (quoting, missing values of every kind, -0, inf, booleans, nullable integers)."""
    _, seen = runs
    rec, ts, ac, row = seen[AVOIDS]
    odd = pd.DataFrame({
        "x": [1.0, np.nan, -0.0, 1e300, 5e-324, np.inf, 0.1 + 0.2],
        "text": ["a,b", 'say "hi"', None, "", "two\nlines", " pad ", "nan"],
        "flag": [True, False, True, False, True, True, False],
        "n": pd.array([1, None, 3, 4, 5, 6, 7], dtype="Int64"),
        "mixed": [0.1, "s", 3, None, np.nan, True, -0.0],
    })  # fmt: skip
    frames = {
        "timeseries": ts,
        "actors": ac,
        "summary": report.summary_frame([row]),
        "odd": odd,
        "one empty column": pd.DataFrame({"only": ["", "x", ""]}),
        "no rows": pd.DataFrame(columns=["a", "b"]),
    }
    for name, df in frames.items():
        report.write_csv(tmp_path / "ours.csv", df)
        df.to_csv(tmp_path / "pandas.csv", index=False, float_format="%.6g", na_rep="")
        assert (tmp_path / "ours.csv").read_bytes() == (tmp_path / "pandas.csv").read_bytes(), name
