"""Single-track model (eq. 4): coefficients, closed-form motion, steady-state cornering, conversions."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cosim.config import VehicleParams
from cosim.frames import center_from_cg, cg_from_front, front_from_cg, sumo_angle, yaw_from_sumo
from cosim.vehicle import State, coefficients, dynamic_step, rk4_step

P = VehicleParams()


def simulate(s: State, delta: float, v: float, t: float, dt: float) -> State:
    c = coefficients(P, v)
    for _ in range(round(t / dt)):
        s = rk4_step(s, delta, c, v, dt)
    return s


def test_coefficients_match_eq4():
    v = 12.0
    c = coefficients(P, v)
    m, iz, lf, lr, cf, cr = 1575.0, 2875.0, 1.2, 1.6, 38000.0, 66000.0
    assert c.a11 == pytest.approx(-(cf + cr) / (m * v))
    assert c.a12 == pytest.approx(-1 + (cr * lr - cf * lf) / (m * v * v))
    assert c.a21 == pytest.approx((cr * lr - cf * lf) / iz)
    assert c.a22 == pytest.approx(-(cf * lf**2 + cr * lr**2) / (iz * v))
    assert c.b1 == pytest.approx(cf / (m * v))
    assert c.b2 == pytest.approx(cf * lf / iz)


def test_coefficients_reject_standstill():
    with pytest.raises(ValueError, match="v > 0"):
        coefficients(P, 0.0)


def test_straight_line_at_constant_speed():
    # after 2 s at 20 m/s heading 30 deg with no steer: 40 m along the heading, no yaw
    psi = math.radians(30)
    s = simulate(State(0.0, 0.0, 1.0, 2.0, psi), 0.0, 20.0, 2.0, 0.01)
    assert s.x == pytest.approx(1.0 + 40.0 * math.cos(psi), abs=1e-9)
    assert s.y == pytest.approx(2.0 + 40.0 * math.sin(psi), abs=1e-9)
    assert s.psi == pytest.approx(psi) and s.r == 0.0 and s.beta == 0.0


def test_steady_state_yaw_rate_matches_understeer_gradient():
    # linear single-track theory: r_ss = v delta / (L + K v^2), K = m/L (lr/Cf - lf/Cr)
    v, delta = 10.0, 0.02
    L = P.lf_m + P.lr_m
    K = P.mass_kg / L * (P.lr_m / P.cf_n_per_rad - P.lf_m / P.cr_n_per_rad)
    s = simulate(State(0, 0, 0, 0, 0), delta, v, 10.0, 0.01)
    assert K > 0  # the parameter set understeers
    assert s.r == pytest.approx(v * delta / (L + K * v * v), rel=1e-6)


def test_rk4_is_fourth_order():
    s0 = State(0.01, 0.2, 0.0, 0.0, 0.3)
    ref = simulate(s0, 0.05, 10.0, 1.0, 0.0005)
    err = [
        math.hypot(simulate(s0, 0.05, 10.0, 1.0, dt).x - ref.x, simulate(s0, 0.05, 10.0, 1.0, dt).y - ref.y)
        for dt in (0.04, 0.02)
    ]
    assert 12.0 < err[0] / err[1] < 20.0  # halving dt divides the error by about 2^4


def test_front_bumper_and_centre_conversions():
    x, y, psi = 10.0, -3.0, math.radians(120)
    xf, yf = front_from_cg(P, x, y, psi)
    assert math.hypot(xf - x, yf - y) == pytest.approx(P.lf_m + P.front_overhang_m)
    assert cg_from_front(P, xf, yf, psi) == pytest.approx((x, y))
    cx, cy = center_from_cg(P, x, y, psi)
    # the footprint centre is half a length behind the front bumper
    assert math.hypot(xf - cx, yf - cy) == pytest.approx(P.length_m / 2)
    assert P.circumradius_m >= math.hypot(P.length_m / 2, P.width_m / 2)


@pytest.mark.parametrize(("psi_deg", "sumo_deg"), [(0, 90), (90, 0), (180, 270), (-90, 180), (45, 45)])
def test_sumo_angle_is_navigational(psi_deg, sumo_deg):
    assert sumo_angle(math.radians(psi_deg)) == pytest.approx(sumo_deg)
    back = yaw_from_sumo(sumo_deg)
    assert math.cos(back) == pytest.approx(math.cos(math.radians(psi_deg)), abs=1e-12)
    assert math.sin(back) == pytest.approx(math.sin(math.radians(psi_deg)), abs=1e-12)


# --- speed as a state ----------------------------------------------------------------------------

from cosim.tyres import Tyres  # noqa: E402
from cosim.vehicle import VariableSpeed, kinematic_slip  # noqa: E402


def step(s, v, delta, accel, p, dt, v_kin):
    return VariableSpeed(p, v_kin, Tyres(p, 0.9)).step(s, v, delta, accel, dt)[:2]


def test_braking_to_a_stop_never_reverses():
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), 10.0
    for _ in range(300):
        s, v = step(s, v, 0.0, -8.0, P, 0.01, 3.0)
        assert v >= 0.0
    assert v == 0.0
    assert s.x == pytest.approx(10.0**2 / (2 * 8.0), abs=0.02)  # stopping distance v^2 / (2 a)


def test_constant_acceleration_matches_closed_form():
    s, v = State(0.0, 0.0, 0.0, 0.0, 0.0), 5.0
    for _ in range(200):
        s, v = step(s, v, 0.0, 1.5, P, 0.01, 3.0)
    assert v == pytest.approx(8.0) and s.x == pytest.approx(5.0 * 2 + 0.5 * 1.5 * 4, abs=1e-6)


def test_kinematic_switch_is_continuous():
    """Just above and just below the switch speed, the same steer gives nearly the same motion."""
    s0, delta = State(*kinematic_slip(P, 3.0, 0.05), 0.0, 0.0, 0.0), 0.05
    dyn, kin = (s0, 3.0001), (s0, 2.9999)
    for _ in range(100):
        dyn = step(*dyn, delta, 0.0, P, 0.01, 3.0)  # dynamic: v >= 3
        kin = step(*kin, delta, 0.0, P, 0.01, 3.0)  # kinematic: v < 3
    assert math.hypot(dyn[0].x - kin[0].x, dyn[0].y - kin[0].y) < 0.02
    # the dynamic model understeers: its yaw rate is lower by K v^2 / (L + K v^2), 4 % at 3 m/s
    L = P.lf_m + P.lr_m
    K = P.mass_kg / L * (P.lr_m / P.cf_n_per_rad - P.lf_m / P.cr_n_per_rad)
    assert dyn[0].psi / kin[0].psi == pytest.approx(L / (L + K * 9.0), abs=0.01)


def test_kinematic_model_at_standstill_is_finite():
    s, v = step(State(0.0, 0.0, 1.0, 2.0, 0.3), 0.0, 0.4, 0.0, P, 0.01, 3.0)
    assert v == 0.0 and (s.x, s.y, s.psi) == pytest.approx((1.0, 2.0, 0.3))
    assert all(math.isfinite(x) for x in s)


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    state=st.tuples(*[st.floats(-0.3, 0.3, allow_nan=False)] * 2, st.just(0.0), st.just(0.0), st.floats(-7.0, 7.0)),
    v=st.floats(3.0, 40.0), delta=st.floats(-0.6, 0.6), accel=st.floats(-9.0, 4.0),
)  # fmt: skip
def test_the_written_out_linear_dynamics_are_eq4_called_as_a_function(state, v, delta, accel):
    """dynamic_step given eq. (4)'s coefficients (linear tyres, written out) steps exactly as given eq. (4) as
    a function of (beta, r, v, delta), the form every tyre model takes."""
    c = coefficients(P, v)

    def eq4(b, r, _v, d):
        return c.a11 * b + c.a12 * r + c.b1 * d, c.a21 * b + c.a22 * r + c.b2 * d

    s = State(*state)
    assert dynamic_step(c, s, v, delta, accel, 0.01) == dynamic_step(eq4, s, v, delta, accel, 0.01)


@pytest.mark.parametrize("cf, cr", [(6.0e4, 1.5e4), (1.0e7, 1.0e3), (2.0e5, 1.0e5)])
def test_an_oversteering_cars_linear_model_is_unstable_above_its_critical_speed(cf, cr):
    """eq. (4)'s lateral dynamics ``[beta, r]' = A [beta, r] + B delta``: 2 % below the critical speed both
    eigenvalues of A have negative real parts, 2 % above one is positive (each pair has lf cf > lr cr).
    The default car understeers: no critical speed, and stable at 60 m/s."""
    import numpy as np

    from cosim.vehicle import critical_speed_mps

    def max_real_part(p: VehicleParams, v: float) -> float:
        c = coefficients(p, v)
        return float(np.linalg.eigvals(np.array([[c.a11, c.a12], [c.a21, c.a22]])).real.max())

    p = VehicleParams(cf_n_per_rad=cf, cr_n_per_rad=cr, tyre="linear")
    assert p.lf_m * cf > p.lr_m * cr
    v_crit = critical_speed_mps(p)
    assert 0.5 < v_crit < 100.0
    assert max_real_part(p, 0.98 * v_crit) < 0.0 < max_real_part(p, 1.02 * v_crit)
    default = VehicleParams()
    assert critical_speed_mps(default) == math.inf and max_real_part(default, 60.0) < 0.0


def test_the_kinematic_slip_and_yaw_rate_of_a_steer():
    """The kinematic single-track model: beta = atan(lr tan(delta) / L), r = v cos(beta) tan(delta) / L.
    The default car (lf 1.2, lr 1.6 m) at 3 m/s and 0.1 rad: beta 0.057271 rad, r 0.107325 rad/s."""
    p = VehicleParams()
    beta, r = kinematic_slip(p, 3.0, 0.1)
    wheelbase = p.lf_m + p.lr_m
    assert beta == pytest.approx(math.atan(p.lr_m * math.tan(0.1) / wheelbase), rel=1e-12)
    assert r == pytest.approx(3.0 * math.cos(beta) * math.tan(0.1) / wheelbase, rel=1e-12)
    assert (beta, r) == pytest.approx((0.057271, 0.107325), abs=1e-6)


def test_the_kinematic_model_at_a_constant_steer_drives_a_circle():
    """At 2 m/s and a steer of 0.3 rad the kinematic single-track model's CG runs on a circle of radius
    L / (cos(beta) tan(delta)) = 9.19196 m about (-R sin(beta), R cos(beta)): 500 steps of 0.01 s keep it
    within 2e-6 m of it (the heading at the step's middle; at its start the CG drifts 9 mm outwards)."""
    from cosim.vehicle import kinematic_step

    p = VehicleParams()
    v, delta = 2.0, 0.3
    beta, r = kinematic_slip(p, v, delta)
    radius = (p.lf_m + p.lr_m) / (math.cos(beta) * math.tan(delta))
    assert radius == pytest.approx(9.19196, abs=1e-5)
    cx, cy = -radius * math.sin(beta), radius * math.cos(beta)
    s = State(beta, r, 0.0, 0.0, 0.0)
    for _ in range(500):
        s, speed = kinematic_step(p, s, v, delta, 0.0, 0.01)
        assert abs(math.hypot(s.x - cx, s.y - cy) - radius) < 2e-6 and speed == v
    assert s.psi == pytest.approx(500 * 0.01 * v * math.cos(beta) * math.tan(delta) / (p.lf_m + p.lr_m))
