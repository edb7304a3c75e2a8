"""Tyre models: the Fiala axle force against its closed form, saturation, and the plant that uses it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.config import G_MPS2, VehicleParams
from cosim.tyres import Tyres, fiala
from cosim.vehicle import ConstantSpeed, State

P = VehicleParams()
MU = 0.9


def test_fiala_is_linear_for_small_slip_and_saturates_at_mu_fz():
    c, fz = P.cf_n_per_rad, P.mass_kg * G_MPS2 * P.lr_m / P.wheelbase_m
    assert fiala(1e-4, c, fz, MU) == pytest.approx(-c * 1e-4, rel=1e-3)
    alpha_sl = math.atan(3 * MU * fz / c)
    assert fiala(alpha_sl, c, fz, MU) == pytest.approx(-MU * fz)
    assert alpha_sl == pytest.approx(0.56, abs=0.01)
    assert fiala(-0.7, c, fz, MU) == pytest.approx(MU * fz)  # beyond the slide limit: mu Fz, sign opposed
    # continuous at the slide limit, monotonic below it
    assert fiala(alpha_sl * (1 - 1e-6), c, fz, MU) == pytest.approx(-MU * fz, rel=1e-6)
    forces = [fiala(a * alpha_sl / 50, c, fz, MU) for a in range(51)]
    assert all(f1 < f0 for f0, f1 in zip(forces, forces[1:], strict=False))


def test_axle_loads_and_friction_use():
    t = Tyres(P, MU)
    assert t.fz_front_n + t.fz_rear_n == pytest.approx(P.mass_kg * G_MPS2)
    assert t.fz_front_n / t.fz_rear_n == pytest.approx(P.lr_m / P.lf_m)
    ax = t.axles(0.0, 0.0, 10.0, 0.7)  # 0.7 rad of steer, no yaw yet: the front axle slides
    assert ax.front_friction_use == pytest.approx(1.0) and ax.rear_friction_use == 0.0
    lin = Tyres(VehicleParams(tyre="linear"), MU).axles(0.0, 0.0, 10.0, 0.7)
    assert lin.front_friction_use > 2.0  # the linear tyre asks for more than the road gives
    spin = t.axles(0.0, 3.0, 10.0, 0.0)  # 3 rad/s of yaw at 10 m/s, no steer: the rear axle slides too
    assert spin.rear_slip_rad < -t.rear.slide_rad and spin.rear_friction_use == pytest.approx(1.0)
    grip = t.axles(0.02, 0.3, 10.0, 0.05)  # both axles grip: each axle's force over its own load
    assert 0.0 < grip.rear_friction_use < 1.0
    assert grip.rear_friction_use == pytest.approx(abs(grip.rear_force_n) / (MU * t.fz_rear_n), rel=1e-12)
    assert grip.front_friction_use == pytest.approx(abs(grip.front_force_n) / (MU * t.fz_front_n), rel=1e-12)


def test_fiala_plant_corners_within_friction_where_the_linear_one_does_not():
    """A steady 0.3 rad steer at 20 m/s: the linear plant's lateral acceleration exceeds mu g, Fiala's cannot.

    Linear steady state: a_y = v^2 delta / (L + K v^2) = 14.7 m/s^2 (understeer gradient K = 0.0135 s^2/m).
    """
    v, dt = 20.0, 0.01
    out = {}
    for tyre in ("linear", "fiala"):
        p = VehicleParams(tyre=tyre)
        plant, s = ConstantSpeed(p, v, Tyres(p, MU)), State(0.0, 0.0, 0.0, 0.0, 0.0)
        for _ in range(400):
            s = plant.step(s, v, 0.3, 0.0, dt).state
        ax = plant.tyres.axles(s.beta, s.r, v, 0.3)
        out[tyre] = (ax.front_force_n + ax.rear_force_n) / p.mass_kg  # a_y = v (beta' + r) = sum Fy / m
    assert abs(out["linear"]) > 1.5 * MU * G_MPS2 and abs(out["fiala"]) <= MU * G_MPS2 * (1 + 1e-9)


def test_fiala_and_linear_plants_agree_for_gentle_steering():
    v, dt = 12.0, 0.01
    ends = []
    for tyre in ("linear", "fiala"):
        p = VehicleParams(tyre=tyre)
        plant, s = ConstantSpeed(p, v, Tyres(p, MU)), State(0.0, 0.0, 0.0, 0.0, 0.0)
        for k in range(300):
            s = plant.step(s, v, 0.01 * math.sin(0.02 * k), 0.0, dt).state
        ends.append(s)
    assert math.hypot(ends[0].x - ends[1].x, ends[0].y - ends[1].y) < 0.05


def test_linear_tyre_forces_are_eq4():
    """With Fy = -C alpha the force-based lateral dynamics are eq. (4) exactly."""
    from cosim.vehicle import coefficients

    p = VehicleParams(tyre="linear")
    t, v = Tyres(p, MU), 11.0
    c = coefficients(p, v)
    for beta, r, delta in ((0.01, 0.2, 0.03), (-0.02, -0.1, 0.1), (0.0, 0.0, -0.2)):
        db, dr = t.derivatives(beta, r, v, delta)
        assert db == pytest.approx(c.a11 * beta + c.a12 * r + c.b1 * delta, rel=1e-12, abs=1e-15)
        assert dr == pytest.approx(c.a21 * beta + c.a22 * r + c.b2 * delta, rel=1e-12, abs=1e-15)
        ax = t.axles(beta, r, v, delta)  # the record's forces are the plant's
        assert (ax.front_force_n + ax.rear_force_n) / (p.mass_kg * v) - r == pytest.approx(db, rel=1e-12)


def test_the_recorded_axles_are_the_plants_arithmetic_to_the_last_bit():
    """``Tyres.axles_of`` (whole columns, for the record) against the plant's lateral dynamics, one state at a
    time: the force sum gives the plant's beta' and the moment its r', exactly, for random states and at
    rest, at the slide angle, on NaN and on an infinite steer (a state that blew up is NaN in the record,
    not a crash or a zero)."""
    rng = np.random.default_rng(11)
    for tyre in ("fiala", "linear"):
        p = VehicleParams(tyre=tyre)
        t = Tyres(p, MU)
        n = 4000
        beta, r, delta = rng.normal(0, 0.1, n), rng.normal(0, 0.6, n), rng.normal(0, 0.4, n)
        v = rng.uniform(0.0, 25.0, n)
        v[:20], v[20:40], beta[40] = 0.0, 0.05, math.nan  # at rest, creeping, a NaN state
        v[41], delta[42], delta[43] = math.nan, math.inf, t.front.slide_rad  # NaN speed, infinite steer
        ax = t.axles_of(beta, r, v, delta)
        m, iz = p.mass_kg, p.yaw_inertia_kgm2
        for i in range(n):
            ff, fr = ax.front_force_n[i], ax.rear_force_n[i]
            if v[i] == 0.0:  # at rest: no slip, no force (the plant's dynamics are not evaluated there)
                assert ff == fr == 0.0
                continue
            want = t.derivatives(float(beta[i]), float(r[i]), float(v[i]), float(delta[i]))
            got = ((ff + fr) / (m * v[i]) - r[i], (p.lf_m * ff - p.lr_m * fr) / iz)
            assert np.array_equal(got, want, equal_nan=True), (tyre, i, got, want)
        assert math.isnan(ax.front_force_n[40]) and math.isnan(ax.front_friction_use[41])
        assert ax.front_friction_use[42] == (pytest.approx(1.0) if tyre == "fiala" else math.inf)
