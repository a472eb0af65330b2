r"""SLIP with a DC motor at the hip that swings the leg in flight
(Dilmac-thesis ch. 3).

Body (eq. 3.1-3.10).  A point mass ``m`` at the hip on a massless leg with a
linear spring (stiffness ``k``, rest length ``l0``).  The leg angle ``theta``
is the thesis's: the angle between the leg and the ground, i.e. the direction
of the vector from the foot to the hip measured from +x,
``theta = arctan((y_h - y_f) / (x_h - x_f))`` (eq. 3.4, 3.7); 90 deg is a
vertical leg and the touchdown reference 97 deg puts the foot 7 deg ahead of
the hip for motion in +x.  (This is *not* AKH-factored's angle from the
vertical.)

* ``stance`` (eq. 3.1-3.3, 3.7-3.8): the foot is pinned at ``(xf, 0)``
  (``xf`` a state with zero derivative, set by touchdown), and
  ``x'' = (k/m)(l0 - l) cos(theta)``, ``y'' = (k/m)(l0 - l) sin(theta) - g``
  with ``l = sqrt((x - xf)^2 + y^2)``.  The thesis prints the spring term of
  3.1 with a minus sign and ``(l - l0)``; the physics (a compressed spring
  pushes the hip away from the foot) fixes the sign used here.
* ``flight`` (eq. 3.5-3.6, 3.9-3.10): ballistic body, leg at rest length at
  the motor angle, foot at ``(x - l0 cos(theta), y - l0 sin(theta))``.
* touchdown (eq. 3.11): ``y - l0 sin(theta) = 0``, falling; sets
  ``xf = x - l0 cos(theta)``.  Accepted only when the hip moves towards the
  foot (``(cos theta, sin theta) . (vx, vy) < 0``, the leg would compress):
  a massless leg that meets the ground while the hip moves away from the
  foot carries no force, and taking it as a touchdown would make stance and
  flight chatter (Zeno) when the swinging leg sweeps into the ground behind
  the hip after a stumble.  Not in the thesis.
* liftoff (eq. 3.12): ``l - l0 = 0``, lengthening.

Motor (eq. 3.13-3.14, Table 3.1) and controller, states of the flight flow:

.. math::

    J \ddot{\theta} + b \dot{\theta} = k_m I \qquad (3.13) \\
    L \dot{I} + R I = V - k_m \dot{\theta} \qquad (3.14) \\
    V = K_p e + K_i \int e\, dt + K_d \dot{e}, \qquad e = \theta_\mathrm{ref} - \theta, \quad \dot{e} = -\dot{\theta}

``theta`` is the motor angle, which in flight *is* the leg angle (direct
drive, no gear: the thesis gives none).  The PID (Kp = 1.12, Ki = 0.58,
Kd = 0.042, found by the thesis with a genetic algorithm; reference 97 deg,
Table 3.3) acts in flight only ("when the system is in the stance phase, it
performs its dynamics without any control sign", sec. 3.2.1).  The thesis
does not give the gains' units; they are taken per radian (V/rad).  The
closed loop's characteristic polynomial is
``J L s^4 + (J R + b L) s^3 + (b R + k_m^2 + k_m Kd) s^2 + k_m Kp s + k_m Ki``;
per radian its roots are -293, -20.0 +- 9.3i and -0.542 /s (the last nearly
cancelled by the PID zero at -0.528), so the leg settles in well under a
flight time; read per degree they would be -153 +- 544i, -26.2 and
-0.529 /s (a lightly damped motor resonance).  Per radian, the voltage
stays below 1 V and the current below 2.1 A (plausible for the motor of
Table 3.1); per degree (preset ``dilmac-gains-per-deg``) they reach 51 V and
41 A.

What the preset does (checked numerically, tests/test_dilmac_sim.py):
from Table 3.3 the leg first reaches 97 deg about 0.2 s after each liftoff
and then creeps past it, driven by the PID integral, to 0.59, 0.75, 0.89,
1.17, 1.47 deg above the reference at the five touchdowns (per degree, the
first four: 0.20, 0.29, 0.36, 0.49 deg).  The thesis's "without any overshoot"
(Fig. 3.12, drawn on a 0-180 deg scale) does not resolve this.  The run is
not periodic: the forward speed grows hop by hop (1.59, 1.80, 2.15, 2.71,
3.34, 3.66 m/s at liftoff) and after the sixth liftoff, far behind the hip,
the leg swings forward into the ground behind the hip (no touchdown: the hip
moves away from the foot) and the body falls at t = 3.45 s; the thesis shows
the first 3 s (hip x about 6.4 m at 3 s here, Fig. 3.8 ends near 7 m).
At the energy of Table 3.3 (E = 11.174 J) the apex return map with the controller in the loop
has a fixed point at y = 1.04142 m (vx = 1.3839 m/s, touchdown at 97.59 deg,
liftoff at 82.41 deg), with eigenvalues 2.005 (unstable), -0.0137 and three
below 1e-7 (the motor states, slaved to the liftoff state); with the gains
per degree: y = 1.05111 m, vx = 1.3134 m/s, touchdown at 97.21 deg,
eigenvalues 2.066, -0.0071 and three below 1e-5.

Modelling choices the thesis leaves open (stated here):

* In stance the motor is unpowered and open-circuit (``I = 0``) and its shaft
  turns with the leg; its angle and speed are the leg's, so stance needs no
  motor states.  At liftoff the flight states are set to
  ``theta = theta_LO``, ``theta' = dtheta/dt`` of the leg at liftoff (shaft
  speed continuous), ``I = 0`` and the PID integral ``e_int = 0``.
* The leg and the rotor are massless as far as the body is concerned (the
  thesis's SLIP assumption): the motor torque has no reaction on the body,
  so the body is ballistic in flight and the controller changes no body
  energy.  The total body energy is conserved over the whole hybrid run.
* Table 3.3's initial state is in stance but the foot position is not given;
  ``initial="table-3.3"`` puts the foot at the origin, under the initial hip ``x = 0`` (leg
  vertical, 0.1 m compressed).

Transfer function.  Eliminating ``I`` from 3.13-3.14 gives (eq. 3.15):

.. math::

    \frac{\theta(s)}{V(s)} = \frac{k_m}{J L s^3 + (J R + b L) s^2 + (b R + k_m^2) s}

With Table 3.1 (J = 0.00025, b = 0.0001, k_m = 0.05, R = 0.5, L = 0.0015)
that is ``0.05 / (3.75e-7 s^3 + 1.2515e-4 s^2 + 2.55e-3 s)``.  The thesis's
eq. 3.16 prints ``0.005 / (3.75e-6 s^3 + 1.265e-4 s^2 + 2.55e-3 s)``: its
s^3 and s^2 coefficients are those of L = 0.015 H (J L = 3.75e-6,
J R + b L = 1.265e-4), ten times Table 3.1's inductance, and its numerator is
a tenth of k_m.  The model follows the equations and Table 3.1 (L = 0.0015 H,
preset ``dilmac``); preset ``dilmac-eq3.16`` uses L = 0.015 H, the inductance
eq. 3.16 implies (the numerator 0.005 matches neither and is taken as a
misprint).  See :func:`motor_transfer_function`.

Sections: ``apex`` (the flight apex ``y' = 0``, an observer event) with the
total energy ``E`` as the section's constant and reduced coordinates
``(y, theta, omega, current, e_int)``; ``vx`` follows from ``E``.
"""
from __future__ import annotations

