r"""Compass-gait passive walker (Goswami, Thuilot and Espiau 1996; Drake's
``examples/compass_gait``; Dilmac-thesis ch. 2).

Two rigid legs of length ``l = a + b`` joined by a frictionless hip.  A point
mass ``mh`` sits at the hip and a point mass ``m`` on each leg, at distance
``a`` from the foot and ``b`` from the hip.  The walker goes down a ramp of
slope ``gamma`` in the +x direction.

States (one mode, ``stance``):

* ``stance``, ``swing``: the angles of the stance and swing legs from the
  *vertical*, each measured as the direction from the leg's foot to the hip,
  positive when the hip is ahead (downhill, +x) of that foot.  Drake's
  convention: the hip is at ``l (sin stance, cos stance)`` from the stance foot
  and the swing foot at ``-l (sin swing, cos swing)`` from the hip.
* ``stance_dot``, ``swing_dot``: their rates.
* ``toe``: the distance of the stance foot along the ramp from the start; zero
  derivative, advanced by each heelstrike by the step length ``2 l sin(alpha)``
  (``2 alpha`` the angle between the legs at heelstrike).

Swing dynamics (Lagrange, derived here; identical to Drake's
``MassMatrix``/``DynamicsBiasTerm``), with ``q = (stance, swing)`` written
(q_1, q_2) and the matrix ``M`` by its entries:

.. math::

    M(q)\, \ddot{q} + C(q, \dot{q}) + G(q) = 0, \\
    M_{11} = m_h l^2 + m (l^2 + a^2), \quad M_{12} = M_{21} = -m l b \cos(q_1 - q_2), \quad M_{22} = m b^2, \\
    C = (-m l b \sin(q_1 - q_2)\, \dot{q}_2^2,\; m l b \sin(q_1 - q_2)\, \dot{q}_1^2), \\
    G = (-(m_h l + m (a + l))\, g \sin q_1,\; m b g \sin q_2)

Heelstrike (plastic, no slip, no bounce) when the swing foot reaches the ramp
in front of the stance foot: ``stance + swing = 2 gamma`` with
``stance > swing`` (the isosceles condition of Drake's ``FootCollision``; the
crossing near mid-stance, where the legs pass each other and the straight
swing leg scuffs the ramp, is excluded by ``stance > swing`` as in Garcia et
al. and in Dilmac-thesis sec. 2.2).  The impact conserves (i) the angular
momentum of the whole walker about the new stance foot and (ii) that of the
old stance leg (the new swing leg) about the hip; then the legs swap names
(Goswami et al.'s ``Q+ qd+ = Q- qd-``), M after the impact:

.. math::

    Q^+ \dot{q}^+ = Q^- \dot{q}^-, \qquad c = \cos(q_1^- - q_2^-), \\
    Q^+_{11} = M_{11} + M_{12}, \quad Q^+_{12} = M_{12} + M_{22}, \quad Q^+_{21} = M_{12}, \quad Q^+_{22} = M_{22}, \\
    Q^-_{11} = (m_h l^2 + 2 m a l)\, c - m a b, \quad Q^-_{12} = Q^-_{21} = -m a b, \quad Q^-_{22} = 0, \\
    q_1^+ = q_2^-, \qquad q_2^+ = q_1^-

Relation to Dilmac-thesis ch. 2 and the simplest walker.  The thesis's model
(eq. 2.1-2.3) is Garcia et al.'s *simplest walking model*: the hip mass
dominates (``M >> m``) and the leg masses sit at the feet.  That is this model
in the limit ``a -> 0`` (so ``b = l``) and ``m / mh -> 0``; with time in units
of ``sqrt(l / g)`` and Garcia's angles (``theta`` the stance leg from the ramp
normal, positive uphill; ``phi`` the angle between the legs):

.. math::

    \mathrm{stance} = \gamma - \theta, \qquad \mathrm{swing} = \gamma - \theta + \phi

the equations above reduce to eq. 2.1-2.2 (theta'' = sin(theta - gamma);
theta'' - phi'' + theta'^2 sin(phi) - cos(theta - gamma) sin(phi) = 0) and the
impact to eq. 2.3 (theta+ = -theta-, phi+ = -2 theta-, theta'+ = cos(2 theta)
theta'-, phi'+ = cos(2 theta) (1 - cos(2 theta)) theta'-).  Note: the limit
needs the leg mass *at the foot* (a = 0); with ``a = b = l/2`` and
``m -> 0`` the swing leg is a pendulum of length l/2, not Garcia's.  The
``dilmac-ch2`` preset is that limit with ``g = l = 1`` (dimensionless time, as
in the thesis's eq. 2.5-2.8); :func:`from_simplest` converts the thesis's
initial values.  The thesis does not state its slope; eq. 2.4 (printed as
"1 2 180 theta + theta =") is not legible; its heelstrike condition in the
text is ``phi = 2 theta``.

The slope of the thesis's initial values: eq. 2.5-2.8 give theta = 0.1534,
theta' = -0.1561, phi = 0.33, phi' = -0.0073.  The period-one gait of the
simplest walker (this model's ``dilmac-ch2`` preset) at gamma = 0.0040 is,
just after heelstrike, theta = 0.15339, theta' = -0.15608, phi = 2 theta =
0.30678, phi' = -0.00729: the thesis's values to their printed digits except
phi, which on the heelstrike surface must be 2 theta = 0.3068 (0.33 is taken
as a misprint; from 0.33 the walker still converges to the same gait).  At
gamma = 0.0039 and 0.0041 theta* is 0.15211 and 0.15465, so the slope is
0.0040 to two significant digits.

Parameters of the ``drake`` preset (the defaults): Drake's
``CompassGaitParams`` (hip 10 kg, legs 5 kg, a = b = 0.5 m, slope 0.0525 rad).
"""
from __future__ import annotations

