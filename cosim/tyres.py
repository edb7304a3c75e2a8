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
from collections.abc import Callable
from typing import NamedTuple

import cython
import numpy as np
from cython.cimports.libc.math import copysign, tan  # libm's, called from C where compiled (setup.py)

from cosim.config import G_MPS2, VehicleParams

MIN_SLIP_SPEED_MPS = 0.1  # below this speed the slip angles are taken as 0 (the vehicle is at rest)


class AxleState(NamedTuple):
    """Slip angles [rad], lateral forces [N] and friction use ``|Fy| / (mu Fz)`` [-] of both axles: floats
    (:meth:`Tyres.axles`) or arrays of shape (N,) (:meth:`Tyres.axles_of`)."""

    front_slip_rad: float | np.ndarray
    rear_slip_rad: float | np.ndarray
    front_force_n: float | np.ndarray
    rear_force_n: float | np.ndarray
    front_friction_use: float | np.ndarray
    rear_friction_use: float | np.ndarray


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
        self.force = _fiala_curve(c, self.k2, self.k3, self.slide_rad, self.mu_fz)


def _fiala_curve(c: float, k2: float, k3: float, slide_rad: float, mu_fz: float) -> Callable[[float], float]:
    """The lateral force [N] of a slip angle [rad] on one Fiala curve (its constants held in the closure:
    no attribute look-ups in the plant's 8 evaluations a tick)."""

    def force(alpha: float) -> float:
        if abs(alpha) >= slide_rad:
            return -math.copysign(mu_fz, alpha)
        z = math.tan(alpha)
        return (-c + k2 * abs(z) - k3 * z * z) * z

    return force


def _fiala_forces(axle: FialaAxle, alpha: np.ndarray) -> np.ndarray:
    """:meth:`FialaAxle.force` of slip angles of shape (N,), element by element the same: ``math.tan`` as the
    plant (numpy's tan may differ in the last bit), and only where the axle grips (``tan`` of a sliding or
    infinite slip is never taken; a NaN slip gives a NaN force)."""
    slide = axle.slide_rad
    z = np.array([math.tan(a) if not abs(a) >= slide else 0.0 for a in alpha.tolist()])
    grip = (-axle.c + axle.k2 * np.abs(z) - axle.k3 * z * z) * z
    return np.where(np.abs(alpha) >= slide, -np.copysign(axle.mu_fz, alpha), grip)


