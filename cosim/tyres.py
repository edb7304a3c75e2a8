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
    mfz = mu * fz
    if abs(alpha) >= math.atan(3.0 * mfz / c):
        return -math.copysign(mfz, alpha)
    z = math.tan(alpha)
    return -c * z + c * c / (3.0 * mfz) * abs(z) * z - c**3 / (27.0 * mfz * mfz) * z**3


class Tyres:
    """The tyre model of one vehicle on one road: ``model`` (linear | fiala) and friction ``mu``."""

    def __init__(self, p: VehicleParams, mu: float):
        self.params, self.mu = p, mu
        self.fiala = p.tyre == "fiala"
        self.fz_front_n = p.mass_kg * G_MPS2 * p.lr_m / p.wheelbase_m
        self.fz_rear_n = p.mass_kg * G_MPS2 * p.lf_m / p.wheelbase_m

    def slips(self, beta: float, r: float, v: float, delta: float) -> tuple[float, float]:
        """(alpha_f, alpha_r) [rad]; 0 at rest."""
        if v < MIN_SLIP_SPEED_MPS:
            return 0.0, 0.0
        p = self.params
        return beta + p.lf_m * r / v - delta, beta - p.lr_m * r / v

    def forces(self, alpha_f: float, alpha_r: float) -> tuple[float, float]:
        """(Fy_f, Fy_r) [N] at the slip angles."""
        p = self.params
        if not self.fiala:
            return -p.cf_n_per_rad * alpha_f, -p.cr_n_per_rad * alpha_r
        return (
            fiala(alpha_f, p.cf_n_per_rad, self.fz_front_n, self.mu),
            fiala(alpha_r, p.cr_n_per_rad, self.fz_rear_n, self.mu),
        )

    def axles(self, beta: float, r: float, v: float, delta: float) -> AxleState:
        """Both axles at a state and steer, for the record."""
        af, ar = self.slips(beta, r, v, delta)
        ff, fr = self.forces(af, ar)
        return AxleState(af, ar, ff, fr, abs(ff) / (self.mu * self.fz_front_n), abs(fr) / (self.mu * self.fz_rear_n))

    def derivatives(self, beta: float, r: float, v: float, delta: float) -> tuple[float, float]:
        """(beta', r') of the lateral dynamics at constant speed [rad/s, rad/s^2]."""
        p = self.params
        ff, fr = self.forces(*self.slips(beta, r, v, delta))
        return (ff + fr) / (p.mass_kg * v) - r, (p.lf_m * ff - p.lr_m * fr) / p.yaw_inertia_kgm2
