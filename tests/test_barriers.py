"""Every L_f, L_f^2 and L_g L_f against finite differences of the simulated dynamics (eq. 15-24)."""

from __future__ import annotations

import math
import random

import pytest

from cosim import barriers, constraints
from cosim.config import Gains, VehicleParams
from cosim.reference import Projection
from cosim.ssm import footprints
from cosim.sumo_bridge import Actor
from cosim.vehicle import State, coefficients, rk4_step

P = VehicleParams()
H = 1e-3  # [s] finite-difference step


def flow(s: State, delta: float, v: float, t: float) -> State:
    """State after time t (negative: backwards) under constant steer, in fine RK4 steps."""
    c = coefficients(P, v)
    n = 20
    for _ in range(n):
        s = rk4_step(s, delta, c, v, t / n)
    return s


def _central(phi, s: State, delta: float, v: float, h: float) -> tuple[float, float]:
    p0 = phi(s, 0.0)
    pp = phi(flow(s, delta, v, h), h)
    pm = phi(flow(s, delta, v, -h), -h)
    return (pp - pm) / (2 * h), (pp - 2 * p0 + pm) / (h * h)


def richardson(central) -> tuple[float, float]:
    """(phi', phi'') from central differences at steps H and H/2, Richardson-extrapolated (O(h^4))."""
    a1, a2 = central(H)
    b1, b2 = central(H / 2)
    return (4 * b1 - a1) / 3, (4 * b2 - a2) / 3


def fd(phi, s: State, delta: float, v: float) -> tuple[float, float]:
    """(phi', phi'') at t = 0 of phi(state(t), t) under the paper's constant-speed model."""
    return richardson(lambda h: _central(phi, s, delta, v, h))


def random_state(rng: random.Random) -> State:
    return State(
        rng.uniform(-0.05, 0.05),
        rng.uniform(-0.4, 0.4),
        rng.uniform(-20, 20),
        rng.uniform(-20, 20),
        rng.uniform(-math.pi, math.pi),
    )


def check(terms: barriers.Terms, phi, s: State, v: float) -> None:
    d1_0, d2_0 = fd(phi, s, 0.0, v)
    _, d2_1 = fd(phi, s, 0.1, v)
    scale = max(abs(d2_0), abs(d2_1), 1.0)
    assert terms.value == pytest.approx(phi(s, 0.0), rel=1e-12, abs=1e-12)
    assert terms.d1 == pytest.approx(d1_0, rel=1e-8, abs=1e-8 * max(abs(d1_0), 1.0))
    assert terms.lf2 == pytest.approx(d2_0, abs=1e-6 * scale)
    assert terms.lglf == pytest.approx((d2_1 - d2_0) / 0.1, abs=1e-5 * scale)


@pytest.mark.parametrize("seed", range(8))
def test_static_circle_matches_finite_differences(seed):
    rng = random.Random(seed)
    s, v = random_state(rng), rng.uniform(3, 20)
    ox, oy, r = rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(0.5, 4)
    terms = barriers.circle(s, coefficients(P, v), v, barriers.Circle(ox, oy, radius=r))
    check(terms, lambda q, t: (q.x - ox) ** 2 + (q.y - oy) ** 2 - r * r, s, v)


@pytest.mark.parametrize("seed", range(8))
def test_moving_circle_matches_finite_differences(seed):
    rng = random.Random(100 + seed)
    s, v = random_state(rng), rng.uniform(3, 20)
    ox, oy, r = rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(0.5, 4)
    wx, wy, ax, ay = rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-3, 3), rng.uniform(-3, 3)

    def h(q: State, t: float) -> float:
        px, py = ox + wx * t + 0.5 * ax * t * t, oy + wy * t + 0.5 * ay * t * t
        return (q.x - px) ** 2 + (q.y - py) ** 2 - r * r

    terms = barriers.circle(s, coefficients(P, v), v, barriers.Circle(ox, oy, wx, wy, ax, ay, r))
    check(terms, h, s, v)


def test_moving_terms_differ_from_frozen_obstacle():
    # the paper's frozen-obstacle terms are wrong for a moving obstacle: the difference must show
    s, v = State(0.0, 0.1, 0.0, 0.0, 0.0), 10.0
    c = coefficients(P, v)
    frozen = barriers.circle(s, c, v, barriers.Circle(10.0, 3.0, radius=2.0))
    moving = barriers.circle(s, c, v, barriers.Circle(10.0, 3.0, 0.0, -4.0, radius=2.0))
    assert moving.d1 != pytest.approx(frozen.d1)
    assert moving.lf2 != pytest.approx(frozen.lf2)


