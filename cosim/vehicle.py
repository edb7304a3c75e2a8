"""Linear single-track (bicycle) model of the ego vehicle, paper eq. (1) and (4).

State ``s = (beta, r, x, y, psi)``: side-slip angle [rad], yaw rate [rad/s], centre-of-gravity
position [m] in SUMO network coordinates, yaw angle [rad] (mathematical: 0 = east, counter-clockwise).
Input: front steer angle ``delta`` [rad]. Speed ``v`` [m/s] is constant along a run (paper section 2).

    beta' = A11 beta + A12 r + B1 delta
    r'    = A21 beta + A22 r + B2 delta
    x'    = v cos(beta + psi),  y' = v sin(beta + psi),  psi' = r

    A11 = -(Cf + Cr)/(m v)        A12 = -1 + (Cr lr - Cf lf)/(m v^2)
    A21 = (Cr lr - Cf lf)/Iz      A22 = -(Cf lf^2 + Cr lr^2)/(Iz v)
    B1  = Cf/(m v)                B2  = Cf lf/Iz

Cf and Cr are whole-axle cornering stiffnesses (:class:`cosim.config.VehicleParams`). Beyond the
paper, :class:`VariableSpeed` makes the speed a state with the acceleration as a second input, and switches to the
kinematic single-track model near standstill. :class:`ConstantSpeed` and :class:`VariableSpeed` are the
two plants a controller kind plugs into the tick loop.
"""

from __future__ import annotations

from collections.abc import Callable
from math import inf, nan
from typing import NamedTuple

import cython
from cython.cimports.libc.math import atan, cos, sin, sqrt, tan  # libm's, called from C where compiled

from cosim.config import VehicleParams
from cosim.tuples import new_tuple
from cosim.tyres import Tyres


class Coefficients(NamedTuple):
    """The A and B entries of eq. (4) at one speed."""

    a11: float  # [1/s]
    a12: float  # [-]
    a21: float  # [1/s^2]
    a22: float  # [1/s]
    b1: float  # [1/s]
    b2: float  # [1/s^2]


def coefficients(p: VehicleParams, v_mps: float) -> Coefficients:
    """A11..B2 of eq. (4) at speed ``v_mps`` > 0."""
    return CoefficientsAtSpeed(p)(v_mps)


@cython.cclass
class CoefficientsAtSpeed:
    """A11..B2 of eq. (4) as a function of speed, the parts that do not depend on it computed once (the
    braking controller's plant evaluates them every tick). Where compiled, an extension type on C doubles."""

    m = cython.declare(cython.double, visibility="readonly")  # [kg]
    iz = cython.declare(cython.double, visibility="readonly")  # [kg m^2]
    cf = cython.declare(cython.double, visibility="readonly")  # [N/rad]
    a11_num = cython.declare(cython.double, visibility="readonly")  # a11 = a11_num / (m v)
    a12_num = cython.declare(cython.double, visibility="readonly")  # a12 = -1 + a12_num / (m v^2)
    a22_num = cython.declare(cython.double, visibility="readonly")  # a22 = a22_num / (Iz v)
    a21 = cython.declare(cython.double, visibility="readonly")
    b2 = cython.declare(cython.double, visibility="readonly")

    def __init__(self, p: VehicleParams):
        m, iz, lf, lr, cf, cr = p.mass_kg, p.yaw_inertia_kgm2, p.lf_m, p.lr_m, p.cf_n_per_rad, p.cr_n_per_rad
        self.m, self.iz, self.cf = m, iz, cf
        self.a11_num = -(cf + cr)
        self.a12_num = cr * lr - cf * lf
        self.a22_num = -(cf * lf * lf + cr * lr * lr)
        self.a21 = (cr * lr - cf * lf) / iz
        self.b2 = cf * lf / iz

    def __call__(self, v_mps: float) -> Coefficients:
        return self.at(v_mps)

    @cython.ccall
    @cython.locals(v_mps=cython.double, m=cython.double, v=cython.double)
    def at(self, v_mps: float) -> Coefficients:
        """The coefficients at speed ``v_mps`` > 0 (a C call from the plant where compiled)."""
        if v_mps <= 0.0:
            raise ValueError(f"single-track coefficients need v > 0, got {v_mps}")
        m, v = self.m, v_mps
        return new_tuple(Coefficients, (
            self.a11_num / (m * v),  # a11
            -1.0 + self.a12_num / (m * v * v),  # a12
            self.a21,  # a21
            self.a22_num / (self.iz * v),  # a22
            self.cf / (m * v),  # b1
            self.b2,  # b2
        ))  # fmt: skip


