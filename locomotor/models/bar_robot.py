r"""Robot with a bar mass on the hip (Dilmac-thesis ch. 5, eq. 5.1-5.15).

A rigid bar (mass ``m``, length ``d``, centre of mass at its middle, moment
of inertia ``m d^2 / 12``, eq. 5.3) carries a massless sprung leg at each
end (stiffness ``k``, rest length ``l0``).  Configuration: the centre of
mass ``(x, y)`` and the bar angle ``alpha`` from the ground (positive
counter-clockwise, front end at +x).  The leg tops (hips) are (eq. 5.4-5.7):

.. math::

    \mathrm{front:}\quad (x + \frac{d}{2} \cos\alpha,\; y + \frac{d}{2} \sin\alpha) \\
    \mathrm{rear:}\quad (x - \frac{d}{2} \cos\alpha,\; y - \frac{d}{2} \sin\alpha)

A leg's angle from the body is ``beta = arctan((y_top - y_foot) / (x_top -
x_foot)) - alpha`` (eq. 5.8, 5.10): ``alpha + beta`` is the direction of the
vector from the foot to the hip, from +x.  The leg force on its hip is
``k (l0 - l) (cos(alpha + beta), sin(alpha + beta))``, so (eq. 5.1-5.3):

.. math::

    m \ddot{x} = \sum_i k (l_0 - l_i) \cos(\alpha + \beta_i) \\
    m \ddot{y} = \sum_i k (l_0 - l_i) \sin(\alpha + \beta_i) - m g \\
    \frac{m d^2}{12} \ddot{\alpha} = \frac{d}{2} k\, [(l_0 - l_f) \sin\beta_f - (l_0 - l_r) \sin\beta_r]

The thesis prints eq. 5.3 with the factor ``d`` (not ``d/2``) and with the
spring terms divided by ``m`` and then by ``m d^2 / 12``; the torque of a
force at a bar end about the middle has lever arm d/2, which is used here
(derived from the moment balance; the garbled text allows either reading of
the printed factor).  Sign check: a front leg pushing up (beta_f near 90
deg, l_f < l0) raises the front end (alpha'' > 0).

Modes (sec. 5.2-5.4) and states beyond ``(x, y, alpha, vx, vy, valpha)``:

* ``double_stance``: both feet pinned at ``(xfoot_f, 0)``, ``(xfoot_r, 0)``.
* ``front_stance``: front foot pinned; the rear leg in the air at rest
  length with a constant ``beta_r`` ("we assume for the simulation that its
  angle between the body is constant", sec. 5.3; its foot from eq.
  5.12-5.13).
* ``rear_stance``: the mirror image (constant ``beta_f``).
* ``flight``: both legs at rest length with constant ``beta_r``, ``beta_f``
  (eq. 5.12-5.15); ballistic bar.

Transitions (the thesis names the modes but not their guards; these follow
ch. 3-4): liftoff of a leg when ``l_i - l0`` crosses zero upwards (its
``beta`` is then frozen at the liftoff value), touchdown when its foot height
``y_top - l0 sin(alpha + beta_i)`` crosses zero downwards (its foot is then
pinned at ``x_top - l0 cos(alpha + beta_i)``), accepted only while that hip
moves towards the foot (the leg would compress; otherwise a foot that the
rotating bar sweeps into the ground at zero force would chatter between
stance and flight, a Zeno run).  double <-> front/rear stance
<-> flight.  The run ends (``fell``) when an end of the bar reaches the
ground.  There is no controller: the thesis studies each mode without
control.

Tables (sec. 5.2.1: k = 50 N/m, printed "kg/m"; m = 10 kg; g = 9.81 m/s^2;
l0 = 5 m; d = 6 m) are the ``dilmac`` preset; the initial states of Tables
5.2-5.4 are :data:`INITIAL_CONDITIONS` (presets of the same names carry the
same constants).  Readings of the garbled tables:

* Table 5.2 (double stance): x = 0, y = 3 m, velocities 0, alpha = -2 deg
  (the text says "starts ... from 2 degrees"; the table's sign is used),
  feet at x = -3 m (rear) and 3 m (front).
* Table 5.3 (front stance): x = 0, y = 5 m, velocities 0, alpha = -45 deg,
  beta_r = pi/4, front foot at x = 3 m.  Check: this gives the thesis's
  initial beta_f = 151.97 deg and l0 - l_f = 2 m (sec. 5.3.1).
* Table 5.4 (flight): x = 0, y = 10 m, vx = 0, vy = 15 m/s, alpha = -45 deg,
  valpha = 0; the leg angles are cut off in the text ("... pi"): beta_f = pi
  (the one legible value) and beta_r = pi/4 (as in Table 5.3) are assumed.

Section ``apex``: the flight apex (``vy = 0``, observer), reduced
coordinates ``(y, alpha, vx, valpha, beta_r, beta_f)`` with x = 0.  The
energy is conserved, so apex return maps of this model have an eigenvalue 1
along the energy.
"""
from __future__ import annotations

