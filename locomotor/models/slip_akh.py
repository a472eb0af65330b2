"""Dimensionless SLIP of AKH-factored sec. 3.1.3 with its leg-placement policies.

A point mass on a massless spring leg (AKH-factored eq. 6 with d = 0 and no
pitch), written in the paper's dimensionless variables: lengths in units of
the rest length eta_0, time in units of sqrt(eta_0 / g), so that

* E-bar = E / (m g eta_0) is the (conserved) total energy and
* gamma = kappa eta_0 / (m g) the spring stiffness, V(eta) = gamma/2 (eta - 1)^2.

Modes (states in the paper's coordinates):

``flight``  x2 = (y, z, ydot, zdot): ballistic flight (eq. 8, 10); y is the
            horizontal position of the mass measured from the foothold of the
            stance phase that preceded it (the return map does not use it).
            Time-reversal symmetry S2 = diag(-1, 1, 1, -1) (eq. 9, the sign of
            y chosen to match S1: y -> -y, ydot -> ydot).
``stance``  x1 = (zeta, psi, zetadot, psidot): polar coordinates of the mass
            about the foot, psi measured from the vertical, positive when the
            mass (= hip) is ahead of the foot (eq. 6, d = 0). S1 = diag(1, -1,
            -1, 1) (eq. 7 without theta).

Leg angle convention (AKH-factored sec. 3.1.3; docs/design.md): phi is the angle of the hip
seen from the foot, from the vertical, positive when the hip is ahead of the
foot.  Touchdown (eq. 11, d = 0) is z(t) = cos(phi(t)) with phi in
(3 pi/2, 2 pi) modulo 2 pi, i.e. the foot ahead of the hip; the threshold is
h = z - cos(phi(tau)), crossing from above (the foot reaching the ground).
At liftoff the leg has unit length, so the leg angle there is arccos(z0).

Policies (``slip_akh(policy=...)``), AKH-factored eq. 15 and its three cases:

``"fixed"``          phi = 2 pi - beta for the whole flight (k = l = 0,
                     alpha = 2 pi - beta); parameter ``beta``, the touchdown
                     angle from the vertical.
``"retraction"``     k = 0, l = 1: phi(t) = alpha(t - zdot0) with
                     alpha(x) = alpha_A + omega x for x >= 0 and 0 for x < 0
                     (leg angle alpha_A at apex, then rotating at omega).
``"recirculation"``  the whole family phi(t) = k arccos(z0) + alpha(t - l zdot0),
                     alpha(x) = alpha_A + omega x for x >= 0, 0 for x < 0
                     (defaults: k = 1, l = 0, alpha_A = pi, omega = 14, the
                     leg recirculating from liftoff, Fig. 2).

"alpha(x) = 0 for x < 0" is taken literally (the issue and eq. 15 say so):
before the argument turns positive the leg sits at k arccos(z0).  That angle is
in (0, pi/2) (foot behind the hip), where the `when` condition of the
touchdown event rejects crossings, so the pre-apex leg never touches down.
For a state entered in flight that is not a liftoff state (|z0| > 1) the
arccos argument is clipped to [-1, 1].

Events: ``flight``: ``touchdown`` (-> stance), ``apex`` (observer, zdot
crossing 0 from above), ``fell`` (terminal: z <= 0).  ``stance``: ``liftoff``
(zeta = 1 from below, -> flight), ``fell`` (terminal: the mass touches the
ground, zeta cos(psi) <= 0).

Section ``liftoff``: the paper's return map on (z, zdot) at liftoff, energy
E-bar as the section constant (default 2.1, Fig. 2).  lift puts the mass at
unit distance from the foot, y = +sqrt(1 - z^2), ydot = sqrt(2 (E - z) - zdot^2)
> 0 (energy at liftoff has no spring term).  The lifted state is a *flight*
state (the state just after the liftoff transition); the map runs flight,
touchdown, stance and stops at the next liftoff.

Dimensional form: :func:`dimensionless_params` and :func:`time_scale`
convert (m, kappa, eta_0, g, E, omega) to the paper's variables; the
dimensional model is ``locomotor.models.slip``.
"""
from __future__ import annotations