class Tyres:
    """The tyre model of one vehicle on one road: ``p.tyre`` (linear | fiala) and friction ``mu``."""

    def __init__(self, p: VehicleParams, mu: float):
        self.params, self.mu = p, mu
        self.fiala = p.tyre == "fiala"
        self.fz_front_n = p.mass_kg * G_MPS2 * p.lr_m / p.wheelbase_m
        self.fz_rear_n = p.mass_kg * G_MPS2 * p.lf_m / p.wheelbase_m
        self.front = FialaAxle(p.cf_n_per_rad, self.fz_front_n, mu)
        self.rear = FialaAxle(p.cr_n_per_rad, self.fz_rear_n, mu)
        self.derivatives = self._lateral_dynamics()  # (beta, r, v, delta) -> (beta', r') [rad/s, rad/s^2]

    def slips(self, beta: np.ndarray, r: np.ndarray, v: np.ndarray, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(alpha_f, alpha_r) [rad], shape (N,) each, of states and steers of shape (N,); 0 at rest."""
        p = self.params
        moving = ~(v < MIN_SLIP_SPEED_MPS)  # as the plant's test: a NaN speed gives NaN slips, not 0
        with np.errstate(divide="ignore", invalid="ignore"):  # v = 0 only where not moving
            return np.where(moving, beta + p.lf_m * r / v - delta, 0.0), np.where(moving, beta - p.lr_m * r / v, 0.0)

    def forces(self, alpha_f: np.ndarray, alpha_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Fy_f, Fy_r) [N] at the slip angles, shape (N,) each."""
        if not self.fiala:
            return -self.params.cf_n_per_rad * alpha_f, -self.params.cr_n_per_rad * alpha_r
        return _fiala_forces(self.front, alpha_f), _fiala_forces(self.rear, alpha_r)

    def axles_of(self, beta: np.ndarray, r: np.ndarray, v: np.ndarray, delta: np.ndarray) -> AxleState:
        """Both axles at states and steers of shape (N,), for the record: each field of shape (N,).

        Element by element the arithmetic of the plant's lateral dynamics, to the last bit (at the recorded
        states; the plant itself evaluates them at its RK4 stages)."""
        af, ar = self.slips(beta, r, v, delta)
        ff, fr = self.forces(af, ar)
        use_f, use_r = np.abs(ff) / (self.mu * self.fz_front_n), np.abs(fr) / (self.mu * self.fz_rear_n)
        return AxleState(af, ar, ff, fr, use_f, use_r)

    def axles(self, beta: float, r: float, v: float, delta: float) -> AxleState:
        """Both axles at one state and steer (floats)."""
        one = self.axles_of(*(np.array([x], float) for x in (beta, r, v, delta)))
        return AxleState(*(float(x[0]) for x in one))

    # fmt: off
    @cython.locals(lf=cython.double, lr=cython.double, m=cython.double, iz=cython.double, cf=cython.double,
                   cr=cython.double, fs=cython.double, fk2=cython.double, fk3=cython.double, fmax=cython.double,
                   rs=cython.double, rk2=cython.double, rk3=cython.double, rmax=cython.double)
    # fmt: on
    def _lateral_dynamics(self) -> Callable[[float, float, float, float], tuple[float, float]]:
        """(beta, r, v, delta) -> (beta', r') of the lateral dynamics at constant speed [rad/s, rad/s^2]: the
        plant calls it four times a tick, so :meth:`slips`, :meth:`forces` and the Fiala curves are written
        out and the constants are held in the closure (the same arithmetic as :class:`FialaAxle`). The
        ``cython.locals`` make them C doubles where setup.py compiles the module (the same IEEE arithmetic
        in the same order: bit-identical; plain Python ignores them)."""
        p = self.params
        lf, lr, m, iz = p.lf_m, p.lr_m, p.mass_kg, p.yaw_inertia_kgm2
        cf, cr = p.cf_n_per_rad, p.cr_n_per_rad
        if not self.fiala:

            # fmt: off
            @cython.locals(beta=cython.double, r=cython.double, v=cython.double, delta=cython.double)
            # fmt: on
            def linear(beta: float, r: float, v: float, delta: float) -> tuple[float, float]:
                if v < MIN_SLIP_SPEED_MPS:
                    af = ar = 0.0
                else:
                    af, ar = beta + lf * r / v - delta, beta - lr * r / v
                ff, fr = -cf * af, -cr * ar
                return (ff + fr) / (m * v) - r, (lf * ff - lr * fr) / iz

            return linear
        fs, fk2, fk3, fmax = self.front.slide_rad, self.front.k2, self.front.k3, self.front.mu_fz
        rs, rk2, rk3, rmax = self.rear.slide_rad, self.rear.k2, self.rear.k3, self.rear.mu_fz

        # fmt: off
        @cython.locals(beta=cython.double, r=cython.double, v=cython.double, delta=cython.double,
                       ff=cython.double, fr=cython.double, z=cython.double)
        # fmt: on
        def fiala(beta: float, r: float, v: float, delta: float) -> tuple[float, float]:
            if v < MIN_SLIP_SPEED_MPS:
                af = ar = 0.0
            else:
                af, ar = beta + lf * r / v - delta, beta - lr * r / v
            if abs(af) >= fs:
                ff = -copysign(fmax, af)
            else:
                z = tan(af)
                ff = (-cf + fk2 * abs(z) - fk3 * z * z) * z
            if abs(ar) >= rs:
                fr = -copysign(rmax, ar)
            else:
                z = tan(ar)
                fr = (-cr + rk2 * abs(z) - rk3 * z * z) * z
            return (ff + fr) / (m * v) - r, (lf * ff - lr * fr) / iz

        return fiala