import math

import numpy as np

from ..drawing import Circle, Ground, Spring
from ..model import Event, Mode, Model, ModelError, Param, Section

__all__ = ["slip_motor", "motor_transfer_function", "INITIAL_CONDITIONS", "body_energy"]

# Parameter order (indices into p):
# 0 m, 1 k, 2 l0, 3 g, 4 J, 5 b_m, 6 k_m, 7 R, 8 L, 9 Kp, 10 Ki, 11 Kd, 12 theta_ref
PARAMS = (
    Param("m", 1.0, "kg", 0.0, math.inf, doc="body (hip) mass, Table 3.2"),
    Param("k", 1000.0, "N/m", 0.0, math.inf, doc="leg spring stiffness, Table 3.2"),
    Param("l0", 0.5, "m", 0.0, math.inf, doc="leg rest length, Table 3.2"),
    Param("g", 9.81, "m/s^2", 0.0, math.inf, doc="gravity, Table 3.2"),
    Param("J", 0.00025, "kg m^2", 0.0, math.inf, doc="motor and load inertia, Table 3.1"),
    Param("b_m", 0.0001, "N m s/rad", 0.0, math.inf, closed="low", doc="motor viscous friction, Table 3.1"),
    Param("k_m", 0.05, "N m/A", 0.0, math.inf, doc="torque and speed constant, Table 3.1"),
    Param("R", 0.5, "ohm", 0.0, math.inf, doc="terminal resistance, Table 3.1"),
    Param("L", 0.0015, "H", 0.0, math.inf, doc="terminal inductance, Table 3.1"),
    Param("Kp", 1.12, "V/rad", 0.0, math.inf, closed="low", doc="PID proportional gain, sec. 3.4"),
    Param("Ki", 0.58, "V/(rad s)", 0.0, math.inf, closed="low", doc="PID integral gain, sec. 3.4"),
    Param("Kd", 0.042, "V s/rad", 0.0, math.inf, closed="low", doc="PID derivative gain, sec. 3.4"),
    Param("theta_ref", math.radians(97.0), "rad", 0.0, math.pi,
          doc="touchdown-angle reference (97 deg, Table 3.3), from the ground"),
)

