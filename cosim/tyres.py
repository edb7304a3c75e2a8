"""Tyre models of the single-track plant: each axle's lateral force from its slip angle.

Slip angles of the single-track model (``beta`` side slip, ``r`` yaw rate, ``v`` speed, ``delta`` steer):

    alpha_f = beta + lf r / v - delta,        alpha_r = beta - lr r / v

Static axle loads: ``Fz_f = m g lr / L``, ``Fz_r = m g lf / L`` (wheelbase ``L``).

- ``linear`` (the paper's eq. 4): ``Fy = -C alpha``. It never saturates: the force can exceed what
  the road gives (friction use ``|Fy| / (mu Fz)`` above 1).
- ``fiala`` (brush model; Pacejka, *Tire and Vehicle Dynamics*): with ``z = tan(alpha)`` and
  ``alpha_sl = atan(3 mu Fz / C)``,
  ``Fy = -C z + C^2 / (3 mu Fz) |z| z - C^3 / (27 mu^2 Fz^2) z^3`` for ``|alpha| < alpha_sl``,
  else ``Fy = -mu Fz sign(alpha)``. For small slip it is the linear model; it saturates at ``mu Fz``.

With these forces the plant's lateral dynamics are ``m v (beta' + r) = Fy_f + Fy_r`` and
``Iz r' = lf Fy_f - lr Fy_r`` (small steer angles, as eq. 4); with ``Fy = -C alpha`` they are eq. 4.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from cosim.config import G_MPS2, VehicleParams

MIN_SLIP_SPEED_MPS = 0.1  # below this speed the slip angles are taken as 0 (the vehicle is at rest)


class AxleState(NamedTuple):
    """Slip angles [rad], lateral forces [N] and friction use ``|Fy| / (mu Fz)`` [-] of both axles."""

    front_slip_rad: float
    rear_slip_rad: float
    front_force_n: float
    rear_force_n: float
    front_friction_use: float
    rear_friction_use: float


def fiala(alpha: float, c: float, fz: float, mu: float) -> float:
    """The Fiala (brush) lateral force [N] of an axle: slip angle ``alpha`` [rad], stiffness ``c`` [N/rad]."""
    return FialaAxle(c, fz, mu).force(alpha)


class FialaAxle:
    """One axle's Fiala curve with its constants computed once (the plant evaluates it 8 times a tick)."""

    def __init__(self, c: float, fz: float, mu: float):
        self.c, self.mu_fz = c, mu * fz
        self.slide_rad = math.atan(3.0 * self.mu_fz / c)  # alpha_sl: full sliding beyond it
        self.k2 = c * c / (3.0 * self.mu_fz)
        self.k3 = c**3 / (27.0 * self.mu_fz * self.mu_fz)

    def force(self, alpha: float) -> float:
        if abs(alpha) >= self.slide_rad:
            return -math.copysign(self.mu_fz, alpha)
        z = math.tan(alpha)
        return (-self.c + self.k2 * abs(z) - self.k3 * z * z) * z


class Tyres:
    """The tyre model of one vehicle on one road: ``model`` (linear | fiala) and friction ``mu``."""

    def __init__(self, p: VehicleParams, mu: float):
        self.params, self.mu = p, mu
        self.fiala = p.tyre == "fiala"
        self.fz_front_n = p.mass_kg * G_MPS2 * p.lr_m / p.wheelbase_m
        self.fz_rear_n = p.mass_kg * G_MPS2 * p.lf_m / p.wheelbase_m
        self.front = FialaAxle(p.cf_n_per_rad, self.fz_front_n, mu)
        self.rear = FialaAxle(p.cr_n_per_rad, self.fz_rear_n, mu)

    def slips(self, beta: float, r: float, v: float, delta: float) -> tuple[float, float]:
        """(alpha_f, alpha_r) [rad]; 0 at rest."""
        if v < MIN_SLIP_SPEED_MPS:
            return 0.0, 0.0
        p = self.params
        return beta + p.lf_m * r / v - delta, beta - p.lr_m * r / v

    def forces(self, alpha_f: float, alpha_r: float) -> tuple[float, float]:
        """(Fy_f, Fy_r) [N] at the slip angles."""
        if not self.fiala:
            return -self.params.cf_n_per_rad * alpha_f, -self.params.cr_n_per_rad * alpha_r
        return self.front.force(alpha_f), self.rear.force(alpha_r)

    def axles(self, beta: float, r: float, v: float, delta: float) -> AxleState:
        """Both axles at a state and steer, for the record."""
        af, ar = self.slips(beta, r, v, delta)
        ff, fr = self.forces(af, ar)
        return AxleState(af, ar, ff, fr, abs(ff) / (self.mu * self.fz_front_n), abs(fr) / (self.mu * self.fz_rear_n))

    def derivatives(self, beta: float, r: float, v: float, delta: float) -> tuple[float, float]:
        """(beta', r') of the lateral dynamics at constant speed [rad/s, rad/s^2] (the plant calls it four
        times a tick: :meth:`slips` and :meth:`forces` written out)."""
        p = self.params
        lf, lr = p.lf_m, p.lr_m
        if v < MIN_SLIP_SPEED_MPS:
            af = ar = 0.0
        else:
            af, ar = beta + lf * r / v - delta, beta - lr * r / v
        if self.fiala:
            ff, fr = self.front.force(af), self.rear.force(ar)
        else:
            ff, fr = -p.cf_n_per_rad * af, -p.cr_n_per_rad * ar
        return (ff + fr) / (p.mass_kg * v) - r, (lf * ff - lr * fr) / p.yaw_inertia_kgm2