import math

from ..drawing import Circle, Ground, Line, Spring
from ..model import Event, Helper, Mode, Model, Param, Section

__all__ = ["bar_robot", "INITIAL_CONDITIONS", "body_energy"]

# Parameter order (indices into p): 0 m, 1 k, 2 l0, 3 g, 4 d
PARAMS = (
    Param("m", 10.0, "kg", 0.0, math.inf, doc="bar mass (sec. 5.2.1, 'mass of hip')"),
    Param("k", 50.0, "N/m", 0.0, math.inf, doc="leg spring stiffness (printed 'kg/m')"),
    Param("l0", 5.0, "m", 0.0, math.inf, doc="leg rest length"),
    Param("g", 9.81, "m/s^2", 0.0, math.inf, doc="gravity"),
    Param("d", 6.0, "m", 0.0, math.inf, doc="bar length, distance between the hips"),
)

BODY = ("x", "y", "alpha", "vx", "vy", "valpha")
DS_STATES = BODY + ("xfoot_f", "xfoot_r")
FS_STATES = BODY + ("xfoot_f", "beta_r")
RS_STATES = BODY + ("xfoot_r", "beta_f")
FL_STATES = BODY + ("beta_r", "beta_f")


def br_leg_force(hx, hy, fx, k, l0):
    """Force (Fx, Fy) of a leg from the foot (fx, 0) on the hip (hx, hy)."""
    rx = hx - fx
    l = math.sqrt(rx * rx + hy * hy)
    f = k * (l0 - l) / l
    return f * rx, f * hy


def br_body(x, p, dx, ffx, ffy, frx, fry):
    """Body derivatives (rows 0-5) given the front and rear leg forces."""
    m = p.m
    g = p.g
    d = p.d
    ca = math.cos(x.alpha)
    sa = math.sin(x.alpha)
    dx.x = x.vx
    dx.y = x.vy
    dx.alpha = x.valpha
    dx.vx = (ffx + frx) / m
    dx.vy = (ffy + fry) / m - g
    tau = 0.5 * d * ((ca * ffy - sa * ffx) - (ca * fry - sa * frx))
    dx.valpha = tau / (m * d * d / 12.0)


def br_ds_flow(t, x, p, dx):
    k = p.k
    l0 = p.l0
    h = 0.5 * p.d
    ca = math.cos(x.alpha)
    sa = math.sin(x.alpha)
    ffx, ffy = br_leg_force(x.x + h * ca, x.y + h * sa, x.xfoot_f, k, l0)
    frx, fry = br_leg_force(x.x - h * ca, x.y - h * sa, x.xfoot_r, k, l0)
    br_body(x, p, dx, ffx, ffy, frx, fry)
    dx.xfoot_f = 0.0
    dx.xfoot_r = 0.0


