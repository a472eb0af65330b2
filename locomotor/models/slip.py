r"""Spring-loaded inverted pendulum (SLIP): a point mass on a massless linear
spring leg, dimensional, with a fixed touchdown angle.

Seyfarth, Geyer, Guenther & Blickhan (J. Biomech. 2002) parameters are the
defaults: m = 80 kg, L0 = 1 m, k = 20 kN/m, touchdown angle 68 deg from the
ground, and the energy of an apex 1 m high at 5 m/s.

Flight (ballistic):

.. math::

    \ddot{x} = 0, \qquad \ddot{y} = -g

touchdown when the foot, held at the touchdown angle alpha (from the
horizontal, foot ahead of the hip), reaches the ground:
y = L0 sin(alpha) while falling; the foot is then fixed at
xf = x + L0 cos(alpha).  Stance, with leg length l = sqrt((x - xf)^2 + y^2):

.. math::

    m \ddot{x} = k (L_0 - l) \frac{x - x_f}{l} \\
    m \ddot{y} = k (L_0 - l) \frac{y}{l} - m g

liftoff when the leg is back to its rest length, l = L0, while extending.
The total energy E = m (vx^2 + vy^2)/2 + m g y + k (L0 - l)^2 / 2 is
conserved; the apex return map at fixed E is one-dimensional (apex height).

States: flight (x, y, vx, vy); stance adds the foot position xf, set by the
touchdown transition map (the dimension changes 4 -> 5 -> 4).

Leg-placement policies (``slip(policy=...)``), AKH-factored eq. 15 in
dimensional form.  With the paper's leg angle phi (the hip seen from the
foot, from the vertical, positive with the hip ahead), flight entered from
(y0, vy0) at liftoff and tau the time since liftoff:

.. math::

    \phi(\tau) = k_\mathrm{rec} \arccos(y_0 / L_0) + a(\tau - l_\mathrm{rec} v_{y0} / g), \\
    a(s) = \alpha_A + \omega s \quad (s \geq 0), \qquad a(s) = 0 \quad (s < 0)

(the dimensionless eq. 15 with t-bar = t sqrt(g/L0), zdot-bar = vy /
sqrt(g L0), omega-bar = omega sqrt(L0/g)).  Touchdown is eq. 11:
y = L0 cos(phi(tau)) with phi in (3 pi/2, 2 pi) mod 2 pi (the foot ahead of
the hip), a threshold on the state, the liftoff state and the time since
liftoff.  ``"fixed"`` is the touchdown angle alpha above; ``"retraction"``
is k_rec = 0, l_rec = 1 (the leg at alpha_A at the apex, then rotating at
omega); ``"recirculation"`` the whole family.  For policies that use the
liftoff state, return maps belong on the ``liftoff`` section (the apex
section's lifted state is no liftoff state).
"""
from __future__ import annotations

import math

from ..drawing import Circle, Ground, Spring
from ..model import Event, Helper, Mode, Model, ModelError, Param, Section
from .slip_akh import akh_in_touchdown_quadrant, akh_leg_angle

# --- flight --------------------------------------------------------------
def slip_flight(t, x, p, dx):
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = 0.0
    dx.vy = -p.g


def slip_ballistic(tau, xe, p, x):
    x.x = xe.x + xe.vx * tau
    x.y = xe.y + xe.vy * tau - 0.5 * p.g * tau * tau
    x.vx = xe.vx
    x.vy = xe.vy - p.g * tau


def slip_ballistic_step(xe, p):
    # threshold sampling spacing along the parabola: 1/16 of the pendulum
    # time sqrt(L0/g); two touchdown crossings closer than that would need an
    # apex within ~g dt^2/8 (a few mm at L0 = 1 m) of touchdown height
    return math.sqrt(p.L0 / p.g) / 16.0


def slip_touchdown_height(x, xe, tau, p):
    return x.y - p.L0 * p.sin_alpha


def slip_place_foot(x, p, xn):
    # the leg of rest length L0 reaches from the hip down to the ground ahead
    xn.x = x.x
    xn.y = x.y
    xn.vx = x.vx
    xn.vy = x.vy
    xn.xf = x.x + math.sqrt(max(0.0, p.L0 * p.L0 - x.y * x.y))


def slip_retraction_angle(tau, xe, p):
    return akh_leg_angle(tau, xe.y / p.L0, xe.vy / p.g, 0.0, 1.0, p.alpha_A, p.omega)


def slip_recirculation_angle(tau, xe, p):
    return akh_leg_angle(tau, xe.y / p.L0, xe.vy / p.g, p.k_rec, p.l_rec, p.alpha_A, p.omega)


def slip_touchdown_retraction(x, xe, tau, p):
    return x.y - p.L0 * math.cos(slip_retraction_angle(tau, xe, p))


