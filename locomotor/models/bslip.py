"""Bipedal SLIP with leg-alternation state machine and double stance
(Dilmac-thesis ch. 4).

A point mass ``m`` at the hip with two massless sprung legs (right ``r`` and
left ``l``), stiffness ``k`` and rest length ``l0`` (Table 4.1).  Leg angles
follow the thesis: the direction of the vector from the foot to the hip,
measured from the +x axis (90 deg vertical; eq. 4.3, 4.5, 4.7).

Modes (Fig. 4.2, plus double stance):

``right_stance`` (RS)
    right foot pinned at ``(xf_r, 0)``, single-stance dynamics eq. 3.1-3.2
    with eq. 4.7-4.8; the left leg is in the air at rest length (eq.
    4.9-4.10) and driven to the touchdown reference.
``left_flight`` (LF)
    ballistic (eq. 3.5-3.6) after the right liftoff; the left leg goes on to
    the touchdown reference, the right leg is driven to the flight reference
    ``theta_fly`` (0 deg) "not to crush to ground" (eq. 4.9-4.12).
``left_stance`` (LS), ``right_flight`` (RF)
    the mirror images.
``double_stance`` (DS)
    both feet pinned, eq. 4.1-4.6: ``m x'' = sum k (l0 - l_i) cos(theta_i)``,
    ``m y'' = sum k (l0 - l_i) sin(theta_i) - m g`` (the thesis puts the
    first foot at the origin and the second at ``d``; here the feet are at
    ``xf_r`` and ``xf_l``).  The thesis's own simulation skips this mode
    ("double stance mode is not necessary for running", sec. 4.1) and
    lets a swinging foot pass under the ground while the other leg stands;
    here a foot that reaches the ground while the other is down starts
    double stance.

Transitions: touchdown of a leg ``y - l0 sin(theta_i) = 0`` falling (eq.
4.13, 4.15; sets ``xf_i = x - l0 cos(theta_i)``; accepted only while the hip
moves towards that foot, so that the leg would compress: see
``slip-motor``), liftoff ``l_i - l0 = 0``
lengthening (eq. 4.14, 4.16).  The alternation of Fig. 4.2 is RS -> LF
(right liftoff) -> LS (left touchdown) -> RF (left liftoff) -> RS (right
touchdown).  Added for physical consistency: RS/LS -> DS when the flying
foot touches down, DS -> RS (left liftoff) or LS (right liftoff), and the
out-of-turn touchdowns LF -> RS, RF -> LS.  All modes end with ``fell``
when the hip reaches the ground.

Leg control.  "Proportional controller is used to control this system with
the parameter Kp = 0.45" (sec. 4.3) and the control block "sends control
signals to the motors on the hip" (sec. 4.2), but the chapter gives no motor:
each hip here has the DC motor of ch. 3 (eq. 3.13-3.14, Table 3.1), driven
by ``V = Kp (theta_ref - theta)`` with Kp in V/rad.  (Read per degree, 0.45
V/deg = 25.8 V/rad, that loop is unstable with Table 3.1's motor: roots
4.7 +- 100i /s of ``J L s^3 + (J R + b L) s^2 + (b R + k_m^2) s + k_m Kp``;
per radian they are -312.6 and -10.6 +- 9.0i /s.)  A leg on the
ground is not driven and its motor is open-circuit (as in ``slip-motor``);
at liftoff the motor takes the leg's angle, angular speed and zero current.

References, in the motor angle: the flight reference ``theta_fly`` (0 deg:
the leg horizontal behind the hip) for the leg that just lifted off while
the other leg is in the air (LF for the right leg, RF for the left), and the
touchdown reference (105 deg) otherwise (LS and RF for the right leg, RS and
LF for the left).  "The leg should circulate above the hip instead of below"
(sec. 4.3): from 0 deg to 105 deg the leg turns backwards over the hip
(0 -> -90 deg, foot above the hip -> -180 -> -255 deg = 105 deg), the same
sense in which it turns in stance, so the controller's touchdown target is
``theta_td - 2 pi`` in the motor angle, which starts each flight at the
liftoff angle in (0, pi).  (Going forwards from 0 to 105 deg the foot would
sweep under the hip, i.e. through the ground.)

Table 4.2's initial state is in left stance with the left foot at the origin;
the thesis computes the right foot "from initial angle of the right leg"
without giving it: ``initial="table-4.2"`` takes ``theta_r = 0`` (the flight reference), at
rest.

What the preset does (checked numerically): from Table 4.2 the run follows
LS -> RF -> RS -> LF -> LS ... (no double stance: each swing leg comes over
the top and lands ahead of the hip after the other has left the ground);
every touchdown is within 0.2 deg of 105 deg; the forward speed decays
(2.44, 2.37, 2.22, 1.84, 0.78 m/s at successive liftoffs) and reverses
after about 4.3 s (hip x about 8.1 m), so Table 4.2 is not on a periodic
gait.  At its energy (E = 13.454 J) the stride map on ``apex`` has a
symmetric running fixed point at y = 1.0557 m, vx = 2.489 m/s, with
eigenvalues 4.92 (unstable) and six below 1e-4 (the motor states).

Sections: ``apex`` (the apex of the right flight, ``y' = 0``; one stride RF
apex -> RS -> LF -> LS -> RF apex), energy ``E`` fixed, reduced coordinates
``(y, th_r, om_r, i_r, th_l, om_l, i_l)``.  The body energy is conserved
(massless legs, lossless springs, no reaction of the hip motors on the body).
"""
from __future__ import annotations