import math

import numpy as np

from ..drawing import Circle, Ground, Line
from ..model import Event, Mode, Model, Param, Section

__all__ = ["compass_gait", "from_simplest", "to_simplest", "GARCIA_STATE_DILMAC"]

# Parameter order (the index into p used by the functions below):
# 0 mh, 1 m, 2 a, 3 b, 4 gamma, 5 g
PARAMS = (
    Param("mh", 10.0, "kg", 0.0, math.inf, doc="hip point mass"),
    Param("m", 5.0, "kg", 0.0, math.inf, doc="point mass of each leg"),
    Param("a", 0.5, "m", 0.0, math.inf, closed="low", doc="foot to leg mass (a = 0: mass at the foot)"),
    Param("b", 0.5, "m", 0.0, math.inf, doc="hip to leg mass; leg length l = a + b"),
    Param("gamma", 0.0525, "rad", -0.5, 0.5, doc="ramp slope, downhill in +x"),
    Param("g", 9.81, "m/s^2", 0.0, math.inf, doc="gravity"),
)

# The thesis's initial values, eq. 2.5-2.8 (Garcia's dimensionless
# coordinates: theta, theta', phi, phi').
GARCIA_STATE_DILMAC = {"theta": 0.1534, "theta_dot": -0.1561, "phi": 0.33, "phi_dot": -0.0073}


def cg_flow(t, x, p, dx):
    mh = p.mh
    m = p.m
    a = p.a
    b = p.b
    g = p.g
    l = a + b
    st = x.stance
    sw = x.swing
    wst = x.stance_dot
    wsw = x.swing_dot
    c = math.cos(st - sw)
    s = math.sin(st - sw)
    m11 = mh * l * l + m * (l * l + a * a)
    m12 = -m * l * b * c
    m22 = m * b * b
    # right-hand side -(C + G)
    r1 = m * l * b * s * wsw * wsw + (mh * l + m * (a + l)) * g * math.sin(st)
    r2 = -m * l * b * s * wst * wst - m * b * g * math.sin(sw)
    det = m11 * m22 - m12 * m12
    dx.stance = wst
    dx.swing = wsw
    dx.stance_dot = (m22 * r1 - m12 * r2) / det
    dx.swing_dot = (m11 * r2 - m12 * r1) / det
    dx.toe = 0.0