def br_fs_flow(t, x, p, dx):
    h = 0.5 * p.d
    ffx, ffy = br_leg_force(x.x + h * math.cos(x.alpha), x.y + h * math.sin(x.alpha), x.xfoot_f, p.k, p.l0)
    br_body(x, p, dx, ffx, ffy, 0.0, 0.0)
    dx.xfoot_f = 0.0
    dx.beta_r = 0.0


def br_rs_flow(t, x, p, dx):
    h = 0.5 * p.d
    frx, fry = br_leg_force(x.x - h * math.cos(x.alpha), x.y - h * math.sin(x.alpha), x.xfoot_r, p.k, p.l0)
    br_body(x, p, dx, 0.0, 0.0, frx, fry)
    dx.xfoot_r = 0.0
    dx.beta_f = 0.0


def br_fl_flow(t, x, p, dx):
    br_body(x, p, dx, 0.0, 0.0, 0.0, 0.0)
    dx.beta_r = 0.0
    dx.beta_f = 0.0


# -- thresholds ------------------------------------------------------------
def br_len_f6_h(x, x_entry, tau, p):
    """Front leg length - l0, front foot at x[6] (double and front stance)."""
    h = 0.5 * p.d
    rx = x.x + h * math.cos(x.alpha) - x.xfoot_f
    ry = x.y + h * math.sin(x.alpha)
    return math.sqrt(rx * rx + ry * ry) - p.l0


def br_len_r7_h(x, x_entry, tau, p):
    """Rear leg length - l0, rear foot at x[7] (double stance)."""
    h = 0.5 * p.d
    rx = x.x - h * math.cos(x.alpha) - x.xfoot_r
    ry = x.y - h * math.sin(x.alpha)
    return math.sqrt(rx * rx + ry * ry) - p.l0


def br_len_r6_h(x, x_entry, tau, p):
    """Rear leg length - l0, rear foot at x[6] (rear stance)."""
    h = 0.5 * p.d
    rx = x.x - h * math.cos(x.alpha) - x.xfoot_r
    ry = x.y - h * math.sin(x.alpha)
    return math.sqrt(rx * rx + ry * ry) - p.l0


def br_td_r7_h(x, x_entry, tau, p):
    """Rear foot height, beta_r at x[7] (front stance)."""
    return x.y - 0.5 * p.d * math.sin(x.alpha) - p.l0 * math.sin(x.alpha + x.beta_r)


def br_td_f7_h(x, x_entry, tau, p):
    """Front foot height, beta_f at x[7] (rear stance, flight)."""
    return x.y + 0.5 * p.d * math.sin(x.alpha) - p.l0 * math.sin(x.alpha + x.beta_f)


def br_td_r6_h(x, x_entry, tau, p):
    """Rear foot height, beta_r at x[6] (flight)."""
    return x.y - 0.5 * p.d * math.sin(x.alpha) - p.l0 * math.sin(x.alpha + x.beta_r)


def br_td_f7_when(x, x_entry, tau, p):
    """The front hip approaches its foot (beta_f at x[7]): the leg would compress."""
    h = 0.5 * p.d
    vx = x.vx - h * math.sin(x.alpha) * x.valpha
    vy = x.vy + h * math.cos(x.alpha) * x.valpha
    psi = x.alpha + x.beta_f
    return math.cos(psi) * vx + math.sin(psi) * vy < 0.0


def br_td_r7_when(x, x_entry, tau, p):
    """The rear hip approaches its foot (beta_r at x[7])."""
    h = 0.5 * p.d
    vx = x.vx + h * math.sin(x.alpha) * x.valpha
    vy = x.vy - h * math.cos(x.alpha) * x.valpha
    psi = x.alpha + x.beta_r
    return math.cos(psi) * vx + math.sin(psi) * vy < 0.0