def slip_foot_ahead_retraction(x, xe, tau, p):
    return akh_in_touchdown_quadrant(slip_retraction_angle(tau, xe, p))


def slip_touchdown_recirculation(x, xe, tau, p):
    return x.y - p.L0 * math.cos(slip_recirculation_angle(tau, xe, p))


def slip_foot_ahead_recirculation(x, xe, tau, p):
    return akh_in_touchdown_quadrant(slip_recirculation_angle(tau, xe, p))


def slip_policy_step(xe, p):
    # thresholds sampled every 0.02 rad of leg rotation, and at least 1/16 of sqrt(L0/g)
    return min(math.sqrt(p.L0 / p.g) / 16.0, 0.02 / (abs(p.omega) + 1e-12))


def slip_vertical_velocity(x, xe, tau, p):
    return x.vy


def slip_body_height(x, xe, tau, p):
    return x.y


# --- stance --------------------------------------------------------------
def slip_stance(t, x, p, dx):
    rx = x.x - x.xf
    ry = x.y
    leg = math.sqrt(rx * rx + ry * ry)
    push = p.k * (p.L0 - leg) / (p.m * leg)
    dx.x = x.vx
    dx.y = x.vy
    dx.vx = push * rx
    dx.vy = push * ry - p.g
    dx.xf = 0.0


def slip_leg_extension(x, xe, tau, p):
    rx = x.x - x.xf
    return math.sqrt(rx * rx + x.y * x.y) - p.L0


def slip_release_foot(x, p, xn):
    xn.x = x.x
    xn.y = x.y
    xn.vx = x.vx
    xn.vy = x.vy


# --- apex sections -------------------------------------------------------
def slip_apex_lift(z, p, s, x):
    x.x = 0.0
    x.y = z[0]
    x.vx = math.sqrt(max(0.0, 2.0 * (s[0] / p.m - p.g * z[0])))
    x.vy = 0.0


def slip_apex_reduce(x, p, s, z):
    z[0] = x.y


def slip_liftoff_lift(z, p, s, x):
    # foot at the origin, hip at unit leg length ahead of it, speed from E
    x.x = math.sqrt(max(0.0, p.L0 * p.L0 - z[0] * z[0]))
    x.y = z[0]
    x.vx = math.sqrt(max(0.0, 2.0 * (s[0] / p.m - p.g * z[0]) - z[1] * z[1]))
    x.vy = z[1]


def slip_liftoff_reduce(x, p, s, z):
    z[0] = x.y
    z[1] = x.vy


def slip_apex_state_lift(z, p, s, x):
    x.x = 0.0
    x.y = z[0]
    x.vx = z[1]
    x.vy = 0.0


def slip_apex_state_reduce(x, p, s, z):
    z[0] = x.y
    z[1] = x.vx


# --- drawing (plain Python, never compiled) -------------------------------
def slip_flight_foot(policy: str, x, p) -> tuple[float, float]:
    """Where the foot of the rest-length leg is in flight: at the fixed
    touchdown angle alpha ahead of the hip, or for a policy at its leg angle
    phi(tau) (the hip seen from the foot, from the vertical)."""
    if policy == "fixed":
        a = math.radians(p.alpha)
        return x.x + p.L0 * math.cos(a), x.y - p.L0 * math.sin(a)
    entry = x.entry if x.entry is not None else x
    angle = slip_retraction_angle if policy == "retraction" else slip_recirculation_angle
    phi = angle(x.time_in_mode, entry, p)
    return x.x - p.L0 * math.sin(phi), x.y - p.L0 * math.cos(phi)


def slip_drawing(policy: str):
    """The SLIP's drawing: the ground, the spring leg from the foot to the
    point mass, the foot fixed on the ground in stance and held at the
    touchdown angle (at rest length) in flight."""
    def draw(mode, x, p):
        foot = (x.xf, 0.0) if mode == "stance" else slip_flight_foot(policy, x, p)
        return [Ground(),
                Spring(foot, (x.x, x.y), coils=7, radius=0.05 * p.L0, color="#333333"),
                Circle(foot, 0.02 * p.L0, color="#333333", fill="#333333"),
                Circle((x.x, x.y), 0.08 * p.L0, color="#1f3b73", fill="#4a78c2")]
    return draw


def _touchdown_height(params):
    """L0 sin(alpha) with a fixed touchdown angle; a policy's touchdown height
    varies from stride to stride, and only the ground bounds an apex."""
    if "alpha" not in params:
        return 0.0
    return params["L0"] * math.sin(math.radians(params["alpha"]))


def _check_apex(z, params, fixed):
    y = z["y"]
    y_td = _touchdown_height(params)
    y_max = fixed["E"] / (params["m"] * params["g"])
    if not (y_td < y < y_max):
        raise ModelError(
            f"apex height y = {y!r} m is out of range; allowed: ({y_td:.6g}, {y_max:.6g}) m "
            f"(above the touchdown height L0 sin(alpha), below E/(m g))"
        )


