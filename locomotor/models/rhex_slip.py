"""Clock-driven 3DoF SLIP for RHex (AKH-clock sec. 2.1), dimensionless.

Stance and flight are those of :mod:`locomotor.models.slip_pitch` (AKH-clock
sec. 1.3.1: rigid body with a massless spring leg whose hip coincides with
the COM, d = 0; the parameter ``d`` is kept, default 0, as an extension, but
AKH-clock Table 1 assumes d = 0).  The stance potential is AKH-clock eq. 15,

    V = gamma/2 (zeta - 1)^2 (1 + c_tt theta^2 + c_tp theta psi + c_pp psi^2),

which satisfies P1-P3; the default c_tt = c_tp/2 = c_pp = 0.1 is the
"physical" single-leg form gamma/2 (zeta - 1)^2 (1 + c (theta + psi)^2) quoted
there (a torsional spring between body and leg), and J = 0.75 is roughly
RHex's I / (m eta_0^2) (7 kg, 0.53 m body, 0.175 m leg: Saranli et al. 2001).

The leg law (AKH-clock eq. 7-13).  The RHex clock (eq. 7, reconstructed from
the garbled print, see :mod:`locomotor.analysis.closed_forms`): each tripod's
body-frame reference angle advances by 2 pi per period t_c, slowly (omega_s =
phi_s / t_s) through the sweep phi_s centred on the offset phi_o, fast
(omega_f = (2 pi - phi_s)/(t_c - t_s)) through the rest; the right tripod is
the left one delayed by t_c/2.  The bipedal construction (eq. 8-12) reduces to
one leg: at liftoff the stance (left) leg's body-frame angle arccos(z0) +
theta0 (eq. 8: phi_B = phi + theta; arccos of the hip height when d > 0) fixes
the clock time t_LO = phi_L^{-1}(.) (eq. 10-11, the clock is enslaved to the
stance leg during stance); in flight the flight (right) leg follows the clock,

    phi(tau, x0) = phi_R(t_LO + tau) - theta(tau)        (eq. 12-13),

and touchdown is z + d cos(theta) = cos(phi) with phi in (3 pi/2, 2 pi).  The
clock regions (Fig. 2) of the liftoff and touchdown clock times, 1: [0, t_s/2],
2: [t_s/2, (t_c - t_s)/2], 3: [(t_c - t_s)/2, t_c/2], are given by
:func:`locomotor.analysis.closed_forms.clock_region`.

Parameter ranges: R1 of AKH-clock (t_s < t_c / 2, substantial flight) is
required by the region construction and checked by the factory.

Section ``liftoff``: (z, theta, zdot, thetadot) just after liftoff, energy E.
"""
from __future__ import annotations

import math

from ..model import Helper, Model, ModelError, Param
from .slip_akh import akh_in_touchdown_quadrant
from .slip_pitch import (
    PITCH_SYMMETRIC_ORBIT,
    COMMON_PARAMS, with_defaults, liftoff_section, pitch_drawing, pitch_modes, pitch_stance_rhs,
    pitch_touchdown_state,
)

__all__ = ["rhex_slip", "rhex_clock_g", "rhex_clock_g_inv", "rhex_leg_angle"]


def rhex_clock_g(t, t_c, t_s, phi_s):
    """Clock angle relative to phi_o at clock time t (0 = centre of the slow phase)."""
    ws = phi_s / t_s
    wf = (2.0 * math.pi - phi_s) / (t_c - t_s)
    n = math.floor((t + 0.5 * t_c) / t_c)
    r = t - n * t_c
    if abs(r) <= 0.5 * t_s:
        g0 = ws * r
    elif r > 0.0:
        g0 = 0.5 * phi_s + wf * (r - 0.5 * t_s)
    else:
        g0 = -(0.5 * phi_s + wf * (-r - 0.5 * t_s))
    return 2.0 * math.pi * n + g0


def rhex_clock_g_inv(a, t_c, t_s, phi_s):
    """Inverse of rhex_clock_g on the branch a in [-pi, pi) (+ 2 pi n)."""
    ws = phi_s / t_s
    wf = (2.0 * math.pi - phi_s) / (t_c - t_s)
    n = math.floor((a + math.pi) / (2.0 * math.pi))
    r = a - 2.0 * math.pi * n
    if abs(r) <= 0.5 * phi_s:
        t0 = r / ws
    elif r > 0.0:
        t0 = 0.5 * t_s + (r - 0.5 * phi_s) / wf
    else:
        t0 = -(0.5 * t_s + (-r - 0.5 * phi_s) / wf)
    return n * t_c + t0