def br_td_r6_when(x, x_entry, tau, p):
    """The rear hip approaches its foot (beta_r at x[6])."""
    h = 0.5 * p.d
    vx = x.vx + h * math.sin(x.alpha) * x.valpha
    vy = x.vy - h * math.cos(x.alpha) * x.valpha
    psi = x.alpha + x.beta_r
    return math.cos(psi) * vx + math.sin(psi) * vy < 0.0


def br_front_end_h(x, x_entry, tau, p):
    return x.y + 0.5 * p.d * math.sin(x.alpha)


def br_rear_end_h(x, x_entry, tau, p):
    return x.y - 0.5 * p.d * math.sin(x.alpha)


def br_apex_h(x, x_entry, tau, p):
    return x.vy


# -- transition maps -------------------------------------------------------
def br_copy_body(x, x_new):
    for i in range(6):
        x_new[i] = x[i]


def br_beta_front(x, xfoot, p):
    h = 0.5 * p.d
    return math.atan2(x.y + h * math.sin(x.alpha), x.x + h * math.cos(x.alpha) - xfoot) - x.alpha


def br_beta_rear(x, xfoot, p):
    h = 0.5 * p.d
    return math.atan2(x.y - h * math.sin(x.alpha), x.x - h * math.cos(x.alpha) - xfoot) - x.alpha


def br_ds_to_rs(x, p, x_new):
    """Double stance, front liftoff -> rear stance (keep the rear foot)."""
    br_copy_body(x, x_new)
    x_new.xfoot_r = x.xfoot_r
    x_new.beta_f = br_beta_front(x, x.xfoot_f, p)


def br_ds_to_fs(x, p, x_new):
    """Double stance, rear liftoff -> front stance (keep the front foot)."""
    br_copy_body(x, x_new)
    x_new.xfoot_f = x.xfoot_f
    x_new.beta_r = br_beta_rear(x, x.xfoot_r, p)


def br_fs_to_fl(x, p, x_new):
    """Front stance, front liftoff -> flight (beta_r carried, beta_f frozen)."""
    br_copy_body(x, x_new)
    x_new.beta_r = x.beta_r
    x_new.beta_f = br_beta_front(x, x.xfoot_f, p)


def br_rs_to_fl(x, p, x_new):
    """Rear stance, rear liftoff -> flight (beta_f carried, beta_r frozen)."""
    br_copy_body(x, x_new)
    x_new.beta_r = br_beta_rear(x, x.xfoot_r, p)
    x_new.beta_f = x.beta_f


def br_fs_to_ds(x, p, x_new):
    """Front stance, rear touchdown -> double stance."""
    br_copy_body(x, x_new)
    x_new.xfoot_f = x.xfoot_f
    x_new.xfoot_r = x.x - 0.5 * p.d * math.cos(x.alpha) - p.l0 * math.cos(x.alpha + x.beta_r)


def br_rs_to_ds(x, p, x_new):
    """Rear stance, front touchdown -> double stance."""
    br_copy_body(x, x_new)
    x_new.xfoot_f = x.x + 0.5 * p.d * math.cos(x.alpha) - p.l0 * math.cos(x.alpha + x.beta_f)
    x_new.xfoot_r = x.xfoot_r


def br_fl_to_fs(x, p, x_new):
    """Flight, front touchdown -> front stance (beta_r carried)."""
    br_copy_body(x, x_new)
    x_new.xfoot_f = x.x + 0.5 * p.d * math.cos(x.alpha) - p.l0 * math.cos(x.alpha + x.beta_f)
    x_new.beta_r = x.beta_r


def br_fl_to_rs(x, p, x_new):
    """Flight, rear touchdown -> rear stance (beta_f carried)."""
    br_copy_body(x, x_new)
    x_new.xfoot_r = x.x - 0.5 * p.d * math.cos(x.alpha) - p.l0 * math.cos(x.alpha + x.beta_r)
    x_new.beta_f = x.beta_f


