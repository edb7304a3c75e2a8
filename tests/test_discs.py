"""Disc covers bound the footprints; the disc-pair HOCBF's Lie derivatives match finite differences."""

from __future__ import annotations

import math
import random

import pandas as pd
import pytest
from shapely.geometry import Polygon
from test_barriers import P, check, check6, fd, fd6, random_state

from cosim import constraints, discs
from cosim.config import Gains
from cosim.constraints import RoadUserBarriers, RoadUserDiscs
from cosim.constraints import overtaking as overtaking_rule
from cosim.sumo_bridge import Actor
from cosim.vehicle import State, coefficients, rates, yaw_rates


def rectangle(cx: float, cy: float, yaw: float, length: float, width: float) -> Polygon:
    c, s = math.cos(yaw), math.sin(yaw)
    pts = [(sx * 0.5 * length, sy * 0.5 * width) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    return Polygon([(cx + x * c - y * s, cy + x * s + y * c) for x, y in pts])


def test_the_cover_is_tighter_than_the_circumcircle():
    ego = discs.cover(P.length_m, P.width_m)
    bike = discs.cover(1.8, 0.65)
    assert len(ego.offsets_m) == 3 and ego.radius_m < 0.5 * math.hypot(P.length_m, P.width_m)
    assert len(bike.offsets_m) == 3 and bike.radius_m < 0.5 * 0.65 * math.sqrt(2) + 1e-9
    # ego + bicyclist, 0.5 m margin: about 2.1 m between disc centres against 4.1 m for the paper's circle
    assert ego.radius_m + bike.radius_m + 0.5 < 2.2


@pytest.mark.parametrize("length,width", [(4.8, 1.8), (1.8, 0.65), (5.0, 2.0), (12.0, 2.5), (1.0, 1.0)])
def test_every_point_of_the_footprint_lies_in_a_disc(length, width):
    rng = random.Random(7)
    cov = discs.cover(length, width, centre_ahead_m=0.3)
    for _ in range(2000):
        x, y = rng.uniform(-0.5, 0.5) * length + 0.3, rng.uniform(-0.5, 0.5) * width
        assert min(math.hypot(x - o, y) for o in cov.offsets_m) <= cov.radius_m + 1e-12


def test_separated_discs_mean_separated_footprints():
    # sample poses: whenever every disc pair is apart, the two footprints must not touch
    rng = random.Random(3)
    ego_cov = discs.cover(P.length_m, P.width_m, P.cg_to_center_m)
    bike_cov = discs.cover(1.8, 0.65)
    apart = 0
    for _ in range(4000):
        psi, yaw = rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi)
        bx, by = rng.uniform(-5, 5), rng.uniform(-5, 5)
        ego_pts = [(o * math.cos(psi), o * math.sin(psi)) for o in ego_cov.offsets_m]
        bike_pts = discs.actor_discs(discs.MovingPoint(bx, by, 0, 0, 0, 0), yaw, bike_cov)
        limit = ego_cov.radius_m + bike_cov.radius_m
        if all(math.hypot(ex - q.x, ey - q.y) >= limit for ex, ey in ego_pts for q in bike_pts):
            apart += 1
            ego = rectangle(
                P.cg_to_center_m * math.cos(psi), P.cg_to_center_m * math.sin(psi), psi, P.length_m, P.width_m
            )
            assert not ego.intersects(rectangle(bx, by, yaw, 1.8, 0.65))
    assert apart > 1000  # the check above ran often


def _disc_h(ahead: float, q: discs.MovingPoint, radius: float):
    def h(s, t):
        px, py = s.x + ahead * math.cos(s.psi), s.y + ahead * math.sin(s.psi)
        qx, qy = q.x + q.vx * t + 0.5 * q.ax * t * t, q.y + q.vy * t + 0.5 * q.ay * t * t
        return (px - qx) ** 2 + (py - qy) ** 2 - radius * radius

    return h


def _random_disc(rng: random.Random) -> tuple[float, discs.MovingPoint, float]:
    q = discs.MovingPoint(*(rng.uniform(-10, 10) for _ in range(2)), *(rng.uniform(-5, 5) for _ in range(4)))
    return rng.uniform(-2.5, 2.5), q, rng.uniform(0.5, 3)


