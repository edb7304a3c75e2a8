"""Actors timed to meet the ego (cosim/meet.py): hand-computed geometry, the loader's errors, and NCAP
CBNA runs whose baseline strikes the bicyclist where meet put it."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from conftest import SCENARIOS

from cosim import cli, scenario
from cosim.meet import ActorMotion, EgoMotion, MeetError, solve

C, W = 2.054, 1.61  # the ego's CG-to-front distance and width [m]
L_BIKE, W_BIKE = 1.6, 0.65
STRAIGHT = np.array([[0.0, 0.0], [200.0, 0.0]])  # the ego's path along +x
NORTH = np.array([[100.0, -50.0], [100.0, 50.0]])  # a bicyclist's line crossing it at x = 100 from the right


def ego(depart=50.0, speed=10.0):
    return EgoMotion(STRAIGHT, speed, C, W, depart)


@pytest.mark.parametrize(("p", "y"), [(0.0, -W / 2), (0.5, 0.0), (1.0, W / 2)])
def test_a_right_angle_crossing_meets_at_the_asked_impact_point(p, y):
    m = solve(ego(), ActorMotion(NORTH, 4.0, L_BIKE, W_BIKE, 0.0, False), p, None, 0.01)
    # the bicycle's near side touches the bumper line: its centre W_bike/2 ahead of the front at x = 100
    t = (100.0 - W_BIKE / 2 - 50.0) / 10.0
    assert m.kind == "crossing"
    assert m.time_s == pytest.approx(t, abs=1e-9)
    assert m.actor_xy == pytest.approx((100.0, y), abs=1e-9)
    assert m.ego_front_xy == pytest.approx((100.0 - W_BIKE / 2, 0.0), abs=1e-9)
    # front bumper at t = 0: its centre at y - 4 t, half a length ahead, along the line from y = -50
    assert m.actor_depart_pos_m == pytest.approx(50.0 + y - 4.0 * t + L_BIKE / 2, abs=1e-9)
    assert m.actor_depart_s == 0.0


def test_without_the_ego_start_the_meeting_places_both_lead_s_before_it():
    m = solve(ego(depart=None), ActorMotion(NORTH, 4.0, L_BIKE, W_BIKE, 0.0, False), 0.25, 4.0, 0.01)
    assert m.time_s == 4.0
    assert m.ego_depart_pos_m == pytest.approx(100.0 - W_BIKE / 2 - 40.0, abs=1e-9)
    assert m.actor_xy == pytest.approx((100.0, -0.25 * W), abs=1e-9)
    with pytest.raises(MeetError, match="already fixes the meeting"):
        solve(ego(), ActorMotion(NORTH, 4.0, L_BIKE, W_BIKE, 0.0, False), 0.5, 4.0, 0.01)


def test_an_actor_that_would_start_before_its_route_departs_later():
    short = np.array([[100.0, -5.0], [100.0, 50.0]])
    m = solve(ego(), ActorMotion(short, 4.0, L_BIKE, W_BIKE, 0.0, False), 0.5, None, 0.01)
    front_at_meet = 5.0 + L_BIKE / 2
    assert m.actor_depart_pos_m >= 0.0
    assert math.isclose(m.actor_depart_s / 0.01, round(m.actor_depart_s / 0.01), abs_tol=1e-9)  # on the tick grid
    # it still reaches the meeting at the ego's time
    assert m.actor_depart_pos_m + 4.0 * (m.time_s - m.actor_depart_s) == pytest.approx(front_at_meet, abs=1e-9)


def test_a_longitudinal_meeting_sets_the_lateral_position_and_the_gap():
    along = ActorMotion(STRAIGHT, 4.0, L_BIKE, W_BIKE, 0.0, True)
    m = solve(ego(depart=50.0, speed=11.0), along, 0.25, 4.0, 0.01)
    assert m.kind == "along"
    assert m.actor_lat_m == pytest.approx(-0.25 * W, abs=1e-9)
    # at t = 4 the ego's front is at 94 and the bicycle's rear there: its front at 94 + L, 16 m ridden
    assert m.actor_depart_pos_m == pytest.approx(94.0 + L_BIKE - 16.0, abs=1e-9)
    with pytest.raises(MeetError, match="never meets"):
        solve(ego(), along._replace(lat_free=False, lat_m=-0.4), 0.25, 4.0, 0.01)


def write(workspace, text: str, name: str = "meet_case.toml"):
    path = workspace / "scenarios" / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace("meet = {", "depart_pos_m = 1.0\nmeet = {"), "exactly one of depart_pos_m and meet"),
        (lambda t: t.replace("lead_s = 4.0", "lead_s = 4.0, at = 1"), "actors[0].meet.at: unknown key"),
        (lambda t: t.replace("impact_point = 0.5", "impact_point = 1.5"), "actors[0].meet.impact_point: expected"),
        (lambda t: t.replace("lead_s = 4.0", "lead_s = 20.0"), "actors[0].meet.lead_s: the ego would start"),
        (lambda t: t.replace("speed_mps = 11.11", "speed_mps = 2.78"), "actors[0].meet.lead_s: puts the ego's start"),
        (lambda t: t.replace("speed_mps = 11.11", "depart_pos_m = 10.0\nspeed_mps = 11.11"), "already fixes"),
        # the ego on a bike lane is the error, not the meeting placed on it
        (lambda t: t.replace("lane = 2\n", "lane = 1\n", 1), "ego.lane: lane W2C_1 does not allow passenger cars"),
    ],
)
def test_meet_errors_name_the_file_and_field(workspace, capsys, edit, message):
    path = write(workspace, edit((SCENARIOS / "ncap_cbna.toml").read_text()))
    assert cli.main(["check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and message in err[0], err


def test_the_loaded_scenario_carries_the_resolved_meeting():
    sc = scenario.load(SCENARIOS / "ncap_cbna.toml")
    bike = sc.actors[0]
    assert bike.meeting is not None and bike.meeting.kind == "crossing"
    assert bike.depart_pos_m == bike.meeting.actor_depart_pos_m
    assert sc.ego.depart_pos_m == pytest.approx(bike.meeting.ego_depart_pos_m)
    assert bike.meeting.time_s == 4.0


def contact_point(run) -> tuple[float, float]:
    """(t [s], impact point) of the first contact: the bicycle's centre across the ego's front, 0 = right."""
    s = pd.read_csv(run / "summary.csv").iloc[0]
    assert s.collided
    ts, ac = pd.read_csv(run / "timeseries.csv"), pd.read_csv(run / "actors.csv")
    e = ts.loc[(ts.t_s - s.t_first_contact_s).abs().idxmin()]
    a = ac.loc[(ac.t_s - s.t_first_contact_s).abs().idxmin()]
    lat = -(a.x_m - e.ego_cx_m) * math.sin(e.ego_psi_rad) + (a.y_m - e.ego_cy_m) * math.cos(e.ego_psi_rad)
    return s.t_first_contact_s, 0.5 + lat / s.ego_width_m


@pytest.mark.parametrize(("speed", "p"), [(5.556, 0.25), (11.11, 0.9), (16.667, 0.1)])
def test_cbna_baseline_strikes_where_meet_put_the_bicyclist(workspace, speed, p):
    text = (SCENARIOS / "ncap_cbna.toml").read_text()
    text = text.replace("speed_mps = 11.11", f"speed_mps = {speed}")
    text = text.replace("impact_point = 0.5", f"impact_point = {p}")
    path = write(workspace, text)
    out = workspace / "out"
    assert cli.main(["run", str(path), "--controller", "hoclf", "--out", str(out), "--no-fcd", "--no-figures"]) == 0
    t, got = contact_point(out / "meet_case" / "hoclf")
    assert t == pytest.approx(4.0, abs=0.03)
    assert abs(got - p) * 1.61 < 0.2  # within 0.2 m across the front


@pytest.mark.parametrize("speed_mps, ok", [(11.0, True), (11.11, False), (15.0, False)])
def test_an_actor_along_the_path_is_met_only_when_slower_than_the_ego(workspace, capsys, speed_mps, ok):
    """CBLA's bicyclist ahead in the lane: the ego's front reaches it only when it rides slower than the
    ego (11.11 m/s); as fast or faster, the asked meeting would have it come through the car from behind."""
    path = write(
        workspace, (SCENARIOS / "ncap_cbla.toml").read_text().replace("speed_mps = 4.167", f"speed_mps = {speed_mps}")
    )
    code = cli.main(["check", str(path)])
    err = capsys.readouterr().err.strip().splitlines()
    if ok:
        assert code == 0, err
    else:
        assert code == 2 and "actors[0].meet: the actor rides the ego's way at" in err[0], err


@pytest.mark.parametrize("lead_s, front_m", [(13.8, 0.31), (13.9, None)])
def test_the_ego_may_start_with_its_front_bumper_at_its_routes_start(workspace, capsys, lead_s, front_m):
    """CBNA at 11.11 m/s placed lead_s before the meeting: 13.8 s puts the ego's front bumper 0.31 m along its
    route (its CG before the route's start, which is allowed: the bumper is the ego's departure position);
    13.9 s would put the bumper 0.8 m before the start."""
    text = (SCENARIOS / "ncap_cbna.toml").read_text().replace("lead_s = 4.0", f"lead_s = {lead_s}")
    path = write(workspace, text.replace("duration_s = 10.0", "duration_s = 20.0"))
    code = cli.main(["check", str(path)])
    err = capsys.readouterr().err
    if front_m is None:
        assert code == 2 and "actors[0].meet.lead_s: the ego would start 0.8 m before its route's start" in err, err
    else:
        assert code == 0, err
        from cosim import scenario

        assert scenario.load(path).ego.depart_pos_m == pytest.approx(front_m, abs=0.01)