class State(NamedTuple):
    """Ego state of eq. (4)."""

    beta: float  # side-slip angle [rad]
    r: float  # yaw rate [rad/s]
    x: float  # CG east [m]
    y: float  # CG north [m]
    psi: float  # yaw [rad]


# fmt: off
@cython.locals(delta=cython.double, v=cython.double, dt=cython.double, a11=cython.double, a12=cython.double,
               a21=cython.double, a22=cython.double, b1=cython.double, b2=cython.double, beta=cython.double,
               r=cython.double, x=cython.double, y=cython.double, psi=cython.double)
# fmt: on
def rk4_step(s: State, delta: float, c: Coefficients, v: float, dt: float) -> State:
    """One classical Runge-Kutta step of length ``dt`` [s] of eq. (4), steer held over the step.

    Written out by hand (it runs every tick): beta and r are linear and do not depend on position, so
    each stage evaluates them directly; x, y, psi follow from the stage's beta, r and psi.
    """
    a11, a12, a21, a22, b1, b2 = c
    beta, r, x, y, psi = s
    h = 0.5 * dt
    u1, u2 = b1 * delta, b2 * delta
    # stage 1
    db1 = a11 * beta + a12 * r + u1
    dr1 = a21 * beta + a22 * r + u2
    th = beta + psi
    dx1, dy1, dp1 = v * cos(th), v * sin(th), r
    # stage 2
    be, re, pe = beta + h * db1, r + h * dr1, psi + h * dp1
    db2 = a11 * be + a12 * re + u1
    dr2 = a21 * be + a22 * re + u2
    th = be + pe
    dx2, dy2, dp2 = v * cos(th), v * sin(th), re
    # stage 3
    be, re, pe = beta + h * db2, r + h * dr2, psi + h * dp2
    db3 = a11 * be + a12 * re + u1
    dr3 = a21 * be + a22 * re + u2
    th = be + pe
    dx3, dy3, dp3 = v * cos(th), v * sin(th), re
    # stage 4
    be, re, pe = beta + dt * db3, r + dt * dr3, psi + dt * dp3
    db4 = a11 * be + a12 * re + u1
    dr4 = a21 * be + a22 * re + u2
    th = be + pe
    dx4, dy4, dp4 = v * cos(th), v * sin(th), re
    w = dt / 6.0
    return new_tuple(State, (
        beta + w * (db1 + 2.0 * db2 + 2.0 * db3 + db4),
        r + w * (dr1 + 2.0 * dr2 + 2.0 * dr3 + dr4),
        x + w * (dx1 + 2.0 * dx2 + 2.0 * dx3 + dx4),
        y + w * (dy1 + 2.0 * dy2 + 2.0 * dy3 + dy4),
        psi + w * (dp1 + 2.0 * dp2 + 2.0 * dp3 + dp4),
    ))


# fmt: off
@cython.locals(delta=cython.double, v=cython.double, dt=cython.double, beta=cython.double, r=cython.double,
               x=cython.double, y=cython.double, psi=cython.double, db1=cython.double, dr1=cython.double,
               db2=cython.double, dr2=cython.double, db3=cython.double, dr3=cython.double, db4=cython.double,
               dr4=cython.double)