import math

import numpy as np

from ..drawing import Circle, Ground, Spring
from ..model import Event, Mode, Model, ModelError, Param, Section, SymmetricOrbitSpec

__all__ = ["slip_akh", "POLICIES", "dimensionless_params", "time_scale", "akh_leg_angle"]

POLICIES = ("fixed", "retraction", "recirculation")

TWO_PI = 2.0 * math.pi
FLIGHT_STATES = ("y", "z", "ydot", "zdot")
STANCE_STATES = ("zeta", "psi", "zetadot", "psidot")


# --------------------------------------------------------------------- helpers
def akh_leg_angle(tau, z0, zd0, k, l, alpha_a, omega):
    """Leg angle of AKH-factored eq. 15 at time tau after liftoff from (z0, zd0).

    phi = k arccos(z0) + alpha(tau - l zd0), alpha(x) = alpha_a + omega x for
    x >= 0 and 0 for x < 0.
    """
    c = z0
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    x = tau - l * zd0
    a = 0.0
    if x >= 0.0:
        a = alpha_a + omega * x
    return k * math.acos(c) + a


def akh_in_touchdown_quadrant(phi):
    """True when phi modulo 2 pi lies in [3 pi/2, 2 pi]: the foot ahead of the hip."""
    r = phi - 2.0 * math.pi * math.floor(phi / (2.0 * math.pi))
    return r >= 1.5 * math.pi


# --------------------------------------------------------------------- flight
def akh_flight_flow(t, x, p, dx):
    dx.y = x.ydot
    dx.z = x.zdot
    dx.ydot = 0.0
    dx.zdot = -1.0


def akh_flight_closed_form(tau, xe, p, x):
    # eq. 10 (and y, ydot ballistic)
    x.y = xe.y + xe.ydot * tau
    x.z = xe.z + xe.zdot * tau - 0.5 * tau * tau
    x.ydot = xe.ydot
    x.zdot = xe.zdot - tau


def akh_step_slow(xe, p):
    return 0.02


def akh_step_retraction(xe, p):
    # p = (gamma, alpha_A, omega): sample the threshold every 0.02 rad of leg rotation
    return min(0.02, 0.02 / (abs(p.omega) + 1e-12))


def akh_step_recirculation(xe, p):
    # p = (gamma, k, l, alpha_A, omega)
    return min(0.02, 0.02 / (abs(p.omega) + 1e-12))


def akh_td_fixed(x, xe, tau, p):
    # p = (gamma, beta); phi = 2 pi - beta
    return x.z - math.cos(p.beta)


def akh_td_retraction(x, xe, tau, p):
    # p = (gamma, alpha_A, omega); k = 0, l = 1
    phi = akh_leg_angle(tau, xe.z, xe.zdot, 0.0, 1.0, p.alpha_A, p.omega)
    return x.z - math.cos(phi)


def akh_td_when_retraction(x, xe, tau, p):
    return akh_in_touchdown_quadrant(akh_leg_angle(tau, xe.z, xe.zdot, 0.0, 1.0, p.alpha_A, p.omega))


def akh_td_recirculation(x, xe, tau, p):
    # p = (gamma, k, l, alpha_A, omega)
    phi = akh_leg_angle(tau, xe.z, xe.zdot, p.k, p.l, p.alpha_A, p.omega)
    return x.z - math.cos(phi)


def akh_td_when_recirculation(x, xe, tau, p):
    return akh_in_touchdown_quadrant(akh_leg_angle(tau, xe.z, xe.zdot, p.k, p.l, p.alpha_A, p.omega))


def akh_apex(x, xe, tau, p):
    return x.zdot


def akh_flight_fell(x, xe, tau, p):
    return x.z


def akh_touchdown_map(x, p, xn):
    """Flight (y, z, ydot, zdot) -> stance (zeta, psi, zetadot, psidot).

    The new foot is where the leg of unit length meets the ground with phi in
    (3 pi/2, 2 pi): psi = -arccos(z) (the hip behind the foot).  Only z is
    needed, so the map is a function of the state alone.
    """
    c = x.z
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    psi = -math.acos(c)
    s = math.sin(psi)
    co = math.cos(psi)
    xn.zeta = 1.0
    xn.psi = psi
    xn.zetadot = x.ydot * s + x.zdot * co
    xn.psidot = x.ydot * co - x.zdot * s


