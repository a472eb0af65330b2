"""Steinkamp's passive hopper: two planar rigid bodies joined by a leaf spring
(Stiesberg, van Oijen & Ruina, "Steinkamp's toy can hop 100 times but can't
stand up", ASME J. Mechanisms Robotics 9(1), 011013, 2017; short name
Steinkamp-hopper), sec. 3.  The variant here is the paper's GS model: the
slot of the pin-in-slot inextensibility constraint is fixed in the body
(``steinkamp_hopper(slot="leg")``, the TvO model, reads the same equations
with the slot along the leg; ``held=True`` adds the hand of sec. 6.1).

Frames (sec. 3.1.1, Fig. 7b).  The ground frame is aligned with the ramp:
X downhill along the slope, Y normal to it, gravity (g sin gamma, -g cos
gamma).  The hinge frame is fixed in the body at the spring-relaxed hinge,
x forward, y along the slot (up); the leaf spring lies along x.  In the
spring-relaxed state the body COM is at (r0x, r0y), the leg COM at (r1x,
r1y) and the foot centre at (l - r_f)(sin alpha, -cos alpha) in that frame
(l: hinge to the far edge of the foot along the line through the foot
centre; alpha: leg angle from the body's -y axis, forward positive).

Deformation (eq. 1).  The leg's pin slides a distance d along the slot and
the leg turns by theta relative to the body: the leg frame is the hinge
frame translated by d along y and turned by theta.  These are the
generalized coordinates, so the slot constraint holds exactly by
construction (no projection, no drift).  The spring force and torque on
(d, theta) are -(K [d, theta] + C [d', theta']) with

* eq. 2, K = EI/L [[12/L^2, -6b/L], [-6b/L, 4]] (b = 1: Euler-Bernoulli
  clamped beam; the sign of b is the sign convention of a beam running from
  its clamp on the body in the +x direction of the hinge frame to the leg,
  d up, theta counter-clockwise);
* eq. 3, C = R(c3)^T diag(c1^2, c2^2) R(c3) in the nondimensional units
  (length l, time sqrt(l/g), mass m0) of sec. 3.1.1, acting on (d/l, theta):
  c1, c2 are dimensionless, c3 an angle.

Flight (5 DOF, sec. 3.1): x = (X0, Y0, phi, d, theta) and their rates, X0,
Y0 the body COM, phi the body angle (counter-clockwise).  The leg angle is
psi = phi + theta.

Stance (3 DOF): the round foot rolls without slipping, so its centre is at
(xc - r_f psi, r_f) with xc constant in a stance phase; x = (phi, d, theta,
rates, xc).  Both constraints (no penetration, rolling) hold exactly by
construction.

Equations of motion: M(q) q'' = sum_i J_i^T m_i (g - a_i) + Q_spring, J_i
the Jacobian of body i's COM in the chosen coordinates and a_i its
velocity-dependent acceleration (the virtual power form of sec. 4).

Foot strike: plastic in both directions (sec. 3); the impulse acts at the
contact point only, so the post-strike stance velocities u+ solve
M_stance u+ = G^T M_flight q'-, G the stance-to-flight velocity map.  This
is angular momentum balance about the contact point for the whole hopper,
angular momentum of the body about the pin and momentum of the body along
the slot (the slot transmits no impulse along itself), which the tests
check.  Lift-off: the normal contact force, computed from the stance
accelerations, reaches zero (sec. 3.1); the state is continuous there.

Parameters (the 19 of sec. 3.1.1: 8 geometric, 11 mechanical), SI units.
The paper's Appendix A (the parameter table) is not available.  Each
parameter's provenance is in :data:`PROVENANCE` and its doc string:
measured (stated in sec. 2 and 3.2: m0 = 0.403 kg, m1 = 0.012 kg,
r_f = 0.016 m, gamma = 0.079 rad), identified, or assumed (r1x, r1y,
alpha, I1, b, and l and c3, which the targets cannot separate from I0 and
c1).  The identified ones (r0y, r0x, I0, EI, L, c1, c2)
come from :func:`locomotor.reproduce.steinkamp.identify_hopper`: least
squares with bounds on every quantity the paper states about the gait
(period, stance time, speed, overall COM height ~18 cm, the leg's ~0.4
rad swing, the clamped-body swing decay of 6.5 s, the speed eigenvalue
1.03, the totter pair 0.985 at arg 0.558, only the speed mode unstable);
:data:`IDENTIFIED` holds the result with each target's residual and each
parameter's interval.  These are the model's defaults (preset
``identified``), and its x0 the state just after a strike on that gait.
The earlier set, l = 0.14 m with r0x, c2, EI, L fitted to period, stance
and speed only, is the preset ``gait-fit`` (:data:`FIT`); ``initial`` is
where that fit started.  The paper's "dimensionless modal damping 0.837"
is in a normalisation it does not give and cannot be eq. 3's c1 in (l, g,
m0) units: that would damp the swing mode several times critically; the
decay time itself (:func:`clamped_leg_decay_times`) is the target.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..drawing import Circle, Ground, Line, Polygon
from ..model import (
    Event, Helper, LocomotorRuntimeError, Mode, Model, ModelError, Param, Section, StateLayout, StateVector,
)

__all__ = [
    "steinkamp_hopper", "PARAMS", "FLIGHT_STATES", "STANCE_STATES", "SECTION_COORDS", "flight_view", "stance_view",
    "stiffness_matrix", "damping_matrix", "clamped_leg_modes", "swing_mode_damping",
    "flight_accel", "stance_accel", "strike_velocities", "body_positions", "energy",
    "momentum_about", "GaitMetrics", "hop_metrics", "foot_point", "foot_path", "mode_shares", "flight_state_scale",
    "mean_hand_force", "release", "FIT", "IDENTIFIED", "PROVENANCE", "INITIAL_GUESS", "nondimensional", "clamped_leg_decay_times", "com_height",
]

FLIGHT_STATES = ("X0", "Y0", "phi", "d", "theta", "X0dot", "Y0dot", "phidot", "ddot", "thetadot")
STANCE_STATES = ("phi", "d", "theta", "phidot", "ddot", "thetadot", "xc")
# the generalized coordinates q and their rates, as the paper's M q'' = ... indexes them
FLIGHT_FAMILIES = {"q": FLIGHT_STATES[:5], "qdot": FLIGHT_STATES[5:10]}
STANCE_FAMILIES = {"q": STANCE_STATES[:3], "qdot": STANCE_STATES[3:6]}
FLIGHT_LAYOUT = StateLayout.of("flight", FLIGHT_STATES, FLIGHT_FAMILIES)
STANCE_LAYOUT = StateLayout.of("stance", STANCE_STATES, STANCE_FAMILIES)
SECTION_COORDS = ("phi", "d", "theta", "phidot", "ddot", "thetadot")

PARAMS = (
    # geometric (8), sec. 3.1.1 and Fig. 7b
    Param("r0x", 0.0, "m", -0.1, 0.1, doc="body+tail COM, hinge frame x"),
    Param("r0y", 0.045, "m", -0.1, 0.3, doc="body+tail COM, hinge frame y"),
    Param("r1x", 0.0, "m", -0.1, 0.1, doc="leg COM, hinge frame x"),
    Param("r1y", -0.08, "m", -0.3, 0.1, doc="leg COM, hinge frame y"),
    Param("l", 0.14, "m", 0.0, 1.0, doc="hinge to far edge of the foot"),
    Param("alpha", 0.0, "rad", -0.5, 0.5, doc="relaxed leg angle from the body's -y axis"),
    Param("r_f", 0.016, "m", 0.0, 0.1, closed="low", doc="foot radius"),
    Param("gamma", 0.079, "rad", -0.5, 0.5, doc="ramp slope"),
    # mechanical (11), sec. 3.1.1 and Fig. 7c
    Param("m0", 0.403, "kg", 0.0, 10.0, doc="body and tail mass"),
    Param("I0", 0.004, "kg m^2", 0.0, 1.0, doc="body+tail moment of inertia about its COM"),
    Param("m1", 0.012, "kg", 0.0, 1.0, doc="leg mass"),
    Param("I1", 2.0e-5, "kg m^2", 0.0, 0.1, doc="leg moment of inertia about its COM"),
    Param("g", 9.81, "m/s^2", 0.0, 100.0, closed="low", doc="gravitational acceleration"),
    Param("EI", 0.004, "N m^2", 0.0, 10.0, doc="leaf spring bending stiffness, eq. 2"),
    Param("L", 0.012, "m", 0.0, 0.2, doc="leaf spring length, eq. 2"),
    Param("b", 1.0, "", -1.1547, 1.1547, doc="eq. 2 coupling (1: beam theory; K > 0 for b^2 < 4/3)"),
    Param("c1", 0.02125, "", 0.0, 10.0, closed="low", doc="eq. 3, sqrt of the first modal damping, nondimensional"),
    Param("c2", 0.0, "", 0.0, 10.0, closed="low", doc="eq. 3, sqrt of the second modal damping, nondimensional"),
    Param("c3", -1.528, "rad", -math.pi, math.pi, closed="both", doc="eq. 3, rotation of the damping eigenvectors"),
)


# --------------------------------------------------------------- eq. 2 and 3
def _stiffness(q):
    k = q["EI"] / q["L"]
    return (12.0 * k / q["L"] ** 2, -6.0 * q["b"] * k / q["L"], 4.0 * k)


def _damping_nd(q):
    c, s = math.cos(q["c3"]), math.sin(q["c3"])
    a, e = q["c1"] ** 2, q["c2"] ** 2
    # R^T diag(a, e) R with R = [[c, -s], [s, c]]
    return (a * c * c + e * s * s, -a * c * s + e * s * c, a * s * s + e * c * c)


def _damping_dimensional(q):
    """eq. 3's C (in (d/l, theta), force / (m0 g), time sqrt(l/g)) in SI."""
    c11, c12, c22 = _damping_nd(q)
    m0, g, l = q["m0"], q["g"], q["l"]
    return (m0 * c11 * math.sqrt(g / l), m0 * c12 * math.sqrt(g * l), m0 * c22 * l * math.sqrt(g * l))


