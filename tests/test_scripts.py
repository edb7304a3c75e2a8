"""Crash-script triggers and the conflict point, without SUMO."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.reference import ReferencePath
from cosim.scenario import ActorSpec, ScriptStep
from cosim.scripts import ScriptRunner, conflict_arc_length, conflicts

EGO = ReferencePath(np.array([[0.0, 0.0], [100.0, 0.0]]))
CROSSING = np.array([[60.0, -20.0], [60.0, 20.0]])


def actor(*steps: ScriptStep) -> ActorSpec:
    return ActorSpec("bike", ("E",), 0, 0.0, 5.0, script=steps)


def runner(*actors: ActorSpec, paths: dict | None = None) -> ScriptRunner:
    return ScriptRunner(actors, conflicts(actors, EGO, paths or {"bike": CROSSING}))


def test_conflict_point_is_the_first_crossing():
    assert conflict_arc_length(EGO, CROSSING) == pytest.approx(60.0)
    assert conflict_arc_length(EGO, np.array([[0.0, 5.0], [100.0, 5.0]])) is None


def test_time_to_conflict_trigger_fires_once_at_the_right_moment():
    run = runner(actor(ScriptStep(ego_time_to_conflict_s=2.0, speed_mps=5.0)))
    present = {"bike"}
    assert run.due(0.0, 30.0, (30.0, 0.0), 10.0, {}, present) == []  # 3 s away
    fired = run.due(1.0, 40.0, (40.0, 0.0), 10.0, {}, present)  # 2 s away
    assert [a for a, _ in fired] == ["bike"] and fired[0][1].speed_mps == 5.0
    assert run.due(1.1, 41.0, (41.0, 0.0), 10.0, {}, present) == []  # once only
    assert run.fired == [(1.0, "bike", 0)]


def test_time_and_distance_triggers_wait_for_the_actor():
    run = runner(actor(ScriptStep(at_s=0.5, speed_mps=0.0), ScriptStep(ego_distance_m=10.0, lane=2)))
    assert run.due(1.0, 0.0, (0.0, 0.0), 10.0, {}, set()) == []  # not in SUMO yet
    assert len(run.due(1.0, 0.0, (0.0, 0.0), 10.0, {"bike": (50.0, 0.0)}, {"bike"})) == 1
    assert run.due(2.0, 0.0, (42.0, 0.0), 10.0, {"bike": (50.0, 0.0)}, {"bike"})[0][1].lane == 2


def test_time_to_conflict_needs_crossing_paths():
    with pytest.raises(ValueError, match="never crosses"):
        runner(
            actor(ScriptStep(ego_time_to_conflict_s=2.0, speed_mps=5.0)),
            paths={"bike": np.array([[0.0, 5.0], [100.0, 5.0]])},
        )


def test_a_stopped_ego_never_reaches_the_conflict():
    run = runner(actor(ScriptStep(ego_time_to_conflict_s=2.0, speed_mps=5.0)))
    assert run.due(0.0, 55.0, (55.0, 0.0), 0.0, {}, {"bike"}) == []
    assert len(run.pending) == 1
