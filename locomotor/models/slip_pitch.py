"""SLIP with pitching dynamics and hip offset (AKH-factored sec. 3.1), dimensionless.

A rigid body (mass m, moment of inertia I) with a massless spring leg on a
frictionless hip a distance d from the centre of mass (AKH-factored Fig. 1).
Units as in AKH-factored sec. 3.1.2: length eta_0 (leg rest length), time
sqrt(eta_0 / g), energy m g eta_0; J = I / (m eta_0^2), d-tilde = d / eta_0.

Stance (AKH-factored eq. 6), x1 = (zeta, psi, theta, zetadot, psidot, thetadot):
(zeta, psi) are the polar coordinates of the COM about the foot (psi from the
vertical, positive with the COM ahead of the foot), theta the pitch angle
(counter-clockwise, nose up).  The hip sits at d (-sin theta, cos theta) from
the COM; this is what makes the spring length the printed
eta = sqrt(d^2 + zeta^2 + 2 d zeta cos(psi + theta)).  The equations follow
from L = (zetadot^2 + zeta^2 psidot^2 + J thetadot^2)/2 - zeta cos psi - V:

    zeta''  = zeta psi'^2 - cos psi - dV/dzeta
    psi''   = (sin psi - 2 zeta' psi' - dV/dpsi / zeta) / zeta
    theta'' = -dV/dtheta / J

which is eq. 6 for V = V(eta).  The stance potential is the AKH-clock eq. 15
form, satisfying P1-P3 of AKH-clock sec. 1.3.1 (gravity added separately; V
even under (psi, theta) -> (-psi, -theta); V factorised with a factor that
vanishes at liftoff and touchdown):

    V = gamma/2 (eta - 1)^2 (1 + c_tt theta^2 + c_tp theta psi + c_pp psi^2).

With c_tt = c_tp = c_pp = 0 this is the spring V(eta) of AKH-factored.  S1 =
diag(1, -1, -1, -1, 1, 1) (eq. 7).  Liftoff: h = eta^2 - 1 crossing zero from
below (sec. 3.1.1).

Flight (eq. 8), x2 = (y, z, theta, ydot, zdot, thetadot), y from the last
foothold; S2 = diag(-1, 1, -1, 1, -1, 1) (eq. 9 with the upper signs: y -> -y,
ydot -> ydot, matching S1).  Touchdown: eq. 11, h = z + d cos(theta) -
cos(phi(tau)), the hip height reaching the leg's reach with phi in
(3 pi/2, 2 pi).  Policies:

``"fixed"``
    phi = 2 pi - beta (inertial frame).
``"recirculation"``
    the eq. 15 family with the liftoff angle of the hip,
    phi = k arccos(z0 + d cos theta0) + alpha(tau - l zdot0),
    alpha(x) = alpha_A + omega x (x >= 0), 0 (x < 0).  The paper leaves the
    pitching case to AKH-clock; this is the direct generalisation (the
    liftoff leg angle is the angle of the hip seen from the old foot).

Section ``liftoff``: (z, theta, zdot, thetadot) at liftoff, energy E as the
section constant; the lifted state is a flight state with the hip at unit
distance ahead of the old foot and ydot from the energy.
"""
from __future__ import annotations

import math

import numpy as np

from ..drawing import Circle, Ground, Polygon, Spring
from ..model import Event, Helper, Mode, Model, ModelError, Param, Section, SymmetricOrbitSpec
from .slip_akh import akh_foothold, akh_in_touchdown_quadrant, akh_leg_angle

__all__ = ["slip_pitch", "pitch_stance_rhs", "pitch_potential"]

FLIGHT_STATES = ("y", "z", "theta", "ydot", "zdot", "thetadot")
STANCE_STATES = ("zeta", "psi", "theta", "zetadot", "psidot", "thetadot")


