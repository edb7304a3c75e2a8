"""HOCLF and HOCBF terms for the single-track model (pure functions, no SUMO).

Every function returns ``Terms(value, d1, lf2, lglf)`` of a relative-degree-two function ``phi`` of the
state of :mod:`cosim.vehicle` (eq. 4), so that along the dynamics

    phi'' = lf2 + lglf * delta,        phi' = d1  (delta does not enter phi').

With ``theta = beta + psi`` the heading of the velocity, ``theta' = A11 beta + (A12 + 1) r + B1 delta``.

Goal point, paper eq. (15)-(18): ``V = |p - g|^2``.
Circular obstacle, paper eq. (20)-(23), extended to a moving obstacle at ``o(t)`` with velocity ``w`` and
acceleration ``alpha`` (the paper freezes the obstacle; its eq. 17 also lacks a factor ``r`` that its
twin eq. 22 has). With ``d = p - o`` and ``e = v (cos theta, sin theta) - w``:

    h = d.d - R^2,   h' = 2 d.e,   h'' = 2 e.e + 2 d.e',
    e' = v theta' (-sin theta, cos theta) - alpha,
    L_g L_f h = 2 v B1 (-d_x sin theta + d_y cos theta).

The goal point is the obstacle case with ``w = alpha = 0`` and ``R = 0``.

With speed as a state and acceleration ``a`` as a second input (controller ``hoclf-hocbf-brake``),
``theta' = thf + thd delta + tha a`` (:class:`cosim.vehicle.Rates`) and each function also returns
``lga``, the coefficient of ``a`` in ``phi''``; the ``*_rates`` functions take that general form.

Cross-track error (beyond the paper): ``V = e_y^2`` with the signed lateral offset ``e_y`` from a reference
path of heading ``psi_p`` and curvature ``kappa`` at the projection point (Frenet frame, kappa locally
constant). With ``chi = theta - psi_p``:

    e_y' = v sin chi,   psi_p' = kappa v cos chi / (1 - kappa e_y),
    e_y'' = v cos chi (theta' - psi_p'),
    V' = 2 e_y e_y',    V'' = 2 e_y'^2 + 2 e_y e_y''.

The constraint rows built from these terms (eq. 19 and 24) are

    HOCLF:  lf2 + lglf delta + a1 d1 + a2 value <= slack
    HOCBF:  lf2 + lglf delta + a3 d1 + a4 value >= 0
"""

from __future__ import annotations

import math
from typing import NamedTuple

from cosim.vehicle import Coefficients, Rates, State


class Terms(NamedTuple):
    """Value and Lie derivatives of a relative-degree-two function of the ego state."""

    value: float  # phi
    d1: float  # L_f phi = phi'
    lf2: float  # L_f^2 phi
    lglf: float  # L_g L_f phi (coefficient of delta in phi'')
    lga: float = 0.0  # coefficient of the acceleration input in phi'' (0 at constant speed)


def circle(
    s: State,
    c: Coefficients,
    v: float,
    ox: float,
    oy: float,
    radius: float,
    wx: float = 0.0,
    wy: float = 0.0,
    ax: float = 0.0,
    ay: float = 0.0,
) -> Terms:
    """``h = |p - o|^2 - radius^2`` for a circle centred at ``o`` [m] moving with ``w`` [m/s], ``alpha`` [m/s^2].

    Eq. (20)-(23) with the moving-obstacle terms; with ``w = alpha = 0`` it is eq. (20)-(23) exactly.
    Constant speed (the paper's model); :func:`circle_rates` is the general form.
    """
    return circle_rates(
        s, v, Rates(c.a11 * s.beta + (c.a12 + 1.0) * s.r, c.b1, 0.0), False, ox, oy, radius, wx, wy, ax, ay
    )


def circle_rates(
    s: State,
    v: float,
    rt: Rates,
    accel_input: bool,
    ox: float,
    oy: float,
    radius: float,
    wx: float = 0.0,
    wy: float = 0.0,
    ax: float = 0.0,
    ay: float = 0.0,
) -> Terms:
    """The circle barrier for ``theta' = thf + thd delta + tha a`` and, when ``accel_input``, ``v' = a``.

    ``h'' = 2 e.e + 2 d.(a t + v theta' n - alpha)`` with ``t = (cos theta, sin theta)``, ``n = (-sin, cos)``.
    """
    th = s.beta + s.psi
    ct, st = math.cos(th), math.sin(th)
    dx, dy = s.x - ox, s.y - oy
    ex, ey = v * ct - wx, v * st - wy
    cross = -dx * st + dy * ct  # d . n
    along = dx * ct + dy * st  # d . t
    return Terms(
        value=dx * dx + dy * dy - radius * radius,
        d1=2.0 * (dx * ex + dy * ey),
        lf2=2.0 * (ex * ex + ey * ey) + 2.0 * (v * rt.thf * cross - dx * ax - dy * ay),
        lglf=2.0 * v * rt.thd * cross,
        lga=(2.0 * along if accel_input else 0.0) + 2.0 * v * rt.tha * cross,
    )