def _disc_case(seed: int, v_min: float = 4.0):
    """A random ego state, speed [m/s], disc pair (ahead [m], road-user disc, radius [m]) and the model's
    coefficients at that speed."""
    rng = random.Random(seed)
    s, v = random_state(rng), rng.uniform(v_min, 20)
    ahead, q, radius = _random_disc(rng)
    return s, v, ahead, q, radius, coefficients(P, v)


@pytest.mark.parametrize("seed", range(8))
def test_disc_pair_matches_finite_differences_at_constant_speed(seed):
    s, v, ahead, q, radius, c = _disc_case(900 + seed, v_min=3.0)
    rt = discs.Rates(c.a11 * s.beta + (c.a12 + 1.0) * s.r, c.b1, 0.0)
    terms = discs.disc_pair(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False), ahead, q, radius)
    check(terms, _disc_h(ahead, q, radius), s, v)


@pytest.mark.parametrize("seed", range(6))
def test_disc_pair_matches_finite_differences_with_acceleration_input(seed):
    s, v, ahead, q, radius, c = _disc_case(950 + seed)
    terms = discs.disc_pair(
        discs.EgoMotion(s, v, rates(s, c, v, P, False), yaw_rates(s, c, False), True), ahead, q, radius
    )
    h = _disc_h(ahead, q, radius)
    check6(terms, lambda qs, vq, t: h(qs, t), s, v)


def test_a_disc_at_the_cg_is_the_papers_circle():
    from cosim import barriers

    rng = random.Random(5)
    s, v = random_state(rng), 10.0
    c = coefficients(P, v)
    rt = rates(s, c, v, P, False)
    q = discs.MovingPoint(3.0, 1.0, 1.0, -2.0, 0.3, 0.1)
    a = discs.disc_pair(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), True), 0.0, q, 2.0)
    b = barriers.circle_rates(s, v, rt, True, barriers.Circle(*q), 2.0)
    assert a == pytest.approx(b, rel=1e-12, abs=1e-12)


def test_a_disc_ahead_of_the_cg_gives_steering_authority_head_on():
    # dead ahead the paper's circle has L_g L_f h = 0; a disc ahead of the CG turns with the yaw
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), 10.0
    c = coefficients(P, v)
    rt = rates(s, c, v, P, False)
    q = discs.MovingPoint(20.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    centre = discs.disc_pair(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False), 0.0, q, 2.0)
    front = discs.disc_pair(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False), 1.5, q, 2.0)
    assert centre.lglf == pytest.approx(0.0, abs=1e-12)
    assert front.lglf == pytest.approx(0.0, abs=1e-12)  # on the axis: still symmetric, d . m = 0
    off = discs.disc_pair(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False), 1.5, q._replace(y=0.5), 2.0)
    assert abs(off.lglf) > abs(
        discs.disc_pair(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False), 0.0, q._replace(y=0.5), 2.0).lglf
    )


def test_a_disc_run_keeps_footprints_apart_wherever_its_barriers_hold(workspace):
    # dynamic_obstacle with barrier_shape = "discs": h (the smallest over the disc pairs, at the true
    # positions) >= 0 must mean a positive footprint gap at every tick, whichever controller
    from cosim import cli

    path = workspace / "scenarios" / "dynamic_obstacle.toml"
    path.write_text(path.read_text() + '\n[gains]\nbarrier_shape = "discs"\n')
    out = workspace / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-figures", "--no-fcd"]) == 0
    summary = pd.read_csv(out / "summary.csv").set_index("controller")
    assert not summary.loc["hoclf-hocbf", "collided"] and not summary.loc["hoclf-hocbf-brake", "collided"]
    for controller in summary.index:
        ac = pd.read_csv(out / "dynamic_obstacle" / controller / "actors.csv")
        assert (ac.barrier_radius_m < 2.3).all()  # ego disc + bicyclist disc + 0.5 m margin, not 4.1 m
        held = ac[ac.h >= 0]
        assert len(held) > 100 and (held.gap_m > 0).all()


def _car(x: float, y: float, vx: float) -> Actor:
    return Actor("car", "passenger", x, y, 0.0, 4.8, 1.8, abs(vx), vx, 0.0, 0.0, 0.0, 0.5 * math.hypot(4.8, 1.8))