@pytest.mark.parametrize("seed", range(6))
def test_goal_point_matches_finite_differences(seed):
    rng = random.Random(200 + seed)
    s, v = random_state(rng), rng.uniform(3, 20)
    gx, gy = rng.uniform(-30, 30), rng.uniform(-30, 30)
    terms = barriers.goal_point(s, coefficients(P, v), v, gx, gy)
    check(terms, lambda q, t: (q.x - gx) ** 2 + (q.y - gy) ** 2, s, v)


def test_goal_point_second_derivative_has_the_r_factor():
    # eq. 17 in the paper drops the factor r of its last term; eq. 22 has it. At beta = 0 the drift of
    # theta is (A12 + 1) r, so L_f^2 V must scale with r beyond the 2 v^2 term.
    v = 10.0
    c = coefficients(P, v)
    a = barriers.goal_point(State(0.0, 0.0, 0.0, 0.0, 0.0), c, v, 10.0, 5.0)
    b = barriers.goal_point(State(0.0, 0.3, 0.0, 0.0, 0.0), c, v, 10.0, 5.0)
    assert a.lf2 == pytest.approx(2 * v * v)
    assert b.lf2 - 2 * v * v == pytest.approx(2 * v * (c.a12 + 1) * 0.3 * (-10.0 * 0 + (-5.0) * 1))


@pytest.mark.parametrize(("seed", "turn"), [(s, t) for s in range(4) for t in (+1, -1, 0)])
def test_cross_track_matches_finite_differences(seed, turn):
    """V = e^2 on a circle (left turn +1, right turn -1) or a straight line (0)."""
    rng = random.Random(300 + seed)
    v = rng.uniform(3, 20)
    rc = rng.uniform(15, 60)
    cx, cy = 0.0, 0.0

    def frenet(q: State) -> tuple[float, float, float]:
        if turn == 0:  # the x axis, heading east
            return q.y, 0.0, 0.0
        ang = math.atan2(q.y - cy, q.x - cx)
        dist = math.hypot(q.x - cx, q.y - cy)
        if turn > 0:  # counter-clockwise: left of the path is towards the centre
            return rc - dist, ang + math.pi / 2, 1.0 / rc
        return dist - rc, ang - math.pi / 2, -1.0 / rc

    ang0 = rng.uniform(-math.pi, math.pi)
    e0 = rng.uniform(-2, 2)
    if turn == 0:
        x, y, psi_p = rng.uniform(-10, 10), e0, 0.0
    else:
        dist = rc - turn * e0
        x, y = dist * math.cos(ang0), dist * math.sin(ang0)
        psi_p = ang0 + turn * math.pi / 2
    s = State(rng.uniform(-0.03, 0.03), rng.uniform(-0.3, 0.3), x, y, psi_p + rng.uniform(-0.3, 0.3))
    e, hp, kap = frenet(s)
    terms = barriers.cross_track(s, coefficients(P, v), v, Projection(0.0, e, hp, kap, 0))
    check(terms, lambda q, t: frenet(q)[0] ** 2, s, v)


# --- with speed as a state and acceleration as a second input -----------------------------------

from cosim.vehicle import rates  # noqa: E402


def f6(s: State, v: float, delta: float, a: float) -> tuple[tuple[float, ...], float]:
    """Continuous single-track dynamics with v' = a (coefficients at the current speed), for reference."""
    c = coefficients(P, v)
    th = s.beta + s.psi
    return (
        c.a11 * s.beta + c.a12 * s.r + c.b1 * delta - s.beta * a / v,
        c.a21 * s.beta + c.a22 * s.r + c.b2 * delta,
        v * math.cos(th),
        v * math.sin(th),
        s.r,
    ), a


