"""Lateral leg spring (LLS): horizontal-plane insect running (AKH-factored
sec. 3.2; Schmitt & Holmes, Biol. Cybern. 83, 2000).

A rigid body (mass m, yaw inertia I) in the horizontal plane is driven by two
alternating massless "virtual" leg springs (stiffness k, rest length l0),
one standing for each tripod.  A leg acts at the centre of pressure (COP), a
point a distance d ahead of the COM on the body axis (d < 0: behind).  At
touchdown the foot is placed at the leg's rest length from the COP, at the
angle beta to the body axis (left leg: theta + beta, right leg: theta - beta);
it stays fixed until the spring is back at rest length (liftoff), when the
other leg touches down at once (no aerial phase).  No gravity, no damping.

Stance (both legs), state x = (zeta, psi, theta, zetadot, psidot, thetadot):
(zeta, psi) are the polar coordinates of the COM about the foot and theta the
body axis, all angles from the inertial X axis (the mean heading), ccw.  With
eta = |COP - foot| = sqrt(zeta^2 + d^2 + 2 d zeta cos(psi - theta)) and
L = m (zetadot^2 + zeta^2 psidot^2)/2 + I thetadot^2/2 - k (eta - l0)^2 / 2:

    zeta''  = zeta psi'^2 - (k/m)(eta - l0)(zeta + d cos(psi - theta)) / eta
    psi''   = (-2 zeta' psi' + (k/m)(eta - l0) d sin(psi - theta) / eta) / zeta
    theta'' = -(k/I)(eta - l0) zeta d sin(psi - theta) / eta

the form of AKH-factored eq. 6 with g = 0 and the angle psi - theta in place
of psi + theta (the hip offset is along the body axis here, along its normal
there).  Time-reversal symmetry: S = diag(1, -1, -1, -1, 1, 1), as eq. 7 (the
reflection about the X axis through the foot, composed with t -> -t).  Note:
S reverses the direction of travel, so forward-running stance phases are not
pseudosymmetric under it; the reflection about the lateral axis that keeps
the direction of travel maps theta to pi - theta (an affine map, not a sign
involution) and turns the body round.  AKH-factored's statement about the
LLS stance is volume preservation by Liouville (Hamiltonian stance between
the unloaded touchdown and liftoff states), not pseudosymmetry.

Reduced coordinates (AKH-factored sec. 3.2): (v, delta, theta, omega) with v
the COM speed, delta the angle of the COM velocity relative to the body axis
(velocity direction minus theta, ccw), omega = thetadot.

Sections: ``touchdown``: (v, delta, theta, omega) at touchdown of the left
leg; the return map is R = T_2^1 o r_2^1 o T_1^2 o r_1^2 (one full stride).
``touchdown-beta``: (v, delta, theta, omega, beta) with the leg angle as a
fifth state variable, the first touchdown placed at z[4]; as the transition
maps reset it to the parameter beta (eq. 18), the Jacobian has rank four and
det 0, and "no deductions can be made regarding the reduced four-dimensional
map" (sec. 3.2).

Parameters (SI): the defaults are cockroach-like (Blaberus discoidalis) values
as used by Schmitt & Holmes 2000 from the data of Full & Tu 1990 and Kram et
al. 1997: m = 2.5 g, I = 2.04e-7 kg m^2, l0 = 1 cm, k = 2.25 N/m, beta = 1 rad,
d = -2.5 mm (COP behind the COM), at speeds of about 0.2 m/s.  These numbers are
quoted from memory of that paper, not from one of the papers this project
implements (docs/references.md); treat them
as representative, not as a reproduction of its tables.
"""
from __future__ import annotations

import math

from ..drawing import Circle, Polygon, Spring
from ..model import Event, Helper, Mode, Model, ModelError, Param, Section

__all__ = ["lls", "lls_place_foot", "lls_reduced_state", "lls_transition_5d"]

STATES = ("zeta", "psi", "theta", "zetadot", "psidot", "thetadot")   # both stances


# --------------------------------------------------------------------- helpers
def lls_place_foot(x, d, l0, side, beta, xn):
    """Touchdown of a leg on ``side`` (+1 left, -1 right) at angle beta to the
    body axis: stance state about the old foot -> stance state about the new."""
    zeta = x.zeta
    psi = x.psi
    th = x.theta
    cp = math.cos(psi)
    sp = math.sin(psi)
    vx = x.zetadot * cp - zeta * x.psidot * sp
    vy = x.zetadot * sp + zeta * x.psidot * cp
    a = th + side * beta
    rx = -d * math.cos(th) - l0 * math.cos(a)
    ry = -d * math.sin(th) - l0 * math.sin(a)
    z2 = rx * rx + ry * ry
    zn = math.sqrt(z2)
    xn.zeta = zn
    xn.psi = math.atan2(ry, rx)
    xn.theta = th
    xn.zetadot = (rx * vx + ry * vy) / zn
    xn.psidot = (rx * vy - ry * vx) / z2
    xn.thetadot = x.thetadot


