"""Surrogate safety measures of a run: time to collision, post-encroachment time, first contact.

Definitions (footprints are the rectangles of ``actors.csv`` and ``timeseries.csv``, SUMO network
coordinates, metres, seconds):

- **Time to collision** (TTC, Hayward 1972, extended to 2-D footprints): the time until the two
  footprints first touch if both keep their current velocities and do not rotate. 0 when they already
  touch or overlap; empty (NaN) when they never meet within the horizon (:data:`HORIZON_S`, 10 s, by
  default). Exact, not sampled: with ``a + v_a t = b + v_b t`` for points ``a`` of the ego's footprint
  ``A`` and ``b`` of the road user's ``B``, the footprints touch at time ``t`` iff ``t (v_a - v_b)`` lies
  in the Minkowski sum ``M = B + (-A)``. For rectangles ``M`` is a convex polygon whose edge normals are
  the four edge normals of each rectangle, so it is the intersection of 8 half-planes
  ``n_i . x <= c_i``, ``c_i`` being its support function in ``n_i``; the TTC is the entry time of the ray
  into that intersection, the largest of the half-planes' entry times when that is not after the
  smallest of their exit times.
- **Post-encroachment time** (PET, Allen, Shin and Cooper 1978): the time between the first road user
  leaving the conflict area and the second entering it. The conflict area is the intersection of the
  areas the two footprints swept over the run (the union of each one's footprints at its ticks). A
  road user occupies the conflict area from the first to the last tick its footprint touches it
  (closed sets: touching counts); the road user that enters first is the first. PET is never negative:
  0 when both occupy the conflict area at a common tick (which includes every collision). Empty (NaN)
  when the swept areas do not meet. Occupancy is sampled at the ticks, so PET is at least the
  continuous value and less than two ticks longer (one each at leaving and entering), apart from the
  swept areas being unions of the sampled footprints. The whole intersection counts as one
  conflict area, so two road users on the same path (one following or overtaking the other) get a
  PET of 0 whenever both are on the common stretch at once: PET is a measure of crossing conflicts.
- **First contact**: the first tick with a footprint gap of 0 and the magnitude of the relative
  velocity (ego minus road user) there [m/s]; empty (NaN, NaN) when there is none.

The ego's velocity is that of its centre of gravity, ``v (cos(psi + beta), sin(psi + beta))``
(heading plus side slip); static obstacles (``kind == "static"``) have zero velocity. For TTC and
(unless their polygons are given) PET a static obstacle is its rectangle row of ``actors.csv``: an
axis-aligned square of side ``2 r`` (``r`` its circumradius), which contains the polygon.

Sources: J. C. Hayward, Near-miss determination through use of a scale of danger, Highway Research
Record 384, 1972. B. L. Allen, B. T. Shin, P. J. Cooper, Analysis of traffic conflicts and collisions,
Transportation Research Record 667, 1978.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
import shapely

HORIZON_S = 10.0  # default TTC horizon [s]


def footprints(cx: np.ndarray, cy: np.ndarray, yaw: np.ndarray, length: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Shapely polygons of oriented rectangles, shape (N,), from centre [m], yaw [rad], size [m] of shape (N,)."""
    cx, cy, yaw, length, width = np.broadcast_arrays(*(np.asarray(a, float) for a in (cx, cy, yaw, length, width)))
    c, s = np.cos(yaw), np.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    corners = np.empty((cx.size, 5, 2))
    for j, (a, b) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1), (1, 1))):
        corners[:, j, 0] = (cx + a * hl * c - b * hw * s).ravel()
        corners[:, j, 1] = (cy + a * hl * s + b * hw * c).ravel()
    return shapely.polygons(corners)


def _support(nx: np.ndarray, ny: np.ndarray, yaw: np.ndarray, half_l: np.ndarray, half_w: np.ndarray) -> np.ndarray:
    """Support function of a centred rectangle in the unit directions (nx, ny): ``hl |n.u| + hw |n.v|``."""
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return half_l[:, None] * np.abs(nx * c + ny * s) + half_w[:, None] * np.abs(ny * c - nx * s)