# -- section ---------------------------------------------------------------
def br_apex_lift(z, p, s, x):
    x.x = 0.0
    x.y = z[0]
    x.alpha = z[1]
    x.vx = z[2]
    x.vy = 0.0
    x.valpha = z[3]
    x.beta_r = z[4]
    x.beta_f = z[5]


def br_apex_reduce(x, p, s, z):
    z[0] = x.y
    z[1] = x.alpha
    z[2] = x.vx
    z[3] = x.valpha
    z[4] = x.beta_r
    z[5] = x.beta_f


def body_energy(x, mode, p):
    """Kinetic + gravitational + spring energy (J) in ``mode``."""
    m, k, l0, g, d = p.m, p.k, p.l0, p.g, p.d
    states = {"double_stance": DS_STATES, "front_stance": FS_STATES, "rear_stance": RS_STATES}.get(mode, FL_STATES)
    s = dict(zip(states, x))
    e = 0.5 * m * (s["vx"] ** 2 + s["vy"] ** 2) + 0.5 * (m * d * d / 12.0) * s["valpha"] ** 2 + m * g * s["y"]
    h = 0.5 * d
    ca, sa = math.cos(s["alpha"]), math.sin(s["alpha"])
    front = (s["x"] + h * ca, s["y"] + h * sa)
    rear = (s["x"] - h * ca, s["y"] - h * sa)
    legs = {
        "double_stance": ((front, s.get("xfoot_f")), (rear, s.get("xfoot_r"))),
        "front_stance": ((front, s.get("xfoot_f")),),
        "rear_stance": ((rear, s.get("xfoot_r")),),
    }.get(mode, ())
    for (hx, hy), xf in legs:
        e += 0.5 * k * (l0 - math.hypot(hx - xf, hy)) ** 2
    return e


INITIAL_CONDITIONS = {
    "table-5.2": (
        "double_stance",
        {"x": 0.0, "y": 3.0, "alpha": math.radians(-2.0), "vx": 0.0, "vy": 0.0, "valpha": 0.0,
         "xfoot_f": 3.0, "xfoot_r": -3.0},
    ),
    "table-5.3": (
        "front_stance",
        {"x": 0.0, "y": 5.0, "alpha": math.radians(-45.0), "vx": 0.0, "vy": 0.0, "valpha": 0.0,
         "xfoot_f": 3.0, "beta_r": math.pi / 4},
    ),
    "table-5.4": (
        "flight",
        {"x": 0.0, "y": 10.0, "alpha": math.radians(-45.0), "vx": 0.0, "vy": 15.0, "valpha": 0.0,
         "beta_r": math.pi / 4, "beta_f": math.pi},
    ),
}


def br_drawing(mode, x, p):
    """The ground, the bar between its hips (x +- d/2 (cos alpha, sin
    alpha)) and a spring leg at each: from its pinned foot (xfoot_f,
    xfoot_r) on the ground, or in the air at rest length along alpha + beta
    (foot to hip, from +x); front dark, rear red."""
    values = x.as_dict()
    c, s = math.cos(x.alpha), math.sin(x.alpha)
    hips = {"f": (x.x + 0.5 * p.d * c, x.y + 0.5 * p.d * s), "r": (x.x - 0.5 * p.d * c, x.y - 0.5 * p.d * s)}
    shapes = [Ground(), Line([hips["r"], hips["f"]], color="#1f3b73", width=5.0)]
    for side, color in (("f", "#333333"), ("r", "#b5523b")):
        hip = hips[side]
        if f"xfoot_{side}" in values:
            foot = (values[f"xfoot_{side}"], 0.0)
        else:
            angle = x.alpha + values[f"beta_{side}"]
            foot = (hip[0] - p.l0 * math.cos(angle), hip[1] - p.l0 * math.sin(angle))
        shapes += [Spring(foot, hip, coils=8, radius=0.04 * p.l0, color=color),
                   Circle(foot, 0.015 * p.l0, color=color, fill=color)]
    shapes.append(Circle((x.x, x.y), 0.03 * p.d, color="#1f3b73", fill="#4a78c2"))
    return shapes