# fmt: on
def tyre_rk4_step(tyres: Tyres, s: State, delta: float, v: float, dt: float) -> State:
    """:func:`rk4_step` with the tyre model's axle forces in place of eq. (4)'s linear lateral dynamics.

    Written out by hand for the same reason: it runs every tick.
    """
    lat = tyres.derivatives
    beta, r, x, y, psi = s
    h = 0.5 * dt
    db1, dr1 = lat(beta, r, v, delta)
    th = beta + psi
    dx1, dy1, dp1 = v * cos(th), v * sin(th), r
    be, re, pe = beta + h * db1, r + h * dr1, psi + h * dp1
    db2, dr2 = lat(be, re, v, delta)
    th = be + pe
    dx2, dy2, dp2 = v * cos(th), v * sin(th), re
    be, re, pe = beta + h * db2, r + h * dr2, psi + h * dp2
    db3, dr3 = lat(be, re, v, delta)
    th = be + pe
    dx3, dy3, dp3 = v * cos(th), v * sin(th), re
    be, re, pe = beta + dt * db3, r + dt * dr3, psi + dt * dp3
    db4, dr4 = lat(be, re, v, delta)
    th = be + pe
    dx4, dy4, dp4 = v * cos(th), v * sin(th), re
    w = dt / 6.0
    return new_tuple(State, (
        beta + w * (db1 + 2.0 * db2 + 2.0 * db3 + db4),
        r + w * (dr1 + 2.0 * dr2 + 2.0 * dr3 + dr4),
        x + w * (dx1 + 2.0 * dx2 + 2.0 * dx3 + dx4),
        y + w * (dy1 + 2.0 * dy2 + 2.0 * dy3 + dy4),
        psi + w * (dp1 + 2.0 * dp2 + 2.0 * dp3 + dp4),
    ))


# --- beyond the paper: speed as a state, acceleration as an input ----------------------------------


class Rates(NamedTuple):
    """Heading rate of the velocity, ``theta' = thf + thd delta + tha accel`` [rad/s]."""

    thf: float  # drift [rad/s]
    thd: float  # per rad of steer [1/s]
    tha: float  # per m/s^2 of acceleration [s/m]


@cython.locals(v=cython.double, st=tuple, co=tuple, beta=cython.double, r=cython.double, a11=cython.double,
               a12=cython.double, b1=cython.double)  # fmt: skip
def rates(s: State, c: Coefficients, v: float, p: VehicleParams, kinematic: bool) -> Rates:
    """``theta'`` of the single-track model (eq. 4, plus ``-beta a / v`` when the speed changes).

    With a varying speed, ``beta = atan(v_y / v_x)`` gains ``-beta v'/v`` in its derivative. In the
    kinematic model (low speed) ``theta' = v delta / L`` (beta and r follow the steer, see :func:`kinematic_step`).
    """
    if kinematic:
        return kinematic_rates(p, v)
    st, co = cython.cast(tuple, s), cython.cast(tuple, c)  # by position: State (beta, r, ...), Coefficients
    beta, r, a11, a12, b1 = st[0], st[1], co[0], co[1], co[4]
    return new_tuple(Rates, (a11 * beta + (a12 + 1.0) * r, b1, -beta / v))


class YawRates(NamedTuple):
    """Yaw acceleration of the design model, ``r' = rf + rd delta`` [rad/s^2] (eq. 4's second row)."""

    rf: float  # drift [rad/s^2]
    rd: float  # per rad of steer [1/s^2]


def yaw_rates(s: State, c: Coefficients, kinematic: bool) -> YawRates:
    """``r' = A21 beta + A22 r + B2 delta``; 0 in the kinematic model, where ``r`` follows the steer
    algebraically (the disc barriers of :mod:`cosim.discs` then see no yaw acceleration)."""
    if kinematic:
        return YawRates(0.0, 0.0)
    return YawRates(c.a21 * s.beta + c.a22 * s.r, c.b2)


