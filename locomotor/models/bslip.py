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


from ..drawing import Circle, Ground, Spring
from ..model import Event, Helper, Mode, Model, ModelError, Param, Section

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


def bs_motor(th, om, cur, ref, p):
    """(theta', omega', I') of a P-driven hip motor."""
    J = p.J
    bm = p.b_m
    km = p.k_m
    R = p.R
    L = p.L
    v = p.Kp * (ref - th)
    return om, (km * cur - bm * om) / J, (v - R * cur - km * om) / L


def bs_single_stance(x, p, dx, foot):
    """The body's derivatives (dx.x .. dx.vy) on one leg with its foot at
    ``foot`` (the body states lead every mode, so any mode's layout serves)."""
    m = p.m
    k = p.k
    l0 = p.l0
    g = p.g
    rx = x.x - foot
    ry = x.y
    l = math.sqrt(rx * rx + ry * ry)
    f = k * (l0 - l) / (m * l)
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = f * rx
    dx.vy = f * ry - g


def bs_rs_flow(t, x, p, dx):
    bs_single_stance(x, p, dx, x.xf_r)
    dx.xf_r = 0.0
    dx.th_l, dx.om_l, dx.i_l = bs_motor(x.th_l, x.om_l, x.i_l, p.theta_td - 2.0 * math.pi, p)


def bs_ls_flow(t, x, p, dx):
    bs_single_stance(x, p, dx, x.xf_l)
    dx.xf_l = 0.0
    dx.th_r, dx.om_r, dx.i_r = bs_motor(x.th_r, x.om_r, x.i_r, p.theta_td - 2.0 * math.pi, p)


def bs_lf_flow(t, x, p, dx):
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = 0.0
    dx.vy = -p.g
    dx.th_r, dx.om_r, dx.i_r = bs_motor(x.th_r, x.om_r, x.i_r, p.theta_fly, p)  # right: flight reference
    dx.th_l, dx.om_l, dx.i_l = bs_motor(x.th_l, x.om_l, x.i_l, p.theta_td - 2.0 * math.pi, p)  # left: touchdown


def bs_rf_flow(t, x, p, dx):
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = 0.0
    dx.vy = -p.g
    dx.th_r, dx.om_r, dx.i_r = bs_motor(x.th_r, x.om_r, x.i_r, p.theta_td - 2.0 * math.pi, p)  # right: touchdown
    dx.th_l, dx.om_l, dx.i_l = bs_motor(x.th_l, x.om_l, x.i_l, p.theta_fly, p)  # left: flight reference


def bs_ds_flow(t, x, p, dx):
    m = p.m
    k = p.k
    l0 = p.l0
    g = p.g
    rx = x.x - x.xf_r
    lx = x.x - x.xf_l
    y = x.y
    lr = math.sqrt(rx * rx + y * y)
    ll = math.sqrt(lx * lx + y * y)
    fr = k * (l0 - lr) / (m * lr)
    fl = k * (l0 - ll) / (m * ll)
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = fr * rx + fl * lx
    dx.vy = (fr + fl) * y - g
    dx.xf_r = 0.0
    dx.xf_l = 0.0


# -- thresholds ------------------------------------------------------------
def bs_rs_liftoff_h(x, x_entry, tau, p):
    """Right stance: the stance leg back at rest length."""
    rx = x.x - x.xf_r
    return math.sqrt(rx * rx + x.y * x.y) - p.l0


def bs_ls_liftoff_h(x, x_entry, tau, p):
    """Left stance: the stance leg back at rest length."""
    rx = x.x - x.xf_l
    return math.sqrt(rx * rx + x.y * x.y) - p.l0


def bs_ds_liftoff_r_h(x, x_entry, tau, p):
    rx = x.x - x.xf_r
    return math.sqrt(rx * rx + x.y * x.y) - p.l0


def bs_ds_liftoff_l_h(x, x_entry, tau, p):
    lx = x.x - x.xf_l
    return math.sqrt(lx * lx + x.y * x.y) - p.l0


def bs_rs_td_h(x, x_entry, tau, p):
    """Right stance: the flying left foot's height."""
    return x.y - p.l0 * math.sin(x.th_l)


def bs_ls_td_h(x, x_entry, tau, p):
    """Left stance: the flying right foot's height."""
    return x.y - p.l0 * math.sin(x.th_r)


def bs_td_r_h(x, x_entry, tau, p):
    """Flight: right foot height (eq. 4.13)."""
    return x.y - p.l0 * math.sin(x.th_r)


def bs_td_l_h(x, x_entry, tau, p):
    """Flight: left foot height (eq. 4.15)."""
    return x.y - p.l0 * math.sin(x.th_l)


def bs_rs_td_when(x, x_entry, tau, p):
    """Right stance: the hip approaches the flying left foot (the leg would compress)."""
    return math.cos(x.th_l) * x.vx + math.sin(x.th_l) * x.vy < 0.0


def bs_ls_td_when(x, x_entry, tau, p):
    """Left stance: the hip approaches the flying right foot."""
    return math.cos(x.th_r) * x.vx + math.sin(x.th_r) * x.vy < 0.0


def bs_td_r_when(x, x_entry, tau, p):
    return math.cos(x.th_r) * x.vx + math.sin(x.th_r) * x.vy < 0.0


def bs_td_l_when(x, x_entry, tau, p):
    return math.cos(x.th_l) * x.vx + math.sin(x.th_l) * x.vy < 0.0


