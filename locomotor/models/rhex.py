"""RHex, the compliant hexapod of SimSect: a rigid body in 3D on six massless
compliant legs, clock-driven alternating-tripod hip control, DC motors
through a gear, and a battery.

Saranli, Buehler & Koditschek, "RHex: a simple and highly mobile hexapod
robot", Int. J. Robotics Research 20(7), 2001 (RHex), sec. 2.2 (model), 3
(controllers), 4.1-4.2 (motor, battery), 5.1 (the robot's dimensions).
Each parameter's doc says where its value comes from: measured (a paper
section), identified (from what) or ASSUMED (RHexLib ``SimSect.rc``'s
value where the paper gives none; RHex sec. 4.3 says SimSect's spring,
damping, inertia and friction values were not experimentally verified).

Frames.  World W: z up, ground z = 0.  Body B: x to the right, y forward
(the long axis), z up; the centre of mass at the origin.  The orientation is
a unit quaternion q = (qw, qx, qy, qz), R(q) maps body to world vectors.  R
is built from q/|q|, so the dynamics are exactly those on SO(3) whatever
|q|; the flow adds lambda (1 - |q|^2) q, which is zero on the group and
pulls round-off back to it (harmless: it changes nothing where |q| = 1).

Legs (i = 0..5): 0 front-right, 1 middle-right, 2 rear-right, 3 front-left,
4 middle-left, 5 rear-left; hips a_i at z = 0 of B.  Tripod A = {3, 1, 5}
(front-left, middle-right, rear-left), tripod B = {0, 4, 2}.  A leg's
hip-to-toe vector in B is d = rho u(theta, psi) with

    u = (sin psi, -sin theta cos psi, -cos theta cos psi):

theta the hip (actuated) angle about the body x axis, 0 straight down,
positive with the toe behind the hip (a forward-running leg turns with
theta increasing); psi the lateral (unactuated) angle out of the sagittal
plane.  The leg's generalised forces Q = (F_r, tau_theta, tau_psi) act on
the body as F = -J^T Q with J = d(rho, theta, psi)/dd (the single-leg
balance of RHex sec. 2.2.1 in these coordinates: F_r along the leg,
tau_theta / (rho cos psi) and tau_psi / rho across it), and the torque
about the centre of mass is (a_i + d) x F (sec. 2.2.1); the sum over stance
legs with gravity (eq. 1-2) drives

    m dv/dt = m g + R sum F_i,   I dw/dt = sum tau_i - w x I w   (in B).

Radial: F_r = k (rho0 - rho) - c drho/dt; lateral: tau_psi = -k_psi (psi -
psi0) - c_psi dpsi/dt (psi0 splays the toes outwards); hip: PD on the clock
reference, tau = kp (theta_ref - theta) + kd (dtheta_ref - dtheta), clipped
to the motor line through the gear (below).  A leg in flight is massless:
it carries no force, so each of its springs relaxes through its damper
(length rho_i: d rho / dt = k (L0 - rho) / c; lateral angle lat_i: -k_psi
(psi - psi0) / c_psi; hip angle th_i: the PD's zero-torque rate, below);
a spring without a damper sits at rest, and a coordinate with neither
spring nor damper stays where the leg left the ground.

Contacts as states.  Six contact flags (0 flight, 1 stick, 2 slide) and
six toe positions (fx_i, fy_i) are states, set by the touchdown and
lift-off transition maps; one flow and eighteen thresholds cover every
contact pattern (no mode per pattern).  Touchdown of leg i: its flight toe
reaches z = 0 going down; the toe is placed there.  Lift-off: the ground's
normal force on the toe (world z of the leg's force on the ground: the
radial force and the hip and lateral torques' share) falls to zero.  The
contact is unilateral: the ground never pulls.  The flight leg starts from
the stance leg's length and angles, so the toe leaves the ground without a
jump; where it would descend at once it touches down again by the same
rule (its length is taken 1e-12 short so the crossing is seen), and a
flight leg the clock places below the ground (``flight_motor`` 0) is placed
again at once, along its line.  A transition map also sets every other leg
whose threshold is that of the leg whose event it is (within 1e-8:
simultaneous touchdowns of a level body; relative, so that the
finite-difference stencil of the map's Jacobian, which moves the whole
body, keeps the same set of legs).

Coulomb friction (mu, SimSect's 0.5), exact.  A sticking toe stays put
while its ground force F = R F_i lies in the cone |F_t| <= mu N.  When it
leaves the cone (event ``slide-i``) the toe slides, its position moving
with the velocity u that puts the force on the cone's edge against the
slide, F_t(u) = -mu N(u) u / |u| (the massless leg's force depends on u
through its dampers and the hip's PD: rhex_slide_velocity solves it).  The
slide speed reaches zero exactly where the force the leg would exert with
its toe at rest re-enters the cone, so the same threshold, mu N - |F_t| at
rest, ends the slide (``slide-i`` again).  No regularised friction: the
stiff smoothing of a tanh law never enters.  With finite mu a toe whose
normal force tends to zero slides first, so at lift-off the whole leg
force is zero and the massless leg leaves with no energy in its springs
beyond what its dampers hold.  A toe that touches down with its force at
rest outside the cone (the massless leg's PD derivative term already
pulling sideways at nearly zero normal load, as at the first touchdown
from a drop) slides from the start.  The body touching the ground (a hip
at z = 0; the hips are the body's lowest points here, a simplification of
the 53 x 20 x 15 cm box) is a fall.

Large friction is ill-posed here (measured).  A sliding massless leg's
toe obeys v = M F (M = J C^-1 J^T, C its damping), and with F on the cone's
edge the normal compliance is M_zz - mu (M s)_z for the slide direction s:
for mu large enough it changes sign, the contact's Painleve paradox, and
neither sticking, sliding nor lifting is consistent.  At the default gait
mu = 0.5, 1 and 2 run 10 s; mu = 5 and 20 end in Zeno within 1.3 s, and
mu = inf (no sliding: at zero normal force the tangential force need not
vanish, so the flight toe can head into the ground) in lift-off and
touchdown at one instant, again and again, at 1.5 s.  Such runs end as
``zeno`` results.

Clock (RHex sec. 3.1, as AKH-clock eq. 7): each tripod's reference advances
by 2 pi per period t_c, slowly (phi_s in t_s) through the sweep centred on
phi_o, fast (2 pi - phi_s in t_c - t_s) through the rest; tripod B lags by
t_c / 2 (``tripod_lag`` 0.5; 0 gives a left-right symmetric pronk).
``direction`` -1 negates the profile (backward running); ``turn`` 1 negates
it for the left legs only (turning in place, sec. 3.2); ``stand`` 1 holds
every hip at phi_o.  The reference's rate jumps where a tripod enters or
leaves its slow phase; those instants are transitions (``phase-A``,
``phase-B``, identity maps), so no integration step crosses a jump.
``stride`` (clock = n t_c) is the stroboscopic event of the ``restart``
and ``strobe`` sections, ``apex`` (vz = 0 going down) that of the ``apex``
section.

Return maps.  ``strobe``: the state at each clock period with forward
position, lateral position and yaw factored out (the body at the origin
heading along y; tilt as pitch then roll; heading-frame velocity; tripod
A's toe offsets), defined where tripod A is in stance and B in flight at
the strobe.  ``apex``: the same factoring at each apex plus the clock phase
and every leg's toe offset, for the stance pattern ``stance`` (bit i: leg
i); an apex with the mirror pattern is mirrored (x -> -x, leg i <-> i + 3,
the clock half a period back), which the alternating tripods' symmetry
(mirror and half-period shift) makes the same section: the map is the
symmetry-factored half-period map (AKH-factored sec. 2).  Any other contact
pattern reduces to NaN.  ``apex`` is the default section; the default
guess of either gait map is the robot run from its drop (``x0``) for ten
strides (``Section.warm_up``), and ``restart`` (height and forward speed
after the first stride from a level flight) maps drops, not the gait.
:func:`locomotor.reproduce.rhex.rhex_gait_guess` gives Newton the same start
at any parameters and finds the apex's stance pattern.

Motor (RHex sec. 4.1): hip torque limited by the torque-speed line of the
Maxon RE118751 through the gear k_g, with motor speed w_m = k_g dtheta/dt:
tau / k_g in [tau_stall (-1 - w_m / w_nl), tau_stall (1 - w_m / w_nl)].
Current i = tau / (K_tau k_g) [A], voltage v = i r_a + w_m / K_w [V] (K_w in
rad/s per V, so back-EMF w_m / K_w; the seed's "K_w w / k_g" with consistent
units), electrical power v i per motor; ``energy`` integrates sum max(v i, 0)
(drives dissipate what a motor regenerates).

Battery (RHex sec. 4.2): dC/dt = -1 / f(I), C the fraction left, I the
PWM drives' battery current sum |d_i i_i| with duty d_i = v_i / V
(``battery_law`` 1, the default: the paper's "approximation of the PWM
electronics") or the motor currents sum |i_i| (``battery_law`` 0, the
equation as printed).  f, the discharge time
at constant current, is Peukert's law f(I) = H (C_Ah / (I H))^k_peukert
hours, through the rated point (C_Ah at the H-hour rate) of a 12 V 2.2 Ah
sealed lead-acid battery (Panasonic LC-R122R2: 2.2 Ah at the 20 h rate).
The exponent 1.2 is an ASSUMPTION (typical of sealed lead-acid, 1.1-1.3;
the datasheet curve of RHex Fig. 5b is not available).  Empty battery
(C = 0) is the terminal event ``battery``.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from ..drawing import Circle, Ground, Line, Polygon, Spring
from ..model import Event, Helper, Mode, Model, ModelError, Param, Section

__all__ = ["rhex", "rhex_settle", "rhex_standing_state", "STATES", "LEG_NAMES", "rhex_leg_forces", "rhex_contact_forces", "rhex_energy", "rhex_state",
           "rhex_standing_geometry"]

LEG_NAMES = ("front-right", "middle-right", "rear-right", "front-left", "middle-left", "rear-left")

STATES = (("x", "y", "z", "qw", "qx", "qy", "qz", "wx", "wy", "wz", "vx", "vy", "vz")
          + tuple(f"c{i}" for i in range(6))
          + tuple(n for i in range(6) for n in (f"fx{i}", f"fy{i}"))
          + ("clock", "energy", "charge", "slow_a", "slow_b")
          + tuple(f"th{i}" for i in range(6))
          + tuple(f"rho{i}" for i in range(6))
          + tuple(f"lat{i}" for i in range(6)))
# state layout: 0-2 position, 3-6 quaternion, 7-9 body angular velocity,
# 10-12 world velocity, 13-18 contact flags (0 flight, 1 stick, 2 slide),
# 19-30 toes (they move while their leg slides), 31 clock, 32 electrical
# energy [J], 33 battery charge fraction, 34-35 tripod A/B in its slow phase
# (1) or fast phase (0), set by the phase events, 36-53 the flight legs'
# hip angles, lengths and lateral angles (unused in stance)
N_STATES = len(STATES)


# --- helpers (compiled with the model) --------------------------------------
def rhex_hip(p, i):
    """(a_x, a_y, k, c, k_psi, c_psi, psi0) of leg i."""
    side = 1.0 if i < 3 else -1.0
    g = i % 3
    if g == 0:
        return (side * p.hip_x_front, p.hip_y_front, p.k_front, p.c_front, p.kpsi_front, p.cpsi_front,
                side * p.psi0)
    if g == 1:
        return (side * p.hip_x_middle, p.hip_y_middle, p.k_middle, p.c_middle, p.kpsi_middle,
                p.cpsi_middle, side * p.psi0)
    return (side * p.hip_x_rear, p.hip_y_rear, p.k_rear, p.c_rear, p.kpsi_rear, p.cpsi_rear,
            side * p.psi0)


def rhex_rotation(x):
    """R(q/|q|) row by row (body -> world)."""
    n = math.sqrt(x.qw * x.qw + x.qx * x.qx + x.qy * x.qy + x.qz * x.qz)
    w = x.qw / n
    a = x.qx / n
    b = x.qy / n
    c = x.qz / n
    return (1.0 - 2.0 * (b * b + c * c), 2.0 * (a * b - w * c), 2.0 * (a * c + w * b),
            2.0 * (a * b + w * c), 1.0 - 2.0 * (a * a + c * c), 2.0 * (b * c - w * a),
            2.0 * (a * c - w * b), 2.0 * (b * c + w * a), 1.0 - 2.0 * (a * a + b * b))


def rhex_clock_branch(t, t_c, t_s, phi_s, slow_flag):
    """rhex_clock_g and its rate, the phase taken from ``slow_flag`` near a
    phase switch (within a tenth of the shorter phase): there the flow
    before and after a phase event differ, as the saltation of the
    variational equations needs, and the finite-difference stencil of the
    flow's Jacobian, which moves the clock by up to 2e-5 max(1, |clock|),
    stays on the branch the trajectory is on (a window of 1e-9 t_c let it
    straddle the switch just after a phase event, a spurious d/dclock of
    order (rate jump) / 1e-5 in the variational equations)."""
    ws = phi_s / t_s
    wf = (2.0 * math.pi - phi_s) / (t_c - t_s)
    n = math.floor((t + 0.5 * t_c) / t_c)
    r = t - n * t_c
    if abs(abs(r) - 0.5 * t_s) < max(1e-9 * t_c, 0.1 * min(t_s, t_c - t_s)):
        slow = slow_flag > 0.5
    else:
        slow = abs(r) <= 0.5 * t_s
    if slow:
        return 2.0 * math.pi * n + ws * r, ws
    if r > 0.0:
        return 2.0 * math.pi * n + 0.5 * phi_s + wf * (r - 0.5 * t_s), wf
    return 2.0 * math.pi * n - (0.5 * phi_s + wf * (-r - 0.5 * t_s)), wf


def rhex_reference(p, x, i):
    """(theta_ref, dtheta_ref/dt) of leg i in state x (its clock and phase flags)."""
    if p.stand > 0.5:
        return p.phi_o, 0.0
    tripod_a = i == 3 or i == 1 or i == 5
    lag = 0.0 if tripod_a else p.tripod_lag * p.t_c
    sign = p.direction
    if i >= 3:
        sign = sign * (1.0 - 2.0 * abs(p.turn))
    g, rate = rhex_clock_branch(x.clock - lag, p.t_c, p.t_s, p.phi_s, x.slow_a if tripod_a else x.slow_b)
    return sign * (p.phi_o + g), sign * rate


def rhex_phase_set(x, p, xn, tripod):
    """Phase-switch map of ``tripod`` (0: A, 1: B): it enters (1) or leaves
    (0) its slow phase, by the side of the switch the clock is on, so that
    the finite-difference stencil of the map's Jacobian, which moves the
    clock a little, gets the same map; the other tripod switches with it
    only when its own switch is at this instant (within 1e-9 t_c).  The
    reference's rate jumps there, so the hip's PD torque and every stance
    leg's ground force jump with it: the contacts are settled again at once
    (rhex_settle_contacts)."""
    for j in range(54):
        xn[j] = x[j]
    for k in range(2):
        t = x.clock - (0.0 if k == 0 else p.tripod_lag * p.t_c)
        r = t - p.t_c * math.floor((t + 0.5 * p.t_c) / p.t_c)
        if k == tripod or abs(abs(r) - 0.5 * p.t_s) < 1e-9 * p.t_c:
            xn.slow[k] = 1.0 if r < 0.0 else 0.0
    rhex_settle_contacts(p, xn)


def rhex_settle_contacts(p, xn):
    """Every stance leg of xn made consistent with its ground force after a
    jump of that force (the clock's rate jumps at a phase switch, and the
    massless leg's PD torque with it): a toe whose force at rest is outside
    the friction cone slides, one inside it sticks, and a leg whose normal
    force is then negative leaves the ground (the ground never pulls; a
    threshold that starts on the far side of zero would never be crossed)."""
    R = rhex_rotation(xn)
    for i in range(6):
        if xn.c[i] > 0.5:
            xn.c[i] = 2.0 if rhex_stick_margin(xn, p, i, R) < 0.0 else 1.0
            if rhex_normal_force(xn, p, i, R) < 0.0:
                rhex_lift_leg(xn, p, xn, i, R)


def rhex_lift_leg(x, p, xn, i, R):
    """Stance leg i of x leaves the ground in xn, its flight leg starting
    from its stance length and angles (so its toe does not jump)."""
    rho, th, psi = rhex_stance_config(x, p, i, R)
    xn.c[i] = 0.0
    xn.th[i] = th
    xn.rho[i] = rho * (1.0 - 1e-12)
    xn.lat[i] = psi


def rhex_wrap(a):
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


def rhex_flight_angle(x, p, i):
    """Flight leg i's hip angle: the state th_i, which the motor moves (see
    rhex_flight_rate); with kd = 0 and a hip spring (kp or k_hip_passive >
    0) the massless leg has no rate law and sits where its hip torque is
    zero, kp (theta_ref - theta) = k_hip_passive theta."""
    th_ref, dth_ref = rhex_reference(p, x, i)
    if p.flight_motor < 0.5:
        return th_ref
    if p.kd > 0.0 or p.kp + p.k_hip_passive == 0.0:
        return x.th[i]
    return p.kp * th_ref / (p.kp + p.k_hip_passive)


def rhex_motor_speed_limit(p):
    """The hip's no-load speed [rad/s]: the motor's K_w V through the gear."""
    return p.K_w * p.supply_voltage / p.gear


def rhex_flight_rate(x, p, i):
    """d th_i / dt of flight leg i.  The leg is massless, so the hip torque
    on it is zero: the PD's kp (theta_ref - theta) + kd (dtheta_ref -
    dtheta) - k_hip_passive theta = 0 gives the rate, a first-order lag of
    time constant kd / kp behind the clock; the motor can deliver that zero
    torque only below its no-load speed (the torque-speed line crosses zero
    there), so the rate is clipped to +-K_w V / k_g: a leg the clock asks
    to move faster arrives late."""
    return rhex_flight_rate_at(x, p, i, x.th[i])


def rhex_flight_rate_at(x, p, i, th):
    """rhex_flight_rate for a flight leg at hip angle th."""
    th_ref, dth_ref = rhex_reference(p, x, i)
    if p.kd > 0.0:
        rate = dth_ref + (p.kp * rhex_wrap(th_ref - th) - p.k_hip_passive * th) / p.kd
    elif p.kp + p.k_hip_passive == 0.0:
        rate = 0.0
    else:
        rate = dth_ref
    if p.motor_limit > 0.5:
        top = rhex_motor_speed_limit(p)
        rate = min(top, max(-top, rate))
    return rate


def rhex_flight_toe_z(x, p, i):
    """World height of flight leg i's toe (rhex_flight_toe)."""
    R = rhex_rotation(x)
    fx, fy, fz = rhex_flight_toe(x, p, i, R)
    return fz