# --------------------------------------------------------------------- helpers
def pitch_potential(zeta, psi, theta, gamma, d, ctt, ctp, cpp):
    """V of AKH-clock eq. 15 with the spring length of AKH-factored eq. 6."""
    eta = math.sqrt(d * d + zeta * zeta + 2.0 * d * zeta * math.cos(psi + theta))
    w = 1.0 + ctt * theta * theta + ctp * theta * psi + cpp * psi * psi
    return 0.5 * gamma * (eta - 1.0) ** 2 * w


def pitch_mid_stance(p, E, zeta_b, thetadot_b):
    """The stance state (zeta_b, 0, 0, 0, psidot, thetadot_b) at mid-stance (on Fix(S1),
    AKH-factored eq. 7) with energy E = (zeta^2 psidot^2 + J thetadot^2) / 2 + zeta + V
    (the Lagrangian above at psi = theta = zetadot = 0, V of AKH-clock eq. 15), or None
    if E is too low."""
    V = pitch_potential(zeta_b, 0.0, 0.0, p.gamma, p.d, p.c_tt, p.c_tp, p.c_pp)
    q = 2.0 * (E - zeta_b - V) - p.J * thetadot_b ** 2
    if q <= 0.0:
        return None
    return np.array([zeta_b, 0.0, 0.0, 0.0, math.sqrt(q) / zeta_b, thetadot_b])


PITCH_SYMMETRIC_ORBIT = SymmetricOrbitSpec(pitch_mid_stance, pitch="theta", pitch_rate="thetadot",
                                           stance_params=("gamma", "J", "d", "c_tt", "c_tp", "c_pp"))


def pitch_stance_rhs(x, gamma, J, d, ctt, ctp, cpp, dx):
    """Stance vector field (module docstring) for potential pitch_potential."""
    zeta = x.zeta
    psi = x.psi
    theta = x.theta
    zd = x.zetadot
    pd = x.psidot
    cs = math.cos(psi + theta)
    sn = math.sin(psi + theta)
    eta = math.sqrt(d * d + zeta * zeta + 2.0 * d * zeta * cs)
    w = 1.0 + ctt * theta * theta + ctp * theta * psi + cpp * psi * psi
    a = gamma * (eta - 1.0) * w / eta          # dV/deta / eta
    b = 0.5 * gamma * (eta - 1.0) * (eta - 1.0)
    v_zeta = a * (zeta + d * cs)
    v_psi = -a * d * zeta * sn + b * (ctp * theta + 2.0 * cpp * psi)
    v_theta = -a * d * zeta * sn + b * (2.0 * ctt * theta + ctp * psi)
    dx.zeta = zd
    dx.psi = pd
    dx.theta = x.thetadot
    dx.zetadot = zeta * pd * pd - math.cos(psi) - v_zeta
    dx.psidot = (math.sin(psi) - 2.0 * zd * pd - v_psi / zeta) / zeta
    dx.thetadot = -v_theta / J


def pitch_touchdown_state(x, d, xn):
    """Flight (y, z, theta, ydot, zdot, thetadot) -> stance polar state, the
    foot placed where the unit leg from the hip meets the ground ahead of it."""
    theta = x.theta
    c = x.z + d * math.cos(theta)
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    Y = d * math.sin(theta) - math.sqrt(1.0 - c * c)   # COM - foot, horizontal
    Z = x.z
    zeta = math.sqrt(Y * Y + Z * Z)
    xn.zeta = zeta
    xn.psi = math.atan2(Y, Z)
    xn.theta = theta
    xn.zetadot = (Y * x.ydot + Z * x.zdot) / zeta
    xn.psidot = (Z * x.ydot - Y * x.zdot) / (zeta * zeta)
    xn.thetadot = x.thetadot


# --------------------------------------------------------------------- flight
def pitch_flight_flow(t, x, p, dx):
    dx.y = x.ydot
    dx.z = x.zdot
    dx.theta = x.thetadot
    dx.ydot = 0.0
    dx.zdot = -1.0
    dx.thetadot = 0.0


def pitch_flight_closed_form(tau, xe, p, x):
    x.y = xe.y + xe.ydot * tau
    x.z = xe.z + xe.zdot * tau - 0.5 * tau * tau
    x.theta = xe.theta + xe.thetadot * tau
    x.ydot = xe.ydot
    x.zdot = xe.zdot - tau
    x.thetadot = xe.thetadot