def bs_apex_h(x, x_entry, tau, p):
    return x.vy


def bs_ground_h(x, x_entry, tau, p):
    return x.y


# -- transition maps -------------------------------------------------------
def bs_rs_to_lf(x, p, x_new):
    """Right liftoff: right motor takes the leg's angle and rate, I = 0."""
    rx = x.x - x.xf_r
    ry = x.y
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.th_r = math.atan2(ry, rx)
    x_new.om_r = (rx * x.vy - ry * x.vx) / (rx * rx + ry * ry)
    x_new.i_r = 0.0
    x_new.th_l = x.th_l
    x_new.om_l = x.om_l
    x_new.i_l = x.i_l


def bs_ls_to_rf(x, p, x_new):
    """Left liftoff: left motor takes the leg's angle and rate, I = 0."""
    lx = x.x - x.xf_l
    ly = x.y
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.th_r = x.th_r
    x_new.om_r = x.om_r
    x_new.i_r = x.i_r
    x_new.th_l = math.atan2(ly, lx)
    x_new.om_l = (lx * x.vy - ly * x.vx) / (lx * lx + ly * ly)
    x_new.i_l = 0.0


def bs_fl_to_ls(x, p, x_new):
    """Flight, left touchdown: pin the left foot, keep the right motor."""
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf_l = x.x - p.l0 * math.cos(x.th_l)
    x_new.th_r = x.th_r
    x_new.om_r = x.om_r
    x_new.i_r = x.i_r


def bs_fl_to_rs(x, p, x_new):
    """Flight, right touchdown: pin the right foot, keep the left motor."""
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf_r = x.x - p.l0 * math.cos(x.th_r)
    x_new.th_l = x.th_l
    x_new.om_l = x.om_l
    x_new.i_l = x.i_l


def bs_rs_to_ds(x, p, x_new):
    """Right stance, left touchdown."""
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf_r = x.xf_r
    x_new.xf_l = x.x - p.l0 * math.cos(x.th_l)


def bs_ls_to_ds(x, p, x_new):
    """Left stance, right touchdown."""
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf_r = x.x - p.l0 * math.cos(x.th_r)
    x_new.xf_l = x.xf_l


def bs_ds_to_ls(x, p, x_new):
    """Double stance, right liftoff: left stays; right motor from the leg."""
    rx = x.x - x.xf_r
    ry = x.y
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf_l = x.xf_l
    x_new.th_r = math.atan2(ry, rx)
    x_new.om_r = (rx * x.vy - ry * x.vx) / (rx * rx + ry * ry)
    x_new.i_r = 0.0


def bs_ds_to_rs(x, p, x_new):
    """Double stance, left liftoff: right stays; left motor from the leg."""
    lx = x.x - x.xf_l
    ly = x.y
    x_new.x = x.x
    x_new.y = x.y
    x_new.vx = x.vx
    x_new.vy = x.vy
    x_new.xf_r = x.xf_r
    x_new.th_l = math.atan2(ly, lx)
    x_new.om_l = (lx * x.vy - ly * x.vx) / (lx * lx + ly * ly)
    x_new.i_l = 0.0


# -- section ---------------------------------------------------------------
def bs_apex_lift(z, p, s, x):
    m = p.m
    g = p.g
    x.x = 0.0
    x.y = z[0]
    x.vx = math.sqrt(max(2.0 * (s[0] / m - g * z[0]), 0.0))
    x.vy = 0.0
    x.th_r = z[1]
    x.om_r = z[2]
    x.i_r = z[3]
    x.th_l = z[4]
    x.om_l = z[5]
    x.i_l = z[6]


def bs_apex_reduce(x, p, s, z):
    z[0] = x.y
    z[1] = x.th_r
    z[2] = x.om_r
    z[3] = x.i_r
    z[4] = x.th_l
    z[5] = x.om_l
    z[6] = x.i_l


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
    states = {"right_stance": RS_STATES, "left_stance": LS_STATES, "double_stance": DS_STATES}.get(mode, FL_STATES)
    s = dict(zip(states, x))
    e = 0.5 * m * (s["vx"] ** 2 + s["vy"] ** 2) + m * g * s["y"]
    for foot in ("xf_r", "xf_l"):
        if foot not in s:
            continue
        l = math.hypot(s["x"] - s[foot], s["y"])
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
            Event("liftoff_r", bs_rs_liftoff_h, +1, target="left_flight", reset=bs_rs_to_lf,
                  doc="eq. 4.14"),
            Event("touchdown_l", bs_rs_td_h, -1, target="double_stance", reset=bs_rs_to_ds, when=bs_rs_td_when,
                  doc="eq. 4.15 while the right foot is down"),
            ground,
        ),
        doc="right foot pinned; left leg driven to the touchdown reference",
    )
    ls = Mode(
        "left_stance", LS_STATES, bs_ls_flow,
        events=(
            Event("liftoff_l", bs_ls_liftoff_h, +1, target="right_flight", reset=bs_ls_to_rf,
                  doc="eq. 4.16"),
            Event("touchdown_r", bs_ls_td_h, -1, target="double_stance", reset=bs_ls_to_ds, when=bs_ls_td_when,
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
        helpers=(bs_motor, Helper(bs_single_stance, x="right_stance", dx="right_stance")),
        doc=__doc__,
        drawing=bs_drawing,
    )