DERIVED = {
    "k_dd": lambda q: _stiffness(q)[0],
    "k_dt": lambda q: _stiffness(q)[1],
    "k_tt": lambda q: _stiffness(q)[2],
    "c_dd": lambda q: _damping_dimensional(q)[0],
    "c_dt": lambda q: _damping_dimensional(q)[1],
    "c_tt": lambda q: _damping_dimensional(q)[2],
    "foot_x": lambda q: (q["l"] - q["r_f"]) * math.sin(q["alpha"]),
    "foot_y": lambda q: -(q["l"] - q["r_f"]) * math.cos(q["alpha"]),
    "g_x": lambda q: q["g"] * math.sin(q["gamma"]),
    "g_y": lambda q: -q["g"] * math.cos(q["gamma"]),
    "slot_in_leg": lambda q: 0.0,
}


def stiffness_matrix(params) -> np.ndarray:
    """eq. 2, SI (N/m, N, N m/rad) on (d, theta)."""
    kdd, kdt, ktt = _stiffness(params)
    return np.array([[kdd, kdt], [kdt, ktt]])


def damping_matrix(params, dimensional: bool = True) -> np.ndarray:
    """eq. 3: SI on (d, theta) rates, or nondimensional on (d/l, theta)."""
    c = _damping_dimensional(params) if dimensional else _damping_nd(params)
    return np.array([[c[0], c[1]], [c[1], c[2]]])


def clamped_leg_mass(params) -> np.ndarray:
    """M of sec. 3.2: the leg's mass matrix on (d, theta) with the body clamped."""
    m1, I1, r1x, r1y = params["m1"], params["I1"], params["r1x"], params["r1y"]
    # leg COM at (0, d) + Rot(theta) r1: at theta = 0, d/dd = (0, 1), d/dtheta = (-r1y, r1x)
    return np.array([[m1, m1 * r1x], [m1 * r1x, m1 * (r1x ** 2 + r1y ** 2) + I1]])


def clamped_leg_modes(params):
    """(angular frequencies rad/s, mode shapes as columns) of the leg on the
    clamped body, swing (lowest) first."""
    M, K = clamped_leg_mass(params), stiffness_matrix(params)
    w2, V = np.linalg.eig(np.linalg.solve(M, K))
    order = np.argsort(w2.real)
    return np.sqrt(w2.real[order]), V.real[:, order]


def swing_mode_damping(params, decay_time: float = 6.5):
    """(c1, c3) of eq. 3 so that the swing mode of the clamped-body leg
    decays (amplitude by e) in ``decay_time`` seconds and C shares the
    eigenvectors of M^-1 K (sec. 3.2's modal damping assumption).

    In nondimensional units (d/l, theta, time sqrt(l/g), mass m0) the mode
    shape v of the swing mode, normalised, is C's first eigenvector
    (cos c3, -sin c3) and the modal equation m_v a'' + c1^2 a' + k_v a = 0
    decays as exp(-c1^2 t / (2 m_v)): c1^2 = 2 m_v / T, m_v = v^T M v
    (with c1^2 << 2 sqrt(m_v k_v), light damping)."""
    l, g, m0 = params["l"], params["g"], params["m0"]
    _, V = clamped_leg_modes(params)
    scale = np.diag([1.0 / l, 1.0])              # SI (d, theta) -> (d/l, theta)
    v = scale @ V[:, 0]
    v = v / np.linalg.norm(v)
    if v[0] < 0:
        v = -v
    M_nd = np.diag([l, 1.0]) @ clamped_leg_mass(params) @ np.diag([l, 1.0]) / (m0 * l * l)
    m_v = float(v @ M_nd @ v)
    T_nd = decay_time / math.sqrt(l / g)
    c3 = math.atan2(-v[1], v[0])
    return math.sqrt(2.0 * m_v / T_nd), c3


def clamped_leg_decay_times(params):
    """(swing, translational) e-folding amplitude decay times (s) of the
    leg's two damped modes on the clamped body (sec. 3.2's vibration
    experiment): the eigenvalues of M q'' + C q' + K q = 0 in SI, the
    swing mode the lower-frequency pair.  Exact (no light-damping or
    modal-damping assumption): what the paper's 6.5 s measures."""
    M, K, C = clamped_leg_mass(params), stiffness_matrix(params), damping_matrix(params)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    lam = np.linalg.eigvals(A)
    upper = sorted((e for e in lam if e.imag > 0), key=lambda e: e.imag)
    if len(upper) < 2:
        # an overdamped mode has no frequency: its slower real root sets its decay
        real = sorted(lam.real)
        return -1.0 / real[-1], -1.0 / real[0]
    return -1.0 / upper[0].real, -1.0 / upper[1].real


def com_height(params) -> float:
    """Height (m) of the whole hopper's COM above level ground, standing
    spring-relaxed on its foot with the body upright (hinge frame y
    vertical): sec. 2's "overall center-of-mass ... at a height of about
    18 cm".  The foot's lowest point is r_f below the foot centre, which
    is (l - r_f)(sin alpha, -cos alpha) from the hinge."""
    m0, m1 = params["m0"], params["m1"]
    com_y = (m0 * params["r0y"] + m1 * params["r1y"]) / (m0 + m1)
    return com_y + (params["l"] - params["r_f"]) * math.cos(params["alpha"]) + params["r_f"]


def nondimensional(params) -> dict:
    """The parameters in the units of sec. 3.1.1 (length l, acceleration g,
    mass m0): lengths / l, masses / m0, inertias / (m0 l^2), EI / (m0 g l^2)."""
    l, g, m0 = params["l"], params["g"], params["m0"]
    out = {}
    for name in ("r0x", "r0y", "r1x", "r1y", "r_f", "L"):
        out[name] = params[name] / l
    out.update(alpha=params["alpha"], gamma=params["gamma"], m1=params["m1"] / m0,
               I0=params["I0"] / (m0 * l * l), I1=params["I1"] / (m0 * l * l),
               EI=params["EI"] / (m0 * g * l * l), b=params["b"], c1=params["c1"], c2=params["c2"],
               c3=params["c3"])
    return out


