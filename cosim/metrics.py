"""Run metrics: footprint gaps, centre distances, collisions, tracking error and solver statistics.

``gap_m`` is the Euclidean distance between the ego's footprint rectangle and the actor's footprint
(rectangle for road users, the polygon for static obstacles), 0 when they touch or overlap; shapely
computes it for all ticks at once. ``center_distance_m`` is between the two footprint centres.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pandas as pd
import shapely

from cosim import ssm, unsafe_entry
from cosim.errors import InputError
from cosim.simulate import Record
from cosim.ssm import footprints
from cosim.tables import ACTORS_COLUMNS, AXLE_COLUMNS, TIMESERIES_COLUMNS, ActorRow, SummaryRow, TickRow
from cosim.tyres import Tyres

STANDING_MPS = 0.1  # the ego stands below this speed [m/s]: SUMO's own halting threshold (its detectors, queues)
INSERTION_TICKS = 2  # a road user first seen at most this many ticks after its depart_s was seen as SUMO inserted it


def ego_footprints(rec: Record, ts: pd.DataFrame) -> np.ndarray:
    """The ego's footprint rectangle at every tick of ``ts`` (N,)."""
    p, n = rec.params, len(ts)
    return footprints(ts["ego_cx_m"].to_numpy(), ts["ego_cy_m"].to_numpy(), ts["ego_psi_rad"].to_numpy(),
                      np.full(n, p.length_m), np.full(n, p.width_m))  # fmt: skip


def axle_columns(rec: Record, ts: pd.DataFrame) -> pd.DataFrame:
    """Slip angles and friction use of both axles per tick, and the lateral acceleration the plant's tyres
    give, ``(Fy_f + Fy_r) / m`` [m/s^2] (on a tick of the kinematic model, which has no tyre forces, its
    ``v theta'``) (:data:`cosim.tables.AXLE_COLUMNS`). The design model's ``lat_accel_mps2`` is linear in
    the slips and keeps growing where the plant's tyres saturate."""
    tyres = Tyres(rec.params, rec.scene.scenario.limits.friction_mu)
    cols = ("ego_beta_rad", "ego_r_radps", "ego_v_mps", "steer_rad")
    axles = tyres.axles_of(*(ts[c].to_numpy(dtype=float) for c in cols))
    out = pd.DataFrame(axles._asdict(), index=ts.index)
    tyre = (axles.front_force_n + axles.rear_force_n) / rec.params.mass_kg
    out["tyre_lat_accel_mps2"] = np.where(ts["kinematic"].to_numpy(dtype=bool), ts["lat_accel_mps2"], tyre)
    return out[list(AXLE_COLUMNS)]


class RunTables(NamedTuple):
    timeseries: pd.DataFrame  # timeseries.csv
    actors: pd.DataFrame  # actors.csv
    measures: dict[str, float]  # the run's surrogate safety measures (cosim.ssm.run_measures)