def pitch_step_fixed(xe, p):
    return 0.02


def pitch_step_recirculation(xe, p):
    # p = (gamma, J, d, ctt, ctp, cpp, k, l, alpha_A, omega)
    return min(0.02, 0.02 / (abs(p.omega) + abs(xe.thetadot) + 1e-12))


def pitch_td_fixed(x, xe, tau, p):
    # p = (gamma, J, d, ctt, ctp, cpp, beta)
    return x.z + p.d * math.cos(x.theta) - math.cos(p.beta)


def pitch_td_recirculation(x, xe, tau, p):
    # the hip height at liftoff plays the role of z0 in eq. 15
    phi = akh_leg_angle(tau, xe.z + p.d * math.cos(xe.theta), xe.zdot, p.k, p.l, p.alpha_A, p.omega)
    return x.z + p.d * math.cos(x.theta) - math.cos(phi)


def pitch_td_when_recirculation(x, xe, tau, p):
    phi = akh_leg_angle(tau, xe.z + p.d * math.cos(xe.theta), xe.zdot, p.k, p.l, p.alpha_A, p.omega)
    return akh_in_touchdown_quadrant(phi)


def pitch_touchdown_map(x, p, xn):
    pitch_touchdown_state(x, p.d, xn)


def pitch_apex(x, xe, tau, p):
    return x.zdot


def pitch_flight_fell(x, xe, tau, p):
    return x.z


# --------------------------------------------------------------------- stance
def pitch_stance_flow(t, x, p, dx):
    pitch_stance_rhs(x, p.gamma, p.J, p.d, p.c_tt, p.c_tp, p.c_pp, dx)


def pitch_liftoff(x, xe, tau, p):
    d = p.d
    return d * d + x.zeta * x.zeta + 2.0 * d * x.zeta * math.cos(x.psi + x.theta) - 1.0


def pitch_stance_fell(x, xe, tau, p):
    return x.zeta * math.cos(x.psi)


def pitch_liftoff_map(x, p, xn):
    zeta = x.zeta
    s = math.sin(x.psi)
    c = math.cos(x.psi)
    xn.y = zeta * s
    xn.z = zeta * c
    xn.theta = x.theta
    xn.ydot = x.zetadot * s + zeta * x.psidot * c
    xn.zdot = x.zetadot * c - zeta * x.psidot * s
    xn.thetadot = x.thetadot


# --------------------------------------------------------------------- section
def pitch_lift_liftoff(z, p, s, x):
    # z = (z, theta, zdot, thetadot) at liftoff; s = (E,); p.J = J, p.d = d
    d = p.d
    c = z[0] + d * math.cos(z[1])
    x.y = d * math.sin(z[1]) + math.sqrt(max(0.0, 1.0 - c * c))
    x.z = z[0]
    x.theta = z[1]
    x.ydot = math.sqrt(max(0.0, 2.0 * (s[0] - z[0]) - z[2] * z[2] - p.J * z[3] * z[3]))
    x.zdot = z[2]
    x.thetadot = z[3]


def pitch_reduce_liftoff(x, p, s, z):
    z[0] = x.z
    z[1] = x.theta
    z[2] = x.zdot
    z[3] = x.thetadot


def _check_pitch_liftoff(z, params, fixed):
    # z, params, fixed: mappings by name (the ReturnMap convention)
    zz, th, zd, thd = (float(z[c]) for c in ("z", "theta", "zdot", "thetadot"))
    J, d = float(params["J"]), float(params["d"])
    E = float(fixed["E"])
    c = zz + d * math.cos(th)
    if not (-1.0 < c < 1.0):
        raise ModelError(f"hip height z + d cos(theta) = {c} must lie in (-1, 1) at liftoff")
    if 2.0 * (E - zz) - zd * zd - J * thd * thd <= 0.0:
        raise ModelError(f"state {tuple(z)} has no positive forward speed at energy E = {E}")