def rhex_leg_angle(tau, xe, theta, p):
    """Inertial flight-leg angle phi(tau, x0) of eq. 12-13.

    p = (gamma, J, d, c_tt, c_tp, c_pp, t_c, t_s, phi_s, phi_o); xe the flight
    state at liftoff, theta the current pitch."""
    d = p.d
    t_c = p.t_c
    t_s = p.t_s
    phi_s = p.phi_s
    phi_o = p.phi_o
    c = xe.z + d * math.cos(xe.theta)
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    a = math.acos(c) + xe.theta
    t_lo = rhex_clock_g_inv(a - phi_o, t_c, t_s, phi_s)
    return phi_o + rhex_clock_g(t_lo + tau - 0.5 * t_c, t_c, t_s, phi_s) - theta


def rhex_td(x, xe, tau, p):
    phi = rhex_leg_angle(tau, xe, x.theta, p)
    return x.z + p.d * math.cos(x.theta) - math.cos(phi)


def rhex_td_when(x, xe, tau, p):
    return akh_in_touchdown_quadrant(rhex_leg_angle(tau, xe, x.theta, p))


def rhex_step(xe, p):
    wf = (2.0 * math.pi - p.phi_s) / (p.t_c - p.t_s)
    return min(0.02, 0.02 / (wf + abs(xe.thetadot) + 1e-12))


def rhex_flight_leg_angle(x, entry, tau, p):
    """The clock's inertial flight-leg angle (eq. 12-13) at the current pitch."""
    return rhex_leg_angle(tau, entry, x.theta, p)


def rhex_slip(**defaults) -> Model:
    """The AKH-clock RHex SLIP; ``defaults`` override parameter defaults."""
    params = COMMON_PARAMS[:3] + (
        Param("c_tt", 0.1, "", -math.inf, math.inf, doc="AKH-clock eq. 15 coefficient of theta^2"),
        Param("c_tp", 0.2, "", -math.inf, math.inf, doc="AKH-clock eq. 15 coefficient of theta psi"),
        Param("c_pp", 0.1, "", -math.inf, math.inf, doc="AKH-clock eq. 15 coefficient of psi^2"),
        Param("t_c", 2.0, "", 0.0, math.inf, doc="clock period (dimensionless)"),
        Param("t_s", 0.6, "", 0.0, math.inf, doc="slow-phase duration (dimensionless), t_s < t_c/2 (R1)"),
        Param("phi_s", 1.0, "rad", 0.0, 2 * math.pi, doc="slow-phase sweep angle"),
        Param("phi_o", -0.1, "rad", -math.pi, math.pi, doc="leg offset angle (centre of the sweep)"),
    )
    params = with_defaults(params, defaults, "rhex_slip")
    byname = {q.name: q.default for q in params}
    if not byname["t_s"] < 0.5 * byname["t_c"]:
        raise ModelError(f"rhex_slip needs t_s < t_c / 2 (AKH-clock R1); got t_s = {byname['t_s']}, "
                         f"t_c = {byname['t_c']}")
    flight, stance = pitch_modes(rhex_td, rhex_td_when, rhex_step,
                                 td_doc="AKH-clock eq. 1 with the clock leg law eq. 12-13")
    return Model(
        name="rhex-slip",
        params=params,
        modes=(flight, stance),
        sections=(liftoff_section(),),
        initial_mode="flight",
        x0={"y": 0.4, "z": 0.92, "theta": 0.0, "ydot": 1.5, "zdot": 0.1, "thetadot": 0.0},
        helpers=(akh_in_touchdown_quadrant, Helper(pitch_stance_rhs, x="stance", dx="stance"),
                 Helper(pitch_touchdown_state, x="flight", xn="stance"),
                 rhex_clock_g, rhex_clock_g_inv, Helper(rhex_leg_angle, xe="flight")),
        doc=__doc__,
        symmetric_orbit=PITCH_SYMMETRIC_ORBIT,   # the slip-pitch stance and flight
        drawing=pitch_drawing(rhex_flight_leg_angle),
    )