def tables(rec: Record) -> RunTables:
    """The tables of a run: the ego's footprint centre, axles and lane use per tick; each actor's centre
    distance, footprint gap and time to collision; and the run's surrogate safety measures."""
    ts = pd.DataFrame.from_records(rec.ticks, columns=list(TickRow._fields))
    d = rec.params.cg_to_center_m  # footprint centre, computed here rather than in the tick loop
    ts["ego_cx_m"] = ts["ego_x_m"] + d * np.cos(ts["ego_psi_rad"])
    ts["ego_cy_m"] = ts["ego_y_m"] + d * np.sin(ts["ego_psi_rad"])
    ts[list(AXLE_COLUMNS)] = axle_columns(rec, ts)
    ego_poly = ego_footprints(rec, ts)
    for name, flags in rec.scene.lane_use.classify(ego_poly).items():
        ts[name] = flags
    ts = ts[list(TIMESERIES_COLUMNS)]
    ac = pd.DataFrame.from_records(rec.actors, columns=list(ActorRow._fields))
    if len(ac):
        at = ts["t_s"].searchsorted(ac["t_s"].to_numpy())  # the ego's row of each actor row
        ego = ts.iloc[at]
        act_poly = footprints(
            ac["x_m"].to_numpy(),
            ac["y_m"].to_numpy(),
            ac["heading_rad"].to_numpy(),
            ac["length_m"].to_numpy(),
            ac["width_m"].to_numpy(),
        )
        static = ac["kind"].to_numpy() == "static"
        for sid, shape in rec.static_shapes.items():
            act_poly[static & (ac["actor"].to_numpy() == sid)] = shapely.Polygon(shape)
        ac["center_distance_m"] = np.hypot(
            ac["x_m"].to_numpy() - ego["ego_cx_m"].to_numpy(), ac["y_m"].to_numpy() - ego["ego_cy_m"].to_numpy()
        )
        ac["gap_m"] = shapely.distance(ego_poly[at], act_poly)
    else:
        act_poly = np.empty(0, dtype=object)
        ac["center_distance_m"] = pd.Series(dtype=float)
        ac["gap_m"] = pd.Series(dtype=float)
    p = rec.params
    ac["ttc_s"], measures = ssm.run_measures(
        ts, ac, p.length_m, p.width_m, static_shapes=rec.static_shapes, footprints_of=(ego_poly, act_poly)
    )
    return RunTables(ts, ac[list(ACTORS_COLUMNS)], measures)


def check_insertions(rec: Record, ac: pd.DataFrame) -> None:
    """Raise :class:`InputError` when SUMO inserted a road user touching the ego: its first row in ``ac``
    (the actors table), at most :data:`INSERTION_TICKS` ticks after its ``depart_s``, has a footprint gap
    of 0. The summary would count that contact as the controller's collision. The loader rejects it for
    a departure at t = 0 from the scenario alone (``clear_start``); at a later departure the ego is where
    its run took it, which only the run knows."""
    if not len(ac):
        return
    sc = rec.scene.scenario
    first = ac.drop_duplicates("actor")  # the rows are in tick order
    seen = dict(zip(first["actor"], zip(first["t_s"], first["gap_m"], strict=True), strict=True))
    for i, a in enumerate(sc.actors):
        if a.id not in seen:
            continue
        t, gap = seen[a.id]
        if gap <= 0.0 and t <= a.depart_s + (INSERTION_TICKS + 0.5) * sc.dt_s:
            raise InputError(
                f"{sc.path}: actors[{i}]: SUMO inserted {a.id!r} touching the ego at t = {t:g} s (depart_s = "
                f"{a.depart_s:g} s), a contact the summary would count as the controller's collision: "
                "move it (depart_pos_m, lane) or change its depart_s"
            )


def status_counts(status: pd.Series) -> str:
    """``status=count`` for every QP status of a run, most frequent first: ``solved=1013 relaxed=87``."""
    return " ".join(f"{k}={v}" for k, v in status.value_counts().items())


def final_run(flags: np.ndarray) -> int:
    """How many of the last entries of ``flags`` (N,) are all true: 0 when the last is false."""
    false = np.flatnonzero(~flags)
    return int(len(flags) - 1 - false[-1]) if len(false) else len(flags)