COMMON_PARAMS = (
    Param("gamma", 13.0, "", 0.0, math.inf, doc="dimensionless stiffness kappa eta_0 / (m g)"),
    Param("J", 0.75, "", 0.0, math.inf, doc="dimensionless moment of inertia I / (m eta_0^2)"),
    Param("d", 0.0, "", 0.0, 1.0, closed="low", doc="hip offset above the COM in units of eta_0"),
    Param("c_tt", 0.0, "", -math.inf, math.inf, doc="AKH-clock eq. 15 coefficient of theta^2"),
    Param("c_tp", 0.0, "", -math.inf, math.inf, doc="AKH-clock eq. 15 coefficient of theta psi"),
    Param("c_pp", 0.0, "", -math.inf, math.inf, doc="AKH-clock eq. 15 coefficient of psi^2"),
)


def pitch_modes(td, when, step, stance_flow=pitch_stance_flow, touchdown_map=pitch_touchdown_map,
                td_doc="eq. 11"):
    flight = Mode(
        "flight", FLIGHT_STATES, pitch_flight_flow,
        events=(
            Event("touchdown", td, -1, target="stance", reset=touchdown_map, when=when, doc=td_doc),
            Event("apex", pitch_apex, -1, doc="zdot = 0 from above"),
            Event("fell", pitch_flight_fell, -1, terminal="the body touched the ground in flight"),
        ),
        closed_form=pitch_flight_closed_form, closed_form_step=step,
        symmetry=(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0),
        doc="ballistic flight with pitch, AKH-factored eq. 8/10; S2 of eq. 9",
    )
    stance = Mode(
        "stance", STANCE_STATES, stance_flow,
        events=(
            Event("liftoff", pitch_liftoff, 1, target="flight", reset=pitch_liftoff_map,
                  doc="h = eta^2 - 1 (AKH-factored sec. 3.1.1)"),
            Event("fell", pitch_stance_fell, -1, terminal="the body touched the ground in stance"),
        ),
        symmetry=(1.0, -1.0, -1.0, -1.0, 1.0, 1.0),
        doc="AKH-factored eq. 6 with the AKH-clock eq. 15 potential; S1 of eq. 7",
    )
    return flight, stance


def liftoff_section(doc="(z, theta, zdot, thetadot) just after liftoff; the lifted state is a flight state"):
    return Section(
        "liftoff", "stance", "liftoff", ("z", "theta", "zdot", "thetadot"),
        pitch_lift_liftoff, pitch_reduce_liftoff,
        fixed=(Param("E", 2.1, "", -math.inf, math.inf, doc="total energy / (m g eta_0)"),),
        check=_check_pitch_liftoff, doc=doc,
    )


def with_defaults(params, defaults, what):
    if not defaults:
        return tuple(params)
    names = [q.name for q in params]
    unknown = [k for k in defaults if k not in names]
    if unknown:
        raise ModelError(f"{what} has no parameter {unknown[0]!r}; valid: {', '.join(names)}")
    return tuple(Param(q.name, float(defaults.get(q.name, q.default)), q.unit, q.low, q.high, q.closed, q.doc)
                 for q in params)


def pitch_fixed_leg_angle(x, entry, tau, p):
    return 2.0 * math.pi - p.beta


def pitch_recirculation_leg_angle(x, entry, tau, p):
    return akh_leg_angle(tau, entry.z + p.d * math.cos(entry.theta), entry.zdot, p.k, p.l, p.alpha_A, p.omega)