import math


from ..model import Event, Mode, Model, ModelError, Param, Section

__all__ = ["bslip", "INITIAL_CONDITIONS", "body_energy"]

# Parameter order (indices into p):
# 0 m, 1 k, 2 l0, 3 g, 4 J, 5 b_m, 6 k_m, 7 R, 8 L, 9 Kp, 10 theta_td, 11 theta_fly
PARAMS = (
    Param("m", 1.0, "kg", 0.0, math.inf, doc="hip mass, Table 4.1"),
    Param("k", 750.0, "N/m", 0.0, math.inf, doc="leg spring stiffness, Table 4.1"),
    Param("l0", 0.5, "m", 0.0, math.inf, doc="leg rest length, Table 4.1"),
    Param("g", 9.81, "m/s^2", 0.0, math.inf, doc="gravity, Table 4.1"),
    Param("J", 0.00025, "kg m^2", 0.0, math.inf, doc="hip motor inertia (Table 3.1; assumed)"),
    Param("b_m", 0.0001, "N m s/rad", 0.0, math.inf, closed="low", doc="motor friction (Table 3.1)"),
    Param("k_m", 0.05, "N m/A", 0.0, math.inf, doc="motor constant (Table 3.1)"),
    Param("R", 0.5, "ohm", 0.0, math.inf, doc="motor resistance (Table 3.1)"),
    Param("L", 0.0015, "H", 0.0, math.inf, doc="motor inductance (Table 3.1)"),
    Param("Kp", 0.45, "V/rad", 0.0, math.inf, closed="low", doc="P gain of both legs, sec. 4.3"),
    Param("theta_td", math.radians(105.0), "rad", 0.0, math.pi,
          doc="touchdown reference (105 deg, Table 4.2), from the ground"),
    Param("theta_fly", 0.0, "rad", -math.pi, math.pi, closed="both",
          doc="flight reference of the leg that just lifted off (0 deg, Table 4.2)"),
)

BODY = ("x", "y", "vx", "vy")
RS_STATES = BODY + ("xf_r", "th_l", "om_l", "i_l")
LS_STATES = BODY + ("xf_l", "th_r", "om_r", "i_r")
FL_STATES = BODY + ("th_r", "om_r", "i_r", "th_l", "om_l", "i_l")
DS_STATES = BODY + ("xf_r", "xf_l")


def bs_motor(th, om, cur, ref, p, d, i):
    """Writes d[i:i+3] = (theta', omega', I') of a P-driven hip motor."""
    J = p.J
    bm = p.b_m
    km = p.k_m
    R = p.R
    L = p.L
    v = p.Kp * (ref - th)
    d[i] = om
    d[i + 1] = (km * cur - bm * om) / J
    d[i + 2] = (v - R * cur - km * om) / L


def bs_single_stance(x, p, dx):
    """Body derivatives with the foot at x[4] (rows 0-3 of dx)."""
    m = p.m
    k = p.k
    l0 = p.l0
    g = p.g
    rx = x[0] - x[4]
    ry = x[1]
    l = math.sqrt(rx * rx + ry * ry)
    f = k * (l0 - l) / (m * l)
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = f * rx
    dx[3] = f * ry - g
    dx[4] = 0.0


def bs_rs_flow(t, x, p, dx):
    bs_single_stance(x, p, dx)
    bs_motor(x[5], x[6], x[7], p.theta_td - 2.0 * math.pi, p, dx, 5)


def bs_ls_flow(t, x, p, dx):
    bs_single_stance(x, p, dx)
    bs_motor(x[5], x[6], x[7], p.theta_td - 2.0 * math.pi, p, dx, 5)