def rhex_flight_length(x, p, i):
    """Flight leg i's length: the state rho_i, which its radial damper lets
    relax to rest length (rate k (L0 - rho) / c: the massless leg carries no
    force); at rest length when the leg has no damper."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    if c > 0.0:
        return x.rho[i]
    return p.rest_length


def rhex_flight_lateral(x, p, i):
    """Flight leg i's lateral angle: the state lat_i, relaxing to psi0 at the
    rate -k_psi (psi - psi0) / c_psi; at psi0 without a lateral damper, and
    where it left the ground without a lateral spring either."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    if cpsi > 0.0 or kpsi == 0.0:
        return x.lat[i]
    return psi0


def rhex_flight_toe(x, p, i, R):
    """World position of flight leg i's toe: its length, hip angle and
    lateral angle (rhex_flight_length, rhex_flight_angle, rhex_flight_lateral)."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    th = rhex_flight_angle(x, p, i)
    psi = rhex_flight_lateral(x, p, i)
    length = rhex_flight_length(x, p, i)
    bx = ax + length * math.sin(psi)
    by = ay - length * math.sin(th) * math.cos(psi)
    bz = -length * math.cos(th) * math.cos(psi)
    return (x.x + R[0] * bx + R[1] * by + R[2] * bz, x.y + R[3] * bx + R[4] * by + R[5] * bz,
            x.z + R[6] * bx + R[7] * by + R[8] * bz)


def rhex_torque_range(p, hip_rate):
    """(lowest, highest) hip torque [N m] at hip rate ``hip_rate``: the motor
    line K_tau (+-V - w_m / K_w) / r_a through the gear (w_m = k_g dtheta/dt,
    K_tau = 1 / K_w in SI, V the PWM's full supply), which passes through
    the stall torque of RHex sec. 5.1 (6 N m at zero speed: r_a is
    identified from it), and the drive's optional current limit +-tau_max
    (none by default).  The line's slope is what makes the massless leg's
    sliding and lift-off well posed: at a flat limit the hip torque would
    not depend on the hip's rate, and a toe sliding across the leg would
    meet no resistance but the radial damper's share."""
    w_m = p.gear * hip_rate
    hi = p.gear * (p.supply_voltage - w_m / p.K_w) / (p.K_w * p.r_a)
    lo = p.gear * (-p.supply_voltage - w_m / p.K_w) / (p.K_w * p.r_a)
    return max(lo, -p.output_torque_limit), min(hi, p.output_torque_limit)


def rhex_hip_torque(p, x, i, theta, theta_dot):
    """(tau, kappa): leg i's hip torque [N m] at hip angle theta and rate
    theta_dot, the PD on the clock reference clipped to the motor line
    (rhex_torque_range), and kappa = -d tau / d theta_dot [N m s/rad] of the
    piece it is on (kd on the PD, the line's k_g^2 / (K_w^2 r_a) on the
    line, 0 at a flat drive limit)."""
    th_ref, dth_ref = rhex_reference(p, x, i)
    tau = p.kp * rhex_wrap(th_ref - theta) + p.kd * (dth_ref - theta_dot) - p.k_hip_passive * theta
    kappa = p.kd
    if p.motor_limit > 0.5:
        lo, hi = rhex_torque_range(p, theta_dot)
        line = p.gear * p.gear / (p.K_w * p.K_w * p.r_a)
        if tau > hi:
            tau = hi
            kappa = 0.0 if hi >= p.output_torque_limit else line
        elif tau < lo:
            tau = lo
            kappa = 0.0 if lo <= -p.output_torque_limit else line
    return tau, kappa


def rhex_leg_state(x, p, i, R, ux, uy):
    """Stance leg i with its toe moving over the ground at world velocity
    (ux, uy) (zero while it sticks): (toe point a + d in B (3), d (3), d' (3),
    rho, theta, psi), d' = R^T (u - v) - w x (a + d)."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    rx = x.fx[i] - x.x
    ry = x.fy[i] - x.y
    rz = -x.z
    # toe relative to the centre of mass in B: R^T (f - r); d = that - a
    ex = R[0] * rx + R[3] * ry + R[6] * rz
    ey = R[1] * rx + R[4] * ry + R[7] * rz
    ez = R[2] * rx + R[5] * ry + R[8] * rz
    dx = ex - ax
    dy = ey - ay
    dz = ez
    vbx = R[0] * (x.vx - ux) + R[3] * (x.vy - uy) + R[6] * x.vz
    vby = R[1] * (x.vx - ux) + R[4] * (x.vy - uy) + R[7] * x.vz
    vbz = R[2] * (x.vx - ux) + R[5] * (x.vy - uy) + R[8] * x.vz
    ddx = -vbx - (x.wy * ez - x.wz * ey)
    ddy = -vby - (x.wz * ex - x.wx * ez)
    ddz = -vbz - (x.wx * ey - x.wy * ex)
    rho = math.sqrt(dx * dx + dy * dy + dz * dz)
    theta = math.atan2(-dy, -dz)
    psi = math.asin(max(-1.0, min(1.0, dx / rho)))
    return ex, ey, ez, dx, dy, dz, ddx, ddy, ddz, rho, theta, psi


def rhex_leg_directions(dx, dy, dz, ddy, ddz, rho):
    """A stance leg's hip-to-toe vector d (body axes, length rho) and its
    rate d': (s^2, s, the unit vector d / rho, dtheta/dt), s^2 = d_y^2 +
    d_z^2 the leg's squared reach in the hip's sagittal plane."""
    s2 = dy * dy + dz * dz
    return s2, math.sqrt(s2), dx / rho, dy / rho, dz / rho, (dz * ddy - dy * ddz) / s2


def rhex_leg(x, p, i, R, ux, uy):
    """A stance leg whose toe moves over the ground at world velocity (ux,
    uy) (zero while it sticks): (force on the body in B (3), toe point a + d
    in B (3), F_r, tau_theta, dtheta/dt (hip rate relative to the body))."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    ex, ey, ez, dx, dy, dz, ddx, ddy, ddz, rho, theta, psi = rhex_leg_state(x, p, i, R, ux, uy)
    s2, s, ux_, uy_, uz_, theta_dot = rhex_leg_directions(dx, dy, dz, ddy, ddz, rho)
    sin_psi = ux_
    rho_dot = ux_ * ddx + uy_ * ddy + uz_ * ddz
    psi_dot = (ddx - sin_psi * rho_dot) / s
    f_r = k * (p.rest_length - rho) - c * rho_dot
    tau_psi = -kpsi * (psi - psi0) - cpsi * psi_dot
    tau, kappa = rhex_hip_torque(p, x, i, theta, theta_dot)
    # G = J^T Q: dtheta/dd = (0, dz, -dy) / s^2, dpsi/dd = (e_x - sin_psi u) / s
    gx = f_r * ux_ + tau_psi * (1.0 - sin_psi * ux_) / s
    gy = f_r * uy_ + tau * dz / s2 - tau_psi * sin_psi * uy_ / s
    gz = f_r * uz_ - tau * dy / s2 - tau_psi * sin_psi * uz_ / s
    return -gx, -gy, -gz, ex, ey, ez, f_r, tau, theta_dot


def rhex_ground_force(x, p, i, R, ux, uy):
    """The ground's force on stance leg i's toe, world axes, the toe moving
    at (ux, uy): the massless leg passes to the ground exactly the force it
    exerts on the body."""
    fx, fy, fz, ex, ey, ez, f_r, tau, thd = rhex_leg(x, p, i, R, ux, uy)
    return (R[0] * fx + R[1] * fy + R[2] * fz, R[3] * fx + R[4] * fy + R[5] * fz,
            R[6] * fx + R[7] * fy + R[8] * fz)


def rhex_slide_resistance(x, p, i, R, ux, uy):
    """How the ground force on stance leg i's toe grows with the toe's
    velocity u over the ground, at u: (A11, A12, A22, b1, b2) with d F_t / d u
    = A (symmetric, positive semi-definite) and d N / d u = b.  The
    massless leg's force is J^T Q with Q = (F_r, tau, tau_psi) and J the
    rows d(rho, theta, psi)/dd; its dampers make d Q / dd' = -diag(c, kappa,
    c_psi) J, and d' moves with R^T u, so d F / d u = R J^T diag(c, kappa,
    c_psi) J R^T restricted to the ground plane: a sum over the three leg
    coordinates of their damping times the outer product of their gradient
    in world axes."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    ex, ey, ez, dx, dy, dz, ddx, ddy, ddz, rho, theta, psi = rhex_leg_state(x, p, i, R, ux, uy)
    s2, s, ux_, uy_, uz_, theta_dot = rhex_leg_directions(dx, dy, dz, ddy, ddz, rho)
    tau, kappa = rhex_hip_torque(p, x, i, theta, theta_dot)
    a11 = 0.0
    a12 = 0.0
    a22 = 0.0
    b1 = 0.0
    b2 = 0.0
    for n in range(3):
        if n == 0:
            gbx, gby, gbz, damping = ux_, uy_, uz_, c
        elif n == 1:
            gbx, gby, gbz, damping = 0.0, dz / s2, -dy / s2, kappa
        else:
            gbx, gby, gbz, damping = (1.0 - ux_ * ux_) / s, -ux_ * uy_ / s, -ux_ * uz_ / s, cpsi
        wx = R[0] * gbx + R[1] * gby + R[2] * gbz
        wy = R[3] * gbx + R[4] * gby + R[5] * gbz
        wz = R[6] * gbx + R[7] * gby + R[8] * gbz
        a11 += damping * wx * wx
        a12 += damping * wx * wy
        a22 += damping * wy * wy
        b1 += damping * wz * wx
        b2 += damping * wz * wy
    return a11, a12, a22, b1, b2


def rhex_stick_margin(x, p, i, R):
    """mu N - |F_t| of stance leg i's ground force with its toe at rest: >= 0
    where sticking is consistent, < 0 where the toe must slide (+1 for mu =
    inf: a toe that never slides).  The same function decides both ways: a
    sliding massless toe's speed is zero exactly where its force at rest
    re-enters the cone (rhex_slide_velocity)."""
    if p.mu > 1e300:
        return 1.0
    gx, gy, gz = rhex_ground_force(x, p, i, R, 0.0, 0.0)
    return p.mu * gz - math.sqrt(gx * gx + gy * gy)


def rhex_slide_velocity(x, p, i, R):
    """(ux, uy): the world velocity of stance leg i's sliding toe, the root
    of r(u) = F_t(u) + mu N(u) u / |u| = 0 (Coulomb: the ground force on the
    cone's edge, against the slide).  The massless leg's force is piecewise
    affine in u (its dampers, and the hip torque's PD or motor-line piece:
    rhex_slide_resistance), so Newton with the exact Jacobian A + mu (e b^T
    + N (I - e e^T) / |u|), e = u / |u|, converges in a few steps; it starts
    from the one-dimensional solution along -F_t(0) and halves a step that
    would not shrink |r|.  Zero where the force at rest is inside the cone
    (the event has just put the toe on the edge)."""
    g0x, g0y, g0z = rhex_ground_force(x, p, i, R, 0.0, 0.0)
    gt = math.sqrt(g0x * g0x + g0y * g0y)
    excess = gt - p.mu * g0z
    if excess <= 0.0 or gt == 0.0:
        return 0.0, 0.0
    scale = gt + abs(g0z)
    ex = -g0x / gt
    ey = -g0y / gt
    a11, a12, a22, b1, b2 = rhex_slide_resistance(x, p, i, R, 0.0, 0.0)
    along = ex * (a11 * ex + a12 * ey) + ey * (a12 * ex + a22 * ey) + p.mu * (b1 * ex + b2 * ey)
    speed = excess / along if along > 1e-12 * scale else 1e-3
    ux = speed * ex
    uy = speed * ey
    gx, gy, gz = rhex_ground_force(x, p, i, R, ux, uy)
    sp = math.sqrt(ux * ux + uy * uy)
    rx = gx + p.mu * gz * ux / sp
    ry = gy + p.mu * gz * uy / sp
    for it in range(40):
        size = abs(rx) + abs(ry)
        if size <= 1e-13 * scale:
            break
        a11, a12, a22, b1, b2 = rhex_slide_resistance(x, p, i, R, ux, uy)
        e1 = ux / sp
        e2 = uy / sp
        q = p.mu * gz / sp
        j11 = a11 + p.mu * e1 * b1 + q * (1.0 - e1 * e1)
        j12 = a12 + p.mu * e1 * b2 - q * e1 * e2
        j21 = a12 + p.mu * e2 * b1 - q * e1 * e2
        j22 = a22 + p.mu * e2 * b2 + q * (1.0 - e2 * e2)
        det = j11 * j22 - j12 * j21
        if det == 0.0:
            break
        du = (j22 * rx - j12 * ry) / det
        dv = (j11 * ry - j21 * rx) / det
        step = 1.0
        accepted = False
        for k in range(40):
            nx = ux - step * du
            ny = uy - step * dv
            nsp = math.sqrt(nx * nx + ny * ny)
            if nsp > 0.0:
                ngx, ngy, ngz = rhex_ground_force(x, p, i, R, nx, ny)
                nrx = ngx + p.mu * ngz * nx / nsp
                nry = ngy + p.mu * ngz * ny / nsp
                if abs(nrx) + abs(nry) < size:
                    accepted = True
                    break
            step = 0.5 * step
        if not accepted:
            break
        ux = nx
        uy = ny
        gz = ngz
        sp = nsp
        rx = nrx
        ry = nry
    return ux, uy


def rhex_toe_velocity(x, p, i, R):
    """Stance leg i's toe velocity on the ground: zero while its force at
    rest is inside the friction cone (it sticks), the Coulomb slide while it
    is outside.  Decided by the force, not by the contact flag (1 stick, 2
    slide), which only orients the stick/slide event: the slide speed is
    zero on the cone's edge, so the flow is continuous there, and a state
    whose flag disagrees with its force (a start state set by hand) still
    moves as Coulomb says."""
    if p.mu > 1e300:
        return 0.0, 0.0
    return rhex_slide_velocity(x, p, i, R)


def rhex_peukert_rate(current, p):
    """1 / f(I) [1/s] for the Peukert discharge time f(I) = H (C / (I H))^k hours."""
    if current <= 0.0:
        return 0.0
    return (current * p.battery_hours / p.battery_ah) ** p.peukert / (3600.0 * p.battery_hours)


def rhex_flow(t, x, p, dx):
    R = rhex_rotation(x)
    fbx = 0.0
    fby = 0.0
    fbz = 0.0
    tbx = 0.0
    tby = 0.0
    tbz = 0.0
    power = 0.0
    current = 0.0
    for i in range(6):
        dx.fx[i] = 0.0
        dx.fy[i] = 0.0
        if x.c[i] > 0.5:
            ux, uy = rhex_toe_velocity(x, p, i, R)
            dx.fx[i] = ux
            dx.fy[i] = uy
            fx, fy, fz, ex, ey, ez, f_r, tau, thd = rhex_leg(x, p, i, R, ux, uy)
            fbx += fx
            fby += fy
            fbz += fz
            tbx += ey * fz - ez * fy
            tby += ez * fx - ex * fz
            tbz += ex * fy - ey * fx
            amps = tau * p.K_w / p.gear
            volts = amps * p.r_a + p.gear * thd / p.K_w
            power += max(volts * amps, 0.0)
            if p.battery_law > 0.5:
                current += abs(volts * amps) / p.supply_voltage
            else:
                current += abs(amps)
    dx.x = x.vx
    dx.y = x.vy
    dx.z = x.vz
    wx = x.wx
    wy = x.wy
    wz = x.wz
    n2 = x.qw * x.qw + x.qx * x.qx + x.qy * x.qy + x.qz * x.qz
    pull = p.quat_gain * (1.0 - n2)
    dx.qw = 0.5 * (-x.qx * wx - x.qy * wy - x.qz * wz) + pull * x.qw
    dx.qx = 0.5 * (x.qw * wx + x.qy * wz - x.qz * wy) + pull * x.qx
    dx.qy = 0.5 * (x.qw * wy + x.qz * wx - x.qx * wz) + pull * x.qy
    dx.qz = 0.5 * (x.qw * wz + x.qx * wy - x.qy * wx) + pull * x.qz
    # Euler's equations in B with the principal inertia diag(Ixx, Iyy, Izz)
    dx.wx = (tbx - (wy * wz * (p.Izz - p.Iyy))) / p.Ixx
    dx.wy = (tby - (wz * wx * (p.Ixx - p.Izz))) / p.Iyy
    dx.wz = (tbz - (wx * wy * (p.Iyy - p.Ixx))) / p.Izz
    dx.vx = (R[0] * fbx + R[1] * fby + R[2] * fbz) / p.m
    dx.vy = (R[3] * fbx + R[4] * fby + R[5] * fbz) / p.m
    dx.vz = (R[6] * fbx + R[7] * fby + R[8] * fbz) / p.m - p.g
    for i in range(6):     # contacts change only at events
        dx.c[i] = 0.0
        dx.th[i] = 0.0
        dx.rho[i] = 0.0
        dx.lat[i] = 0.0
        if x.c[i] < 0.5:
            # the massless flight leg carries no force: each spring relaxes
            # through its damper
            ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
            if p.flight_motor > 0.5:
                dx.th[i] = rhex_flight_rate(x, p, i)
            if c > 0.0:
                dx.rho[i] = k * (p.rest_length - x.rho[i]) / c
            if cpsi > 0.0:
                dx.lat[i] = -kpsi * (x.lat[i] - psi0) / cpsi
    dx.clock = 1.0
    dx.energy = power
    dx.charge = -rhex_peukert_rate(current, p)
    dx.slow_a = 0.0
    dx.slow_b = 0.0


def rhex_touchdown_height(x, xe, tau, p, i):
    if x.c[i] > 0.5:
        return 1.0
    return rhex_flight_toe_z(x, p, i)


def rhex_normal_force(x, p, i, R):
    """The ground's normal force on stance leg i's toe (world z of R F), at
    the toe's velocity (sticking or sliding)."""
    ux, uy = rhex_toe_velocity(x, p, i, R)
    gx, gy, gz = rhex_ground_force(x, p, i, R, ux, uy)
    return gz


def rhex_leg_length(x, p, i, R):
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    rx = x.fx[i] - x.x
    ry = x.fy[i] - x.y
    rz = -x.z
    dx = R[0] * rx + R[3] * ry + R[6] * rz - ax
    dy = R[1] * rx + R[4] * ry + R[7] * rz - ay
    dz = R[2] * rx + R[5] * ry + R[8] * rz
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def rhex_liftoff_threshold(x, xe, tau, p, i):
    """Lift-off threshold of stance leg i: the ground's normal force [N] on
    its toe.  The contact is unilateral: the leg leaves when the ground
    would have to pull.  With finite mu the toe slides before (the cone
    shrinks to nothing), so the whole leg force is zero there and the flight
    leg starts from the stance leg's configuration without a jump."""
    if x.c[i] < 0.5:
        return 1.0
    R = rhex_rotation(x)
    return rhex_normal_force(x, p, i, R)


def rhex_slide_threshold(x, xe, tau, p, i):
    """Stick/slide threshold of stance leg i, falling through zero at either
    switch: a sticking toe's mu N - |F_t| at rest (it leaves the cone), a
    sliding toe's negative of it (its force at rest re-enters the cone,
    where the slide speed reaches zero)."""
    if x.c[i] < 0.5 or p.mu > 1e300:
        return 1.0
    R = rhex_rotation(x)
    margin = rhex_stick_margin(x, p, i, R)
    if x.c[i] > 1.5:
        return -margin
    return margin


def rhex_slide_switch(x, p, xn, leg):
    """Stick/slide map: leg ``leg`` starts or stops sliding (its toe where it
    is), and so does any other stance leg whose threshold is at zero with it
    (within 1e-8 N: the mirror legs of a symmetric motion reach the cone's
    edge together, and a threshold that starts at zero does not fire)."""
    for j in range(54):
        xn[j] = x[j]
    for i in range(6):
        if x.c[i] > 0.5 and (i == leg or abs(rhex_slide_threshold(x, x, 0.0, p, i)) <= 1e-8):
            xn.c[i] = 1.0 if x.c[i] > 1.5 else 2.0


def rhex_stance_config(x, p, i, R):
    """(length, hip angle theta, lateral angle psi) of stance leg i."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    rx = x.fx[i] - x.x
    ry = x.fy[i] - x.y
    rz = -x.z
    dx = R[0] * rx + R[3] * ry + R[6] * rz - ax
    dy = R[1] * rx + R[4] * ry + R[7] * rz - ay
    dz = R[2] * rx + R[5] * ry + R[8] * rz
    rho = math.sqrt(dx * dx + dy * dy + dz * dz)
    return rho, math.atan2(-dy, -dz), math.asin(max(-1.0, min(1.0, dx / rho)))


def rhex_place_toe(x, p, xn, i, R):
    """Leg i's toe onto the ground where its flight leg (rhex_flight_toe)
    meets it: at the flight toe when that is at the ground (a touchdown),
    nearer the hip along the leg when it is below (a flight leg placed by
    the clock below the ground); sticking if its force at rest is inside the
    friction cone, sliding if not (a massless leg touching down with the
    hip's PD already pulling sideways slides at once)."""
    ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
    th = rhex_flight_angle(x, p, i)
    psi = rhex_flight_lateral(x, p, i)
    ux = math.sin(psi)
    uy = -math.sin(th) * math.cos(psi)
    uz = -math.cos(th) * math.cos(psi)
    length = rhex_flight_length(x, p, i)
    tx, ty, tz = rhex_flight_toe(x, p, i, R)
    if tz < 0.0:
        length = -(x.z + R[6] * ax + R[7] * ay) / (R[6] * ux + R[7] * uy + R[8] * uz)
    bx = ax + length * ux
    by = ay + length * uy
    bz = length * uz
    xn.c[i] = 1.0
    xn.fx[i] = x.x + R[0] * bx + R[1] * by + R[2] * bz
    xn.fy[i] = x.y + R[3] * bx + R[4] * by + R[5] * bz
    if rhex_stick_margin(xn, p, i, R) < 0.0:
        xn.c[i] = 2.0


def rhex_touch(x, p, xn, leg):
    """Touchdown map: leg ``leg`` (and any flight leg whose toe is at the
    same height, within 1e-8 m, at this instant) takes its toe where it is."""
    for j in range(54):
        xn[j] = x[j]
    R = rhex_rotation(x)
    # "at the ground" relative to the touching toe, so that a perturbation of
    # the whole body (the stencil of the map's Jacobian) keeps the set
    here = rhex_flight_toe_z(x, p, leg)
    for i in range(6):
        if x.c[i] < 0.5 and (i == leg or abs(rhex_flight_toe_z(x, p, i) - here) <= 1e-8):
            rhex_place_toe(x, p, xn, i, R)


def rhex_release(x, p, xn, leg):
    """Lift-off map: leg ``leg`` (and any stance leg whose normal force is
    that of ``leg`` within 1e-8 N, at this instant) leaves the ground, its
    flight leg starting from its stance length and angles.  The length is
    taken 1e-12 shorter (1e-13 m) so that a flight toe that would descend at
    once is seen crossing the ground and touches down again by the same
    rule; a flight leg that starts below the ground (one the clock places,
    flight_motor 0) is placed again at once."""
    for j in range(54):
        xn[j] = x[j]
    R = rhex_rotation(x)
    here = rhex_liftoff_threshold(x, x, 0.0, p, leg)
    for i in range(6):
        if x.c[i] > 0.5 and (i == leg or abs(rhex_liftoff_threshold(x, x, 0.0, p, i) - here) <= 1e-8):
            rhex_lift_leg(x, p, xn, i, R)
    for i in range(6):
        if x.c[i] > 0.5 and xn.c[i] < 0.5 and rhex_flight_toe_z(xn, p, i) < 0.0:
            rhex_place_toe(xn, p, xn, i, R)


def rhex_phase(x, xe, tau, p, tripod):
    """Zero where ``tripod`` (0: A, 1: B, lagging by tripod_lag t_c)
    enters or leaves its slow phase."""
    if p.stand > 0.5:
        return 1.0
    lag = 0.0 if tripod == 0 else p.tripod_lag * p.t_c
    return math.cos(2.0 * math.pi * (x.clock - lag) / p.t_c) - math.cos(math.pi * p.t_s / p.t_c)


def rhex_stride(x, xe, tau, p):
    return math.sin(2.0 * math.pi * x.clock / p.t_c)


def rhex_restart_lift(z, p, s, x):
    for j in range(54):
        x[j] = 0.0
    x.z = z[0]
    x.qw = 1.0
    x.vy = z[1]
    x.charge = 1.0
    x.slow_a = 1.0
    lag = p.tripod_lag * p.t_c
    r = -lag - p.t_c * math.floor((-lag + 0.5 * p.t_c) / p.t_c)
    x.slow_b = 1.0 if abs(r) <= 0.5 * p.t_s else 0.0
    rhex_flight_at_reference(p, x)


def rhex_flight_at_reference(p, x):
    """Every flight leg at rest: its angle at its clock reference, rest
    length, psi0 (a start at rest)."""
    for i in range(6):
        if x.c[i] < 0.5:
            ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
            th_ref, dth_ref = rhex_reference(p, x, i)
            x.th[i] = th_ref
            x.rho[i] = p.rest_length
            x.lat[i] = psi0


def rhex_restart_reduce(x, p, s, z):
    z[0] = x.z
    z[1] = x.vy


STROBE_COORDS = ("height", "pitch", "roll", "wx", "wy", "wz", "v_side", "v_fore", "vz",
                 "toe_x3", "toe_y3", "toe_x1", "toe_y1", "toe_x5", "toe_y5", "lag0", "lag4", "lag2",
                 "len0", "len4", "len2", "lat0", "lat4", "lat2")


def rhex_strobe_lift(z, p, s, x):
    """The state at clock 0 from the strobe coordinates: the body at the
    origin, heading along y (yaw 0), tilted by pitch (about the heading
    frame's x axis) then roll (about the body's y axis); tripod A in stance
    with its toes at the given offsets from the centre of mass (heading
    frame; sticking or sliding as the cone says), tripod B in flight, each
    flight leg behind its clock reference by its lag, its length and
    lateral angle off rest by len_i and lat_i."""
    for j in range(54):
        x[j] = 0.0
    x.z = z[0]
    rhex_tilt_quaternion(z[1], z[2], x)
    x.wx = z[3]
    x.wy = z[4]
    x.wz = z[5]
    x.vx = z[6]
    x.vy = z[7]
    x.vz = z[8]
    for k in range(3):
        leg = 3 if k == 0 else (1 if k == 1 else 5)
        x.c[leg] = 1.0
        x.fx[leg] = z[9 + 2 * k]
        x.fy[leg] = z[10 + 2 * k]
    x.charge = 1.0
    rhex_phase_flags(p, x)
    R = rhex_rotation(x)
    for k in range(3):
        leg = 3 if k == 0 else (1 if k == 1 else 5)
        if rhex_stick_margin(x, p, leg, R) < 0.0:
            x.c[leg] = 2.0
    for k in range(3):
        leg = 0 if k == 0 else (4 if k == 1 else 2)
        ax, ay, kr, c, kpsi, cpsi, psi0 = rhex_hip(p, leg)
        th_ref, dth_ref = rhex_reference(p, x, leg)
        x.th[leg] = th_ref - z[15 + k]
        x.rho[leg] = p.rest_length + z[18 + k]
        x.lat[leg] = psi0 + z[21 + k]


def rhex_strobe_reduce(x, p, s, z):
    """Strobe coordinates of x with forward position, lateral position and
    yaw factored out (all NaN unless tripod A is in stance and B in flight,
    the contact pattern the coordinates describe)."""
    pattern = x.c3 > 0.5 and x.c1 > 0.5 and x.c5 > 0.5 and x.c0 < 0.5 and x.c2 < 0.5 and x.c4 < 0.5
    if not pattern:
        for j in range(24):
            z[j] = math.nan
        return
    R = rhex_rotation(x)
    yaw = math.atan2(-R[1], R[4])
    c = math.cos(yaw)
    sn = math.sin(yaw)
    z[0] = x.z
    z[1] = math.atan2(R[7], -sn * R[1] + c * R[4])
    z[2] = math.atan2(c * R[2] + sn * R[5], c * R[0] + sn * R[3])
    z[3] = x.wx
    z[4] = x.wy
    z[5] = x.wz
    z[6] = c * x.vx + sn * x.vy
    z[7] = -sn * x.vx + c * x.vy
    z[8] = x.vz
    for k in range(3):
        leg = 3 if k == 0 else (1 if k == 1 else 5)
        dx = x.fx[leg] - x.x
        dy = x.fy[leg] - x.y
        z[9 + 2 * k] = c * dx + sn * dy
        z[10 + 2 * k] = -sn * dx + c * dy
    for k in range(3):
        leg = 0 if k == 0 else (4 if k == 1 else 2)
        ax, ay, kr, cr, kpsi, cpsi, psi0 = rhex_hip(p, leg)
        z[15 + k] = rhex_flight_lag(x, p, leg)
        z[18 + k] = rhex_flight_length(x, p, leg) - p.rest_length
        z[21 + k] = rhex_flight_lateral(x, p, leg) - psi0


def rhex_flight_lag(x, p, i):
    """How far flight leg i's angle is behind its clock reference [rad], in (-pi, pi]."""
    th_ref, dth_ref = rhex_reference(p, x, i)
    return rhex_wrap(th_ref - x.th[i])


APEX_COORDS = (("height", "pitch", "roll", "wx", "wy", "wz", "v_side", "v_fore", "phase")
               + tuple(n for i in range(6) for n in (f"toe_x{i}", f"toe_y{i}"))
               + tuple(f"lag{i}" for i in range(6)) + tuple(f"len{i}" for i in range(6))
               + tuple(f"lat{i}" for i in range(6)))


def rhex_apex(x, xe, tau, p):
    return x.vz


def rhex_tilt_quaternion(pitch, roll, q):
    """q_x(pitch) * q_y(roll) into the quaternion of the state q: yaw 0 (the body's y axis in the y-z plane)."""
    cp = math.cos(0.5 * pitch)
    sp = math.sin(0.5 * pitch)
    cr = math.cos(0.5 * roll)
    sr = math.sin(0.5 * roll)
    q.qw = cp * cr
    q.qx = sp * cr
    q.qy = cp * sr
    q.qz = sp * sr


def rhex_phase_flags(p, x):
    """The tripods' slow-phase flags at the clock (away from a switch)."""
    for k in range(2):
        t = x.clock - (0.0 if k == 0 else p.tripod_lag * p.t_c)
        r = t - p.t_c * math.floor((t + 0.5 * p.t_c) / p.t_c)
        x.slow[k] = 1.0 if abs(r) <= 0.5 * p.t_s else 0.0


def rhex_stance_bit(pattern, i):
    return math.floor(pattern / 2.0 ** i) % 2.0 > 0.5


def rhex_apex_lift(z, p, s, x):
    """The state at an apex (vz = 0) from the apex coordinates: the body at
    the origin, heading along y, the legs of the pattern s[0] (bit i: leg i)
    in stance with their toes at the given offsets (heading frame; sticking
    or sliding as the cone says), the clock at ``phase``, the flight legs
    behind their references by lag_i, off rest by len_i and lat_i."""
    for j in range(54):
        x[j] = 0.0
    x.z = z[0]
    rhex_tilt_quaternion(z[1], z[2], x)
    x.wx = z[3]
    x.wy = z[4]
    x.wz = z[5]
    x.vx = z[6]
    x.vy = z[7]
    for i in range(6):
        if rhex_stance_bit(s[0], i):
            x.c[i] = 1.0
            x.fx[i] = z[9 + 2 * i]
            x.fy[i] = z[10 + 2 * i]
    x.clock = z[8]
    x.charge = 1.0
    rhex_phase_flags(p, x)
    R = rhex_rotation(x)
    for i in range(6):
        ax, ay, kr, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
        if rhex_stance_bit(s[0], i):
            if rhex_stick_margin(x, p, i, R) < 0.0:
                x.c[i] = 2.0
        else:
            th_ref, dth_ref = rhex_reference(p, x, i)
            x.th[i] = th_ref - z[21 + i]
            x.rho[i] = p.rest_length + z[27 + i]
            x.lat[i] = psi0 + z[33 + i]


def rhex_apex_reduce(x, p, s, z):
    """Apex coordinates of x, forward and lateral position and yaw factored
    out.  At the apex whose stance legs are the mirror image of the pattern
    s[0] (left and right exchanged: tripod B for tripod A), the state is
    mirrored (x -> -x) and its clock taken half a period back: the
    alternating-tripod gait is symmetric under that mirror and half-period
    shift, so the map from one apex to the next, mirrored, is the gait's
    symmetry-factored apex map (its fixed points are mirror-symmetric
    gaits, two apexes a period).  Any other contact pattern gives NaN."""
    same = True
    mirrored = True
    for i in range(6):
        on = x.c[i] > 0.5
        if on != rhex_stance_bit(s[0], i):
            same = False
        if on != rhex_stance_bit(s[0], (i + 3) % 6):
            mirrored = False
    if not same and not mirrored:
        for j in range(39):
            z[j] = math.nan
        return
    R = rhex_rotation(x)
    yaw = math.atan2(-R[1], R[4])
    c = math.cos(yaw)
    sn = math.sin(yaw)
    pitch = math.atan2(R[7], -sn * R[1] + c * R[4])
    roll = math.atan2(c * R[2] + sn * R[5], c * R[0] + sn * R[3])
    v_side = c * x.vx + sn * x.vy
    v_fore = -sn * x.vx + c * x.vy
    sign = 1.0
    shift = 0.0
    if not same:
        # the mirror x -> -x: a rotation R -> M R M keeps pitch, negates
        # roll; body angular velocity (wx, -wy, -wz); leg i <-> leg i + 3
        sign = -1.0
        shift = 0.5 * p.t_c
    z[0] = x.z
    z[1] = pitch
    z[2] = sign * roll
    z[3] = x.wx
    z[4] = sign * x.wy
    z[5] = sign * x.wz
    z[6] = sign * v_side
    z[7] = v_fore
    t = x.clock - shift
    z[8] = t - p.t_c * math.floor(t / p.t_c)
    for i in range(6):
        src = i if same else (i + 3) % 6
        z[9 + 2 * i] = 0.0
        z[10 + 2 * i] = 0.0
        z[21 + i] = 0.0
        z[27 + i] = 0.0
        z[33 + i] = 0.0
        if x.c[src] > 0.5:
            dx = x.fx[src] - x.x
            dy = x.fy[src] - x.y
            z[9 + 2 * i] = sign * (c * dx + sn * dy)
            z[10 + 2 * i] = -sn * dx + c * dy
        else:
            # theta is a sagittal angle, the same under the mirror; leg src
            # half a period later has leg i's reference; the lateral angle
            # (off psi0, which the mirror negates with the side) changes sign
            ax, ay, kr, cr, kpsi, cpsi, psi0 = rhex_hip(p, src)
            z[21 + i] = rhex_flight_lag(x, p, src)
            z[27 + i] = rhex_flight_length(x, p, src) - p.rest_length
            z[33 + i] = sign * (rhex_flight_lateral(x, p, src) - psi0)


def _check_stance_pattern(params, fixed):
    v = fixed["stance"]
    if v != math.floor(v) or not 1 <= v <= 63:
        raise ModelError(f"section constant stance = {v!r} is out of range; allowed: an integer 1..63 "
                         "(bit i set: leg i in stance at the apex)")


def rhex_lowest_hip(x, xe, tau, p):
    R = rhex_rotation(x)
    low = 1e300
    for i in range(6):
        ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
        low = min(low, x.z + R[6] * ax + R[7] * ay)
    return low


def rhex_charge(x, xe, tau, p):
    return x.charge


# --- Python-side physics ------------------------------------------------------
def rhex_leg_forces(model: Model, x, params) -> list[dict]:
    """Per stance leg: force on the body (B), F_r, hip torque and hip rate,
    and the toe's slide velocity (zero while it sticks), evaluated by the
    model's own functions (for tests and plots)."""
    p = params if hasattr(params, "_names") else model.param_vector(params)
    x = model.mode("run").named(np.asarray(x, dtype=float))
    R = rhex_rotation(x)
    out = []
    for i in range(6):
        if x.c[i] > 0.5:
            ux, uy = rhex_toe_velocity(x, p, i, R)
            fx, fy, fz, ex, ey, ez, f_r, tau, thd = rhex_leg(x, p, i, R, ux, uy)
            out.append({"leg": i, "force_body": (fx, fy, fz), "toe_body": (ex, ey, ez), "F_r": f_r,
                        "tau_hip": tau, "hip_rate": thd, "slide_velocity": (ux, uy)})
    return out


def rhex_energy(model: Model, x, params) -> float:
    """Kinetic + gravitational + the stance legs' radial, lateral and passive
    hip spring energy [J] (the conserved quantity without damping, hip
    actuation and friction limits)."""
    p = params if hasattr(params, "_names") else model.param_vector(params)
    x = model.mode("run").named(np.asarray(x, dtype=float))
    R = np.array(rhex_rotation(x)).reshape(3, 3)
    v = np.array([x.vx, x.vy, x.vz])
    e = 0.5 * p.m * float(v @ v) + 0.5 * (p.Ixx * x.wx ** 2 + p.Iyy * x.wy ** 2 + p.Izz * x.wz ** 2)
    e += p.m * p.g * x.z
    for i in range(6):
        if x.c[i] > 0.5:
            ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
            d = R.T @ np.array([x.fx[i] - x.x, x.fy[i] - x.y, -x.z]) - np.array([ax, ay, 0.0])
            rho = float(np.linalg.norm(d))
            psi = math.asin(d[0] / rho)
            theta = math.atan2(-d[1], -d[2])
            e += 0.5 * k * (rho - p.rest_length) ** 2 + 0.5 * kpsi * (psi - psi0) ** 2
            e += 0.5 * p.k_hip_passive * theta ** 2
    return e


LEG_ROD_RADIUS = 0.005  # m: RHex sec. 5.1's legs are 1 cm Delrin rods


def rhex_standing_geometry(model: Model, params=None) -> dict:
    """The robot's dimensions as the paper measures them (RHex sec. 5.1),
    from the parameters: ``standing_height`` of the gear shafts (the hips)
    when standing level on legs at theta = 0, toes where rest-length legs at
    psi0 touch down (the static equilibrium of gravity and the six legs'
    radial and lateral springs); ``width_front_rear`` and ``width_middle``
    across the legs' outsides at half that height; ``body`` (lateral, long,
    vertical) the uniform box whose inertia is (Ixx, Iyy, Izz)."""
    from scipy.optimize import brentq  # scipy.optimize costs its import only to those who ask for a geometry

    p = params if hasattr(params, "_names") else model.param_vector(params or {})
    splay = p.rest_length * math.sin(p.psi0)
    legs = [(p.k_front, p.kpsi_front), (p.k_middle, p.kpsi_middle), (p.k_rear, p.kpsi_rear)] * 2

    def net_up_force(z):
        rho = math.hypot(splay, z)
        psi = math.atan2(splay, z)
        total = -p.m * p.g
        for k, kpsi in legs:
            total += -k * (rho - p.rest_length) * z / rho + kpsi * (psi - p.psi0) * splay / rho ** 2
        return total

    z = brentq(net_up_force, 1e-3, p.rest_length * math.cos(p.psi0))

    def width(hip_x):
        return 2.0 * (hip_x + 0.5 * splay + LEG_ROD_RADIUS)

    box = [math.sqrt(6.0 * (a + b - c) / p.m) for a, b, c in
           ((p.Iyy, p.Izz, p.Ixx), (p.Ixx, p.Izz, p.Iyy), (p.Ixx, p.Iyy, p.Izz))]
    return {"standing_height": z, "width_front_rear": width(max(p.hip_x_front, p.hip_x_rear)),
            "width_middle": width(p.hip_x_middle), "body": tuple(box)}


def rhex_state(z: float = 0.2, vy: float = 0.0, params=None, **values) -> dict:
    """A start state by name: level body at height z, legs in flight at rest
    at their clock references, clock 0, full battery, the phase flags of the
    gait ``params`` (a mapping; default gait: tripod A slow, B fast); other
    entries of ``values`` override."""
    p = _param_namespace(params)
    r = -p.tripod_lag * p.t_c - p.t_c * math.floor((-p.tripod_lag * p.t_c + 0.5 * p.t_c) / p.t_c)
    x = {name: 0.0 for name in STATES}
    x.update(z=z, qw=1.0, vy=vy, charge=1.0, slow_a=1.0, slow_b=1.0 if abs(r) <= 0.5 * p.t_s else 0.0)
    view = SimpleNamespace(**x)
    for i in range(6):
        x[f"th{i}"] = rhex_reference(p, view, i)[0]
        x[f"rho{i}"] = p.rest_length
        x[f"lat{i}"] = p.psi0 if i < 3 else -p.psi0
    unknown = [k for k in values if k not in x]
    if unknown:
        raise ModelError(f"unknown rhex state {unknown[0]!r}; states: {', '.join(STATES)}")
    x.update(values)
    return x


def rhex_standing_state(model: Model, params=None, *, length: float | None = None, sink: float = 0.0,
                        vy: float = 0.0) -> dict:
    """A start state by name with every leg in stance: each toe where a leg
    of ``length`` [m] (default the rest length) at theta = 0 and its lateral
    rest angle reaches from its hip, the body level, ``sink`` [m] below the
    height those legs hold it at, moving forward at ``vy`` [m/s]; contacts
    settled (:func:`rhex_settle`)."""
    p = model.param_vector(params or {})
    length = p.rest_length if length is None else length
    x = rhex_state(z=length * math.cos(p.psi0) - sink, vy=vy, params=params)
    for i in range(6):
        ax, ay, k, c, kpsi, cpsi, psi0 = rhex_hip(p, i)
        x[f"c{i}"] = 1.0
        x[f"fx{i}"] = ax + length * math.sin(psi0)
        x[f"fy{i}"] = ay
    return rhex_settle(model, x, params)


def rhex_settle(model: Model, x, params=None) -> dict:
    """State ``x`` (a mapping by name) with its contact flags made consistent
    with its ground forces, as the phase switch does (rhex_settle_contacts):
    a stance toe outside the friction cone flagged sliding (2), one inside
    it sticking (1), a stance leg whose normal force is negative in flight.
    For start states set by hand, whose thresholds would otherwise start on
    the far side of zero."""
    p = model.param_vector(params or {})
    row = model.state_vector("run", x)
    rhex_settle_contacts(p, model.mode("run").named(row))
    return dict(zip(STATES, row.tolist()))


def _param_namespace(params):
    values = {q.name: q.default for q in _params()}
    values.update(dict(params or {}))
    return SimpleNamespace(**values)


def rhex_contact_forces(model: Model, x, params) -> dict:
    """The ground's force on each toe, by leg, for states ``x`` (one state or
    a trajectory's samples, rows; a Trajectory's ``x``): arrays ``normal``
    (world z), ``tangential_x`` and ``tangential_y`` [N] of shape (samples,
    6), NaN for a leg in flight; ``slide_x`` and ``slide_y`` [m/s], the
    toe's velocity on the ground (zero while it sticks, NaN in flight);
    ``stance`` and ``sliding`` (bool)."""
    p = params if hasattr(params, "_names") else model.param_vector(params)
    rows = np.atleast_2d(np.asarray(getattr(x, "x", x), dtype=float))[:, :N_STATES]
    out = {k: np.full((len(rows), 6), np.nan) for k in ("normal", "tangential_x", "tangential_y", "slide_x",
                                                        "slide_y")}
    out["stance"] = np.zeros((len(rows), 6), dtype=bool)
    out["sliding"] = np.zeros((len(rows), 6), dtype=bool)
    mode = model.mode("run")
    for n, row in enumerate(rows):
        v = mode.named(row)
        R = rhex_rotation(v)
        for i in range(6):
            if v.c[i] > 0.5:
                ux, uy = rhex_toe_velocity(v, p, i, R)
                gx, gy, gz = rhex_ground_force(v, p, i, R, ux, uy)
                out["normal"][n, i] = gz
                out["tangential_x"][n, i] = gx
                out["tangential_y"][n, i] = gy
                out["slide_x"][n, i] = ux
                out["slide_y"][n, i] = uy
                out["stance"][n, i] = True
                out["sliding"][n, i] = ux != 0.0 or uy != 0.0
    return out


# --- the model ----------------------------------------------------------------
def rhex_armature_resistance(p) -> float:
    """r_a [ohm] identified from the stall torque: K_tau k_g V / r_a = tau_stall, K_tau = 1 / K_w."""
    return p["gear"] * p["supply_voltage"] / (p["K_w"] * p["stall_torque"])


SIMSECT = "SimSect.rc (RHexLib) as the RHex issue lists it"


def _params() -> tuple[Param, ...]:
    def P(name, default, unit, low=0.0, high=math.inf, closed="", doc=""):
        return Param(name, default, unit, low, high, closed, doc)

    return (
        P("m", 7.0, "kg", doc="body mass: measured, RHex sec. 5.1 (7 kg robot; the six ~10 g legs are massless here)"),
        P("Ixx", 0.1769833, "kg m^2",
          doc="body inertia about the lateral x axis (pitch): identified as the uniform 7 kg box of the body's "
              "measured 53 x 20 x 15 cm (RHex sec. 5.1), m (0.53^2 + 0.15^2) / 12; RHex sec. 4.3 says SimSect's "
              "inertia was not verified"),
        P("Iyy", 0.0364583, "kg m^2", doc="body inertia about the long y axis (roll): the same box, m (0.20^2 + 0.15^2) / 12"),
        P("Izz", 0.1871917, "kg m^2", doc="body inertia about the vertical z axis (yaw): the same box, m (0.53^2 + 0.20^2) / 12"),
        P("g", 9.81, "m/s^2", closed="low", doc="gravity"),
        P("hip_x_front", 0.18741, "m",
          doc="front hips' lateral offset |a_x|: identified from the measured 39.4 cm across the front and back "
              "legs at half leg length (RHex sec. 5.1): 0.197 m less the standing leg's splay at half height "
              "(L0 sin(psi0) / 2) less the 0.5 cm radius of the 1 cm Delrin rod (ASSUMED: the width is across the "
              "rods' outsides)"),
        P("hip_y_front", 0.20, "m", -math.inf, doc=f"front hips' forward offset a_y: ASSUMED, {SIMSECT} (inside the "
                                                   "53 cm body, RHex sec. 5.1)"),
        P("hip_x_middle", 0.25041, "m",
          doc="middle hips' lateral offset: identified from the measured 52 cm maximum width across the middle legs "
              "(RHex sec. 5.1), as hip_x_front"),
        P("hip_y_middle", 0.0, "m", -math.inf, doc=f"middle hips' forward offset: ASSUMED, {SIMSECT}"),
        P("hip_x_rear", 0.18741, "m", doc="rear hips' lateral offset: identified as hip_x_front (RHex sec. 5.1)"),
        P("hip_y_rear", -0.20, "m", -math.inf, doc=f"rear hips' forward offset: ASSUMED, {SIMSECT}"),
        P("rest_length", 0.1836563, "m",
          doc="leg rest length: identified so that the robot stands (hips at theta = 0) with the gear shaft 17.5 cm "
              "above the ground, the paper's measured leg length (RHex sec. 5.1); the legs' springs sag 8.6 mm"),
        P("k_front", 1200.0, "N/m", doc=f"front legs' radial stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("k_middle", 1600.0, "N/m", doc=f"middle legs' radial stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("k_rear", 1200.0, "N/m", doc=f"rear legs' radial stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("c_front", 12.0, "N s/m", closed="low", doc=f"front legs' radial damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("c_middle", 16.0, "N s/m", closed="low", doc=f"middle legs' radial damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("c_rear", 12.0, "N s/m", closed="low", doc=f"rear legs' radial damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("kpsi_front", 300.0, "N m/rad", closed="low", doc=f"front legs' lateral torsional stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("kpsi_middle", 400.0, "N m/rad", closed="low", doc=f"middle legs' lateral torsional stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("kpsi_rear", 300.0, "N m/rad", closed="low", doc=f"rear legs' lateral torsional stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("cpsi_front", 0.12, "N m s/rad", closed="low", doc=f"front legs' lateral damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("cpsi_middle", 0.16, "N m s/rad", closed="low", doc=f"middle legs' lateral damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("cpsi_rear", 0.12, "N m s/rad", closed="low", doc=f"rear legs' lateral damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("psi0", 0.05, "rad", -0.5, 0.5, doc=f"lateral rest angle, toes splayed outwards (+-psi0): ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("mu", 0.5, "", 0.0, math.inf, "high",
          doc=f"Coulomb friction coefficient of the toes on the ground (a toe sticks inside the cone and slides "
              f"on its edge): ASSUMED, {SIMSECT}; inf: toes never slide (preset sticking); above about 2 the "
              f"sliding contact can be ill-posed and a run end in Zeno (module docstring)"),
        P("kp", 24.03, "N m/rad", closed="low", doc=f"hip PD stiffness: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("kd", 0.6727, "N m s/rad", closed="low", doc=f"hip PD damping: ASSUMED, {SIMSECT} (RHex sec. 4.3: not given, not verified)"),
        P("k_hip_passive", 0.0, "N m/rad", closed="low",
          doc="passive hip spring to theta = 0 (not in SimSect; 0 by default, for conservative tests)"),
        P("t_c", 0.53, "s", doc=f"clock period: the controller parameter of RHex sec. 3.1, value ASSUMED, {SIMSECT} running gait"),
        P("t_s", 0.53 * 0.6226, "s", doc=f"slow-phase duration (duty 0.6226 of t_c): the controller parameter of RHex sec. 3.1, value ASSUMED, {SIMSECT}"),
        P("phi_s", 0.698, "rad", 0.0, 2 * math.pi, doc=f"slow-phase sweep: the controller parameter of RHex sec. 3.1, value ASSUMED, {SIMSECT}"),
        P("phi_o", -0.175, "rad", -math.pi, math.pi, doc=f"sweep offset from the vertical: the controller parameter of RHex sec. 3.1, value ASSUMED, {SIMSECT}"),
        P("tripod_lag", 0.5, "", 0.0, 1.0, "low",
          doc="tripod B's lag in periods: 0.5 alternating tripods (RHex sec. 3), 0 pronking (left-right symmetric)"),
        P("direction", 1.0, "", -1.0, 1.0, "both", doc="+1 forward, -1 backward running (RHex sec. 3.1)"),
        P("turn", 0.0, "", -1.0, 1.0, "both", doc="0 running, 1 turning in place: left legs negated (RHex sec. 3.2)"),
        P("stand", 0.0, "", 0.0, 1.0, "both", doc="1: every hip held at phi_o (standing), 0: the clock"),
        P("flight_motor", 1.0, "", 0.0, 1.0, "both",
          doc="1: a flight leg's angle is a state the motor moves (the massless leg's zero-torque PD rate, clipped "
              "at the no-load speed: it can arrive late); 0: a flight leg sits at its clock reference (the first "
              "version; its toe jumps at lift-off, so a leg can leave below the ground and is placed again)"),
        P("motor_limit", 1.0, "", 0.0, 1.0, "both", doc="1: hip torque clipped to the motor line, 0: unlimited"),
        P("K_w", 55.37, "rad/s/V",
          doc=f"motor speed constant (the torque constant is K_tau = 1 / K_w in SI, 0.01806 N m/A): ASSUMED, "
              f"{SIMSECT} (RHex sec. 4.1 names the constants, Maxon RE118751, without values)"),
        P("supply_voltage", 24.0, "V",
          doc="the PWM drives' full voltage: identified from the robot's two 12 V batteries (RHex sec. 5.1), "
              "ASSUMED in series; with K_w the hip's no-load speed is K_w V / k_g = 40.2 rad/s"),
        P("stall_torque", 6.0, "N m",
          doc="the hip's stall torque, where the torque-speed line meets zero speed: measured, RHex sec. 5.1 "
              "(\"an intermittent stall torque of 6 Nm\"); it fixes the armature resistance r_a = k_g V / "
              "(K_w tau_stall) = 2.388 ohm (a derived parameter; SimSect.rc's 1.33 ohm would stall at 10.8 N m)"),
        P("output_torque_limit", math.inf, "N m", closed="high",
          doc="an optional flat limit +-tau_max of the drive on top of the motor line (inf: none, the "
              "default).  A finite value makes the hip torque independent of the hip's rate there, and a "
              "massless leg sliding or leaving the ground at that limit meets almost no resistance (stiff; "
              "docs/models/rhex.md)"),
        P("gear", 33.0625, "", doc="gear reduction k_g: measured, RHex sec. 4.1 and 5.1 (Maxon 114473, \"33:1\"; "
                                   "the gear's exact 529:16)"),
        P("battery_ah", 2.2, "A h", doc="battery capacity: measured, RHex sec. 4.2 / 5.1 (Panasonic 12 V 2.2 Ah; two in series)"),
        P("battery_hours", 20.0, "h", doc="rated discharge time of battery_ah: identified, the LC-R122R2 datasheet's 20 h rate"),
        P("peukert", 1.2, "", 1.0, 2.0, "both",
          doc="Peukert exponent of f(I): ASSUMED (sealed lead-acid, 1.1-1.3; the curve of RHex Fig. 5b is an "
              "image); 1 is a constant capacity"),
        P("battery_law", 1.0, "", 0.0, 1.0, "both",
          doc="the current the battery law integrates: 1 the PWM battery current, sum |duty_i i_i| with duty "
              "v_i / V (RHex sec. 4.2's \"approximation of the PWM electronics\"), 0 the motor currents "
              "sum |i_i| of RHex's lifetime equation as printed"),
        P("quat_gain", 10.0, "1/s", closed="low", doc="pull of |q| back to 1 (zero on the group; numerical only)"),
    )


def _drawn_flight_angle(x, p, i):
    if p.flight_motor < 0.5:
        return rhex_reference(p, x, i)[0]
    if p.kd > 0.0 or p.kp + p.k_hip_passive == 0.0:
        return getattr(x, f"th{i}")
    return p.kp * rhex_reference(p, x, i)[0] / (p.kp + p.k_hip_passive)


def rhex_drawing(mode, x, p):
    """RHex in 3D, drawn with x forward and y to the left (the world's y and
    -x: the body runs along its y axis): the ground; the body as the box
    through its hips (z = 0 of B) and a lid 0.15 m above; each leg a spring
    from its hip to its toe, at the toe (fx_i, fy_i, 0) in stance and in
    flight at rest length, psi0 and the clock's reference angle (tripod A
    dark, tripod B red)."""
    R = rhex_rotation(x)

    def world(b):
        """A body point: the world point in drawing axes (x fwd, y left, z up)."""
        wx = x.x + R[0] * b[0] + R[1] * b[1] + R[2] * b[2]
        wy = x.y + R[3] * b[0] + R[4] * b[1] + R[5] * b[2]
        wz = x.z + R[6] * b[0] + R[7] * b[1] + R[8] * b[2]
        return (wy, -wx, wz)

    hips = [rhex_hip(p, i) for i in range(6)]
    half_x = max(abs(h[0]) for h in hips)
    front = max(h[1] for h in hips) + 0.05
    rear = min(h[1] for h in hips) - 0.05
    shapes = [Ground()]
    for lid in (0.0, 0.15):
        shapes.append(Polygon([world((sx * half_x, sy, lid)) for sx, sy in
                               ((1, rear), (1, front), (-1, front), (-1, rear))],
                              color="#1f3b73", fill="#9db6e0" if lid else None))
    for sx, sy in ((1, rear), (1, front), (-1, front), (-1, rear)):
        shapes.append(Line([world((sx * half_x, sy, 0.0)), world((sx * half_x, sy, 0.15))], color="#1f3b73"))
    for i, (ax, ay, k, c, kpsi, cpsi, psi0) in enumerate(hips):
        hip = world((ax, ay, 0.0))
        # x is the drawing's StateView (names, no families)
        if getattr(x, f"c{i}") > 0.5:
            toe = (getattr(x, f"fy{i}"), -getattr(x, f"fx{i}"), 0.0)
        else:
            th = _drawn_flight_angle(x, p, i)
            psi = getattr(x, f"lat{i}") if cpsi > 0.0 or kpsi == 0.0 else psi0
            length = getattr(x, f"rho{i}") if c > 0.0 else p.rest_length
            u = (math.sin(psi), -math.sin(th) * math.cos(psi), -math.cos(th) * math.cos(psi))
            toe = world((ax + length * u[0], ay + length * u[1], length * u[2]))
        color = "#333333" if i in (1, 3, 5) else "#b5523b"
        shapes += [Spring(hip, toe, coils=5, radius=0.012, color=color),
                   Circle(toe, 0.008, color=color, fill=color)]
    return shapes


def rhex() -> Model:
    """The SimSect hexapod (see the module docstring)."""
    events = tuple(Event(f"touchdown-{i}", rhex_touchdown_height, -1, target="run", reset=rhex_touch, args=(i,),
                         doc=f"{LEG_NAMES[i]} toe reaches the ground") for i in range(6))
    events += tuple(Event(f"liftoff-{i}", rhex_liftoff_threshold, -1, target="run", reset=rhex_release, args=(i,),
                          doc=f"{LEG_NAMES[i]} toe unloaded: the ground's normal force reaches zero")
                    for i in range(6))
    events += tuple(Event(f"slide-{i}", rhex_slide_threshold, -1, target="run", reset=rhex_slide_switch,
                          args=(i,), doc=f"{LEG_NAMES[i]} toe starts sliding (its force leaves the friction cone) "
                                         "or stops (its force at rest re-enters it)")
                    for i in range(6))
    events += (
        Event("phase-A", rhex_phase, 0, target="run", reset=rhex_phase_set, args=(0,),
              doc="tripod A enters or leaves its slow phase (the reference's rate jumps)"),
        Event("phase-B", rhex_phase, 0, target="run", reset=rhex_phase_set, args=(1,),
              doc="tripod B enters or leaves its slow phase"),
        Event("stride", rhex_stride, 1, doc="the clock completes a period (clock = n t_c)"),
        Event("apex", rhex_apex, -1, doc="the body's apex: vertical velocity zero going down"),
        Event("body-ground", rhex_lowest_hip, -1, terminal="the body touched the ground"),
        Event("battery", rhex_charge, -1, terminal="the battery is empty"),
    )
    mode = Mode("run", STATES, rhex_flow, events=events, families={"slow": ("slow_a", "slow_b")},
                doc="one flow for every contact pattern: contact flags and toes are states")
    return Model(
        name="rhex",
        params=_params(),
        modes=(mode,),
        # the gait's maps first: the apex map is the default section; their
        # default guesses run the robot from its drop (x0) for ten strides
        sections=(Section("apex", "run", "apex", APEX_COORDS, rhex_apex_lift, rhex_apex_reduce,
                          fixed=(Param("stance", 20.0, "", 1.0, 63.0, "both",
                                       doc="the legs in stance at the apex, bit i for leg i (20: legs 2 "
                                           "and 4, measured at the defaults' gait, whose leg 0 of tripod "
                                           "B is up by its apex; 21: the whole of tripod B)"),),
                          check_fixed=_check_stance_pattern, warm_up=20,
                          doc="the gait's apex map (vz = 0 going down), forward and lateral position "
                              "and yaw factored out, every other apex mirrored (left for right, half "
                              "a period back): the symmetry-factored map of the alternating tripods"),
                  Section("strobe", "run", "stride", STROBE_COORDS, rhex_strobe_lift, rhex_strobe_reduce,
                          warm_up=10,
                          doc="the gait's stroboscopic map: the state at each clock period (clock = n t_c: "
                              "tripod A at mid-stance, B in flight), forward and lateral position and yaw "
                              "factored out; toe offsets of tripod A (legs 3, 1, 5) from the centre of "
                              "mass in the heading frame"),
                  Section("restart", "run", "stride", ("z", "vy"), rhex_restart_lift, rhex_restart_reduce,
                          doc="height and forward speed after one clock period, started level in flight "
                              "at clock 0 with that height and speed (the first stride from a drop)")),
        derived={"r_a": rhex_armature_resistance},
        presets={"sticking": {"mu": math.inf}},
        initial_mode="run",
        x0=rhex_state(),
        helpers=(rhex_hip, Helper(rhex_rotation, x="run"), rhex_clock_branch, Helper(rhex_reference, x="run"),
                 rhex_wrap, Helper(rhex_flight_toe_z, x="run"), Helper(rhex_leg, x="run"),
                 Helper(rhex_ground_force, x="run"), Helper(rhex_stick_margin, x="run"),
                 Helper(rhex_slide_velocity, x="run"), Helper(rhex_hip_torque, x="run"), Helper(rhex_settle_contacts, xn="run"), Helper(rhex_lift_leg, x="run", xn="run"), Helper(rhex_leg_state, x="run"), rhex_leg_directions, Helper(rhex_slide_resistance, x="run"), Helper(rhex_toe_velocity, x="run"),
                 rhex_peukert_rate, Helper(rhex_normal_force, x="run"),
                 Helper(rhex_leg_length, x="run"), Helper(rhex_tilt_quaternion, q="run"),
                 Helper(rhex_phase_flags, x="run"), rhex_stance_bit, Helper(rhex_flight_angle, x="run"),
                 rhex_motor_speed_limit, Helper(rhex_flight_rate, x="run"), rhex_torque_range,
                 Helper(rhex_stance_config, x="run"), Helper(rhex_place_toe, x="run", xn="run"),
                 Helper(rhex_flight_at_reference, x="run"), Helper(rhex_flight_lag, x="run"),
                 Helper(rhex_flight_rate_at, x="run"), Helper(rhex_flight_length, x="run"),
                 Helper(rhex_flight_lateral, x="run"), Helper(rhex_flight_toe, x="run")),
        doc=__doc__,
        drawing=rhex_drawing,
    )