def pitch_drawing(leg_angle):
    """The pitching SLIP's drawing (lengths in leg rest lengths): the
    ground; the body as the uniform bar with its moment of inertia (length
    sqrt(12 J)) about the COM, pitched by theta; the hip d above the COM
    along the body's normal, d (-sin theta, cos theta); the spring leg from
    the foot to the hip: in stance the foot at the foothold and the COM at
    zeta (sin psi, cos psi) from it, in flight the leg at rest length at
    ``leg_angle(x, entry, tau, p)`` (foot = hip - (sin phi, cos phi))."""
    def draw(mode, x, p):
        foot_y = akh_foothold(x.events, FLIGHT_STATES, STANCE_STATES)
        if mode == "stance":
            foot = (foot_y, 0.0)
            com = (foot_y + x.zeta * math.sin(x.psi), x.zeta * math.cos(x.psi))
        else:
            com = (foot_y + x.y, x.z)
        c, s = math.cos(x.theta), math.sin(x.theta)
        hip = (com[0] - p.d * s, com[1] + p.d * c)
        if mode != "stance":
            entry = x.entry if x.entry is not None else x
            phi = leg_angle(x, entry, x.time_in_mode, p)
            foot = (hip[0] - math.sin(phi), hip[1] - math.cos(phi))
        half, thick = 0.5 * math.sqrt(12.0 * p.J), 0.06
        corners = [(com[0] + a * half * c - b * thick * s, com[1] + a * half * s + b * thick * c)
                   for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        return [Ground(),
                Polygon(corners, color="#1f3b73", fill="#9db6e0"),
                Spring(foot, hip, coils=7, radius=0.05, color="#333333"),
                Circle(foot, 0.02, color="#333333", fill="#333333"),
                Circle(hip, 0.025, color="#333333", fill="white"),
                Circle(com, 0.04, color="#1f3b73", fill="#4a78c2")]
    return draw


def slip_pitch(policy: str = "recirculation", **defaults) -> Model:
    """SLIP with pitch and hip offset; ``policy`` "fixed" or "recirculation"."""
    if policy == "fixed":
        params = COMMON_PARAMS + (Param("beta", 0.5, "rad", 0.0, math.pi / 2,
                                        doc="touchdown angle from the vertical"),)
        td, when, step = pitch_td_fixed, None, pitch_step_fixed
    elif policy == "recirculation":
        params = COMMON_PARAMS + (
            Param("k", 1.0, "", 0.0, math.inf, closed="low", doc="eq. 15"),
            Param("l", 0.0, "", 0.0, math.inf, closed="low", doc="eq. 15"),
            Param("alpha_A", math.pi, "rad", -math.inf, math.inf, doc="eq. 15"),
            Param("omega", 14.0, "", -math.inf, math.inf, doc="eq. 15, dimensionless"),
        )
        td, when, step = pitch_td_recirculation, pitch_td_when_recirculation, pitch_step_recirculation
    else:
        raise ModelError(f"unknown policy {policy!r}; choose fixed or recirculation")
    params = with_defaults(params, defaults, f"slip_pitch({policy!r})")
    flight, stance = pitch_modes(td, when, step)
    return Model(
        name=f"slip-pitch-{policy}",
        params=params,
        modes=(flight, stance),
        sections=(liftoff_section(),),
        initial_mode="flight",
        # with the default d = c_* = 0 the pitch decouples: the slip-akh default orbits, theta = 0
        x0=dict(zip(("y", "z", "theta", "ydot", "zdot", "thetadot"),
                    (0.47942554, 0.87758256, 0.0, 1.56186199, 0.07363421, 0.0) if policy == "fixed" else
                    (0.48019913, 0.87715951, 0.0, 1.56199891, 0.07642247, 0.0))),
        helpers=(akh_leg_angle, akh_in_touchdown_quadrant, Helper(pitch_stance_rhs, x="stance", dx="stance"),
                 Helper(pitch_touchdown_state, x="flight", xn="stance")),
        doc=__doc__,
        no_gait_reason=_decoupled_reason(params),
        drawing=pitch_drawing(pitch_fixed_leg_angle if policy == "fixed" else pitch_recirculation_leg_angle),
        symmetric_orbit=PITCH_SYMMETRIC_ORBIT,
    )


def _decoupled_reason(params) -> str | None:
    values = {q.name: q.default for q in params}
    if values["d"] == 0.0 and values["c_tt"] == values["c_tp"] == values["c_pp"] == 0.0:
        return ("with the default d = 0 and c_* = 0 the pitch decouples: every constant pitch rate is "
                "a gait (DR - I is singular); give a hip offset, e.g. -p d=0.1")
    return None