def bs_lf_flow(t, x, p, dx):
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = 0.0
    dx[3] = -p.g
    bs_motor(x[4], x[5], x[6], p.theta_fly, p, dx, 4)  # right: flight reference
    bs_motor(x[7], x[8], x[9], p.theta_td - 2.0 * math.pi, p, dx, 7)  # left: touchdown


def bs_rf_flow(t, x, p, dx):
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = 0.0
    dx[3] = -p.g
    bs_motor(x[4], x[5], x[6], p.theta_td - 2.0 * math.pi, p, dx, 4)  # right: touchdown
    bs_motor(x[7], x[8], x[9], p.theta_fly, p, dx, 7)  # left: flight reference


def bs_ds_flow(t, x, p, dx):
    m = p.m
    k = p.k
    l0 = p.l0
    g = p.g
    rx = x[0] - x[4]
    lx = x[0] - x[5]
    y = x[1]
    lr = math.sqrt(rx * rx + y * y)
    ll = math.sqrt(lx * lx + y * y)
    fr = k * (l0 - lr) / (m * lr)
    fl = k * (l0 - ll) / (m * ll)
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = fr * rx + fl * lx
    dx[3] = (fr + fl) * y - g
    dx[4] = 0.0
    dx[5] = 0.0


# -- thresholds ------------------------------------------------------------
def bs_liftoff4_h(x, x_entry, tau, p):
    """Single stance: the stance leg (foot x[4]) back at rest length."""
    rx = x[0] - x[4]
    return math.sqrt(rx * rx + x[1] * x[1]) - p.l0


def bs_ds_liftoff_r_h(x, x_entry, tau, p):
    rx = x[0] - x[4]
    return math.sqrt(rx * rx + x[1] * x[1]) - p.l0


def bs_ds_liftoff_l_h(x, x_entry, tau, p):
    lx = x[0] - x[5]
    return math.sqrt(lx * lx + x[1] * x[1]) - p.l0


def bs_td5_h(x, x_entry, tau, p):
    """Foot height of the flying leg whose angle is x[5] (RS: left, LS: right)."""
    return x[1] - p.l0 * math.sin(x[5])


def bs_td_r_h(x, x_entry, tau, p):
    """Flight: right foot height (eq. 4.13)."""
    return x[1] - p.l0 * math.sin(x[4])


def bs_td_l_h(x, x_entry, tau, p):
    """Flight: left foot height (eq. 4.15)."""
    return x[1] - p.l0 * math.sin(x[7])


def bs_td5_when(x, x_entry, tau, p):
    """The hip approaches the foot of leg angle x[5] (the leg would compress)."""
    return math.cos(x[5]) * x[2] + math.sin(x[5]) * x[3] < 0.0


def bs_td_r_when(x, x_entry, tau, p):
    return math.cos(x[4]) * x[2] + math.sin(x[4]) * x[3] < 0.0


def bs_td_l_when(x, x_entry, tau, p):
    return math.cos(x[7]) * x[2] + math.sin(x[7]) * x[3] < 0.0


def bs_apex_h(x, x_entry, tau, p):
    return x[3]


def bs_ground_h(x, x_entry, tau, p):
    return x[1]


# -- transition maps -------------------------------------------------------
def bs_rs_to_lf(x, p, x_new):
    """Right liftoff: right motor takes the leg's angle and rate, I = 0."""
    rx = x[0] - x[4]
    ry = x[1]
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = math.atan2(ry, rx)
    x_new[5] = (rx * x[3] - ry * x[2]) / (rx * rx + ry * ry)
    x_new[6] = 0.0
    x_new[7] = x[5]
    x_new[8] = x[6]
    x_new[9] = x[7]


def bs_ls_to_rf(x, p, x_new):
    """Left liftoff: left motor takes the leg's angle and rate, I = 0."""
    lx = x[0] - x[4]
    ly = x[1]
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[5]
    x_new[5] = x[6]
    x_new[6] = x[7]
    x_new[7] = math.atan2(ly, lx)
    x_new[8] = (lx * x[3] - ly * x[2]) / (lx * lx + ly * ly)
    x_new[9] = 0.0


def bs_fl_to_ls(x, p, x_new):
    """Flight, left touchdown: pin the left foot, keep the right motor."""
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[0] - p.l0 * math.cos(x[7])
    x_new[5] = x[4]
    x_new[6] = x[5]
    x_new[7] = x[6]


def bs_fl_to_rs(x, p, x_new):
    """Flight, right touchdown: pin the right foot, keep the left motor."""
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[0] - p.l0 * math.cos(x[4])
    x_new[5] = x[7]
    x_new[6] = x[8]
    x_new[7] = x[9]