# --------------------------------------------------------------------- stance
def akh_stance_flow(t, x, p, dx):
    # eq. 6 with d = 0, dimensionless: zeta'' = zeta psi'^2 - cos psi - gamma (zeta - 1),
    # zeta psi'' = -2 zeta' psi' + sin psi
    zeta = x.zeta
    psi = x.psi
    zd = x.zetadot
    pd = x.psidot
    dx.zeta = zd
    dx.psi = pd
    dx.zetadot = zeta * pd * pd - math.cos(psi) - p.gamma * (zeta - 1.0)
    dx.psidot = (math.sin(psi) - 2.0 * zd * pd) / zeta


def akh_mid_stance(p, E, zeta_b, thetadot_b=0.0):
    """The stance state (zeta_b, 0, 0, psidot) at mid-stance (on Fix(S1), AKH-factored
    eq. 7) with energy E = zeta^2 psidot^2 / 2 + zeta + gamma/2 (zeta - 1)^2 (eq. 6 with
    d = 0 at psi = zetadot = 0), or None if E is too low; there is no pitch, so
    ``thetadot_b`` is unused."""
    q = 2.0 * (E - zeta_b - 0.5 * p.gamma * (zeta_b - 1.0) ** 2)
    if q <= 0.0:
        return None
    return np.array([zeta_b, 0.0, 0.0, math.sqrt(q) / zeta_b])


AKH_SYMMETRIC_ORBIT = SymmetricOrbitSpec(akh_mid_stance, stance_params=("gamma",))


def akh_liftoff(x, xe, tau, p):
    return x.zeta - 1.0


def akh_stance_fell(x, xe, tau, p):
    return x.zeta * math.cos(x.psi)


def akh_liftoff_map(x, p, xn):
    """Stance polar -> flight Cartesian, y measured from the foot."""
    zeta = x.zeta
    s = math.sin(x.psi)
    c = math.cos(x.psi)
    xn.y = zeta * s
    xn.z = zeta * c
    xn.ydot = x.zetadot * s + zeta * x.psidot * c
    xn.zdot = x.zetadot * c - zeta * x.psidot * s


# --------------------------------------------------------------------- section
def akh_lift_liftoff(z, p, s, x):
    # (z, zdot) at liftoff, energy s[0] -> flight state
    zz = z[0]
    x.y = math.sqrt(max(0.0, 1.0 - zz * zz))
    x.z = zz
    x.ydot = math.sqrt(max(0.0, 2.0 * (s[0] - zz) - z[1] * z[1]))
    x.zdot = z[1]


def akh_reduce_liftoff(x, p, s, z):
    z[0] = x.z
    z[1] = x.zdot


def _check_liftoff(z, params, fixed):
    # z, params, fixed: mappings by name (the ReturnMap convention)
    zz, zd = float(z["z"]), float(z["zdot"])
    E = float(fixed["E"])
    if not (-1.0 < zz < 1.0):
        raise ModelError(f"liftoff height z = {zz} must lie in (-1, 1) (unit leg length)")
    if 2.0 * (E - zz) - zd * zd <= 0.0:
        raise ModelError(
            f"(z, zdot) = ({zz}, {zd}) needs a positive forward speed: 2 (E - z) - zdot^2 > 0 with E = {E}"
        )


# --------------------------------------------------------------------- factory
# default initial states: liftoff states of symmetric fixed points at E = 2.1 with the
# default parameters (fixed: unstable, |lambda| = 2.44; retraction: stable, 0.764;
# recirculation k = 1: neutral, the Fig. 2 k = 1 orbit)
_X0 = {
    "fixed": (0.47942554, 0.87758256, 1.56186199, 0.07363421),
    "retraction": (0.46216618, 0.88679334, 1.55757202, 0.01956364),
    "recirculation": (0.48019913, 0.87715951, 1.56199891, 0.07642247),
}