@pytest.mark.parametrize("exempt", [True, False])
def test_the_braking_controllers_circle_exempts_a_car_overtaking_it(exempt):
    # the circle, ego at 8 m/s, a car 3.2 m to its left with its centre 1.5 m behind the ego's CG (its
    # footprint beside the ego, not wholly behind): at 13 m/s it overtakes; at 5 m/s the ego overtakes it
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), 8.0
    rt = rates(s, coefficients(P, v), v, P, True)

    def count(behind_exempt: bool, car: Actor) -> int:
        rows = RoadUserBarriers(P, Gains(overtakers_exempt=exempt), True, behind_exempt)
        return len(rows(s, v, rt, [car], [4.0]))

    assert count(True, _car(-1.5, 3.2, 13.0)) == (0 if exempt else 1)
    assert count(True, _car(-1.5, 3.2, 5.0)) == 1  # falling back: the ego's to keep clear of
    assert count(True, _car(1.5, 3.2, 13.0)) == 1  # ahead of the CG, pulling away: back in the QP
    assert count(False, _car(-1.5, 3.2, 13.0)) == 1  # the paper's controller keeps the paper's circle


@pytest.mark.parametrize("form", ["squared", "distance"])
def test_the_recorded_h_is_the_smallest_of_the_rows_pair_values(form):
    # RoadUserDiscs.value (what actors.csv records) against the barrier rows it stands for: a road user
    # close enough that every pair gets a row, random poses, headings and sizes
    rng = random.Random(7)
    gains = Gains(barrier_shape="discs", disc_barrier=form, overtakers_exempt=False)
    for _ in range(200):
        s = State(beta=rng.uniform(-0.1, 0.1), r=rng.uniform(-0.5, 0.5), x=rng.uniform(-5, 5), y=rng.uniform(-5, 5),
                  psi=rng.uniform(-3.2, 3.2))  # fmt: skip
        v = rng.uniform(2.0, 15.0)
        c = coefficients(P, v)
        cover = RoadUserDiscs(P, gains, False, False, lambda s, v, c=c: yaw_rates(s, c, False))
        length, width = rng.choice([(1.8, 0.65), (4.8, 1.8), (2.0, 2.0)])
        heading = rng.uniform(-3.2, 3.2)
        speed = rng.uniform(0.0, 8.0)
        a = Actor("u", "bicycle", s.x + rng.uniform(-6, 6), s.y + rng.uniform(-6, 6), heading, length, width,
                  speed, speed * math.cos(heading), speed * math.sin(heading), 0.0, 0.0,
                  0.5 * math.hypot(length, width))  # fmt: skip
        (radius,) = cover.radii([a])
        rows = cover(s, v, rates(s, c, v, P, False), [a], [radius])
        assert len(rows) == len(cover.ego.offsets_m) * len(cover.cover(a).offsets_m)
        assert cover.value(s, a, radius) == pytest.approx(min(t.value for t in rows), abs=1e-9)


@pytest.mark.parametrize("exempt", [True, False])
def test_a_car_catching_up_in_the_next_lane_gets_no_row_only_while_it_overtakes(exempt):
    # the ego at 8 m/s, a car 3.2 m to its left: 6 m behind at 13 m/s (overtaking), 6 m behind at 5 m/s
    # (falling back), level at 13 m/s (pulling away)
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), 8.0
    c = coefficients(P, v)
    rows = RoadUserDiscs(P, Gains(barrier_shape="discs", overtakers_exempt=exempt), False, False,
                         lambda s, v: yaw_rates(s, c, False))  # fmt: skip
    rt = rates(s, c, v, P, False)

    def count(car: Actor) -> int:
        return len(rows(s, v, rt, [car], rows.radii([car])))

    overtaking = count(_car(-6.0, 3.2, 13.0))
    assert (overtaking == 0) if exempt else (overtaking > 0)
    assert count(_car(-6.0, 3.2, 5.0)) == 9  # falling back: the ego is overtaking it, every pair counts
    level = count(_car(0.0, 3.2, 13.0))  # only the pairs whose car disc has drawn level or ahead
    assert (0 < level < 9) if exempt else (level == 9)
    assert count(_car(0.0, 3.2, 8.0)) == 9  # level at the ego's speed: nobody overtakes
    assert overtaking_rule(1.0, -0.1) and not overtaking_rule(-1.0, -0.1) and not overtaking_rule(1.0, 0.1)