def bs_rs_to_ds(x, p, x_new):
    """Right stance, left touchdown."""
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[4]
    x_new[5] = x[0] - p.l0 * math.cos(x[5])


def bs_ls_to_ds(x, p, x_new):
    """Left stance, right touchdown."""
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[0] - p.l0 * math.cos(x[5])
    x_new[5] = x[4]


def bs_ds_to_ls(x, p, x_new):
    """Double stance, right liftoff: left stays; right motor from the leg."""
    rx = x[0] - x[4]
    ry = x[1]
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[5]
    x_new[5] = math.atan2(ry, rx)
    x_new[6] = (rx * x[3] - ry * x[2]) / (rx * rx + ry * ry)
    x_new[7] = 0.0


def bs_ds_to_rs(x, p, x_new):
    """Double stance, left liftoff: right stays; left motor from the leg."""
    lx = x[0] - x[5]
    ly = x[1]
    x_new[0] = x[0]
    x_new[1] = x[1]
    x_new[2] = x[2]
    x_new[3] = x[3]
    x_new[4] = x[4]
    x_new[5] = math.atan2(ly, lx)
    x_new[6] = (lx * x[3] - ly * x[2]) / (lx * lx + ly * ly)
    x_new[7] = 0.0


# -- section ---------------------------------------------------------------
def bs_apex_lift(z, p, s, x):
    m = p.m
    g = p.g
    x[0] = 0.0
    x[1] = z[0]
    x[2] = math.sqrt(max(2.0 * (s[0] / m - g * z[0]), 0.0))
    x[3] = 0.0
    for i in range(6):
        x[4 + i] = z[1 + i]


def bs_apex_reduce(x, p, s, z):
    z[0] = x[1]
    for i in range(6):
        z[1 + i] = x[4 + i]


def _apex_check(z, params, fixed):
    # z, params, fixed: mappings by name (the engine's convention)
    y_max = fixed["E"] / (params["m"] * params["g"])
    if not 0.0 < z["y"] < y_max:
        raise ModelError(
            f"apex height y = {z['y']!r} m is out of range; allowed: (0, {y_max:.6g}) m "
            "(below E/(m g))"
        )


def body_energy(x, mode, p):
    """Kinetic + gravitational + spring energy of the body (J) in ``mode``."""
    m, k, l0, g = p.m, p.k, p.l0, p.g
    e = 0.5 * m * (x[2] ** 2 + x[3] ** 2) + m * g * x[1]
    feet = {"right_stance": (4,), "left_stance": (4,), "double_stance": (4, 5)}.get(mode, ())
    for i in feet:
        l = math.hypot(x[0] - x[i], x[1])
        e += 0.5 * k * (l0 - l) ** 2
    return e


# Table 4.2: left stance, left foot at the origin; right leg angle our choice.
GAIT_APEX = {"x": 0.0, "y": 1.055661722187037, "vx": 2.4890262050638854, "vy": 0.0,
             "th_r": -4.5076949382074805, "om_r": 0.6289924610811221, "i_r": -0.010420069591896513,
             "th_l": -0.03235971777663241, "om_l": 0.010530860504706897, "i_l": 0.02996397692506994}

INITIAL_CONDITIONS = {
    "table-4.2": (
        "left_stance",
        {"x": 0.2, "y": 0.35, "vx": 2.0, "vy": 3.0, "xf_l": 0.0, "th_r": 0.0, "om_r": 0.0, "i_r": 0.0},
    ),
}

_E_TABLE_4_2 = 0.5 * (2.0 ** 2 + 3.0 ** 2) + 9.81 * 0.35 + 0.5 * 750.0 * (0.5 - math.hypot(0.2, 0.35)) ** 2


def bs_drawing(mode, x, p):
    """The ground and both spring legs from their feet to the hip: a leg on
    the ground from its pinned foot (xf_r, xf_l), a leg in the air at rest
    length at its angle (th_r, th_l, from +x, foot to hip); right dark,
    left red."""
    from ..viz.shapes import Circle, Ground, Spring

    values = x.as_dict()
    shapes = [Ground()]
    for side, color in (("r", "#333333"), ("l", "#b5523b")):
        if f"xf_{side}" in values:
            foot = (values[f"xf_{side}"], 0.0)
        else:
            th = values[f"th_{side}"]
            foot = (x.x - p.l0 * math.cos(th), x.y - p.l0 * math.sin(th))
        shapes += [Spring(foot, (x.x, x.y), coils=7, radius=0.05 * p.l0, color=color),
                   Circle(foot, 0.02 * p.l0, color=color, fill=color)]
    shapes.append(Circle((x.x, x.y), 0.08 * p.l0, color="#1f3b73", fill="#4a78c2"))
    return shapes