def akh_foothold(events, flight_states=FLIGHT_STATES, stance_states=STANCE_STATES) -> float:
    """Where the stance foot is along the ground: y is measured from the
    last foothold, so each touchdown moves it by y- - zeta+ sin(psi+) (the
    mass's position less its offset from the new foot).  The state names
    of the flight and stance modes are this model's unless given (the
    pitching SLIP has the same y, zeta and psi among others)."""
    total = 0.0
    for e in events:
        if e.name == "touchdown":
            before, after = dict(zip(flight_states, e.x_before)), dict(zip(stance_states, e.x_after))
            total += before["y"] - after["zeta"] * math.sin(after["psi"])
    return total


def akh_flight_leg_angle(policy: str, x, p) -> float:
    """The policy's leg angle phi(tau) in flight (eq. 15), from the state at
    flight entry (the liftoff) and the time since."""
    entry = x.entry if x.entry is not None else x
    if policy == "fixed":
        return 2.0 * math.pi - p.beta
    if policy == "retraction":
        return akh_leg_angle(x.time_in_mode, entry.z, entry.zdot, 0.0, 1.0, p.alpha_A, p.omega)
    return akh_leg_angle(x.time_in_mode, entry.z, entry.zdot, p.k, p.l, p.alpha_A, p.omega)


def akh_drawing(policy: str):
    """The dimensionless SLIP's drawing (lengths in leg rest lengths): the
    ground, the spring leg from the foot to the mass; in stance the foot at
    the foothold and the mass at zeta (sin psi, cos psi) from it, in flight
    the leg at rest length at the policy's angle phi (foot = mass - (sin
    phi, cos phi))."""
    def draw(mode, x, p):
        foot_y = akh_foothold(x.events)
        if mode == "stance":
            foot = (foot_y, 0.0)
            mass = (foot_y + x.zeta * math.sin(x.psi), x.zeta * math.cos(x.psi))
        else:
            phi = akh_flight_leg_angle(policy, x, p)
            mass = (foot_y + x.y, x.z)
            foot = (mass[0] - math.sin(phi), mass[1] - math.cos(phi))
        return [Ground(),
                Spring(foot, mass, coils=7, radius=0.05, color="#333333"),
                Circle(foot, 0.02, color="#333333", fill="#333333"),
                Circle(mass, 0.08, color="#1f3b73", fill="#4a78c2")]
    return draw