def cg_heelstrike_h(x, x_entry, tau, p):
    return x.stance + x.swing - 2.0 * p.gamma


def cg_heelstrike_when(x, x_entry, tau, p):
    # swing foot in front of the stance foot: excludes mid-stance scuffing
    return x.stance > x.swing


def cg_heelstrike_T(x, p, x_new):
    mh = p.mh
    m = p.m
    a = p.a
    b = p.b
    l = a + b
    st = x.stance
    sw = x.swing
    wst = x.stance_dot
    wsw = x.swing_dot
    c = math.cos(st - sw)
    # post-impact matrix Q+ (in the new coordinates; c is unchanged by the swap)
    m11 = mh * l * l + m * (l * l + a * a)
    m12 = -m * l * b * c
    m22 = m * b * b
    q11 = m11 + m12
    q12 = m12 + m22
    q21 = m12
    q22 = m22
    # pre-impact side Q- qd-
    r1 = ((mh * l * l + 2.0 * m * a * l) * c - m * a * b) * wst - m * a * b * wsw
    r2 = -m * a * b * wst
    det = q11 * q22 - q12 * q21
    x_new.stance = sw
    x_new.swing = st
    x_new.stance_dot = (q22 * r1 - q12 * r2) / det
    x_new.swing_dot = (q11 * r2 - q21 * r1) / det
    x_new.toe = x.toe + 2.0 * l * math.sin(0.5 * (st - sw))


def cg_fall_h(x, x_entry, tau, p):
    # hip height above the ramp, in leg lengths
    return math.cos(x.stance - p.gamma)


def cg_section_lift(z, p, s, x):
    x.stance = z[0]
    x.swing = 2.0 * p.gamma - z[0]
    x.stance_dot = z[1]
    x.swing_dot = z[2]
    x.toe = 0.0


def cg_section_reduce(x, p, s, z):
    z[0] = x.stance
    z[1] = x.stance_dot
    z[2] = x.swing_dot


def from_simplest(theta, theta_dot, phi, phi_dot, gamma, g=1.0, l=1.0):
    """A compass-gait state from Garcia's simplest-walker coordinates.

    ``theta_dot``, ``phi_dot`` are in Garcia's dimensionless time (units of
    ``sqrt(l/g)``); the result is in seconds for gravity ``g`` and leg length
    ``l`` (equal to the dimensionless values for g = l = 1)."""
    w = math.sqrt(g / l)
    return {
        "stance": gamma - theta,
        "swing": gamma - theta + phi,
        "stance_dot": -theta_dot * w,
        "swing_dot": (phi_dot - theta_dot) * w,
        "toe": 0.0,
    }


def to_simplest(x, gamma, g=1.0, l=1.0):
    """Inverse of :func:`from_simplest`: (theta, theta_dot, phi, phi_dot)."""
    w = math.sqrt(g / l)
    st, sw, wst, wsw = (float(v) for v in np.asarray(x, dtype=float)[:4])
    return (gamma - st, -wst / w, sw - st, (wsw - wst) / w)


# Period-one gait of the default (Drake) parameters just after heelstrike,
# found with the return map (tests/test_dilmac_models.py re-checks it).
# Eigenvalues of the heelstrike return map there: -0.202 +- 0.543i, 0.131
# (|lambda| = 0.580, 0.131: stable).
_X0_DRAKE = {
    "stance": -0.2187746179807149,
    "swing": 0.3237746179807149,
    "stance_dot": 1.0928668105808033,
    "swing_dot": 0.3761345935282928,
    "toe": 0.0,
}