def bslip() -> Model:
    """The bipedal SLIP of Dilmac-thesis ch. 4 (see the module docstring)."""
    ground = Event("ground", bs_ground_h, direction=-1, terminal="body on the ground",
                   doc="the hip reaches the ground")
    rs = Mode(
        "right_stance", RS_STATES, bs_rs_flow,
        events=(
            Event("liftoff_r", bs_liftoff4_h, +1, target="left_flight", reset=bs_rs_to_lf,
                  doc="eq. 4.14"),
            Event("touchdown_l", bs_td5_h, -1, target="double_stance", reset=bs_rs_to_ds, when=bs_td5_when,
                  doc="eq. 4.15 while the right foot is down"),
            ground,
        ),
        doc="right foot pinned; left leg driven to the touchdown reference",
    )
    ls = Mode(
        "left_stance", LS_STATES, bs_ls_flow,
        events=(
            Event("liftoff_l", bs_liftoff4_h, +1, target="right_flight", reset=bs_ls_to_rf,
                  doc="eq. 4.16"),
            Event("touchdown_r", bs_td5_h, -1, target="double_stance", reset=bs_ls_to_ds, when=bs_td5_when,
                  doc="eq. 4.13 while the left foot is down"),
            ground,
        ),
        doc="left foot pinned; right leg driven to the touchdown reference",
    )
    lf = Mode(
        "left_flight", FL_STATES, bs_lf_flow,
        events=(
            Event("touchdown_l", bs_td_l_h, -1, target="left_stance", reset=bs_fl_to_ls, when=bs_td_l_when,
                  doc="eq. 4.15"),
            Event("touchdown_r", bs_td_r_h, -1, target="right_stance", reset=bs_fl_to_rs, when=bs_td_r_when,
                  doc="eq. 4.13, out of turn (the right leg touches again)"),
            Event("apex_lf", bs_apex_h, -1, doc="top of the left flight (observer)"),
            ground,
        ),
        doc="flight after the right liftoff; right leg to theta_fly, left leg to theta_td",
    )
    rf = Mode(
        "right_flight", FL_STATES, bs_rf_flow,
        events=(
            Event("touchdown_r", bs_td_r_h, -1, target="right_stance", reset=bs_fl_to_rs, when=bs_td_r_when,
                  doc="eq. 4.13"),
            Event("touchdown_l", bs_td_l_h, -1, target="left_stance", reset=bs_fl_to_ls, when=bs_td_l_when,
                  doc="eq. 4.15, out of turn (the left leg touches again)"),
            Event("apex_rf", bs_apex_h, -1, doc="top of the right flight (observer)"),
            ground,
        ),
        doc="flight after the left liftoff; right leg to theta_td, left leg to theta_fly",
    )
    ds = Mode(
        "double_stance", DS_STATES, bs_ds_flow,
        events=(
            Event("liftoff_r", bs_ds_liftoff_r_h, +1, target="left_stance", reset=bs_ds_to_ls,
                  doc="eq. 4.14: the right leg leaves, the left stays"),
            Event("liftoff_l", bs_ds_liftoff_l_h, +1, target="right_stance", reset=bs_ds_to_rs,
                  doc="eq. 4.16: the left leg leaves, the right stays"),
            ground,
        ),
        doc="eq. 4.1-4.6: both feet pinned",
    )
    apex = Section(
        name="apex",
        mode="right_flight",
        event="apex_rf",
        coords=("y", "th_r", "om_r", "i_r", "th_l", "om_l", "i_l"),
        lift=bs_apex_lift,
        reduce=bs_apex_reduce,
        fixed=(Param("E", _E_TABLE_4_2, "J", 0.0, math.inf,
                     doc="total body energy (default: Table 4.2's initial state)"),),
        check=_apex_check,
        doc="apex of the right flight, one stride; vx from E, x = 0",
    )
    table = {q.name: q.default for q in PARAMS}
    return Model(
        name="bslip",
        params=PARAMS,
        modes=(rs, lf, ls, rf, ds),
        sections=(apex,),
        # the apex of the controlled stride at Table 4.1's parameters and the
        # energy of Table 4.2's start (unstable: |lambda| = 4.9); the thesis's
        # own start is ``initial="table-4.2"``
        initial_mode="right_flight",
        x0=GAIT_APEX,
        presets={"dilmac": table},
        initial_conditions=INITIAL_CONDITIONS,
        helpers=(bs_motor, bs_single_stance),
        doc=__doc__,
        drawing=bs_drawing,
    )