def test_the_road_user_bound_skips_only_road_users_none_of_whose_pairs_would_get_a_row():
    """The one distance a road user is skipped by (its nearest possible pair cannot close within the
    horizon) keeps every pair the pair-by-pair test keeps: random poses, speeds (also nearly standing), yaw
    rates and footprints up to a 12 m truck (whose farthest disc lies far from its centre), within 40 m."""
    rng = random.Random(11)
    gains = Gains(barrier_shape="discs", overtakers_exempt=False)
    reach = 0.5 * constraints.PAIR_ACCEL_MPS2 * constraints.PAIR_HORIZON_S**2
    near = far = 0
    for _ in range(1500):
        s = State(beta=rng.uniform(-0.1, 0.1), r=rng.uniform(-2.0, 2.0), x=0.0, y=0.0, psi=rng.uniform(-3.2, 3.2))
        v = rng.choice([0.1, rng.uniform(0.1, 15.0)])  # nearly standing: the yaw rate's share is most of it
        c = coefficients(P, max(v, 1.0))
        cover = RoadUserDiscs(P, gains, False, False, lambda s, v, c=c: yaw_rates(s, c, False))
        length, width = rng.choice([(1.8, 0.65), (4.8, 1.8), (12.0, 2.5)])
        heading, speed, dist, bearing = (
            rng.uniform(-3.2, 3.2),
            rng.uniform(0.0, 15.0),
            rng.uniform(0, 40),
            rng.uniform(-3.2, 3.2),
        )
        a = Actor("u", "bicycle", dist * math.cos(bearing), dist * math.sin(bearing), heading, length, width,
                  speed, speed * math.cos(heading), speed * math.sin(heading), 0.0, 0.0,
                  0.5 * math.hypot(length, width))  # fmt: skip
        (radius,) = cover.radii([a])
        th, cp, sp = s.beta + s.psi, math.cos(s.psi), math.sin(s.psi)
        pair_by_pair = sum(
            math.hypot(s.x + ahead * cp - q.x, s.y + ahead * sp - q.y) - radius
            <= math.hypot(v * math.cos(th) - ahead * s.r * sp - q.vx, v * math.sin(th) + ahead * s.r * cp - q.vy)
            * constraints.PAIR_HORIZON_S
            + reach
            for q in cover.points(a)
            for ahead in cover.ego.offsets_m
        )
        rows = cover(s, v, rates(s, c, v, P, False), [a], [radius])
        assert len(rows) == pair_by_pair
        near, far = near + (pair_by_pair > 0), far + (pair_by_pair == 0)
    assert near > 50 and far > 50  # both sides of the bound were tried


@pytest.mark.parametrize("seed", range(6))
def test_the_distance_form_matches_finite_differences(seed):
    s, v, ahead, q, radius, c = _disc_case(970 + seed)
    ego = discs.EgoMotion(s, v, rates(s, c, v, P, False), yaw_rates(s, c, False), True)
    terms = discs.distance_form(discs.disc_pair(ego, ahead, q, radius), radius)
    sq = _disc_h(ahead, q, radius)
    assert terms.value == pytest.approx(math.sqrt(sq(s, 0.0) + radius * radius) - radius, rel=1e-12, abs=1e-12)
    check6(terms, lambda qs, vq, t: math.sqrt(sq(qs, t) + radius * radius) - radius, s, v)


def _cone_h(ahead: float, q: discs.MovingPoint, radius: float):
    """The collision-cone barrier of the pair written out from positions and velocities: phi(state, v, t)."""

    def h(s, v, t):
        th, cp, sp = s.beta + s.psi, math.cos(s.psi), math.sin(s.psi)
        dx = s.x + ahead * cp - (q.x + q.vx * t + 0.5 * q.ax * t * t)
        dy = s.y + ahead * sp - (q.y + q.vy * t + 0.5 * q.ay * t * t)
        ex = v * math.cos(th) - ahead * s.r * sp - (q.vx + q.ax * t)
        ey = v * math.sin(th) + ahead * s.r * cp - (q.vy + q.ay * t)
        e = math.sqrt(ex * ex + ey * ey + discs.EPS_MPS**2)
        return dx * ex + dy * ey + e * math.sqrt(dx * dx + dy * dy - radius * radius)

    return h


