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


def test_the_conflict_point_of_a_route_that_crosses_twice_is_the_first_crossing():
    twice = np.array([[30.0, -20.0], [30.0, 20.0], [70.0, 20.0], [70.0, -20.0]])  # crosses at x = 30 and 70
    assert conflict_arc_length(EGO, twice) == pytest.approx(30.0)


def test_a_time_to_conflict_step_never_fires_once_the_ego_is_past_the_conflict():
    run = runner(actor(ScriptStep(ego_time_to_conflict_s=2.0, speed_mps=5.0)))
    assert run.due(0.0, 65.0, (65.0, 0.0), 10.0, {}, {"bike"}) == []  # 5 m past the crossing at 60 m
    assert len(run.pending) == 1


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


@pytest.mark.parametrize("speed_mps", [7.0, 9.0])
def test_a_script_speed_above_the_actors_own_is_reached(workspace, speed_mps):
    """A step that speeds a bicyclist up beyond its own speed_mps (4 m/s) and beyond a bicycle's desired
    maximum in SUMO (20 km/h = 5.56 m/s): it gets there, at its acceleration. SUMO capped the set speed at
    its type's maximum speed, silently (it rode on at 4 m/s)."""
    import pandas as pd
    from conftest import MINIMAL_SCENARIO

    from cosim import cli

    text = MINIMAL_SCENARIO.replace("lane = 2\ndepart_pos_m = 40.0", "lane = 3\ndepart_pos_m = 40.0")  # beside
    f = workspace / "scenarios" / "speed_up.toml"
    f.write_text(text + f"[[actors.script]]\nat_s = 0.5\nspeed_mps = {speed_mps}\n")
    out = workspace / "out"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf",
                     "--set", "duration_s=8.0"]) == 0  # fmt: skip
    ac = pd.read_csv(out / "speed_up" / "hoclf" / "actors.csv")
    bike = ac[ac.actor == "bike"]
    assert bike.speed_mps.iloc[0] == pytest.approx(4.0, abs=0.01)
    assert bike.speed_mps.max() == pytest.approx(speed_mps, abs=0.01)


@pytest.mark.parametrize("at_s, unfired", [(1.0, 0), (5.0, 1)])
def test_the_summary_counts_the_script_steps_that_never_fired(workspace, at_s, unfired):
    """A crash script whose trigger never holds within the run (here a time beyond the 2 s run) leaves its
    manoeuvre undone: the crash was not staged, and the summary says so rather than only showing a gap."""
    import pandas as pd
    from conftest import MINIMAL_SCENARIO

    from cosim import cli

    f = workspace / "scenarios" / "late_step.toml"
    f.write_text(MINIMAL_SCENARIO + f"[[actors.script]]\nat_s = {at_s}\nspeed_mps = 2.0\n")
    out = workspace / "out"
    assert cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf"]) == 0
    assert pd.read_csv(out / "summary.csv").unfired_script_steps.tolist() == [unfired]


DRIVEWAY_BIKE = """
network = "driveway"
duration_s = 7.0
dt_s = 0.01
controllers = ["hoclf"]
[ego]
route = ["W2M", "M2E"]
lane = 2
depart_pos_m = 10.0
speed_mps = 10.0
[[actors]]
id = "bike"
vclass = "bicycle"
route = ["W2M", "M2E"]
lane = 2
depart_pos_m = 120.0
depart_lat_m = 0.0
speed_mps = 5.0
[[actors.script]]
at_s = {at_s}
route = {route}
"""


@pytest.mark.parametrize(
    "at_s, route, error",
    [
        (0.5, '["M2E"]', None),  # on W2M yet: its route up to M2E comes first (SUMO refused the route)
        (0.5, '["W2M", "M2E"]', None),  # on the new route's first edge
        (6.0, '["W2M", "M2E"]', None),  # past W2M (its front leaves it at 5.1 s), on M2E: the edges passed go
        (6.0, '["W2M", "M2D"]', "SUMO refused the route ['W2M', 'M2D'] for bike"),  # past the fork
    ],
)  # fmt: skip
def test_a_script_route_is_taken_from_where_the_actor_is(workspace, at_s, route, error):
    """A step's new route starts on the actor's route (the loader checks): fired before the actor reaches
    its first edge, or after it left it, SUMO takes it from the edge the actor is on; past the fork (in
    the junction, or beyond), the run fails with a line naming the step's route."""
    import pandas as pd

    from cosim import cli

    f = workspace / "scenarios" / "reroute.toml"
    f.write_text(DRIVEWAY_BIKE.format(at_s=at_s, route=route))
    out = workspace / "out"
    code = cli.main(["run", str(f), "--out", str(out), "--no-figures", "--no-fcd"])
    status = pd.read_csv(out / "summary.csv").status[0]
    if error is None:
        assert code == 0 and status == "ok", status
    else:
        assert code == 1 and error in status, status