def kinematic_rates(p: VehicleParams, v: float) -> Rates:
    """``theta' = v delta / L`` of the kinematic single-track model (wheelbase ``L``)."""
    return Rates(0.0, v / p.wheelbase_m, 0.0)


def kinematic_slip(p: VehicleParams, v: float, delta: float) -> tuple[float, float]:
    """(beta, r) of the kinematic single-track model.

    ``beta = atan(lr tan(delta) / L)``, ``r = v cos(beta) tan(delta) / L`` with wheelbase ``L``.
    """
    b = atan(p.lr_m * tan(delta) / p.wheelbase_m)
    return b, v * cos(b) * tan(delta) / p.wheelbase_m


@cython.locals(v=cython.double, accel=cython.double, dt=cython.double, v_kinematic=cython.double)
def integrates_kinematic(v: float, accel: float, dt: float, v_kinematic: float) -> bool:
    """Whether a variable-speed step runs the kinematic model: below ``v_kinematic``, or ending near standstill."""
    return v < v_kinematic or v + accel * dt < 0.5 * v_kinematic


def kinematic_step(p: VehicleParams, s: State, v: float, delta: float, accel: float, dt: float) -> tuple[State, float]:
    """One step of the kinematic single-track model: beta and r follow the steer (:func:`kinematic_slip`).

    Position and yaw are integrated at the step's exact mean speed; the speed never goes below 0.
    """
    ve = max(v + accel * dt, 0.0)
    vm = 0.5 * (v + ve)  # the exact mean speed of the step (constant acceleration)
    b, r = kinematic_slip(p, vm, delta)
    psi = s.psi + r * dt
    th = s.psi + 0.5 * r * dt + b
    b_end, r_end = kinematic_slip(p, ve, delta)
    return State(b_end, r_end, s.x + vm * dt * cos(th), s.y + vm * dt * sin(th), psi), ve


Lateral = Callable[[float, float, float, float], tuple[float, float]]  # (beta, r, v, delta) -> (beta', r'), constant v


@cython.cfunc
@cython.returns(tuple[cython.double, cython.double])  # a C struct where compiled, no Python tuple
@cython.locals(b=cython.double, r=cython.double, v=cython.double, delta=cython.double, c=tuple,
               a11=cython.double, a12=cython.double, a21=cython.double, a22=cython.double, b1=cython.double,
               b2=cython.double)  # fmt: skip
def _lateral_rates(lateral: Lateral | Coefficients, b: float, r: float, v: float, delta: float):
    """(beta', r') at speed ``v`` and steer ``delta``: eq. (4) written out where ``lateral`` is its
    coefficients (linear tyres: no call, C doubles where compiled), else ``lateral``'s (the tyre model's)."""
    if type(lateral) is not Coefficients:
        return lateral(b, r, v, delta)
    c = cython.cast(tuple, lateral)  # by position (tuple's own indexing where compiled)
    a11, a12, a21, a22, b1, b2 = c[0], c[1], c[2], c[3], c[4], c[5]
    return a11 * b + a12 * r + b1 * delta, a21 * b + a22 * r + b2 * delta


# fmt: off
@cython.locals(v=cython.double, delta=cython.double, accel=cython.double, dt=cython.double, b0=cython.double,
               r0=cython.double, x0=cython.double, y0=cython.double, p0=cython.double, db=cython.double,
               dr1=cython.double, dr2=cython.double, dr3=cython.double, dr4=cython.double)