STANCE_STATES = ("x", "y", "vx", "vy", "xf")
FLIGHT_STATES = ("x", "y", "vx", "vy", "theta", "omega", "current", "e_int")


def sm_stance_flow(t, x, p, dx):
    m = p.m
    k = p.k
    l0 = p.l0
    g = p.g
    rx = x.x - x.xf
    ry = x.y
    l = math.sqrt(rx * rx + ry * ry)
    f = k * (l0 - l) / (m * l)
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = f * rx
    dx.vy = f * ry - g
    dx.xf = 0.0


def sm_flight_flow(t, x, p, dx):
    g = p.g
    J = p.J
    bm = p.b_m
    km = p.k_m
    R = p.R
    L = p.L
    kp = p.Kp
    ki = p.Ki
    kd = p.Kd
    ref = p.theta_ref
    th = x.theta
    om = x.omega
    cur = x.current
    e = ref - th
    v = kp * e + ki * x.e_int - kd * om
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = 0.0
    dx.vy = -g
    dx.theta = om
    dx.omega = (km * cur - bm * om) / J
    dx.current = (v - R * cur - km * om) / L
    dx.e_int = e


def sm_liftoff_h(x, x_entry, tau, p):
    rx = x.x - x.xf
    return math.sqrt(rx * rx + x.y * x.y) - p.l0


def sm_liftoff_T(x, p, x_new):
    rx = x.x - x.xf
    ry = x.y
    l2 = rx * rx + ry * ry
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.theta = math.atan2(ry, rx)
    x_new.omega = (rx * x.vy - ry * x.vx) / l2
    x_new.current = 0.0
    x_new.e_int = 0.0


def sm_touchdown_h(x, x_entry, tau, p):
    return x.y - p.l0 * math.sin(x.theta)


def sm_touchdown_when(x, x_entry, tau, p):
    # the leg would be compressed: the hip approaches the foot
    return math.cos(x.theta) * x.vx + math.sin(x.theta) * x.vy < 0.0


def sm_touchdown_T(x, p, x_new):
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf = x.x - p.l0 * math.cos(x.theta)


def sm_apex_h(x, x_entry, tau, p):
    return x.vy


def sm_ground_h(x, x_entry, tau, p):
    return x.y


def sm_apex_lift(z, p, s, x):
    m = p.m
    g = p.g
    x.x = 0.0
    x.y = z[0]
    x.vx = math.sqrt(max(2.0 * (s[0] / m - g * z[0]), 0.0))
    x.vy = 0.0
    x.theta = z[1]
    x.omega = z[2]
    x.current = z[3]
    x.e_int = z[4]


def sm_apex_reduce(x, p, s, z):
    z[0] = x.y
    z[1] = x.theta
    z[2] = x.omega
    z[3] = x.current
    z[4] = x.e_int


def _apex_check(z, params, fixed):
    # z, params, fixed: mappings by name (the engine's convention)

    y_max = fixed["E"] / (params["m"] * params["g"])
    if not z["y"] < y_max:
        raise ModelError(
            f"apex height y = {z['y']!r} m is out of range; allowed: below E/(m g) = {y_max:.6g} m"
        )
    y_td = params["l0"] * math.sin(z["theta"])
    if not z["y"] > y_td:
        raise ModelError(
            f"apex height y = {z['y']!r} m is out of range; allowed: above the foot-down height "
            f"l0 sin(theta) = {y_td:.6g} m"
        )


def body_energy(x, mode, p):
    """Kinetic + gravitational (+ spring, in stance) energy of the body, J."""
    m, k, l0, g = p.m, p.k, p.l0, p.g
    s = dict(zip(STANCE_STATES if mode == "stance" else FLIGHT_STATES, x))
    e = 0.5 * m * (s["vx"] ** 2 + s["vy"] ** 2) + m * g * s["y"]
    if mode == "stance":
        l = math.hypot(s["x"] - s["xf"], s["y"])
        e += 0.5 * k * (l0 - l) ** 2
    return e