def _far_disc(rng: random.Random) -> tuple[float, discs.MovingPoint, float]:
    """A pair farther apart than its radius (the cone is defined outside the disc)."""
    while True:
        ahead, q, radius = _random_disc(rng)
        if math.hypot(q.x, q.y) > radius + 4.0:
            return ahead, q, radius


@pytest.mark.parametrize("seed", range(6))
def test_the_collision_cone_matches_finite_differences(seed):
    """h' = L_f h + L_g h delta (+ L_g h a): the cone is of relative degree one in both inputs."""
    rng = random.Random(990 + seed)
    s, v = random_state(rng), rng.uniform(4, 20)
    s = s._replace(x=rng.uniform(-2, 2), y=rng.uniform(-2, 2))
    ahead, q, radius = _far_disc(rng)
    c = coefficients(P, v)
    h = _cone_h(ahead, q, radius)
    # constant speed: the paper's model
    rt = discs.Rates(c.a11 * s.beta + (c.a12 + 1.0) * s.r, c.b1, 0.0)
    t = discs.disc_pair_cone(discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False), ahead, q, radius)
    assert t.value == pytest.approx(h(s, v, 0.0), rel=1e-12, abs=1e-12)
    d0, _ = fd(lambda qs, tt: h(qs, v, tt), s, 0.0, v)
    d1, _ = fd(lambda qs, tt: h(qs, v, tt), s, 0.1, v)
    scale = max(abs(d0), abs(d1), 1.0)
    assert t.lf == pytest.approx(d0, abs=1e-6 * scale)
    assert t.lg_steer == pytest.approx((d1 - d0) / 0.1, abs=1e-5 * scale)
    assert t.lg_accel == 0.0
    # speed a state, acceleration an input
    t6 = discs.disc_pair_cone(discs.EgoMotion(s, v, rates(s, c, v, P, False), yaw_rates(s, c, False), True), ahead, q,
                              radius)  # fmt: skip
    e0, _ = fd6(h, s, v, 0.0, 0.0)
    ed, _ = fd6(h, s, v, 0.1, 0.0)
    ea, _ = fd6(h, s, v, 0.0, 1.0)
    scale = max(abs(e0), abs(ed), abs(ea), 1.0)
    assert t6.lf == pytest.approx(e0, abs=1e-6 * scale)
    assert t6.lg_steer == pytest.approx((ed - e0) / 0.1, abs=1e-5 * scale)
    assert t6.lg_accel == pytest.approx(ea - e0, abs=1e-5 * scale)


def test_the_cone_row_is_the_first_order_condition():
    """The cone's row in the HOCBF form: lf2 + lglf delta + a3 d1 + a4 value = h' + k h, k the slower root."""
    from cosim import barriers

    assert barriers.slower_root(3.0, 2.25) == pytest.approx(1.5)
    assert barriers.slower_root(5.0, 6.0) == pytest.approx(2.0)
    f = barriers.FirstOrder(value=-2.0, lf=1.5, lg_steer=40.0, lg_accel=3.0)
    a3, a4, k = 3.0, 2.25, 1.5
    row = barriers.first_order(f, k, a4)
    for delta, a in ((0.0, 0.0), (0.05, -2.0)):
        got = row.lf2 + row.lglf * delta + row.lga * a + a3 * row.d1 + a4 * row.value
        assert got == pytest.approx(f.lf + f.lg_steer * delta + f.lg_accel * a + k * f.value)


def test_the_cone_reads_a_pair_heading_past_as_safe_and_one_heading_in_as_not():
    """Far behind a slower road user: inside the cone when the relative velocity points at its disc,
    outside when the lateral offset is more than the radius."""
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), 12.0
    c = coefficients(P, v)
    rt = discs.Rates(c.a11 * s.beta + (c.a12 + 1.0) * s.r, c.b1, 0.0)
    ego = discs.EgoMotion(s, v, rt, yaw_rates(s, c, False), False)
    ahead = discs.MovingPoint(20.0, -0.4, 4.0, 0.0, 0.0, 0.0)
    beside = discs.MovingPoint(20.0, -3.0, 4.0, 0.0, 0.0, 0.0)
    assert discs.disc_pair_cone(ego, 0.0, ahead, 2.04).value < 0
    assert discs.disc_pair_cone(ego, 0.0, beside, 2.04).value > 0
    # steering left (away from the road user on the right) leaves the cone: L_g h > 0
    assert discs.disc_pair_cone(ego, 0.0, ahead, 2.04).lg_steer > 0