def summarize(rec: Record, tab: RunTables) -> dict:
    """One summary row (:class:`cosim.tables.SummaryRow`, as a dict) of a run."""
    ts, ac = tab.timeseries, tab.actors
    e = ts["lateral_error_m"].to_numpy()
    solved = ts["qp_status"].to_numpy() == "solved"
    standing = ts["ego_v_mps"].to_numpy() < STANDING_MPS
    relaxed = (ts["relaxed"] & ~ts["fallback"]).to_numpy()
    dt = rec.scene.scenario.dt_s
    row = {
        "scenario": rec.scene.scenario.name,
        "controller": rec.controller,
        "collided": False,
        "min_center_distance_m": math.nan,
        "min_gap_m": math.nan,
        "t_min_s": math.nan,
        "closest_actor": "",
        "max_lateral_error_m": float(np.max(np.abs(e))),
        "rms_lateral_error_m": float(np.sqrt(np.mean(e * e))),
        "final_lateral_error_m": float(abs(e[-1])),
        "final_goal_distance_m": float(ts["goal_distance_m"].iloc[-1]),
        "qp_failed_ticks": int((~solved).sum()),
        "relaxed_ticks": int(relaxed.sum()),  # the relaxed QP's input applied
        "relaxed_standing_ticks": int((relaxed & standing).sum()),
        "fallback_ticks": int(ts["fallback"].sum()),
        "qp_status_counts": status_counts(ts["qp_status"]),
        "min_h_solved": math.nan,
        "entered_unsafe_ticks": 0,
        "min_speed_mps": float(ts["ego_v_mps"].min()),
        "standing_s": round(float(standing.sum() * dt), 9),  # round: 831 * 0.01 is 8.310000000000001
        "final_standing_s": round(final_run(standing) * dt, 9),
        "max_lat_accel_mps2": float(ts["lat_accel_mps2"].abs().max()),
        "max_tyre_lat_accel_mps2": float(ts["tyre_lat_accel_mps2"].abs().max()),
        "max_abs_steer_rad": float(ts["steer_rad"].abs().max()),
        "max_steer_rate_radps": float(np.abs(np.diff(ts["steer_rad"].to_numpy(), prepend=0.0)).max() / dt),
        "max_decel_mps2": float(max(0.0, -ts["accel_mps2"].min())),
        "max_front_friction_use": float(ts["front_friction_use"].max()),
        "max_rear_friction_use": float(ts["rear_friction_use"].max()),
        "offroad_ticks": int(ts["offroad"].sum()),
        "oncoming_ticks": int(ts["oncoming"].sum()),
        "bike_lane_ticks": int(ts["bike_lane"].sum()),
        "sidewalk_ticks": int(ts["sidewalk"].sum()),
        "off_pavement_ticks": int(ts["off_pavement"].sum()),
        "yield_ticks": int((ts["yield_to"] != "").sum()),
        "median_solve_us": float(ts["solve_us"].median()),
        "median_controller_us": float(ts["controller_us"].median()),
        "ticks": len(ts),
        "end_reason": rec.end_reason,
        "ego_length_m": rec.params.length_m,
        "ego_width_m": rec.params.width_m,
        "status": "ok",
        **tab.measures,
        "unfired_script_steps": sum(len(a.script) for a in rec.scene.scenario.actors) - len(rec.script_log),
    }
    if len(ac):
        i = ac["gap_m"].to_numpy().argmin()
        row["collided"] = bool(ac["gap_m"].min() <= 0.0)
        row["min_gap_m"] = float(ac["gap_m"].iloc[i])
        row["t_min_s"] = float(ac["t_s"].iloc[i])
        row["closest_actor"] = str(ac["actor"].iloc[i])
        row["min_center_distance_m"] = float(ac["center_distance_m"].min())
        ok_t = ts.loc[solved, "t_s"]
        unsafe = unsafe_entry.entered_unsafe(ac, rec.scene.scenario.dt_s)  # not the barrier's to hold yet
        row["entered_unsafe_ticks"] = int(ac.loc[unsafe, "t_s"].nunique())
        h_ok = ac.loc[ac["t_s"].isin(ok_t).to_numpy() & ~unsafe, "h"]
        if len(h_ok):
            row["min_h_solved"] = float(h_ok.min())
    return SummaryRow(**row).as_dict()


def failed_row(scenario: str, controller: str, error: str) -> dict:
    """The summary row of a run that could not run: every metric empty, the error in ``status``."""
    return SummaryRow.failed(scenario, controller, error).as_dict()