def motor_transfer_function(p=None):
    """Numerator and denominator (descending powers of s) of theta(s)/V(s),
    eq. 3.15, from the parameter vector ``p`` (defaults: Table 3.1)."""
    if p is None:
        p = np.array([q.default for q in PARAMS])
    J, b, km, R, L = (float(p[i]) for i in (4, 5, 6, 7, 8))
    return np.array([km]), np.array([J * L, J * R + b * L, b * R + km * km, 0.0])


# Table 3.3 (initial position and velocity; the foot position is our choice,
# see the module docstring).  mode, state
GAIT_APEX = {"x": 0.0, "y": 1.0414222125752945, "vx": 1.3839422637063743, "vy": 0.0,
             "theta": 1.7056735808959689, "omega": -0.0023273425260656113,
             "current": -0.0015768247582135435, "e_int": 0.022939028705201026}

INITIAL_CONDITIONS = {
    "table-3.3": ("stance", {"x": 0.0, "y": 0.4, "vx": 1.5, "vy": 1.5, "xf": 0.0}),
}

_E_TABLE_3_3 = 0.5 * (1.5 ** 2 + 1.5 ** 2) + 9.81 * 0.4 + 0.5 * 1000.0 * 0.1 ** 2


def sm_drawing(mode, x, p):
    """The ground, the spring leg from the foot to the hip mass: in stance
    the foot pinned at (xf, 0), in flight the leg at rest length at the
    motor angle theta (from +x, foot to hip)."""
    if mode == "stance":
        foot = (x.xf, 0.0)
    else:
        foot = (x.x - p.l0 * math.cos(x.theta), x.y - p.l0 * math.sin(x.theta))
    return [Ground(),
            Spring(foot, (x.x, x.y), coils=7, radius=0.05 * p.l0, color="#333333"),
            Circle(foot, 0.02 * p.l0, color="#333333", fill="#333333"),
            Circle((x.x, x.y), 0.08 * p.l0, color="#1f3b73", fill="#4a78c2")]


def slip_motor() -> Model:
    """SLIP with a PID-controlled DC hip motor (see the module docstring)."""
    stance = Mode(
        name="stance",
        states=STANCE_STATES,
        flow=sm_stance_flow,
        events=(
            Event("liftoff", sm_liftoff_h, direction=+1, target="flight", reset=sm_liftoff_T,
                  doc="eq. 3.12: leg back at rest length while lengthening"),
            Event("ground", sm_ground_h, direction=-1, terminal="body on the ground",
                  doc="the hip reaches the ground"),
        ),
        doc="eq. 3.1-3.3, 3.7-3.8: foot pinned at (xf, 0); motor unpowered",
    )
    flight = Mode(
        name="flight",
        states=FLIGHT_STATES,
        flow=sm_flight_flow,
        events=(
            Event("touchdown", sm_touchdown_h, direction=-1, target="stance", reset=sm_touchdown_T,
                  when=sm_touchdown_when,
                  doc="eq. 3.11: the foot reaches the ground, the hip approaching it"),
            Event("apex", sm_apex_h, direction=-1, doc="top of the flight (observer)"),
            Event("ground", sm_ground_h, direction=-1, terminal="body on the ground",
                  doc="the hip reaches the ground (leg above the horizontal)"),
        ),
        doc="eq. 3.5-3.6, 3.9-3.10 and 3.13-3.14: ballistic body, PID-driven motor",
    )
    apex = Section(
        name="apex",
        mode="flight",
        event="apex",
        coords=("y", "theta", "omega", "current", "e_int"),
        lift=sm_apex_lift,
        reduce=sm_apex_reduce,
        fixed=(Param("E", _E_TABLE_3_3, "J", 0.0, math.inf,
                     doc="total body energy (default: Table 3.3's initial state)"),),
        check=_apex_check,
        doc="flight apex; vx from the energy E, x = 0",
    )
    table = {q.name: q.default for q in PARAMS}
    eq316 = dict(table, L=0.015)
    r2d = 180.0 / math.pi
    per_deg = dict(table, Kp=1.12 * r2d, Ki=0.58 * r2d, Kd=0.042 * r2d)
    return Model(
        name="slip-motor",
        params=PARAMS,
        modes=(stance, flight),
        sections=(apex,),
        # the apex of the controlled gait at Table 3.1's parameters and the
        # energy of Table 3.3's start (unstable: |lambda| = 2.0); the thesis's
        # own start, which speeds up and falls, is ``initial="table-3.3"``
        initial_mode="flight",
        x0=GAIT_APEX,
        presets={"dilmac": table, "dilmac-eq3.16": eq316, "dilmac-gains-per-deg": per_deg},
        initial_conditions=INITIAL_CONDITIONS,
        doc=__doc__,
        drawing=sm_drawing,
    )