# fmt: on
def dynamic_step(
    lateral: Lateral | Coefficients, s: State, v: float, delta: float, accel: float, dt: float
) -> tuple[State, float]:
    """One RK4 step with speed a state: (beta', r') at steer ``delta`` from ``lateral``, the tyre model's
    derivatives or eq. (4)'s coefficients (:func:`_lateral_rates`); ``beta`` gains ``-beta a / v``.
    Written out by hand (it runs every tick); the speed is linear in time.

    Braking to a stop within the step integrates only up to the stopping time; the speed never goes
    below 0 (the vehicle stops, it does not reverse).
    """
    dt_eff = min(dt, v / -accel) if accel < 0.0 else dt
    b0, r0, x0, y0, p0 = s
    h = 0.5 * dt_eff
    v_mid = v + h * accel
    # stage 1
    db, dr1 = _lateral_rates(lateral, b0, r0, v, delta)
    db1 = db - b0 * accel / v
    th = b0 + p0
    dx1, dy1, dp1 = v * cos(th), v * sin(th), r0
    # stage 2
    be, re, pe = b0 + h * db1, r0 + h * dr1, p0 + h * dp1
    db, dr2 = _lateral_rates(lateral, be, re, v_mid, delta)
    db2 = db - be * accel / v_mid
    th = be + pe
    dx2, dy2, dp2 = v_mid * cos(th), v_mid * sin(th), re
    # stage 3
    be, re, pe = b0 + h * db2, r0 + h * dr2, p0 + h * dp2
    db, dr3 = _lateral_rates(lateral, be, re, v_mid, delta)
    db3 = db - be * accel / v_mid
    th = be + pe
    dx3, dy3, dp3 = v_mid * cos(th), v_mid * sin(th), re
    # stage 4
    be, re, pe = b0 + dt_eff * db3, r0 + dt_eff * dr3, p0 + dt_eff * dp3
    v_end = max(v + dt_eff * accel, 1e-9)
    db, dr4 = _lateral_rates(lateral, be, re, v_end, delta)
    db4 = db - be * accel / v_end
    th = be + pe
    dx4, dy4, dp4 = v_end * cos(th), v_end * sin(th), re
    w = dt_eff / 6.0
    return new_tuple(State, (
        b0 + w * (db1 + 2 * db2 + 2 * db3 + db4),
        r0 + w * (dr1 + 2 * dr2 + 2 * dr3 + dr4),
        x0 + w * (dx1 + 2 * dx2 + 2 * dx3 + dx4),
        y0 + w * (dy1 + 2 * dy2 + 2 * dy3 + dy4),
        p0 + w * (dp1 + 2 * dp2 + 2 * dp3 + dp4),
    )), max(v + w * (accel + 2 * accel + 2 * accel + accel), 0.0)


def lateral_accel(rt: Rates, v: float, delta: float, accel: float) -> float:
    """``a_y = v (beta' + r) = v theta'`` [m/s^2], linear in steer and acceleration."""
    return v * (rt.thf + rt.thd * delta + rt.tha * accel)


class PlantState(NamedTuple):
    """The plant at one tick: what its step produced, and which model produced it."""

    state: State
    speed_mps: float
    kinematic: bool  # the kinematic single-track model produced this state


def critical_speed_mps(p: VehicleParams) -> float:
    """The speed [m/s] above which eq. (4)'s linear model of an oversteering car (``lf cf > lr cr``) is
    unstable, ``sqrt(L^2 cf cr / (m (lf cf - lr cr)))`` (where its state matrix's determinant changes
    sign); ``inf`` for a neutral or understeering car, stable at every speed."""
    over = p.lf_m * p.cf_n_per_rad - p.lr_m * p.cr_n_per_rad
    if over <= 0.0:
        return inf
    wheelbase = p.lf_m + p.lr_m
    return sqrt(wheelbase * wheelbase * p.cf_n_per_rad * p.cr_n_per_rad / (p.mass_kg * over))