def flow6(s: State, v: float, delta: float, a: float, t: float) -> tuple[State, float]:
    n = 20
    h = t / n
    for _ in range(n):
        k1, w1 = f6(s, v, delta, a)
        s2 = State(*[x + 0.5 * h * d for x, d in zip(s, k1, strict=True)])
        k2, w2 = f6(s2, v + 0.5 * h * w1, delta, a)
        s3 = State(*[x + 0.5 * h * d for x, d in zip(s, k2, strict=True)])
        k3, w3 = f6(s3, v + 0.5 * h * w2, delta, a)
        s4 = State(*[x + h * d for x, d in zip(s, k3, strict=True)])
        k4, w4 = f6(s4, v + h * w3, delta, a)
        s = State(
            *[x + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4) for x, q1, q2, q3, q4 in zip(s, k1, k2, k3, k4, strict=True)]
        )
        v = v + h / 6 * (w1 + 2 * w2 + 2 * w3 + w4)
    return s, v


def fd6(phi, s: State, v: float, delta: float, a: float) -> tuple[float, float]:
    """(phi', phi'') at t = 0 of phi(state(t), v(t), t) with the acceleration input ``a``."""

    def central(h: float) -> tuple[float, float]:
        sp, vp = flow6(s, v, delta, a, h)
        sm, vm = flow6(s, v, delta, a, -h)
        p0, pp, pm = phi(s, v, 0.0), phi(sp, vp, h), phi(sm, vm, -h)
        return (pp - pm) / (2 * h), (pp - 2 * p0 + pm) / (h * h)

    return richardson(central)


def check6(terms: barriers.Terms, phi, s: State, v: float) -> None:
    d1, d2_00 = fd6(phi, s, v, 0.0, 0.0)
    _, d2_d = fd6(phi, s, v, 0.1, 0.0)
    _, d2_a = fd6(phi, s, v, 0.0, 1.0)
    scale = max(abs(d2_00), abs(d2_d), abs(d2_a), 1.0)
    assert terms.d1 == pytest.approx(d1, rel=1e-7, abs=1e-7 * max(abs(d1), 1.0))
    assert terms.lf2 == pytest.approx(d2_00, abs=1e-5 * scale)
    assert terms.lglf == pytest.approx((d2_d - d2_00) / 0.1, abs=1e-4 * scale)
    assert terms.lga == pytest.approx(d2_a - d2_00, abs=1e-5 * scale)


@pytest.mark.parametrize("seed", range(6))
def test_moving_circle_with_acceleration_input(seed):
    rng = random.Random(400 + seed)
    s, v = random_state(rng), rng.uniform(4, 20)
    ox, oy, r = rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(0.5, 4)
    wx, wy, ax, ay = rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-3, 3), rng.uniform(-3, 3)

    def h(q: State, vq: float, t: float) -> float:
        return (q.x - ox - wx * t - 0.5 * ax * t * t) ** 2 + (q.y - oy - wy * t - 0.5 * ay * t * t) ** 2 - r * r

    rt = rates(s, coefficients(P, v), v, P, False)
    check6(barriers.circle_rates(s, v, rt, True, barriers.Circle(ox, oy, wx, wy, ax, ay), r), h, s, v)


@pytest.mark.parametrize("seed", range(4))
def test_cross_track_sliding_and_road_edges_with_acceleration_input(seed):
    rng = random.Random(500 + seed)
    v, rc = rng.uniform(4, 20), rng.uniform(20, 60)
    ang0, e0 = rng.uniform(-math.pi, math.pi), rng.uniform(-2, 2)
    dist = rc - e0
    s = State(rng.uniform(-0.03, 0.03), rng.uniform(-0.3, 0.3), dist * math.cos(ang0), dist * math.sin(ang0),
              ang0 + math.pi / 2 + rng.uniform(-0.3, 0.3))  # fmt: skip

    def frenet(q: State) -> tuple[float, float]:  # counter-clockwise circle about the origin
        return rc - math.hypot(q.x, q.y), math.atan2(q.y, q.x) + math.pi / 2

    e, hp = frenet(s)
    rt = rates(s, coefficients(P, v), v, P, False)
    lat = barriers.lateral(s, v, rt, True, Projection(0.0, e, hp, 1 / rc, 0))
    check6(barriers.cross_track_rates(lat), lambda q, vq, t: frenet(q)[0] ** 2, s, v)
    left, right = barriers.road_edges(lat, 3.0, -2.5)
    check6(left, lambda q, vq, t: 3.0 - frenet(q)[0], s, v)
    check6(right, lambda q, vq, t: frenet(q)[0] + 2.5, s, v)
    # sliding variable sigma = e' + lam e: V = sigma^2 is relative degree one, V' = L_f V + L_g V u
    lam = 1.3
    val, lfv, lgd, lga, sig = barriers.sliding(lat, lam)

    def sigma2(q: State, vq: float, t: float) -> float:
        pq = Projection(0.0, *frenet(q), 1 / rc, 0)
        de = barriers.lateral(q, vq, rates(q, coefficients(P, vq), vq, P, False), True, pq).rate
        return (de + lam * frenet(q)[0]) ** 2

    d_00, _ = fd6(sigma2, s, v, 0.0, 0.0)
    d_d, _ = fd6(sigma2, s, v, 0.1, 0.0)
    d_a, _ = fd6(sigma2, s, v, 0.0, 1.0)
    assert val == pytest.approx(sigma2(s, v, 0.0))
    scale = max(abs(d_00), 1.0)
    assert lfv == pytest.approx(d_00, abs=1e-6 * scale)
    assert lgd == pytest.approx((d_d - d_00) / 0.1, abs=1e-5 * scale)
    assert lga == pytest.approx(d_a - d_00, abs=1e-5 * scale)