def lls_state_from_reduced(v, delta, theta, omega, d, l0, side, beta, x):
    """Stance state just after touchdown from (v, delta, theta, omega)."""
    a = theta + side * beta
    rx = -d * math.cos(theta) - l0 * math.cos(a)
    ry = -d * math.sin(theta) - l0 * math.sin(a)
    vx = v * math.cos(theta + delta)
    vy = v * math.sin(theta + delta)
    z2 = rx * rx + ry * ry
    zn = math.sqrt(z2)
    x.zeta = zn
    x.psi = math.atan2(ry, rx)
    x.theta = theta
    x.zetadot = (rx * vx + ry * vy) / zn
    x.psidot = (rx * vy - ry * vx) / z2
    x.thetadot = omega


def lls_reduced_state(x, z):
    """(v, delta, theta, omega) of a stance state (delta wrapped to (-pi, pi])."""
    zeta = x.zeta
    cp = math.cos(x.psi)
    sp = math.sin(x.psi)
    vx = x.zetadot * cp - zeta * x.psidot * sp
    vy = x.zetadot * sp + zeta * x.psidot * cp
    z[0] = math.sqrt(vx * vx + vy * vy)
    dl = math.atan2(vy, vx) - x.theta
    z[1] = math.atan2(math.sin(dl), math.cos(dl))
    z[2] = x.theta
    z[3] = x.thetadot


# --------------------------------------------------------------------- model functions
def lls_stance_flow(t, x, p, dx):
    # p = (m, I, k, l0, d, beta)
    m = p.m
    inertia = p.I
    k = p.k
    l0 = p.l0
    d = p.d
    zeta = x.zeta
    rel = x.psi - x.theta
    c = math.cos(rel)
    s = math.sin(rel)
    eta = math.sqrt(zeta * zeta + d * d + 2.0 * d * zeta * c)
    f = k * (eta - l0) / eta
    dx.zeta = x.zetadot
    dx.psi = x.psidot
    dx.theta = x.thetadot
    dx.zetadot = zeta * x.psidot * x.psidot - f * (zeta + d * c) / m
    dx.psidot = (-2.0 * x.zetadot * x.psidot + f * d * s / m) / zeta
    dx.thetadot = -f * zeta * d * s / inertia


def lls_liftoff(x, xe, tau, p):
    d = p.d
    zeta = x.zeta
    return math.sqrt(zeta * zeta + d * d + 2.0 * d * zeta * math.cos(x.psi - x.theta)) - p.l0


def lls_touchdown_right(x, p, xn):
    lls_place_foot(x, p.d, p.l0, -1.0, p.beta, xn)


def lls_touchdown_left(x, p, xn):
    lls_place_foot(x, p.d, p.l0, 1.0, p.beta, xn)


def lls_lift(z, p, s, x):
    lls_state_from_reduced(z[0], z[1], z[2], z[3], p.d, p.l0, 1.0, p.beta, x)


def lls_lift_beta(z, p, s, x):
    lls_state_from_reduced(z[0], z[1], z[2], z[3], p.d, p.l0, 1.0, z[4], x)


def lls_reduce(x, p, s, z):
    lls_reduced_state(x, z)


def lls_reduce_beta(x, p, s, z):
    lls_reduced_state(x, z)
    # the angle of the leg (COP -> foot) to the body axis, read off the state
    th = x.theta
    fx = -(x.zeta * math.cos(x.psi) + p.d * math.cos(th))
    fy = -(x.zeta * math.sin(x.psi) + p.d * math.sin(th))
    b = math.atan2(fy, fx) - th
    z[4] = math.atan2(math.sin(b), math.cos(b))


def _check(z, params, fixed):
    if not float(z["v"]) > 0.0:
        raise ModelError(f"speed v = {z['v']} must be positive")


def lls_transition_5d(state, beta):
    """AKH-factored eq. 18: T_1^2(v, delta, theta, omega, beta_LO) = (v, delta, theta, omega, beta)."""
    v, delta, theta, omega, _ = state
    return (v, delta, theta, omega, beta)


def lls_foot(events) -> tuple[float, float]:
    """The stance foot in the plane: each liftoff/touchdown keeps the COM
    where it is and moves the pole of (zeta, psi) from the old foot to the
    new one, so the foot moves by zeta- (cos psi-, sin psi-) - zeta+ (cos
    psi+, sin psi+)."""
    fx = fy = 0.0
    for e in events:
        if e.name == "liftoff":
            b, a = dict(zip(STATES, e.x_before)), dict(zip(STATES, e.x_after))
            fx += b["zeta"] * math.cos(b["psi"]) - a["zeta"] * math.cos(a["psi"])
            fy += b["zeta"] * math.sin(b["psi"]) - a["zeta"] * math.sin(a["psi"])
    return fx, fy