class ConstantSpeed:
    """The paper's plant: the single-track model at the constant speed ``speed_mps``, RK4, steer the only
    input; eq. (4) with linear tyres, the tyre model's forces otherwise (:mod:`cosim.tyres`)."""

    accel_input = False

    def __init__(self, p: VehicleParams, speed_mps: float, tyres: Tyres):
        self.params, self.tyres = p, tyres
        self.coefficients = coefficients(p, speed_mps)

    def rates(self, s: State, v: float) -> Rates:
        """``theta'`` of the model the controller designs with: the paper's linear one."""
        return rates(s, self.coefficients, v, self.params, False)

    def yaw_rates(self, s: State, v: float) -> YawRates:
        """``r'`` of the model the controller designs with."""
        return yaw_rates(s, self.coefficients, False)

    def step(self, s: State, v: float, steer: float, accel: float, dt: float) -> PlantState:
        if self.tyres.fiala:
            return new_tuple(PlantState, (tyre_rk4_step(self.tyres, s, steer, v, dt), v, False))
        return new_tuple(PlantState, (rk4_step(s, steer, self.coefficients, v, dt), v, False))


@cython.cclass
class VariableSpeed:
    """Beyond the paper: speed a state, acceleration an input, the kinematic model below ``v_kinematic``.

    The controller designs with the linear model, its coefficients evaluated at each tick's speed;
    ``rates`` and ``step`` of one tick share them (``_at_v``, the last speed asked for, and ``_at``, its
    coefficients). The plant integrates the tyre model's forces (:mod:`cosim.tyres`). Where compiled, an
    extension type (its attributes read-only).
    """

    accel_input = True

    params = cython.declare(object, visibility="readonly")
    tyres = cython.declare(object, visibility="readonly")
    v_kinematic_mps = cython.declare(cython.double, visibility="readonly")
    _fiala = cython.declare(cython.bint)
    _at_v = cython.declare(cython.double)
    _at = cython.declare(object)
    _model = cython.declare(CoefficientsAtSpeed)

    def __init__(self, p: VehicleParams, v_kinematic_mps: float, tyres: Tyres):
        self.params, self.tyres = p, tyres
        self.v_kinematic_mps = v_kinematic_mps
        self._fiala = tyres.fiala
        self._at_v, self._at = nan, None  # none computed yet (_at is None)
        self._model = CoefficientsAtSpeed(p)

    @cython.cfunc
    @cython.locals(v=cython.double)
    def _coefficients(self, v: float) -> Coefficients:
        if self._at is None or self._at_v != v:
            self._at_v, self._at = v, self._model.at(v)
        return self._at

    @cython.locals(v=cython.double)
    def rates(self, s: State, v: float) -> Rates:
        """``theta'`` of the model the controller designs with: kinematic below ``v_kinematic``."""
        if v < self.v_kinematic_mps:
            return kinematic_rates(self.params, v)
        return rates(s, self._coefficients(v), v, self.params, False)

    @cython.locals(v=cython.double)
    def yaw_rates(self, s: State, v: float) -> YawRates:
        """``r'`` of the model the controller designs with: none below ``v_kinematic``."""
        if v < self.v_kinematic_mps:
            return YawRates(0.0, 0.0)
        return yaw_rates(s, self._coefficients(v), False)

    @cython.locals(v=cython.double, steer=cython.double, accel=cython.double, dt=cython.double)
    def step(self, s: State, v: float, steer: float, accel: float, dt: float) -> PlantState:
        """One step of ``dt`` [s]: the dynamic model (:func:`dynamic_step`) at or above ``v_kinematic``, the
        kinematic one (:func:`kinematic_step`) below it or when the step ends near standstill."""
        if integrates_kinematic(v, accel, dt, self.v_kinematic_mps):
            nxt, ve = kinematic_step(self.params, s, v, steer, accel, dt)
            return new_tuple(PlantState, (nxt, ve, True))
        nxt, ve = dynamic_step(self.tyres.derivatives if self._fiala else self._coefficients(v), s, v, steer, accel, dt)
        return new_tuple(PlantState, (nxt, ve, False))
