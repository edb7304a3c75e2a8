"""Bicyclist crash scripts: triggers evaluated every tick, firing SUMO commands through the bridge.

A script is data in the scenario (:class:`cosim.scenario.ScriptStep`). Each step fires once, on the
first tick its trigger holds and its actor is in the simulation:

- ``at_s``: ``t >= at_s``;
- ``ego_distance_m``: the ego's CG is within this distance of the actor's footprint centre;
- ``ego_time_to_conflict_s``: ``0 <= (s_c - s_ego) / v_ego <= value``, where ``s_c`` is the arc length on
  the ego's reference path of its first crossing with the actor's route centre line (the conflict point)
  and ``s_ego`` the ego's own. This keeps a crash a crash when the ego's speed or start changes.

What a step does is up to SUMO: speed mode, speed, lane change, route (:meth:`SumoBridge.command`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from cosim.reference import ReferencePath
from cosim.scenario import ActorSpec, ScriptStep


def conflict_arc_length(path: ReferencePath, other: np.ndarray) -> float | None:
    """Arc length [m] on ``path`` of its first crossing with polyline ``other`` (N, 2), if they cross."""
    hit = shapely.LineString(path.points).intersection(shapely.LineString(other))
    if hit.is_empty:
        return None
    pts = [(g.x, g.y) for g in getattr(hit, "geoms", [hit]) if g.geom_type == "Point"]
    if not pts and hasattr(hit, "geoms"):
        pts = [c for g in hit.geoms for c in g.coords]
    elif not pts:
        pts = list(hit.coords)
    return min(path.project(x, y).s_m for x, y in pts)


@dataclass
class _Pending:
    actor: str
    index: int
    step: ScriptStep
    conflict_s: float | None


def conflicts(
    actors: tuple[ActorSpec, ...], ego_path: ReferencePath, actor_paths: dict[str, np.ndarray]
) -> dict[str, float]:
    """Conflict arc length [m] on the ego's path of every actor whose script waits for the ego's time to it."""
    out = {}
    for a in actors:
        if any(st.ego_time_to_conflict_s is not None for st in a.script):
            cs = conflict_arc_length(ego_path, actor_paths[a.id])
            if cs is None:
                raise ValueError(f"actor {a.id}: its route never crosses the ego's reference path, "
                                 "so ego_time_to_conflict_s cannot fire")  # fmt: skip
            out[a.id] = cs
    return out


class ScriptRunner:
    """The steps of every actor's script still to fire (``pending``), and those fired (``fired``).

    ``conflict_s``: per actor, the arc length of its conflict point on the ego's path (:func:`conflicts`).
    """

    def __init__(self, actors: tuple[ActorSpec, ...], conflict_s: dict[str, float]):
        self.pending: list[_Pending] = []
        self.fired: list[tuple[float, str, int]] = []  # (t [s], actor, step index)
        for a in actors:
            self.pending += [_Pending(a.id, j, st, conflict_s.get(a.id)) for j, st in enumerate(a.script)]

    def need_positions(self, present: set[str]) -> set[str]:
        """Actors in SUMO whose pending steps wait for an ``ego_distance_m`` trigger."""
        return {p.actor for p in self.pending if p.step.ego_distance_m is not None and p.actor in present}

    def due(self, t: float, ego_s_m: float, ego_xy: tuple[float, float], v_ego: float,
            actor_xy: dict[str, tuple[float, float]], present: set[str]) -> list[tuple[str, ScriptStep]]:  # fmt: skip
        """Steps whose trigger holds now (removed from the pending list)."""
        out, keep = [], []
        for p in self.pending:
            st = p.step
            if p.actor not in present:
                keep.append(p)
                continue
            if st.at_s is not None:
                go = t >= st.at_s - 1e-9
            elif st.ego_distance_m is not None:
                xy = actor_xy.get(p.actor)
                go = xy is not None and math.hypot(xy[0] - ego_xy[0], xy[1] - ego_xy[1]) <= st.ego_distance_m
            else:
                ttc = (p.conflict_s - ego_s_m) / v_ego if v_ego > 1e-6 else math.inf  # a stopped ego never arrives
                go = 0.0 <= ttc <= st.ego_time_to_conflict_s
            if go:
                out.append((p.actor, st))
                self.fired.append((t, p.actor, p.index))
            else:
                keep.append(p)
        self.pending = keep
        return out