def slip_akh(policy: str = "recirculation", **defaults) -> Model:
    """The dimensionless AKH SLIP with leg-placement ``policy``.

    ``defaults`` override parameter defaults by name (e.g. ``k=0.5``).
    Parameters: ``gamma`` always; ``beta`` (fixed); ``alpha_A``, ``omega``
    (retraction); ``k``, ``l``, ``alpha_A``, ``omega`` (recirculation).
    """
    if policy not in POLICIES:
        raise ModelError(f"unknown policy {policy!r}; choose one of {', '.join(POLICIES)}")
    gamma = Param("gamma", 13.0, "", 0.0, math.inf, doc="dimensionless stiffness kappa eta_0 / (m g)")
    if policy == "fixed":
        params = [gamma, Param("beta", 0.5, "rad", 0.0, math.pi / 2,
                               doc="touchdown angle from the vertical, phi_TD = 2 pi - beta")]
        td, when, step = akh_td_fixed, None, akh_step_slow
    elif policy == "retraction":
        params = [gamma,
                  Param("alpha_A", 2 * math.pi - 0.5, "rad", 1.5 * math.pi, 2 * math.pi,
                        doc="leg angle at apex (AKH-factored eq. 15, k = 0, l = 1)"),
                  Param("omega", 1.0, "", -math.inf, math.inf,
                        doc="dimensionless retraction rate omega sqrt(eta_0/g)")]
        td, when, step = akh_td_retraction, akh_td_when_retraction, akh_step_retraction
    else:
        params = [gamma,
                  Param("k", 1.0, "", 0.0, math.inf, closed="low", doc="weight of the liftoff angle (eq. 15)"),
                  Param("l", 0.0, "", 0.0, math.inf, closed="low", doc="delay in units of zdot0 (eq. 15)"),
                  Param("alpha_A", math.pi, "rad", -math.inf, math.inf, doc="leg angle offset (eq. 15)"),
                  Param("omega", 14.0, "", -math.inf, math.inf,
                        doc="dimensionless recirculation rate omega sqrt(eta_0/g)")]
        td, when, step = akh_td_recirculation, akh_td_when_recirculation, akh_step_recirculation
    if defaults:
        names = [q.name for q in params]
        unknown = [k for k in defaults if k not in names]
        if unknown:
            raise ModelError(f"slip_akh({policy!r}) has no parameter {unknown[0]!r}; valid: {', '.join(names)}")
        params = [Param(q.name, float(defaults.get(q.name, q.default)), q.unit, q.low, q.high, q.closed, q.doc)
                  for q in params]

    flight = Mode(
        "flight", FLIGHT_STATES, akh_flight_flow,
        events=(
            Event("touchdown", td, -1, target="stance", reset=akh_touchdown_map, when=when,
                  doc="eq. 11 with d = 0: z = cos(phi(tau; x_liftoff))"),
            Event("apex", akh_apex, -1, doc="zdot = 0 from above"),
            Event("fell", akh_flight_fell, -1, terminal="the body touched the ground in flight"),
        ),
        closed_form=akh_flight_closed_form, closed_form_step=step,
        symmetry=(-1.0, 1.0, 1.0, -1.0),
        doc="ballistic flight, AKH-factored eq. 8/10; S2 of eq. 9",
    )
    stance = Mode(
        "stance", STANCE_STATES, akh_stance_flow,
        events=(
            Event("liftoff", akh_liftoff, 1, target="flight", reset=akh_liftoff_map,
                  doc="leg back at rest length, h = zeta - 1"),
            Event("fell", akh_stance_fell, -1, terminal="the body touched the ground in stance"),
        ),
        symmetry=(1.0, -1.0, -1.0, 1.0),
        doc="AKH-factored eq. 6 (d = 0, no pitch), dimensionless; S1 of eq. 7",
    )
    section = Section(
        "liftoff", "stance", "liftoff", ("z", "zdot"), akh_lift_liftoff, akh_reduce_liftoff,
        fixed=(Param("E", 2.1, "", -math.inf, math.inf, doc="E-bar = E / (m g eta_0)"),),
        check=_check_liftoff,
        doc="(z, zdot) just after liftoff (AKH-factored sec. 3.1.3); the lifted state is a flight state",
    )
    presets = {}
    if policy == "recirculation":
        for kk, label in ((1 / 6, "1/6"), (0.5, "0.5"), (1.0, "1"), (2.0, "2"), (3.3, "3.3")):
            presets[f"akh-fig2-k{label}"] = {"gamma": 13.0, "k": kk, "l": 0.0, "alpha_A": math.pi, "omega": 14.0}
    return Model(
        name=f"slip-akh-{policy}",
        params=tuple(params),
        modes=(flight, stance),
        sections=(section,),
        initial_mode="flight",
        x0=dict(zip(("y", "z", "ydot", "zdot"), _X0[policy])),
        presets=presets,
        helpers=(akh_leg_angle, akh_in_touchdown_quadrant),
        doc=__doc__,
        symmetric_orbit=AKH_SYMMETRIC_ORBIT,
        drawing=akh_drawing(policy),
    )


# --------------------------------------------------------------------- units
def time_scale(eta0: float, g: float = 9.81) -> float:
    """The unit of dimensionless time, sqrt(eta_0 / g) (seconds)."""
    return math.sqrt(eta0 / g)


def dimensionless_params(m: float, kappa: float, eta0: float, g: float = 9.81,
                         E: float | None = None, omega: float | None = None) -> dict:
    """Dimensional SLIP quantities -> the paper's: gamma = kappa eta_0/(m g),
    E-bar = E/(m g eta_0) (if E given, E measured with z = 0 at the ground),
    omega-tilde = omega sqrt(eta_0/g) (if omega given)."""
    out = {"gamma": kappa * eta0 / (m * g)}
    if E is not None:
        out["E"] = E / (m * g * eta0)
    if omega is not None:
        out["omega"] = omega * math.sqrt(eta0 / g)
    return out