class Box(NamedTuple):
    """Footprint rectangles moving at constant velocity; every field of shape (N,) or broadcasting to it."""

    x_m: np.ndarray  # centre
    y_m: np.ndarray
    yaw_rad: np.ndarray
    vx_mps: np.ndarray  # velocity
    vy_mps: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray


def ttc_s(ego: Box, other: Box, horizon_s: float = HORIZON_S) -> np.ndarray:
    """Footprint time to collision [s] of ``ego`` and ``other`` under constant velocities, one value per row.

    Returns shape (N,): 0 where the footprints touch or overlap, NaN where they never meet within
    ``horizon_s`` (or an input is not finite), else the first time they touch.
    """
    if not horizon_s > 0:
        raise ValueError(f"horizon_s must be positive, got {horizon_s}")
    args = (*ego, *other)
    arrays = [np.atleast_1d(a).astype(float) for a in np.broadcast_arrays(*(np.asarray(a, float) for a in args))]
    ex, ey, eyaw, evx, evy, el, ew, ax, ay, ayaw, avx, avy, al, aw = arrays
    yaws = np.stack([eyaw, eyaw + 0.5 * np.pi, eyaw + np.pi, eyaw - 0.5 * np.pi], axis=1)
    yaws = np.concatenate([yaws, yaws - eyaw[:, None] + ayaw[:, None]], axis=1)  # (N, 8) normal angles
    nx, ny = np.cos(yaws), np.sin(yaws)
    offset = nx * (ax - ex)[:, None] + ny * (ay - ey)[:, None]  # the sum's centre is B's minus A's
    c = offset + _support(nx, ny, eyaw, 0.5 * el, 0.5 * ew) + _support(nx, ny, ayaw, 0.5 * al, 0.5 * aw)
    d = nx * (evx - avx)[:, None] + ny * (evy - avy)[:, None]  # n_i . w, w the ego's relative velocity
    with np.errstate(divide="ignore", invalid="ignore"):
        r = c / d
    t_in = np.maximum(np.max(np.where(d < 0, r, -np.inf), axis=1), 0.0)
    t_out = np.min(np.where(d > 0, r, np.inf), axis=1)
    blocked = np.any((d == 0) & (c < 0), axis=1)  # moving along a half-plane it is outside of
    finite = np.all(np.isfinite(np.stack(arrays)), axis=0)
    hit = finite & ~blocked & (t_in <= t_out) & (t_in <= horizon_s)
    return np.where(hit, t_in, np.nan)


PET_CHUNK = 256  # candidate pairs tested at a time while looking for the first touching one


def _pet(t_a: np.ndarray, polys_a: np.ndarray, t_b: np.ndarray, polys_b: np.ndarray) -> float:
    """PET [s] of two road users given their ticks and footprints (see the module docstring).

    Without forming the swept areas: a footprint of a lies in a's swept area, so it touches the conflict
    area (a's swept area and b's) exactly when it touches one of b's footprints. Only the first and last
    such tick of each road user count, so the pairs whose bounding boxes meet (one STRtree query) are
    tested in tick order from either end until one touches: two road users on one path have some 10^5
    touching pairs, and testing them all took 30-40 ms.
    """
    ia, ib = shapely.STRtree(polys_b).query(polys_a)
    if ia.size == 0:
        return np.nan
    ta, tb = np.asarray(t_a, float)[ia], np.asarray(t_b, float)[ib]
    pa, pb = polys_a[ia], polys_b[ib]
    by_a, by_b = np.argsort(ta, kind="stable"), np.argsort(tb, kind="stable")
    first = _first_touching(by_a, pa, pb)
    if first is None:
        return np.nan
    in_a, out_a = ta[first], ta[_first_touching(by_a[::-1], pa, pb)]
    in_b, out_b = tb[_first_touching(by_b, pa, pb)], tb[_first_touching(by_b[::-1], pa, pb)]
    gap = in_b - out_a if in_a <= in_b else in_a - out_b
    return float(max(gap, 0.0))