def test_the_cone_holds_road_users_moving_the_egos_way_and_the_squared_form_the_others():
    from cosim.constraints import takes_cone

    east = (1.0, 0.0)
    assert takes_cone(_car(20.0, 0.0, 4.0), *east)  # followed or overtaken
    assert not takes_cone(_car(20.0, 0.0, 0.0), *east)  # at rest: it may set off across the ego's path
    assert takes_cone(_car(20.0, 0.0, 0.0)._replace(kind="static"), *east)  # a static obstacle never does
    assert not takes_cone(_car(20.0, 0.0, -4.0), *east)  # oncoming
    crossing = _car(20.0, 0.0, 0.0)._replace(vx=0.0, vy=4.0, speed=4.0)
    assert not takes_cone(crossing, *east)


def test_a_road_users_form_is_kept_while_it_is_sensed():
    """Decided when first sensed: a crossing bicyclist keeps the squared form when the ego turns its way."""
    from cosim.constraints import RoadUserDiscs
    from cosim.vehicle import Rates, YawRates

    cover = RoadUserDiscs(P, Gains(barrier_shape="discs", disc_barrier="cone"), False, False,
                          lambda s, v: YawRates(0.0, 0.0))  # fmt: skip
    crossing = _car(20.0, 0.0, 0.0)._replace(vx=0.0, vy=-4.0, speed=4.0)
    rt = Rates(0.0, 5.0, 0.0)
    east, south = State(0.0, 0.0, 0.0, 0.0, 0.0), State(0.0, 0.0, 0.0, 0.0, -1.4)
    cover(east, 10.0, rt, [crossing], cover.radii([crossing]))
    assert cover.cone_for == {"car": False}
    cover(south, 10.0, rt, [crossing], cover.radii([crossing]))  # now heading its way: the form stays
    assert cover.cone_for == {"car": False}
    cover(south, 10.0, rt, [], [])  # out of range: forgotten; sensed again, decided again
    cover(south, 10.0, rt, [crossing], cover.radii([crossing]))
    assert cover.cone_for == {"car": True}


def test_with_the_cone_the_papers_controller_passes_a_bicyclist_within_its_lanes(workspace):
    """dynamic_obstacle, discs in collision-cone form: the paper's controller starts its turn early and
    gently, passes with the footprints apart and stays within 3 m of its path (5.8 m in the squared
    form, where the hard QP is infeasible from 17 m on and the relaxed one steers at its limits)."""
    from cosim import cli

    path = workspace / "scenarios" / "dynamic_obstacle.toml"
    path.write_text(path.read_text() + '\n[gains]\nbarrier_shape = "discs"\ndisc_barrier = "cone"\n')
    out = workspace / "out"
    args = ["run", str(path), "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf-hocbf"]
    assert cli.main(args) == 0
    row = pd.read_csv(out / "summary.csv").iloc[0]
    assert not row.collided and row.min_gap_m > 0.5
    assert row.max_lateral_error_m <= 3.0 and row.oncoming_ticks == 0
    assert row.min_h_solved >= -1e-3 and row.relaxed_ticks < 50


def test_a_disc_form_without_discs_is_rejected():
    from cosim.config import ConfigError

    with pytest.raises(
        ConfigError, match='disc_barrier: .cone. is a form of disc pairs: it needs barrier_shape = "discs"'
    ):
        Gains(disc_barrier="cone")
    assert Gains(barrier_shape="discs", disc_barrier="cone").disc_barrier == "cone"


def test_an_unknown_disc_barrier_form_is_rejected():
    from cosim.config import ConfigError

    with pytest.raises(
        ConfigError, match="disc_barrier: unknown value 'cubic', expected one of squared, distance, cone"
    ):
        Gains(barrier_shape="discs", disc_barrier="cubic")
