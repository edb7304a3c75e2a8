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

from cosim.vehicle import Coefficients, State


class Terms(NamedTuple):
    """Value and Lie derivatives of a relative-degree-two function of the ego state."""

    value: float  # phi
    d1: float  # L_f phi = phi'
    lf2: float  # L_f^2 phi
    lglf: float  # L_g L_f phi (coefficient of delta in phi'')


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
    """
    th = s.beta + s.psi
    ct, st = math.cos(th), math.sin(th)
    dx, dy = s.x - ox, s.y - oy
    ex, ey = v * ct - wx, v * st - wy
    thf = c.a11 * s.beta + (c.a12 + 1.0) * s.r
    cross = -dx * st + dy * ct  # d . (-sin theta, cos theta)
    return Terms(
        value=dx * dx + dy * dy - radius * radius,
        d1=2.0 * (dx * ex + dy * ey),
        lf2=2.0 * (ex * ex + ey * ey) + 2.0 * (v * thf * cross - dx * ax - dy * ay),
        lglf=2.0 * v * c.b1 * cross,
    )


def goal_point(s: State, c: Coefficients, v: float, gx: float, gy: float) -> Terms:
    """HOCLF ``V = (x - xg)^2 + (y - yg)^2`` of eq. (15)-(18) for a fixed goal ``(gx, gy)`` [m]."""
    return circle(s, c, v, gx, gy, 0.0)


def cross_track(s: State, c: Coefficients, v: float, e_y: float, psi_path: float, kappa: float) -> Terms:
    """HOCLF ``V = e_y^2`` on the lateral error ``e_y`` [m] from a path of heading ``psi_path`` [rad].

    ``kappa`` [1/m] is the path curvature at the projection point (positive: turning left).
    """
    th = s.beta + s.psi
    chi = th - psi_path
    sc, cc = math.sin(chi), math.cos(chi)
    de = v * sc
    psi_path_rate = kappa * v * cc / (1.0 - kappa * e_y)
    thf = c.a11 * s.beta + (c.a12 + 1.0) * s.r
    dde_f = v * cc * (thf - psi_path_rate)
    dde_g = v * cc * c.b1
    return Terms(
        value=e_y * e_y,
        d1=2.0 * e_y * de,
        lf2=2.0 * de * de + 2.0 * e_y * dde_f,
        lglf=2.0 * e_y * dde_g,
    )