def bar_robot() -> Model:
    """The bar-mass robot of Dilmac-thesis ch. 5 (see the module docstring)."""
    ends = (
        Event("front_end_ground", br_front_end_h, -1, terminal="front end of the bar on the ground"),
        Event("rear_end_ground", br_rear_end_h, -1, terminal="rear end of the bar on the ground"),
    )
    ds = Mode(
        "double_stance", DS_STATES, br_ds_flow,
        events=(
            Event("liftoff_f", br_len_f6_h, +1, target="rear_stance", reset=br_ds_to_rs,
                  doc="front leg back at rest length"),
            Event("liftoff_r", br_len_r7_h, +1, target="front_stance", reset=br_ds_to_fs,
                  doc="rear leg back at rest length"),
        ) + ends,
        doc="sec. 5.2, eq. 5.1-5.11: both feet pinned",
    )
    fs = Mode(
        "front_stance", FS_STATES, br_fs_flow,
        events=(
            Event("liftoff_f", br_len_f6_h, +1, target="flight", reset=br_fs_to_fl),
            Event("touchdown_r", br_td_r7_h, -1, target="double_stance", reset=br_fs_to_ds, when=br_td_r7_when,
                  doc="rear foot (eq. 5.12) reaches the ground"),
        ) + ends,
        doc="sec. 5.3: front foot pinned, rear leg at rest length and constant beta_r",
    )
    rs = Mode(
        "rear_stance", RS_STATES, br_rs_flow,
        events=(
            Event("liftoff_r", br_len_r6_h, +1, target="flight", reset=br_rs_to_fl),
            Event("touchdown_f", br_td_f7_h, -1, target="double_stance", reset=br_rs_to_ds, when=br_td_f7_when,
                  doc="front foot (eq. 5.14) reaches the ground"),
        ) + ends,
        doc="rear foot pinned, front leg at rest length and constant beta_f",
    )
    fl = Mode(
        "flight", FL_STATES, br_fl_flow,
        events=(
            Event("touchdown_f", br_td_f7_h, -1, target="front_stance", reset=br_fl_to_fs,
                  when=br_td_f7_when),
            Event("touchdown_r", br_td_r6_h, -1, target="rear_stance", reset=br_fl_to_rs,
                  when=br_td_r6_when),
            Event("apex", br_apex_h, -1, doc="top of the flight (observer)"),
        ) + ends,
        doc="sec. 5.4, eq. 5.12-5.15: ballistic bar, legs at rest length, constant betas",
    )
    apex = Section(
        name="apex",
        mode="flight",
        event="apex",
        coords=("y", "alpha", "vx", "valpha", "beta_r", "beta_f"),
        lift=br_apex_lift,
        reduce=br_apex_reduce,
        doc="flight apex (x = 0, vy = 0)",
    )
    table = {q.name: q.default for q in PARAMS}
    mode0, x0 = INITIAL_CONDITIONS["table-5.2"]
    return Model(
        name="bar-robot",
        params=PARAMS,
        modes=(ds, fs, rs, fl),
        sections=(apex,),
        initial_mode=mode0,
        x0=dict(x0),
        presets={"dilmac": table, "table-5.2": table, "table-5.3": table, "table-5.4": table},
        initial_conditions=INITIAL_CONDITIONS,
        helpers=(br_leg_force, Helper(br_body, x="double_stance", dx="double_stance"), br_copy_body,
                 Helper(br_beta_front, x="double_stance"), Helper(br_beta_rear, x="double_stance")),
        doc=__doc__,
        drawing=br_drawing,
        no_gait_reason=("Dilmac-thesis ch. 5 runs the uncontrolled robot from Tables 5.2-5.4 and gives no "
                        "periodic gait (each leg keeps its liftoff angle); run those with --initial table-5.x"),
    )