def _first_touching(order: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> int | None:
    """The first index in ``order`` whose pair of footprints ``pa[i]``, ``pb[i]`` touches (closed sets), or None."""
    for k in range(0, order.size, PET_CHUNK):
        idx = order[k : k + PET_CHUNK]
        hit = shapely.intersects(pa[idx], pb[idx])
        if hit.any():
            return int(idx[np.argmax(hit)])
    return None


def post_encroachment_time_s(t_a: np.ndarray, polys_a: np.ndarray, t_b: np.ndarray, polys_b: np.ndarray) -> float:
    """Post-encroachment time [s] of two road users over a run (symmetric in the two).

    ``t_a`` (shape (T_a,)) are the ticks [s] of road user a and ``polys_a`` (shape (T_a,)) its footprints
    there (shapely polygons); the same for b, whose ticks may differ. Returns the time between the
    first leaving the conflict area (the last tick it touches it) and the second entering it (its first
    such tick), 0 when they occupy it at a common tick, NaN when their swept areas do not meet.
    """
    polys_a, polys_b = np.asarray(polys_a, dtype=object), np.asarray(polys_b, dtype=object)
    return _pet(t_a, polys_a, t_b, polys_b)


def first_contact(
    t_s: np.ndarray, gap_m: np.ndarray, rel_vx_mps: np.ndarray, rel_vy_mps: np.ndarray
) -> tuple[float, float]:
    """(time [s], impact speed [m/s]) of the first tick with ``gap_m <= 0``; NaN, NaN when there is none.

    All inputs of shape (T,), one run and road user: tick, footprint gap [m], relative velocity. The
    impact speed is ``|(rel_vx, rel_vy)|`` at that tick; ticks need not be sorted.
    """
    t, gap = np.asarray(t_s, float), np.asarray(gap_m, float)
    contact = np.flatnonzero(gap <= 0.0)
    if contact.size == 0:
        return np.nan, np.nan
    i = contact[np.argmin(t[contact])]
    return float(t[i]), float(np.hypot(np.asarray(rel_vx_mps, float)[i], np.asarray(rel_vy_mps, float)[i]))


def ego_velocity(v_mps: np.ndarray, psi_rad: np.ndarray, beta_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(vx, vy) [m/s] of the ego's centre of gravity from speed, yaw and side slip, all of shape (N,)."""
    course = np.asarray(psi_rad, float) + np.asarray(beta_rad, float)
    v = np.asarray(v_mps, float)
    return v * np.cos(course), v * np.sin(course)


def run_measures(
    ts: pd.DataFrame,
    ac: pd.DataFrame,
    ego_length_m: float,
    ego_width_m: float,
    horizon_s: float = HORIZON_S,
    static_shapes: Mapping[str, Sequence[tuple[float, float]]] | None = None,
    footprints_of: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, dict[str, float]]:
    """The ``ttc_s`` column of ``actors.csv`` and a run's ``min_ttc_s, pet_s, t_first_contact_s, impact_speed_mps``.

    ``ts`` and ``ac`` are the data frames :func:`cosim.metrics.tables` returns; ``static_shapes``
    (obstacle id -> polygon, ``Record.static_shapes``) replaces the static obstacles' squares for PET;
    ``footprints_of``: the footprints (ego per ``ts`` row, road user per ``ac`` row, static obstacles as their
    polygons) when the caller has them already (``static_shapes`` is then not read), else they are built here.
    Returns the TTC [s] of every ``ac`` row, shape (len(ac),), in its order, and per run:

    - ``min_ttc_s``: the smallest TTC over every row (every road user, every tick);
    - ``pet_s``: the smallest PET over the road users (one PET per road user id);
    - ``t_first_contact_s``: the earliest first contact over the road users, and ``impact_speed_mps``
      that of the road user in contact then (the largest if several are).

    Each is NaN when no road user has one.
    """
    out = dict.fromkeys(("min_ttc_s", "pet_s", "t_first_contact_s", "impact_speed_mps"), np.nan)
    if len(ac) == 0:
        return np.empty(0), out
    ego = ts.set_index("t_s").loc[ac["t_s"]]
    evx, evy = ego_velocity(ego["ego_v_mps"].to_numpy(), ego["ego_psi_rad"].to_numpy(), ego["ego_beta_rad"].to_numpy())
    moving = ac["kind"].to_numpy() != "static"
    avx, avy = np.where(moving, ac["vx_mps"].to_numpy(), 0.0), np.where(moving, ac["vy_mps"].to_numpy(), 0.0)
    ego_box = Box(
        ego["ego_cx_m"].to_numpy(), ego["ego_cy_m"].to_numpy(), ego["ego_psi_rad"].to_numpy(), evx, evy,
        ego_length_m, ego_width_m,
    )  # fmt: skip
    actor_box = Box(
        ac["x_m"].to_numpy(), ac["y_m"].to_numpy(), ac["heading_rad"].to_numpy(), avx, avy,
        ac["length_m"].to_numpy(), ac["width_m"].to_numpy(),
    )  # fmt: skip
    ttc = ttc_s(ego_box, actor_box, horizon_s)
    if np.isfinite(ttc).any():
        out["min_ttc_s"] = float(np.nanmin(ttc))
    if footprints_of is not None:
        ego_polys, act_polys = footprints_of
    else:
        act_polys = footprints(ac["x_m"], ac["y_m"], ac["heading_rad"], ac["length_m"], ac["width_m"])
        for sid, shape in (static_shapes or {}).items():
            act_polys[~moving & (ac["actor"].to_numpy() == sid)] = shapely.Polygon(shape)
        ego_polys = footprints(ts["ego_cx_m"], ts["ego_cy_m"], ts["ego_psi_rad"], ego_length_m, ego_width_m)
    t_ac, gap = ac["t_s"].to_numpy(), ac["gap_m"].to_numpy()
    ego_run = (ts["t_s"].to_numpy(), ego_polys)
    pets, contacts = [], []
    for rows in ac.groupby("actor", sort=False).indices.values():
        pets.append(_pet(*ego_run, t_ac[rows], act_polys[rows]))
        contacts.append(first_contact(t_ac[rows], gap[rows], evx[rows] - avx[rows], evy[rows] - avy[rows]))
    if np.isfinite(pets).any():
        out["pet_s"] = float(np.nanmin(pets))
    hits = [c for c in contacts if np.isfinite(c[0])]
    if hits:
        out["t_first_contact_s"] = t0 = min(c[0] for c in hits)
        out["impact_speed_mps"] = max(c[1] for c in hits if c[0] == t0)
    return ttc, out


def read_sumo_ssm(path: str | Path) -> pd.DataFrame:
    """SUMO's SSM device output (with ``device.ssm.trajectories``) as rows ``t_s, ego, foe, ttc_s``.

    SUMO writes "NA" where it has no TTC; those rows hold NaN. Its TTC is lane-based: gaps along the
    lanes of the two vehicles' routes, so it sees followers and leaders and crossings at junctions, not
    the lateral conflicts of vehicles on neighbouring lanes or off their lanes.
    """
    rows = []
    for c in ET.parse(path).getroot().iter("conflict"):
        spans = {ch.tag: (ch.get("values") or "").split() for ch in c}
        times, ttc = spans.get("timeSpan", []), spans.get("TTCSpan", [])
        for t, v in zip(times, ttc, strict=False):
            rows.append((float(t), c.get("ego"), c.get("foe"), math.nan if v == "NA" else float(v)))
    return pd.DataFrame(rows, columns=["t_s", "ego", "foe", "ttc_s"])