def test_circles_rates_reads_any_obstacle_with_the_kinematics_the_same_way():
    """A road user as sensed (Actor), a Circle and any object with x, y, vx, vy, ax, ay give the same rows,
    in one list (NamedTuples are read by field position, anything else by name)."""
    from types import SimpleNamespace

    from cosim.sumo_bridge import Actor
    from cosim.vehicle import Rates

    kin = dict(x=12.0, y=1.5, vx=3.0, vy=-0.4, ax=0.2, ay=-0.1)
    actor = Actor("bike", "bicycle", heading=0.1, length=1.8, width=0.6, speed=3.0, radius=1.0, **kin)
    obstacles = [actor, barriers.Circle(**kin, radius=9.0), SimpleNamespace(**kin), actor]
    s, rt = State(0.01, 0.05, 2.0, 0.3, 0.02), Rates(-0.3, 2.1, -0.002)
    rows = barriers.circles_rates(s, 11.0, rt, True, obstacles, [2.0] * 4)
    assert rows[0] == rows[1] == rows[2] == rows[3]
    assert rows[0] == barriers.circle_rates(s, 11.0, rt, True, barriers.Circle(**kin), 2.0)
    assert rows[0].value == pytest.approx((2.0 - 12.0) ** 2 + (0.3 - 1.5) ** 2 - 4.0)


@pytest.mark.parametrize("size_m", [(1.6, 0.65), (5.0, 1.8)])
def test_a_road_user_on_its_barrier_circle_never_touches_the_ego(size_m):
    """h >= 0 must mean no contact: a road user (bicycle, car) whose footprint centre is anywhere on its
    barrier circle about the ego's CG, at any heading, keeps a footprint gap of at least the barrier margin
    (the circle holds the ego's and the road user's circumradii apart)."""
    length, width = size_m
    gains = Gains()
    ego = footprints(P.cg_to_center_m, 0.0, 0.0, P.length_m, P.width_m)[0]  # the ego's CG at the origin
    actor = Actor("a", "x", 0.0, 0.0, 0.0, length, width, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5 * math.hypot(length, width))
    (r,) = constraints.barrier_radii(gains, P.circumradius_m, [actor])
    gaps = [
        ego.distance(footprints(r * math.cos(b), r * math.sin(b), yaw, length, width)[0])
        for b in [2 * math.pi * i / 72 for i in range(72)]
        for yaw in [math.pi * j / 12 for j in range(12)]
    ]
    assert min(gaps) >= gains.barrier_margin_m - 1e-9


def test_a_road_user_reaching_past_the_rear_bumper_is_ahead_of_it():
    """``ahead_of_rear``: any of the road user's footprint ahead of the ego's rear bumper. A 4 m car whose
    centre is 1.5 m behind the bumper reaches 0.5 m past it; one 2.5 m behind is wholly behind."""
    s = State(0.0, 0.0, 0.0, 0.0, 0.0)  # CG at the origin, heading +x
    rear = P.cg_to_rear_m

    def car(x: float) -> Actor:
        return Actor("c", "passenger", x, 0.3, 0.0, 4.0, 1.8, 0.0, 0.0, 0.0, 0.0, 0.0, math.hypot(2.0, 0.9))

    assert constraints.ahead_of_rear(s, rear, [car(-rear - 1.5), car(-rear - 2.5)]) == [True, False]