def lls_drawing(mode, x, p):
    """The horizontal plane seen from above (points (X, Y, 0), X the mean
    heading): the body as the ellipse of its yaw inertia (length
    sqrt(12 I/m)) along theta, the centre of pressure d ahead of the COM on
    the body axis, and the stance leg spring from the COP to the foot (left
    leg dark, right red)."""
    fx, fy = lls_foot(x.events)
    com = (fx + x.zeta * math.cos(x.psi), fy + x.zeta * math.sin(x.psi))
    c, s = math.cos(x.theta), math.sin(x.theta)
    cop = (com[0] + p.d * c, com[1] + p.d * s)
    half = 0.5 * math.sqrt(12.0 * p.I / p.m)
    outline = [(com[0] + half * math.cos(u) * c - 0.35 * half * math.sin(u) * s,
                com[1] + half * math.cos(u) * s + 0.35 * half * math.sin(u) * c, 0.0)
               for u in [2.0 * math.pi * k / 24 for k in range(24)]]
    color = "#333333" if mode == "left" else "#b5523b"
    return [Polygon(outline, color="#1f3b73", fill="#9db6e0"),
            Spring((cop[0], cop[1], 0.0), (fx, fy, 0.0), coils=6, radius=0.06 * p.l0, color=color),
            Circle((fx, fy, 0.0), 0.04 * p.l0, color=color, fill=color),
            Circle((cop[0], cop[1], 0.0), 0.05 * p.l0, color="#333333", fill="white"),
            Circle((com[0], com[1], 0.0), 0.07 * p.l0, color="#1f3b73", fill="#4a78c2")]


def lls(**defaults) -> Model:
    """The LLS model with Schmitt-Holmes-like defaults (module docstring)."""
    params = (
        Param("m", 0.0025, "kg", 0.0, doc="body mass"),
        Param("I", 2.04e-7, "kg m^2", 0.0, doc="yaw moment of inertia"),
        Param("k", 2.25, "N/m", 0.0, doc="leg stiffness"),
        Param("l0", 0.01, "m", 0.0, doc="leg rest length"),
        Param("d", -0.0025, "m", -math.inf, math.inf, doc="COP offset ahead of the COM on the body axis"),
        Param("beta", 1.0, "rad", 0.0, math.pi, doc="touchdown angle of the leg to the body axis"),
    )
    if defaults:
        names = [q.name for q in params]
        bad = [k for k in defaults if k not in names]
        if bad:
            raise ModelError(f"lls has no parameter {bad[0]!r}; valid: {', '.join(names)}")
        params = tuple(Param(q.name, float(defaults.get(q.name, q.default)), q.unit, q.low, q.high,
                             q.closed, q.doc) for q in params)
    sym = (1.0, -1.0, -1.0, -1.0, 1.0, 1.0)
    left = Mode("left", STATES, lls_stance_flow,
                events=(Event("liftoff", lls_liftoff, 1, target="right", reset=lls_touchdown_right,
                              doc="left leg at rest length; right leg touches down at theta - beta"),),
                symmetry=sym, doc="stance on the left leg (foot at theta + beta at touchdown)")
    right = Mode("right", STATES, lls_stance_flow,
                 events=(Event("liftoff", lls_liftoff, 1, target="left", reset=lls_touchdown_left,
                               doc="right leg at rest length; left leg touches down at theta + beta"),),
                 symmetry=sym, doc="stance on the right leg")
    sections = (
        Section("touchdown", "right", "liftoff", ("v", "delta", "theta", "omega"), lls_lift, lls_reduce,
                check=_check, doc="(v, delta, theta, omega) at touchdown of the left leg"),
        Section("touchdown-beta", "right", "liftoff", ("v", "delta", "theta", "omega", "beta"),
                lls_lift_beta, lls_reduce_beta, check=_check,
                doc="with the leg angle as a state variable (AKH-factored eq. 18): rank 4"),
    )
    return Model(
        name="lls", params=params, modes=(left, right), sections=sections, initial_mode="left",
        # left touchdown on the symmetric gait at v = 0.2 m/s with the defaults
        # (delta = 0.1799, theta = -4.2e-5, omega = -1.096 rad/s; tests/test_akh_models.py)
        x0={"zeta": 8.90139791e-03, "psi": -1.90304600, "theta": -4.16257543e-05,
            "zetadot": -9.80076583e-02, "psidot": 19.5857082, "thetadot": -1.09616048},
        helpers=(Helper(lls_place_foot, x="left", xn="left"), Helper(lls_state_from_reduced, x="left"),
                 Helper(lls_reduced_state, x="left")),
        doc=__doc__,
        drawing=lls_drawing,
    )