def goal_point(s: State, c: Coefficients, v: float, gx: float, gy: float) -> Terms:
    """HOCLF ``V = (x - xg)^2 + (y - yg)^2`` of eq. (15)-(18) for a fixed goal ``(gx, gy)`` [m]."""
    return circle(s, c, v, gx, gy, 0.0)


def lateral(
    s: State, v: float, rt: Rates, accel_input: bool, e_y: float, psi_path: float, kappa: float
) -> tuple[float, float, float, float]:
    """Derivatives of the lateral offset ``e_y`` [m]: (e_y', drift of e_y'', per steer, per acceleration).

    ``e_y' = v sin chi``, ``e_y'' = a sin chi + v cos chi (theta' - psi_p')``, chi = theta - psi_p.
    """
    chi = s.beta + s.psi - psi_path
    sc, cc = math.sin(chi), math.cos(chi)
    psi_path_rate = kappa * v * cc / (1.0 - kappa * e_y)
    return (
        v * sc,
        v * cc * (rt.thf - psi_path_rate),
        v * cc * rt.thd,
        (sc if accel_input else 0.0) + v * cc * rt.tha,
    )


def cross_track(s: State, c: Coefficients, v: float, e_y: float, psi_path: float, kappa: float) -> Terms:
    """HOCLF ``V = e_y^2`` on the lateral error ``e_y`` [m] from a path of heading ``psi_path`` [rad].

    ``kappa`` [1/m] is the path curvature at the projection point (positive: turning left). Constant
    speed (the paper's model); :func:`cross_track_rates` is the general form.
    """
    return cross_track_rates(s, v, Rates(c.a11 * s.beta + (c.a12 + 1.0) * s.r, c.b1, 0.0), False, e_y, psi_path, kappa)


def cross_track_rates(
    s: State, v: float, rt: Rates, accel_input: bool, e_y: float, psi_path: float, kappa: float,
    lat: tuple[float, float, float, float] | None = None,
) -> Terms:  # fmt: skip
    """``V = e_y^2``: ``V' = 2 e e'``, ``V'' = 2 e'^2 + 2 e e''``; ``lat``: :func:`lateral`, if computed already."""
    de, ddf, ddd, dda = lat or lateral(s, v, rt, accel_input, e_y, psi_path, kappa)
    return Terms(e_y * e_y, 2.0 * e_y * de, 2.0 * de * de + 2.0 * e_y * ddf, 2.0 * e_y * ddd, 2.0 * e_y * dda)


def road_edges(
    s: State, v: float, rt: Rates, accel_input: bool, e_y: float, psi_path: float, kappa: float,
    left_m: float, right_m: float, lat: tuple[float, float, float, float] | None = None,
) -> tuple[Terms, Terms]:  # fmt: skip
    """Road-edge barriers ``h_l = left - e_y >= 0`` and ``h_r = e_y - right >= 0`` (offsets from the path [m]).

    ``left_m`` and ``right_m`` are where the ego's CG may go: the drivable edges less half its width
    and a margin. The edges are taken as locally parallel to the path. ``lat``: :func:`lateral`, if
    computed already (the tracker has it).
    """
    de, ddf, ddd, dda = lat or lateral(s, v, rt, accel_input, e_y, psi_path, kappa)
    return Terms(left_m - e_y, -de, -ddf, -ddd, -dda), Terms(e_y - right_m, de, ddf, ddd, dda)


def sliding(
    s: State, v: float, rt: Rates, accel_input: bool, e_y: float, psi_path: float, kappa: float, lam: float,
    lat: tuple[float, float, float, float] | None = None,
) -> tuple[float, float, float, float, float]:  # fmt: skip
    """CLF ``V = sigma^2`` on the sliding variable ``sigma = e_y' + lam e_y`` (beyond the paper).

    ``sigma`` is relative degree one in the steer, so ``V' = 2 sigma (e_y'' + lam e_y')`` holds the input
    wherever ``sigma != 0``; on ``sigma = 0`` the error decays as ``exp(-lam t)``. Returns
    ``(V, L_f V, L_g V for delta, L_g V for a, sigma)``. ``lat``: :func:`lateral`, if computed already.
    """
    de, ddf, ddd, dda = lat or lateral(s, v, rt, accel_input, e_y, psi_path, kappa)
    sig = de + lam * e_y
    return sig * sig, 2.0 * sig * (ddf + lam * de), 2.0 * sig * ddd, 2.0 * sig * dda, sig