def cg_drawing(mode, x, p):
    """The ramp (downhill in +x), the stance foot ``toe`` along it, the
    hip at l (sin stance, cos stance) from that foot, the swing foot at
    -l (sin swing, cos swing) from the hip, and the point masses: mh at the
    hip, m on each leg at a from its foot."""
    l = p.a + p.b
    foot = (x.toe * math.cos(p.gamma), -x.toe * math.sin(p.gamma))
    st, sw = (math.sin(x.stance), math.cos(x.stance)), (math.sin(x.swing), math.cos(x.swing))
    hip = (foot[0] + l * st[0], foot[1] + l * st[1])
    swing_foot = (hip[0] - l * sw[0], hip[1] - l * sw[1])
    r = 0.04 * l
    # each physical leg keeps its colour as the legs swap roles at heelstrike
    c_st, c_sw = ("#333333", "#b5523b")[:: 1 - 2 * (sum(e.name == "heelstrike" for e in x.events) % 2)]
    return [Ground(slope=-p.gamma),
            Line([foot, hip], color=c_st, width=2.5),
            Line([hip, swing_foot], color=c_sw, width=2.5),
            Circle((foot[0] + p.a * st[0], foot[1] + p.a * st[1]), r, color=c_st, fill=c_st),
            Circle((swing_foot[0] + p.a * sw[0], swing_foot[1] + p.a * sw[1]), r, color=c_sw, fill=c_sw),
            Circle(hip, 1.5 * r, color="#1f3b73", fill="#4a78c2")]


def compass_gait() -> Model:
    """The compass-gait walker (see the module docstring)."""
    stance = Mode(
        name="stance",
        states=("stance", "swing", "stance_dot", "swing_dot", "toe"),
        flow=cg_flow,
        events=(
            Event(
                "heelstrike",
                cg_heelstrike_h,
                direction=+1,
                target="stance",
                reset=cg_heelstrike_T,
                when=cg_heelstrike_when,
                doc="swing foot reaches the ramp ahead of the stance foot; plastic impact, legs swap",
            ),
            Event(
                "fall",
                cg_fall_h,
                direction=-1,
                terminal="hip on the ramp",
                doc="the stance leg reaches the ramp (hip height zero)",
            ),
        ),
        doc="single support; double support is instantaneous (the heelstrike)",
    )
    section = Section(
        name="heelstrike",
        mode="stance",
        event="heelstrike",
        coords=("stance", "stance_dot", "swing_dot"),
        lift=cg_section_lift,
        reduce=cg_section_reduce,
        doc="just after heelstrike; swing = 2 gamma - stance there",
    )
    drake = {"mh": 10.0, "m": 5.0, "a": 0.5, "b": 0.5, "gamma": 0.0525, "g": 9.81}
    return Model(
        name="compass-gait",
        params=PARAMS,
        modes=(stance,),
        sections=(section,),
        initial_mode="stance",
        x0=dict(_X0_DRAKE),
        presets={
            "drake": drake,
            # Goswami et al.'s nominal walker: mh/m = 2, a = b, slope 3 deg
            "goswami": {"mh": 10.0, "m": 5.0, "a": 0.5, "b": 0.5, "gamma": math.radians(3.0), "g": 9.81},
            # Dilmac-thesis ch. 2: the simplest walking model (Garcia), i.e.
            # the limit a -> 0, m/mh -> 0, in dimensionless units.
            "dilmac-ch2": {"mh": 1.0, "m": 1e-7, "a": 0.0, "b": 1.0, "gamma": 0.004, "g": 1.0},
        },
        # the thesis's eq. 2.5-2.8, in this model's coordinates (g = l = 1)
        initial_conditions={"dilmac-eq2.5": ("stance", from_simplest(**GARCIA_STATE_DILMAC, gamma=0.004))},
        doc=__doc__,
        drawing=cg_drawing,
    )