def _check_apex_energy(params, fixed):
    y_td = _touchdown_height(params)
    e_min = params["m"] * params["g"] * y_td
    if not fixed["E"] > e_min:
        raise ModelError(
            f"section constant E = {fixed['E']!r} J is out of range; allowed: ({e_min:.6g}, inf) J "
            "(above m g L0 sin(alpha), the energy of an apex at touchdown height)"
        )


def _check_apex_state(z, params, fixed):
    y_td = _touchdown_height(params)
    if not z["y"] > y_td:
        raise ModelError(
            f"apex height y = {z['y']!r} m is out of range; allowed: ({y_td:.6g}, inf) m "
            "(above the touchdown height L0 sin(alpha))"
        )
    if not z["vx"] > 0:
        raise ModelError(f"apex speed vx = {z['vx']!r} m/s is out of range; allowed: (0, inf) m/s")


def _check_liftoff(z, params, fixed):
    y, vy = z["y"], z["vy"]
    if not 0.0 < y < params["L0"]:
        raise ModelError(f"liftoff height y = {y!r} m is out of range; allowed: (0, {params['L0']:g}) m")
    if not vy > 0:
        raise ModelError(f"liftoff vertical speed vy = {vy!r} m/s is out of range; allowed: (0, inf) m/s")
    if 2.0 * (fixed["E"] / params["m"] - params["g"] * y) - vy * vy <= 0:
        raise ModelError(f"liftoff state y = {y!r} m, vy = {vy!r} m/s needs more energy than E = {fixed['E']:g} J")


POLICIES = ("fixed", "retraction", "recirculation")
POLICY_SUMMARIES = {
    "fixed": "",
    "retraction": ("SLIP with leg retraction: the leg at alpha_A at the apex, then rotating at omega "
                   "(AKH-factored eq. 15 with k_rec = 0, l_rec = 1), dimensional.\n\n"),
    "recirculation": ("SLIP with AKH-factored's leg-recirculation family (eq. 15-17): the touchdown "
                      "angle from the liftoff angle and the time since liftoff, dimensional.\n\n"),
}


def apex_energy(m: float = 80.0, g: float = 9.81, height: float = 1.0, speed: float = 5.0) -> float:
    """Total energy [J] of an apex at ``height`` [m] and forward ``speed`` [m/s]."""
    return m * g * height + 0.5 * m * speed * speed


# The recirculation policy reads the liftoff state, so its default section is
# liftoff (an apex state is no liftoff state) and its default start the state
# just after liftoff on its gait at the defaults (E of a 1 m apex at 5 m/s,
# k_rec = 1: neutral, eigenvalues -0.912 +- 0.410 i on the unit circle).
RECIRCULATION_GAIT = {"x": math.sqrt(1.0 - 0.933685031966 ** 2), "y": 0.933685031966,
                      "vx": math.sqrt(2.0 * (apex_energy() / 80.0 - 9.81 * 0.933685031966) - 0.269487247371 ** 2),
                      "vy": 0.269487247371}


def _liftoff_first(policy: str, sections: tuple) -> tuple:
    if policy != "recirculation":
        return sections
    return tuple(s for s in sections if s.name == "liftoff") + tuple(s for s in sections if s.name != "liftoff")