# --------------------------------------------------------------- helpers (compiled)
def sk_solve(A, rhs, n, out):
    """out = A^-1 rhs for a small symmetric positive definite A (Gauss,
    no pivoting needed); A and rhs are overwritten."""
    for k in range(n):
        piv = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / piv
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            rhs[i] -= f * rhs[k]
    for i in range(n - 1, -1, -1):
        acc = rhs[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * out[j]
        out[i] = acc / A[i, i]


def sk_vectors(phi, d, theta, p, v):
    """Body COM -> pin (A), pin -> leg COM (B), pin -> foot centre (F), the
    slot direction e and dA/dtheta, in the ground frame:
    v = (Ax, Ay, Bx, By, Fx, Fy, ex, ey, dAx/dtheta, dAy/dtheta).

    The slot runs along the body's y axis (slot in the body, p.slot_in_leg
    = 0) or the leg's (slot in the leg, 1): e is at angle phi +
    slot_in_leg * theta, and only then does A depend on theta."""
    c = math.cos(phi)
    s = math.sin(phi)
    psi = phi + theta
    cp = math.cos(psi)
    sp = math.sin(psi)
    # e at angle phi + slot_in_leg * theta, from the sines already at hand for the two variants
    if p.slot_in_leg == 0.0:
        ex = -s
        ey = c
    elif p.slot_in_leg == 1.0:
        ex = -sp
        ey = cp
    else:
        ex = -math.sin(phi + p.slot_in_leg * theta)
        ey = math.cos(phi + p.slot_in_leg * theta)
    v[0] = -c * p.r0x + s * p.r0y + d * ex
    v[1] = -s * p.r0x - c * p.r0y + d * ey
    v[2] = cp * p.r1x - sp * p.r1y
    v[3] = sp * p.r1x + cp * p.r1y
    v[4] = cp * p.foot_x - sp * p.foot_y
    v[5] = sp * p.foot_x + cp * p.foot_y
    v[6] = ex
    v[7] = ey
    # d e / d eta = perp(e) = (-ey, ex)
    v[8] = -p.slot_in_leg * d * ey
    v[9] = p.slot_in_leg * d * ex


def sk_pin_bias(v, w, dd, wslot, d):
    """The velocity-dependent part of A'' (A = R(phi) a0 + d e, e turning at
    wslot): -w^2 A + (w^2 - wslot^2) d e + 2 wslot d' perp(e), as (x, y)."""
    k = (w * w - wslot * wslot) * d
    return (-w * w * v[0] + k * v[6] - 2.0 * wslot * dd * v[7],
            -w * w * v[1] + k * v[7] + 2.0 * wslot * dd * v[6])


def sk_spring(d, theta, dd, dtheta, p, f):
    """Generalized spring forces on (d, theta), eq. 1: -(K q + C q')."""
    f[0] = -(p.k_dd * d + p.k_dt * theta + p.c_dd * dd + p.c_dt * dtheta)
    f[1] = -(p.k_dt * d + p.k_tt * theta + p.c_dt * dd + p.c_tt * dtheta)


def sk_flight_jacobians(x, p, J0, J1, bias1):
    """COM Jacobians (2 x 5) of body and leg in flight, and the leg's
    velocity-dependent acceleration (the body's is zero)."""
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    w = x.phidot
    wpsi = x.phidot + x.thetadot
    dd = x.ddot
    for i in range(2):
        for j in range(5):
            J0[i, j] = 0.0
            J1[i, j] = 0.0
    J0[0, 0] = 1.0
    J0[1, 1] = 1.0
    J1[0, 0] = 1.0
    J1[1, 1] = 1.0
    J1[0, 2] = -v[1] - v[3]
    J1[1, 2] = v[0] + v[2]
    J1[0, 3] = v[6]
    J1[1, 3] = v[7]
    J1[0, 4] = -v[3] + v[8]
    J1[1, 4] = v[2] + v[9]
    # d/dt^2 (A + B) at fixed q'': A's bias less psi'^2 B
    abx, aby = sk_pin_bias(v, w, dd, x.phidot + p.slot_in_leg * x.thetadot, x.d)
    bias1[0] = abx - wpsi * wpsi * v[2]
    bias1[1] = aby - wpsi * wpsi * v[3]


def sk_flight_accel(x, p, qdd):
    """q'' in flight: M q'' = sum J^T m (g - a) + Q_spring."""
    sk_flight_dynamics(x, p, 0.0, 0.0, qdd)


def sk_flight_dynamics(x, p, fx, rmy, qdd):
    """q'' in flight with an external force fx along the ramp (X) on a body
    point at rmy (Y) from the body COM: M q'' = sum J^T m (g - a) + Q_spring + Q_ext."""
    J0 = np.empty((2, 5))
    J1 = np.empty((2, 5))
    bias1 = np.empty(2)
    sk_flight_jacobians(x, p, J0, J1, bias1)
    M = np.zeros((5, 5))
    rhs = np.zeros(5)
    for i in range(5):
        for j in range(5):
            M[i, j] = p.m0 * (J0[0, i] * J0[0, j] + J0[1, i] * J0[1, j]) \
                + p.m1 * (J1[0, i] * J1[0, j] + J1[1, i] * J1[1, j])
        rhs[i] = p.m0 * (J0[0, i] * p.g_x + J0[1, i] * p.g_y) \
            + p.m1 * (J1[0, i] * (p.g_x - bias1[0]) + J1[1, i] * (p.g_y - bias1[1]))
    # rotations: body phi (column 2), leg phi + theta (columns 2 and 4)
    M[2, 2] += p.I0 + p.I1
    M[2, 4] += p.I1
    M[4, 2] += p.I1
    M[4, 4] += p.I1
    f = np.empty(2)
    sk_spring(x.d, x.theta, x.ddot, x.thetadot, p, f)
    rhs[3] += f[0]
    rhs[4] += f[1]
    rhs[0] += fx
    rhs[2] -= fx * rmy
    sk_solve(M, rhs, 5, qdd)


def sk_stance_jacobians(x, p, J0, J1, bias0, bias1):
    """COM Jacobians (2 x 3) of body and leg in stance on (phi, d, theta),
    and their velocity-dependent accelerations."""
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    w = x.phidot
    dd = x.ddot
    wpsi = x.phidot + x.thetadot
    rf = p.r_f
    # R0 = F - Fv - A, R1 = F - Fv + B, F = (xc - r_f psi, r_f); perp(u) = (-uy, ux)
    J0[0, 0] = -rf + v[5] + v[1]
    J0[1, 0] = -v[4] - v[0]
    J0[0, 1] = -v[6]
    J0[1, 1] = -v[7]
    J0[0, 2] = -rf + v[5] - v[8]
    J0[1, 2] = -v[4] - v[9]
    J1[0, 0] = -rf + v[5] - v[3]
    J1[1, 0] = -v[4] + v[2]
    J1[0, 1] = 0.0
    J1[1, 1] = 0.0
    J1[0, 2] = J1[0, 0]
    J1[1, 2] = J1[1, 0]
    abx, aby = sk_pin_bias(v, w, dd, x.phidot + p.slot_in_leg * x.thetadot, x.d)
    bias0[0] = wpsi * wpsi * v[4] - abx
    bias0[1] = wpsi * wpsi * v[5] - aby
    bias1[0] = wpsi * wpsi * (v[4] - v[2])
    bias1[1] = wpsi * wpsi * (v[5] - v[3])


def sk_stance_accel(x, p, qdd):
    """q'' in stance; returns the normal contact force (N)."""
    return sk_stance_dynamics(x, p, 0.0, 0.0, qdd)


def sk_stance_mass(J0, J1, p, M):
    """The stance mass matrix on (phi, d, theta): J0^T m0 J0 + J1^T m1 J1
    (the COMs' velocity Jacobians) plus the bodies' inertias, I0 on phi and
    I1 on the leg's absolute angle phi + theta."""
    for i in range(3):
        for j in range(3):
            M[i, j] = p.m0 * (J0[0, i] * J0[0, j] + J0[1, i] * J0[1, j]) \
                + p.m1 * (J1[0, i] * J1[0, j] + J1[1, i] * J1[1, j])
    M[0, 0] += p.I0 + p.I1
    M[0, 2] += p.I1
    M[2, 0] += p.I1
    M[2, 2] += p.I1


def sk_stance_dynamics(x, p, fx, rmy, qdd):
    """q'' in stance with an external force fx along the ramp (X) on a body
    point at rmy (Y) from the body COM; returns the normal contact force (N)
    (fx has no normal component, so the normal force is the Y momentum rate
    less gravity either way)."""
    J0 = np.empty((2, 3))
    J1 = np.empty((2, 3))
    bias0 = np.empty(2)
    bias1 = np.empty(2)
    sk_stance_jacobians(x, p, J0, J1, bias0, bias1)
    M = np.empty((3, 3))
    sk_stance_mass(J0, J1, p, M)
    rhs = np.zeros(3)
    for i in range(3):
        rhs[i] = p.m0 * (J0[0, i] * (p.g_x - bias0[0]) + J0[1, i] * (p.g_y - bias0[1])) \
            + p.m1 * (J1[0, i] * (p.g_x - bias1[0]) + J1[1, i] * (p.g_y - bias1[1]))
    f = np.empty(2)
    sk_spring(x.d, x.theta, x.ddot, x.thetadot, p, f)
    rhs[1] += f[0]
    rhs[2] += f[1]
    for i in range(3):
        rhs[i] += fx * J0[0, i]
    rhs[0] -= fx * rmy
    sk_solve(M, rhs, 3, qdd)
    a0y = J0[1, 0] * qdd[0] + J0[1, 1] * qdd[1] + J0[1, 2] * qdd[2] + bias0[1]
    a1y = J1[1, 0] * qdd[0] + J1[1, 2] * qdd[2] + bias1[1]
    # the ground's normal force balances the Y momentum rate less gravity
    return p.m0 * a0y + p.m1 * a1y - (p.m0 + p.m1) * p.g_y


def sk_foot_centre_flight(x, p, out):
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    out[0] = x.X0 + v[0] + v[4]
    out[1] = x.Y0 + v[1] + v[5]


# --------------------------------------------------------------- flight mode
def sk_flight_flow(t, x, p, dx):
    qdd = np.empty(5)
    sk_flight_accel(x, p, qdd)
    for i in range(5):
        dx.q[i] = x.qdot[i]
        dx.qdot[i] = qdd[i]


def sk_touchdown(x, xe, tau, p):
    """Height of the foot's lowest point above the ramp."""
    fc = np.empty(2)
    sk_foot_centre_flight(x, p, fc)
    return fc[1] - p.r_f


def sk_strike_when(x, xe, tau, p):
    """Accept a strike only with the foot approaching the ramp (faster than
    0.1 mm/s): right after lift-off the foot leaves the ramp with zero
    normal velocity and acceleration, and a threshold a rounding error below
    zero must not re-enter stance."""
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    wpsi = x.phidot + x.thetadot
    # d/dt of Y0 + A_y + F_y: A' = w perp(A) + d' e + theta' dA/dtheta, F' = psi' perp(F)
    vy = x.Y0dot + x.phidot * v[0] + x.ddot * v[7] + x.thetadot * v[9] + wpsi * v[4]
    return vy < -1e-4


def sk_flight_fell(x, xe, tau, p):
    return x.phi * x.phi - 1.0


def sk_strike(x, p, xn):
    """Plastic foot strike (sec. 3, 4): M_stance u+ = G^T M_flight q'-."""
    fc = np.empty(2)
    sk_foot_centre_flight(x, p, fc)
    xn.phi = x.phi
    xn.d = x.d
    xn.theta = x.theta
    xn.xc = fc[0] + p.r_f * (x.phi + x.theta)
    J0f = np.empty((2, 5))
    J1f = np.empty((2, 5))
    b1f = np.empty(2)
    sk_flight_jacobians(x, p, J0f, J1f, b1f)
    v1x = 0.0
    v1y = 0.0
    for j in range(5):
        v1x += J1f[0, j] * x.qdot[j]
        v1y += J1f[1, j] * x.qdot[j]
    J0 = np.empty((2, 3))
    J1 = np.empty((2, 3))
    b0 = np.empty(2)
    b1 = np.empty(2)
    sk_stance_jacobians(xn, p, J0, J1, b0, b1)
    M = np.empty((3, 3))
    sk_stance_mass(J0, J1, p, M)
    rhs = np.zeros(3)
    for i in range(3):
        rhs[i] = p.m0 * (J0[0, i] * x.X0dot + J0[1, i] * x.Y0dot) + p.m1 * (J1[0, i] * v1x + J1[1, i] * v1y)
    rhs[0] += p.I0 * x.phidot + p.I1 * (x.phidot + x.thetadot)
    rhs[2] += p.I1 * (x.phidot + x.thetadot)
    u = np.empty(3)
    sk_solve(M, rhs, 3, u)
    xn.phidot = u[0]
    xn.ddot = u[1]
    xn.thetadot = u[2]


# --------------------------------------------------------------- stance mode
def sk_stance_flow(t, x, p, dx):
    qdd = np.empty(3)
    sk_stance_accel(x, p, qdd)
    for i in range(3):
        dx.q[i] = x.qdot[i]
        dx.qdot[i] = qdd[i]
    dx.xc = 0.0


def sk_normal_force(x, xe, tau, p):
    qdd = np.empty(3)
    return sk_stance_accel(x, p, qdd)


def sk_stance_fell(x, xe, tau, p):
    return x.phi * x.phi - 1.0


def sk_liftoff(x, p, xn):
    """Stance -> flight: the state is continuous (sec. 3.1)."""
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    psi = x.phi + x.theta
    fcx = x.xc - p.r_f * psi
    xn.X0 = fcx - v[4] - v[0]
    xn.Y0 = p.r_f - v[5] - v[1]
    xn.phi = x.phi
    xn.d = x.d
    xn.theta = x.theta
    J0 = np.empty((2, 3))
    J1 = np.empty((2, 3))
    b0 = np.empty(2)
    b1 = np.empty(2)
    sk_stance_jacobians(x, p, J0, J1, b0, b1)
    xn.X0dot = J0[0, 0] * x.phidot + J0[0, 1] * x.ddot + J0[0, 2] * x.thetadot
    xn.Y0dot = J0[1, 0] * x.phidot + J0[1, 1] * x.ddot + J0[1, 2] * x.thetadot
    xn.phidot = x.phidot
    xn.ddot = x.ddot
    xn.thetadot = x.thetadot


# --------------------------------------------------------------- section
def sk_lift_strike(z, p, s, x):
    for i in range(6):
        x[i] = z[i]
    x.xc = 0.0


def sk_reduce_strike(x, p, s, z):
    for i in range(6):
        z[i] = x[i]


# --------------------------------------------------------------- Python-side physics
def flight_view(x) -> StateVector:
    """A flight state (or a longer buffer led by one, a held hopper's) as a
    view by name (``x.phi``, ``x.qdot[i]``) of the same memory, to call the
    model's functions from Python."""
    return StateVector(x, FLIGHT_LAYOUT)


def stance_view(x) -> StateVector:
    """A stance state (or a longer buffer led by one) as a view by name."""
    return StateVector(x, STANCE_LAYOUT)


def _pv(model, params):
    return params if hasattr(params, "_names") and "k_dd" in params._names else model.param_vector(params)


def flight_accel(x, p) -> np.ndarray:
    out = np.empty(5)
    sk_flight_accel(flight_view(x), p, out)
    return out


def stance_accel(x, p):
    """(q'', normal force) in stance."""
    out = np.empty(3)
    n = sk_stance_accel(stance_view(x), p, out)
    return out, n


def strike_velocities(x, p) -> np.ndarray:
    xn = np.empty(7)
    sk_strike(flight_view(x), p, stance_view(xn))
    return xn


def body_positions(x, p, mode: str):
    """(R0, v0, omega0, R1, v1, omega1) of both COMs in the ground frame."""
    if mode == "stance":
        flight = flight_view(np.empty(10))
        sk_liftoff(stance_view(x), p, flight)
        x = flight
    else:
        x = flight_view(x)
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    J0 = np.empty((2, 5))
    J1 = np.empty((2, 5))
    b1 = np.empty(2)
    sk_flight_jacobians(x, p, J0, J1, b1)
    R0 = np.array([x.X0, x.Y0])
    R1 = R0 + v[0:2] + v[2:4]
    return R0, np.array([x.X0dot, x.Y0dot]), x.phidot, R1, J1 @ x.qdot, x.phidot + x.thetadot


def energy(x, p, mode: str) -> float:
    """Kinetic + gravitational + spring energy (J)."""
    R0, v0, w0, R1, v1, w1 = body_positions(x, p, mode)
    x = stance_view(x) if mode == "stance" else flight_view(x)
    d, th = x.d, x.theta
    K = np.array([[p.k_dd, p.k_dt], [p.k_dt, p.k_tt]])
    q = np.array([d, th])
    gvec = np.array([p.g_x, p.g_y])
    return (0.5 * p.m0 * v0 @ v0 + 0.5 * p.I0 * w0 ** 2 + 0.5 * p.m1 * v1 @ v1 + 0.5 * p.I1 * w1 ** 2
            - p.m0 * gvec @ R0 - p.m1 * gvec @ R1 + 0.5 * q @ K @ q)


def momentum_about(x, p, mode: str, point) -> float:
    """Angular momentum (kg m^2/s, counter-clockwise) of the hopper about a ground point."""
    R0, v0, w0, R1, v1, w1 = body_positions(x, p, mode)
    c = np.asarray(point, float)

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    return p.m0 * cross(R0 - c, v0) + p.I0 * w0 + p.m1 * cross(R1 - c, v1) + p.I1 * w1



# --------------------------------------------------------------- a hop's physics, read off a run
# These read a run (anything with the ``t``, ``x``, ``mode``, ``state`` and
# ``events_named`` of a Trajectory) or its states; the runs themselves are
# made above this layer (locomotor.reproduce.steinkamp_gait).
@dataclasses.dataclass(frozen=True)
class GaitMetrics:
    period_s: float
    stance_s: float
    step_m: float
    swing_rad: float        # forward swing of the leg (ground frame) in flight
    retraction_rad_s: float  # leg angular rate just before strike (< 0: retraction)
    speed_m_s: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def hop_metrics(model, traj, z) -> GaitMetrics:
    """Period, stance time, step length (the foot's advance), leg swing and
    retraction of the one hop ``traj`` ran from the post-strike point ``z``
    (stance, strike to strike)."""
    lift = traj.events_named("liftoff")
    strike = traj.events_named("strike")
    if not lift or not strike:
        raise LocomotorRuntimeError(f"the hop from z = {np.round(z, 6).tolist()} has no lift-off")
    psi = traj.state("phi") + traj.state("theta")
    flight = traj.mode == model.mode_index("flight")
    before = flight_view(strike[-1].x_before)
    step = float(stance_view(strike[-1].x_after).xc)   # it was 0 at the start and psi returns
    period = float(strike[-1].t)
    return GaitMetrics(period, float(lift[0].t), step, float(np.nanmax(psi[flight]) - psi[0]),
                       float(before.phidot + before.thetadot), step / period)


def foot_point(x, p, in_flight: bool) -> np.ndarray:
    """The foot centre (X, Y) in the ramp frame of a flight or a stance
    state (in stance it rolls: (xc - r_f psi, r_f))."""
    if in_flight:
        out = np.empty(2)
        sk_foot_centre_flight(flight_view(x), p, out)
        return out
    s = stance_view(x)
    return np.array([s.xc - p.r_f * (s.phi + s.theta), p.r_f])


def foot_path(model, p, traj) -> np.ndarray:
    """The foot centre (X, Y) in the ramp frame at each sample of ``traj``."""
    fl = model.mode_index("flight")
    out = np.empty((len(traj.t), 2))
    for i in range(len(traj.t)):
        out[i] = foot_point(traj.x[i], p, int(traj.mode[i]) == fl)
    return out


def mode_shares(vectors, z, p, spans: dict) -> np.ndarray:
    """For each eigenvector (columns, in SECTION_COORDS) of the strike map at
    the post-strike point ``z``, how much it moves the forward speed, the
    body pitch (totter), the leg swing and the bounce, each relative to how
    much that quantity varies over the gait's own hop (``spans``: the range
    of each section coordinate over the hop), so that a stiff leg spring
    does not make every mode look like swing; normalised to shares summing
    to one (columns: speed, totter, swing, bounce)."""
    base = np.asarray(z, float)
    vx_scale = abs(float(body_positions(np.concatenate([base, [0.0]]), p, "stance")[1][0]))

    def vel(zz):
        return body_positions(np.concatenate([zz, [0.0]]), p, "stance")[1]

    D = np.empty((2, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1e-6
        D[:, j] = (vel(base + e) - vel(base - e)) / 2e-6
    shares = []
    for k in range(vectors.shape[1]):
        v = dict(zip(SECTION_COORDS, vectors[:, k]))
        dv = D @ vectors[:, k]
        speed = abs(dv[0]) / max(vx_scale, 1e-12)
        totter = math.hypot(abs(v["phi"]) / spans["phi"], abs(v["phidot"]) / spans["phidot"])
        swing = math.hypot(abs(v["theta"]) / spans["theta"], abs(v["thetadot"]) / spans["thetadot"])
        bounce = math.hypot(abs(v["d"]) / spans["d"], abs(v["ddot"]) / spans["ddot"])
        tot = speed + totter + swing + bounce
        shares.append(np.array([speed, totter, swing, bounce]) / tot)
    return np.array(shares)


def flight_state_scale(p) -> np.ndarray:
    """Divisors that make a flight state nondimensional (length l, time
    sqrt(l/g0), g0 = 9.81 m/s^2 as the time scale even where g = 0)."""
    l, g0 = p.l, 9.81
    v, w = math.sqrt(g0 * l), math.sqrt(g0 / l)
    return np.array([l, l, 1.0, l, 1.0, v, v, w, v, w])


def mean_hand_force(model, strike) -> float:
    """The held hopper's hand's mean force on it along the ramp (N) over the
    hop that ends at the ``strike`` event: the impulse it gave (a state of
    the held stance mode) over the hop's time."""
    return float(strike.x_after[model.mode("stance").states.index("impulse")] / strike.t)


# --------------------------------------------------------------- where each parameter comes from
# measured: stated in the paper (section); identified: by the identification
# (locomotor.reproduce.steinkamp.identify_hopper) from the targets named; assumed: neither.
PROVENANCE = {
    "r0x": "identified (the sliding weight, sec. 3.2: 'a free variable when fitting'; from all targets, "
           "mostly the speed and its eigenvalue)",
    "r0y": "identified (from the overall COM height ~18 cm of sec. 2, with l)",
    "r1x": "assumed (0: the leg's COM on its axis)",
    "r1y": "assumed (-4/7 of 0.19 m, the leg length where the identification started: two carbon tubes "
           "with the rubber feet at the bottom)",
    "l": "assumed 0.20 m, the text's clue (sec. 2: the launcher's hand 'about 20 cm above the body'; "
         "Fig. 11: the hand at y_m = 1.0 l); free within 0.18-0.22 m the targets do not separate it from I0 "
         "(the weighted Jacobian's singular value 0.45 against 2200: l and I0 trade off), so it is fixed",
    "alpha": "assumed (0: the leg along the slot when relaxed)",
    "r_f": "measured (sec. 2: foot radius about 1.6 cm)",
    "gamma": "measured (sec. 2: 0.079 rad)",
    "m0": "measured (sec. 2: body and tail 403 g)",
    "I0": "identified within 0.0015-0.012 kg m^2 (403 g as a uniform 20 cm bar .. as two weights 15 cm "
          "either side of the COM, plus the tail); from the totter eigenvalue's argument (sec. 5.1)",
    "m1": "measured (sec. 2: leg 12 g)",
    "I1": "assumed (m1 l^2 / 12 at 0.19 m: a uniform rod)",
    "g": "standard gravity",
    "EI": "identified (sec. 3.2: K refined from deflection and vibration tests, not given); from period, "
          "stance and the eigenvalues",
    "L": "identified (with EI: the two stiffnesses of eq. 2)",
    "b": "assumed (1: eq. 2's beam theory)",
    "c1": "identified (from the clamped-body swing decay of 6.5 s, sec. 3.2)",
    "c2": "identified (sec. 3.2: tuned to the period, step length and the long-period eigenvalue)",
    "c3": "assumed: sec. 3.2's modal condition (C's eigenvectors those of M^-1 K, swing_mode_damping) at "
          "the stiffness before the last identification; free, the targets do not separate it from c1 "
          "(singular value 0.26: c1 and c3 trade off along the 6.5 s decay)",
}

# The identified set (locomotor.reproduce.steinkamp.identify_hopper: every target of
# hopper_targets, least squares with bounds); ``targets``: stated value, computed, residual,
# weighted residual and whether it is met; ``parameters``: each free parameter's 95 % interval;
# ``singular_values``/``rank``: of the weighted Jacobian; ``conflicts``: unmet targets and what
# holds them back.  Measured history (how the identification went) is in docs/models/steinkamp.md.
IDENTIFIED = {'params': {'r0x': -0.03601490490102269,
            'r0y': -0.029025738131617233,
            'r1y': -0.10857142857142855,
            'l': 0.2,
            'I0': 0.009439133838718474,
            'I1': 3.6836734693877544e-05,
            'EI': 0.05947903720523652,
            'L': 0.04533848206444061,
            'c1': 0.022295615945844303,
            'c2': 0.23929834164825378,
            'c3': -1.456713315963478},
 'z': [0.0951801768619135,
       -0.0036489674392985063,
       -0.17034031113857545,
       0.19211759748420099,
       0.27989100171901454,
       -2.8085384703943093],
 'free': {'r0y': [-0.05, 0.08],
          'r0x': [-0.06, 0.06],
          'I0': [0.0015, 0.012],
          'EI': [0.005, 0.5],
          'L': [0.01, 0.08],
          'c1': [0.005, 0.2],
          'c2': [0.0, 3.0]},
 'targets': {'period_s': {'stated': 0.09090909090909091,
                          'computed': 0.09063297656884385,
                          'residual': -0.0002761143402470606,
                          'weighted': -0.1380571701235303,
                          'tolerance': 0.002,
                          'kind': 'equal',
                          'met': True},
             'stance_s': {'stated': 0.025,
                          'computed': 0.024767638340524926,
                          'residual': -0.00023236165947507562,
                          'weighted': -0.23236165947507562,
                          'tolerance': 0.001,
                          'kind': 'equal',
                          'met': True},
             'speed_m_s': {'stated': 0.5,
                           'computed': 0.49819053118934153,
                           'residual': -0.0018094688106584655,
                           'weighted': -0.18094688106584655,
                           'tolerance': 0.01,
                           'kind': 'equal',
                           'met': True},
             'com_height_m': {'stated': 0.18,
                              'computed': 0.16867414551831594,
                              'residual': -0.01132585448168405,
                              'weighted': -2.26517089633681,
                              'tolerance': 0.005,
                              'kind': 'equal',
                              'met': False},
             'swing_rad': {'stated': 0.4,
                           'computed': 0.403183376991424,
                           'residual': 0.0031833769914239585,
                           'weighted': 0.10611256638079862,
                           'tolerance': 0.03,
                           'kind': 'equal',
                           'met': True},
             'swing_decay_s': {'stated': 6.5,
                               'computed': 6.493225659846712,
                               'residual': -0.006774340153287817,
                               'weighted': -0.03387170076643908,
                               'tolerance': 0.2,
                               'kind': 'equal',
                               'met': True},
             'speed_eigenvalue': {'stated': 1.03,
                                  'computed': 1.0358597108777443,
                                  'residual': 0.005859710877744284,
                                  'weighted': 1.1719421755488568,
                                  'tolerance': 0.005,
                                  'kind': 'equal',
                                  'met': False},
             'totter_modulus': {'stated': 0.985,
                                'computed': 0.9697972991714789,
                                'residual': -0.015202700828521043,
                                'weighted': -3.0405401657042086,
                                'tolerance': 0.005,
                                'kind': 'equal',
                                'met': False},
             'totter_argument': {'stated': 0.558,
                                 'computed': 0.5504063191462396,
                                 'residual': -0.007593680853760443,
                                 'weighted': -0.7593680853760443,
                                 'tolerance': 0.01,
                                 'kind': 'equal',
                                 'met': True},
             'other_modes_modulus': {'stated': 0.99,
                                     'computed': 0.9697972991714789,
                                     'residual': 0.0,
                                     'weighted': 0.0,
                                     'tolerance': 0.005,
                                     'kind': 'at_most',
                                     'met': True},
             'swing_modulus': {'stated': 0.9,
                               'computed': 0.8976722920588835,
                               'residual': 0.0,
                               'weighted': 0.0,
                               'tolerance': 0.02,
                               'kind': 'at_most',
                               'met': True}},
 'parameters': {'r0y': {'value': -0.029025738131617233,
                        'std_error': 0.011799768212585474,
                        'interval95': [-0.05215328382828476, -0.005898192434949705],
                        'at_bound': '',
                        'identifiable': True},
                'r0x': {'value': -0.03601490490102269,
                        'std_error': 0.00020145333098554703,
                        'interval95': [-0.03640975342975436, -0.035620056372291015],
                        'at_bound': '',
                        'identifiable': True},
                'I0': {'value': 0.009439133838718474,
                       'std_error': 0.0015978506509955533,
                       'interval95': [0.006307346562767189, 0.012570921114669759],
                       'at_bound': '',
                       'identifiable': True},
                'EI': {'value': 0.05947903720523652,
                       'std_error': 0.004732426736568432,
                       'interval95': [0.050203480801562395, 0.06875459360891065],
                       'at_bound': '',
                       'identifiable': True},
                'L': {'value': 0.04533848206444061,
                      'std_error': 0.00035429943816375417,
                      'interval95': [0.04464405516563966, 0.04603290896324157],
                      'at_bound': '',
                      'identifiable': True},
                'c1': {'value': 0.022295615945844303,
                       'std_error': 0.000803966418996388,
                       'interval95': [0.020719841764611384, 0.023871390127077223],
                       'at_bound': '',
                       'identifiable': True},
                'c2': {'value': 0.23929834164825378,
                       'std_error': 0.1576669465261219,
                       'interval95': [-0.06972887354294513, 0.5483255568394527],
                       'at_bound': '',
                       'identifiable': True}},
 'singular_values': [5018.590580430324,
                     1014.5618208507188,
                     567.7558260481375,
                     262.0186958358492,
                     73.16541789708641,
                     48.68981645947406,
                     13.3281536601306],
 'rank': 7,
 'residual_variance': 5.481390902143489,
 'conflicts': [{'target': 'com_height_m', 'opposed_by': ['totter_modulus', 'totter_argument']},
               {'target': 'speed_eigenvalue', 'opposed_by': ['totter_modulus', 'totter_argument']},
               {'target': 'totter_modulus', 'opposed_by': ['speed_eigenvalue', 'speed_m_s']}],
 'undetermined': []}

# The earlier fit, kept as the ``gait-fit`` preset: l = 0.14 m and the other assumed geometry of
# PARAMS' declared values, r0x, c2, EI, L fitted to the period, stance and speed only (c1, c3 from
# the 6.5 s decay by the light-damping modal formula, swing_mode_damping); nothing fitted to the
# eigenvalues.  Its eigenvalues are far from the paper's (speed 0.721, totter 1.093 at arg 0.149).
INITIAL_GUESS = {"r0x": 0.0, "c2": 0.0, "EI": 0.004, "L": 0.012, "c1": 0.02125, "c3": -1.528}
FIT = {
    "names": ('r0x', 'c2', 'EI', 'L'),
    "params": {'r0x': -0.020596515958467582, 'c2': 0.5034182693724145, 'EI': 0.021594265345841947,
               'L': 0.03232807245366249, 'c1': 0.021426955119595734, 'c3': -1.4546443166997074},
    "z": [0.14005755360268182, -0.00314779883836957, -0.1935089995350593, 0.5252098215588908,
          0.2822694628815716, -4.388076804342643],
    "residuals": {'period_s': 4.3021142204224816e-15, 'stance_s': 1.1796119636642288e-16,
                  'speed_m_s': -1.4349632593280148e-13},
}


def _declared_except(values) -> dict:
    """A full preset: PARAMS' declared values overridden by ``values`` (so that it
    undoes whatever the identified defaults changed)."""
    return {**{q.name: q.default for q in PARAMS}, **values}


def sk_drawing(mode, x, p):
    """The hopper on its ramp (the ramp frame X downhill, Y normal, turned
    by -gamma into the world): the body (a box about the hinge and the
    body's COM), the leaf spring from its clamp on the body to the leg's pin
    (a clamped beam's deflection: the pin d along the slot), the leg from
    the pin to the round foot (radius r_f, rolling on the ramp in stance)
    and both COMs."""
    q = x
    if mode == "stance":
        q = flight_view(np.empty(10))
        sk_liftoff(stance_view([getattr(x, name) for name in STANCE_STATES]), p, q)
    X0, Y0, phi, d, theta = q.X0, q.Y0, q.phi, q.d, q.theta
    v = np.empty(10)
    sk_vectors(phi, d, theta, p, v)
    cg, sg = math.cos(p.gamma), math.sin(p.gamma)

    def world(X, Y):
        return (X * cg + Y * sg, -X * sg + Y * cg)

    c, s = math.cos(phi), math.sin(phi)

    def body(u, w):
        """A point of the body given in the hinge frame (x forward, y up the slot)."""
        return world(X0 + c * (u - p.r0x) - s * (w - p.r0y), Y0 + s * (u - p.r0x) + c * (w - p.r0y))

    pin = (X0 + v[0], Y0 + v[1])
    foot = (pin[0] + v[4], pin[1] + v[5])
    leg_com = (pin[0] + v[2], pin[1] + v[3])
    top = max(p.r0y, 0.0) + 0.03
    outline = [body(u, w) for u, w in ((-p.L - 0.012, -0.01), (0.012, -0.01), (0.012, top), (-p.L - 0.012, top))]
    spring = [body(p.L * (t - 1.0), d * (3.0 * t * t - 2.0 * t * t * t)) for t in np.linspace(0.0, 1.0, 9)]
    return [Ground(slope=-p.gamma),
            Polygon(outline, color="#1f3b73", fill="#9db6e0"),
            Line(spring, color="#b5523b", width=2.5),
            Line([world(*pin), world(*foot)], color="#333333", width=2.5),
            Circle(world(*foot), p.r_f, color="#333333", fill="#cccccc"),
            Circle(world(*leg_com), 0.004, color="#333333", fill="#333333"),
            Circle(world(X0, Y0), 0.007, color="#1f3b73", fill="#4a78c2")]


# --------------------------------------------------------------- the hand launch (sec. 6.1)
# eq. 4: a spring k_l and a parallel damper c_l between the tail point (x_m, y_m) (hinge frame, in
# units of l) and a hand moving along the ramp at v_l; they act on the separation along the ramp
# only (the hand's end slides freely normal to the ramp: "a ring sliding up and down on a
# vertical pole").  The force on the hopper is -(k_l (X_m - h) + c_l (X_m' - v_l)), h the hand's
# position: eq. 4 gives the force with the opposite sign, the force the hopper exerts on the hand.
HELD_PARAMS = (
    Param("k_l", 0.5, "", 0.0, 100.0, closed="low", doc="eq. 4 launch spring, units m0 g / l (Fig. 12: 0.5)"),
    Param("c_l", 0.5, "", 0.0, 100.0, closed="low", doc="eq. 4 launch damper, units m0 sqrt(g / l) (Fig. 12: 0.5)"),
    Param("v_l", 0.5, "m/s", 0.0, 5.0, closed="low", doc="hand speed along the ramp (default: the observed 0.5 m/s)"),
    Param("x_m", -0.8, "", -5.0, 5.0, doc="tail point, hinge frame x, units l (paper: -0.8)"),
    Param("y_m", 1.0, "", -5.0, 5.0, doc="tail point, hinge frame y, units l (paper: 1.0)"),
)
HELD_DERIVED = {
    "k_l_si": lambda q: q["k_l"] * q["m0"] * q["g"] / q["l"],
    "c_l_si": lambda q: q["c_l"] * q["m0"] * math.sqrt(q["g"] / q["l"]),
    "tail_bx": lambda q: q["x_m"] * q["l"] - q["r0x"],
    "tail_by": lambda q: q["y_m"] * q["l"] - q["r0y"],
}


def sk_tail_force(X0, V0x, phi, w, h, p, out):
    """eq. 4 on the hopper: out = (force along the ramp, tail point's Y offset from the body COM)."""
    c = math.cos(phi)
    s = math.sin(phi)
    rmx = c * p.tail_bx - s * p.tail_by
    rmy = s * p.tail_bx + c * p.tail_by
    out[0] = -(p.k_l_si * (X0 + rmx - h) + p.c_l_si * (V0x - w * rmy - p.v_l))
    out[1] = rmy


def sk_stance_body_x(x, p, out):
    """(X, X') of the body COM in stance."""
    v = np.empty(10)
    sk_vectors(x.phi, x.d, x.theta, p, v)
    J0 = np.empty((2, 3))
    J1 = np.empty((2, 3))
    b0 = np.empty(2)
    b1 = np.empty(2)
    sk_stance_jacobians(x, p, J0, J1, b0, b1)
    out[0] = x.xc - p.r_f * (x.phi + x.theta) - v[4] - v[0]
    out[1] = J0[0, 0] * x.phidot + J0[0, 1] * x.ddot + J0[0, 2] * x.thetadot


def sk_held_flight_flow(t, x, p, dx):
    tf = np.empty(2)
    sk_tail_force(x.X0, x.X0dot, x.phi, x.phidot, x.hand, p, tf)
    qdd = np.empty(5)
    sk_flight_dynamics(x, p, tf[0], tf[1], qdd)
    for i in range(5):
        dx.q[i] = x.qdot[i]
        dx.qdot[i] = qdd[i]
    dx.hand = p.v_l
    dx.impulse = tf[0]


def sk_held_stance_flow(t, x, p, dx):
    b = np.empty(2)
    sk_stance_body_x(x, p, b)
    tf = np.empty(2)
    sk_tail_force(b[0], b[1], x.phi, x.phidot, x.hand, p, tf)
    qdd = np.empty(3)
    sk_stance_dynamics(x, p, tf[0], tf[1], qdd)
    for i in range(3):
        dx.q[i] = x.qdot[i]
        dx.qdot[i] = qdd[i]
    dx.xc = 0.0
    dx.hand = p.v_l
    dx.impulse = tf[0]


def sk_held_normal_force(x, xe, tau, p):
    b = np.empty(2)
    sk_stance_body_x(x, p, b)
    tf = np.empty(2)
    sk_tail_force(b[0], b[1], x.phi, x.phidot, x.hand, p, tf)
    qdd = np.empty(3)
    return sk_stance_dynamics(x, p, tf[0], tf[1], qdd)


def sk_held_strike(x, p, xn):
    sk_strike(x, p, xn)
    xn.hand = x.hand
    xn.impulse = x.impulse


def sk_held_liftoff(x, p, xn):
    sk_liftoff(x, p, xn)
    xn.hand = x.hand
    xn.impulse = x.impulse


def sk_held_lift_strike(z, p, s, x):
    for i in range(6):
        x[i] = z[i]
    x.xc = 0.0
    x.hand = z[6]
    x.impulse = 0.0


def sk_held_reduce_strike(x, p, s, z):
    for i in range(6):
        z[i] = x[i]
    z[6] = x.hand - x.xc


def tail_ahead_of_contact(z, p) -> float:
    """X_m - xc of the tail point at the post-strike state ``z`` (stance,
    6 coordinates): where a hand exerting no spring force would be."""
    x = stance_view(np.concatenate([np.asarray(z, float)[:6], [0.0]]))
    b = np.empty(2)
    sk_stance_body_x(x, p, b)
    c, s = math.cos(x.phi), math.sin(x.phi)
    return float(b[0] + c * p.tail_bx - s * p.tail_by)


def release(z_held) -> np.ndarray:
    """The free hopper's post-strike state when the hand lets go at a strike
    of the held hopper: the same bodies and velocities, the hand forgotten."""
    return np.asarray(z_held, float)[:6].copy()


# The slot-in-leg model's gait at the identified parameters (not identified again: Newton from
# IDENTIFIED["z"]), its default start.
SLOT_LEG_Z = [0.09565994119435858, -0.003779381419150172, -0.17489601332328317, 0.16250750161803515, 0.28897452549775493, -2.333263765841923]
SLOT_LEG_DOC = """Steinkamp's passive hopper with the slot of the inextensibility constraint
fixed in the leg (Stiesberg, van Oijen & Ruina 2017, sec. 4.2: the TvO model).

The equations, coordinates and parameters are those of ``steinkamp-hopper``
(the GS model, slot in the body), except that the pin slides along the
leg's y axis: the two agree to first order in the spring's deflection
(``locomotor reproduce steinkamp-fig8``).  The defaults are the identified
set of the slot-in-body model and x0 this model's gait there (not
identified again).
"""
HELD_DOC = """Steinkamp's passive hopper held at the tail by the launcher's hand
(Stiesberg, van Oijen & Ruina 2017, sec. 6.1, eq. 4; slot in the body).

A spring k_l and a parallel damper c_l act along the ramp between the tail
point (x_m, y_m) (hinge frame, units of the leg length l) and a hand moving
at v_l; the force on the hopper is -(k_l (X_m - h) + c_l (X_m' - v_l)).
Two more states, the hand's position and the impulse it has given the
hopper, and one more section coordinate, hand_ahead (the hand less the
contact reference xc).  ``release`` maps a held post-strike state to the
free hopper's.
"""


def steinkamp_hopper(slot: str = "body", held: bool = False) -> Model:
    """The hopper with the slot fixed in the body (``slot="body"``, the
    paper's GS model) or in the leg (``"leg"``, TvO); ``held``: with the
    hand of sec. 6.1 (eq. 4) on the tail, two more states (the hand's
    position, the impulse it has given) and one more section coordinate
    (the hand ahead of the contact reference)."""
    if slot not in ("body", "leg"):
        raise ModelError(f"slot = {slot!r}; allowed: 'body', 'leg'")
    if held and slot != "body":
        raise ModelError("held = True: only with slot = 'body' (the paper's launch model)")
    extra_helpers = (Helper(sk_strike, x="flight", xn="stance"), Helper(sk_liftoff, x="stance", xn="flight"),
                     sk_tail_force, Helper(sk_stance_body_x, x="stance")) if held else ()
    if held:
        return _held_model(extra_helpers)
    flight = Mode(
        "flight", FLIGHT_STATES, sk_flight_flow,
        events=(
            Event("strike", sk_touchdown, -1, target="stance", reset=sk_strike, when=sk_strike_when,
                  doc="the foot's lowest point reaches the ramp; plastic collision"),
            Event("fell", sk_flight_fell, +1, terminal="the body pitched past 1 rad in flight"),
        ),
        doc="5 DOF: body COM, body angle, slot displacement d, relative angle theta",
        families=FLIGHT_FAMILIES,
    )
    stance = Mode(
        "stance", STANCE_STATES, sk_stance_flow,
        events=(
            Event("liftoff", sk_normal_force, -1, target="flight", reset=sk_liftoff,
                  doc="the normal contact force reaches zero"),
            Event("fell", sk_stance_fell, +1, terminal="the body pitched past 1 rad in stance"),
        ),
        doc="3 DOF: the foot rolls without slipping; xc fixes where",
        families=STANCE_FAMILIES,
    )
    section = Section(
        "strike", "flight", "strike", SECTION_COORDS, sk_lift_strike, sk_reduce_strike,
        doc="just after foot strike (stance, xc = 0); 6 coordinates, one eigenvalue 0 along the flow",
    )
    identified = IDENTIFIED["params"]
    gait_z = IDENTIFIED["z"] if slot == "body" else SLOT_LEG_Z
    params = tuple(Param(q.name, float(identified.get(q.name, q.default)), q.unit, q.low, q.high, q.closed,
                         f"{q.doc}; {PROVENANCE[q.name]}")
                   for q in PARAMS)
    return Model(
        name="steinkamp-hopper" if slot == "body" else "steinkamp-hopper-slot-leg",
        params=params,
        modes=(flight, stance),
        sections=(section,),
        # the defaults are the identified set, and x0 the state just after a strike on its gait
        initial_mode="stance",
        x0=dict(zip(STANCE_STATES, (*gait_z, 0.0))),
        initial_conditions={"identified-gait": ("stance", dict(zip(STANCE_STATES, (*gait_z, 0.0))))},
        presets={"identified": dict(identified), "gait-fit": _declared_except(FIT["params"]),
                 "initial": _declared_except(INITIAL_GUESS)},
        helpers=(sk_solve, sk_vectors, sk_pin_bias, sk_spring, Helper(sk_flight_jacobians, x="flight"),
                 Helper(sk_flight_accel, x="flight"), Helper(sk_flight_dynamics, x="flight"),
                 Helper(sk_stance_jacobians, x="stance"), sk_stance_mass, Helper(sk_stance_accel, x="stance"),
                 Helper(sk_stance_dynamics, x="stance"), Helper(sk_foot_centre_flight, x="flight"),
                 *extra_helpers),
        derived=DERIVED if slot == "body" else {**DERIVED, "slot_in_leg": lambda q: 1.0},
        doc=__doc__ if slot == "body" else SLOT_LEG_DOC,
        drawing=sk_drawing,
    )


def _held_model(extra_helpers) -> Model:
    free = steinkamp_hopper()
    flight = Mode(
        "flight", (*FLIGHT_STATES, "hand", "impulse"), sk_held_flight_flow,
        events=(
            Event("strike", sk_touchdown, -1, target="stance", reset=sk_held_strike, when=sk_strike_when,
                  doc="the foot's lowest point reaches the ramp; plastic collision"),
            Event("fell", sk_flight_fell, +1, terminal="the body pitched past 1 rad in flight"),
        ),
        doc="5 DOF as the free hopper, the hand's position and the impulse it has given the hopper",
        families=FLIGHT_FAMILIES,
    )
    stance = Mode(
        "stance", (*STANCE_STATES, "hand", "impulse"), sk_held_stance_flow,
        events=(
            Event("liftoff", sk_held_normal_force, -1, target="flight", reset=sk_held_liftoff,
                  doc="the normal contact force reaches zero"),
            Event("fell", sk_stance_fell, +1, terminal="the body pitched past 1 rad in stance"),
        ),
        doc="3 DOF as the free hopper, the hand's position and impulse",
        families=STANCE_FAMILIES,
    )
    section = Section(
        "strike", "flight", "strike", (*SECTION_COORDS, "hand_ahead"), sk_held_lift_strike,
        sk_held_reduce_strike,
        doc="just after foot strike (xc = 0, impulse 0); hand_ahead = hand position less xc",
    )
    model = Model(
        name="steinkamp-hopper-held", params=free.params + HELD_PARAMS, modes=(flight, stance),
        sections=(section,), initial_mode="stance", x0={}, presets=free.presets,
        helpers=free.helpers + extra_helpers, derived={**DERIVED, **HELD_DERIVED},
        doc=HELD_DOC,
        drawing=free.drawing,
    )
    hand = tail_ahead_of_contact(IDENTIFIED["z"], model.param_vector({}))
    return dataclasses.replace(model, x0=dict(zip(stance.states, (*IDENTIFIED["z"], 0.0, hand, 0.0))))