def slip(flight: str = "closed-form", policy: str = "fixed") -> Model:
    """The dimensional SLIP with a leg-placement ``policy`` (see the module
    docstring).  ``flight="integrated"`` integrates the flight phase like the
    stance (for benchmarks against other integrators) instead of using its
    closed form."""
    if flight not in ("closed-form", "integrated"):
        raise ModelError(f"flight = {flight!r}; allowed: 'closed-form', 'integrated'")
    if policy not in POLICIES:
        raise ModelError(f"policy = {policy!r}; allowed: {', '.join(POLICIES)}")
    fell = "the body reached the ground"
    extra: tuple[Param, ...] = ()
    derived = {}
    helpers: tuple = ()
    if policy == "fixed":
        touchdown = Event("touchdown", slip_touchdown_height, -1, target="stance", reset=slip_place_foot,
                          doc="y = L0 sin(alpha) while falling")
        step = slip_ballistic_step
        derived = {"sin_alpha": lambda q: math.sin(math.radians(q["alpha"]))}
    else:
        helpers = (akh_leg_angle, akh_in_touchdown_quadrant,
                   Helper(slip_retraction_angle if policy == "retraction" else slip_recirculation_angle,
                          xe="flight"))
        thr, cond = ((slip_touchdown_retraction, slip_foot_ahead_retraction) if policy == "retraction"
                     else (slip_touchdown_recirculation, slip_foot_ahead_recirculation))
        touchdown = Event("touchdown", thr, -1, target="stance", reset=slip_place_foot, when=cond,
                          doc="eq. 11: y = L0 cos(phi(tau)), foot ahead of the hip")
        step = slip_policy_step
        if policy == "recirculation":
            extra += (Param("k_rec", 1.0, "", 0.0, closed="low", doc="weight of the liftoff angle (eq. 15)"),
                      Param("l_rec", 0.0, "", 0.0, closed="low", doc="delay in units of vy0/g (eq. 15)"))
        # defaults: recirculation as AKH-factored Fig. 2 (alpha_A = pi, omega-bar
        # = 14 at L0 = 1 m); retraction a stable gait at the default energy
        extra += (Param("alpha_A", math.pi if policy == "recirculation" else 2 * math.pi - 0.42, "rad",
                        doc="leg angle offset of eq. 15 (from the vertical, AKH convention)"),
                  Param("omega", 14.0 * math.sqrt(9.81) if policy == "recirculation" else 0.5, "rad/s",
                        doc="leg rotation rate (eq. 15)"))
    flight_mode = Mode(
        "flight",
        ("x", "y", "vx", "vy"),
        slip_flight,
        events=(
            touchdown,
            Event("apex", slip_vertical_velocity, -1, doc="vy = 0 from above: highest point"),
            Event("ground", slip_body_height, -1, terminal=fell),
        ),
        closed_form=slip_ballistic if flight == "closed-form" else None,
        closed_form_step=step if flight == "closed-form" else None,
        symmetry=(-1.0, 1.0, 1.0, -1.0),
    )
    stance_mode = Mode(
        "stance",
        ("x", "y", "vx", "vy", "xf"),
        slip_stance,
        events=(
            Event("liftoff", slip_leg_extension, +1, target="flight", reset=slip_release_foot,
                  doc="leg back at rest length while extending"),
            Event("ground", slip_body_height, -1, terminal=fell),
        ),
        symmetry=(-1.0, 1.0, 1.0, -1.0, -1.0),
    )
    energy = Param("E", apex_energy(), "J", 0.0, doc="total energy (default: 1 m apex at 5 m/s, m = 80 kg)")
    name = "slip" + ("" if policy == "fixed" else f"-{policy}") + ("" if flight == "closed-form" else "-integrated-flight")
    return Model(
        name=name,
        params=(
            Param("m", 80.0, "kg", 0.0, doc="body mass"),
            Param("L0", 1.0, "m", 0.0, doc="leg rest length"),
            Param("k", 20000.0, "N/m", 0.0, doc="leg stiffness"),
        # only the fixed policy has a touchdown angle: the others would list it unused
        ) + ((Param("alpha", 68.0, "deg", 0.0, 90.0, doc="touchdown angle from the ground"),)
             if policy == "fixed" else ()) + (
            Param("g", 9.81, "m/s^2", 0.0, doc="gravity"),
        ) + extra,
        derived=derived,
        modes=(flight_mode, stance_mode),
        sections=_liftoff_first(policy, (
            Section("apex", "flight", "apex", ("y",), slip_apex_lift, slip_apex_reduce,
                    fixed=(energy,), check=_check_apex,
                    doc="apex height at fixed total energy E", check_fixed=_check_apex_energy),
            Section("apex-state", "flight", "apex", ("y", "vx"), slip_apex_state_lift,
                    slip_apex_state_reduce, check=_check_apex_state,
                    doc="apex height and forward speed (energy conservation makes one eigenvalue 1)"),
            Section("liftoff", "stance", "liftoff", ("y", "vy"), slip_liftoff_lift, slip_liftoff_reduce,
                    fixed=(energy,), check=_check_liftoff,
                    doc="AKH-factored's map on (y, vy) at liftoff, at fixed energy"),
        )),
        initial_mode="flight",
        x0=RECIRCULATION_GAIT if policy == "recirculation" else {"x": 0.0, "y": 1.0, "vx": 5.0, "vy": 0.0},
        helpers=helpers,
        doc=POLICY_SUMMARIES[policy] + __doc__,
        drawing=slip_drawing(policy),
    )


def energy(x, params: dict, mode: str) -> float:
    """Total mechanical energy [J] of a state (flight or stance)."""
    m, g, k, l0 = params["m"], params["g"], params["k"], params["L0"]
    s = dict(zip(("x", "y", "vx", "vy", "xf"), x))   # the stance's states; flight's are its first four
    e = 0.5 * m * (s["vx"] ** 2 + s["vy"] ** 2) + m * g * s["y"]
    if mode == "stance":
        leg = math.hypot(s["x"] - s["xf"], s["y"])
        e += 0.5 * k * (l0 - leg) ** 2
    return e
