"""Closed forms of the symmetry-factored analysis (AKH-factored, AKH-clock).

Every function takes a fixed point and the policy or clock parameters and
returns the determinant (or the table entry) the papers give.  Where the
extracted text of the papers is garbled, the formulas below were re-derived;
each docstring says how.  All quantities are dimensionless (AKH-factored
sec. 3.1.2: lengths by eta_0, time by sqrt(eta_0 / g)).

The common derivation (AKH-factored eq. 12).  Let the flight flow be f with
flow map Phi^t (volume preserving, det D Phi^t = 1) and let the touchdown
time T(x0) be defined implicitly by h(Phi^T(x0), x0, T) = 0.  The flight
factor r(x0) = Phi^{T(x0)}(x0) has D r = D Phi^T + f(r(x0)) grad T, and since
D Phi^T^{-1} f(Phi^T(x0)) = f(x0),

    det D r = det D Phi^T (1 + grad T . f(x0)) = 1 + grad T . f(x0).

For the flight state (z, theta, zdot, thetadot) f(x0) = (zdot0, thetadot0,
-1, 0), hence eq. 12:

    det D r = 1 - d_zdot0 T + zdot0 d_z0 T + thetadot0 d_theta0 T.

(The extracted text prints the first partial as d_z0; it must be d_zdot0.)
With h = z + d cos(theta) - cos(phi(t; x0)) (eq. 11), grad T = -grad h / h_t,
and at a pseudosymmetric fixed point (T = 2 zdot0, z(T) = z0, zdot(T) =
-zdot0, theta(T) = -theta0, cos phi(T) = z0 + d cos theta0, sin phi(T) =
-sqrt(1 - (z0 + d cos theta0)^2)) this gives eq. 13 exactly as printed;
eq. 14 is its d = 0, pitch-free case, eq. 16 eq. 14 for the family eq. 15
(whose alpha-dot is evaluated at (2 - l) zdot0: the extracted text prints
"z0 (2 - l)"), eq. 17 its l = 0 case.
"""
from __future__ import annotations

import math
from typing import Callable


from .differences import central_jacobian

__all__ = [
    "flight_det_eq12", "flight_det_eq13", "flight_det_eq14", "flight_det_eq16",
    "flight_det_eq17", "flight_det_fixed", "flight_det_retraction",
    "flight_det_from_leg_angle", "akh_policy_det",
    "clock_rates", "clock_angle", "clock_time", "clock_region", "clock_leg_angle_coefficients",
    "clock_det_eq3", "clock_det_table1", "clock_side_condition", "REGION_PAIRS",
    "allowed_transitions", "transition_allowed", "clock_stability_condition",
]


# ============================================================ AKH-factored
def flight_det_eq12(zdot0: float, dT_dzdot0: float, dT_dz0: float,
                    thetadot0: float = 0.0, dT_dtheta0: float = 0.0) -> float:
    """AKH-factored eq. 12: det(D r_2^1) from the partials of the touchdown time.

    det = 1 - d_zdot0 t_TD + zdot0 d_z0 t_TD + thetadot0 d_theta0 t_TD
    (derived in the module docstring; valid at any liftoff state, not only
    at a fixed point).
    """
    return 1.0 - dT_dzdot0 + zdot0 * dT_dz0 + thetadot0 * dT_dtheta0


def flight_det_eq13(z0: float, zdot0: float, theta0: float, thetadot0: float, d: float,
                    dphi_dz0: float, dphi_dzdot0: float, dphi_dtheta0: float,
                    dphi_dt: float) -> float:
    """AKH-factored eq. 13: det(D r_2^1) at a pseudosymmetric flight fixed point
    of SLIP with pitch and hip offset d, from the partials of the leg angle
    phi(t; x0) at t = t_TD = 2 zdot0.

        det = 1 + num / den,
        s   = sqrt(1 - (z0 + d cos theta0)^2),
        num = s (-d_zdot0 phi + zdot0 d_z0 phi + thetadot0 d_theta0 phi)
              + zdot0 - d sin(theta0) thetadot0,
        den = -s d_t phi - zdot0 + d sin(theta0) thetadot0.

    Derived from eq. 12 with h = z + d cos(theta) - cos(phi) (module
    docstring); it agrees with the printed eq. 13.  d_theta0 phi is the
    derivative at fixed t, so a body-frame policy phi = phi_B - theta(t)
    contributes -1 to it and -thetadot0 to d_t phi.
    """
    s = math.sqrt(max(0.0, 1.0 - (z0 + d * math.cos(theta0)) ** 2))
    extra = d * math.sin(theta0) * thetadot0
    num = s * (-dphi_dzdot0 + zdot0 * dphi_dz0 + thetadot0 * dphi_dtheta0) + zdot0 - extra
    den = -s * dphi_dt - zdot0 + extra
    return 1.0 + num / den


def flight_det_eq14(z0: float, zdot0: float, dphi_dz0: float, dphi_dzdot0: float,
                    dphi_dt: float) -> float:
    """AKH-factored eq. 14 (SLIP without pitch, d = 0):

        det = 1 + [s (-d_zdot0 phi + zdot0 d_z0 phi) + zdot0] / [-s d_t phi - zdot0],
        s = sqrt(1 - z0^2).

    (The extracted text prints the first partial as d_z0; the derivation
    from eq. 12 gives d_zdot0.)
    """
    return flight_det_eq13(z0, zdot0, 0.0, 0.0, 0.0, dphi_dz0, dphi_dzdot0, 0.0, dphi_dt)


def flight_det_eq16(z0: float, zdot0: float, k: float, l: float, alpha_dot) -> float:
    """AKH-factored eq. 16: the family phi = k arccos(z0) + alpha(t - l zdot0) (eq. 15).

        det = 1 + [-l s alpha'((2 - l) zdot0) + zdot0 (k - 1)] / [s alpha'((2 - l) zdot0) + zdot0]

    ``alpha_dot`` is alpha' at (2 - l) zdot0 (a number) or the function alpha'
    (called there).  Derivation: d_z0 phi = -k / s, d_zdot0 phi = -l alpha',
    d_t phi = alpha' in eq. 14 at t_TD = 2 zdot0.
    """
    ad = float(alpha_dot((2.0 - l) * zdot0)) if callable(alpha_dot) else float(alpha_dot)
    s = math.sqrt(max(0.0, 1.0 - z0 * z0))
    return 1.0 + (-l * s * ad + zdot0 * (k - 1.0)) / (s * ad + zdot0)


def flight_det_eq17(z0: float, zdot0: float, k: float, omega: float) -> float:
    """AKH-factored eq. 17: leg recirculation from liftoff, l = 0, alpha(t) = alpha_A + omega t.

        det = 1 - zdot0 (1 - k) / (zdot0 + omega sqrt(1 - z0^2))

    < 1 for 0 < k < 1, = 1 for k = 1, > 1 for k > 1 (zdot0 >= 0, z0 <= 1).
    For a SLIP orbit made of pseudosymmetric stance and flight this is also
    det(DR) of the full return map on (z, zdot) at liftoff (Fig. 2a).
    """
    s = math.sqrt(max(0.0, 1.0 - z0 * z0))
    return 1.0 - zdot0 * (1.0 - k) / (zdot0 + omega * s)


def flight_det_fixed(z0: float = 0.0, zdot0: float = 0.0) -> float:
    """Constant touchdown angle (eq. 16 with k = l = 0, alpha' = 0): det = 0,
    the Jacobian has rank one (sec. 3.1.3, case 1)."""
    return 0.0


def flight_det_retraction(z0: float = 0.0, zdot0: float = 0.0, omega: float = 0.0) -> float:
    """Leg retraction (eq. 16 with k = 0, l = 1): det = 0 (sec. 3.1.3, case 2),
    for any retraction rate."""
    return 0.0


def akh_policy_det(policy: str, z0: float, zdot0: float, params: dict) -> float:
    """det(D r_2^1) at a pseudosymmetric fixed point for a slip-akh policy
    (eq. 16 with the policy's k, l and alpha' = omega)."""
    if policy == "fixed":
        return flight_det_fixed()
    if policy == "retraction":
        return flight_det_eq16(z0, zdot0, 0.0, 1.0, params.get("omega", 0.0))
    if policy == "recirculation":
        return flight_det_eq16(z0, zdot0, params.get("k", 1.0), params.get("l", 0.0),
                               params.get("omega", 14.0))
    raise ValueError(f"unknown policy {policy!r}")


def flight_det_from_leg_angle(phi: Callable, z0: float, zdot0: float, theta0: float = 0.0,
                              thetadot0: float = 0.0, d: float = 0.0, h: float = 1e-6) -> float:
    """Eq. 13 for any leg-angle law ``phi(t, z0, zdot0, theta0, thetadot0)``
    (inertial angle, including any -theta(t) of a body-frame law), its
    partials by central differences at t = 2 zdot0."""
    T = 2.0 * zdot0
    dphi = central_jacobian(lambda v: phi(*(float(c) for c in v), thetadot0), [T, z0, zdot0, theta0], h,
                            relative=False)[0].tolist()
    return flight_det_eq13(z0, zdot0, theta0, thetadot0, d, dphi[1], dphi[2], dphi[3], dphi[0])


# ============================================================ AKH-clock
#
# The RHex clock (AKH-clock eq. 7, reconstructed): over one period t_c the
# body-frame reference angle of a tripod advances by 2 pi; it sweeps phi_s
# slowly (rate omega_s = phi_s / t_s) during t_s centred on the offset angle
# phi_o, and the remaining 2 pi - phi_s fast (omega_f = (2 pi - phi_s) /
# (t_c - t_s)).  With clock time 0 at the centre of the left tripod's slow
# phase: phi_L(t) = phi_o + g(t), phi_R(t) = phi_L(t - t_c/2) (antiphase), with
# g(t) = omega_s t for |t| <= t_s/2, sign(t) (phi_s/2 + omega_f (|t| - t_s/2))
# for t_s/2 <= |t| <= t_c/2 and g(t + t_c) = g(t) + 2 pi.  Over [0, t_c/2] this
# is the printed eq. 7 (phi_R = -pi + omega_f t + phi_o, then
# omega_s (t - t_c/2) + phi_o).  Regions of the half period (Fig. 2):
# 1: [0, t_s/2], 2: [t_s/2, (t_c - t_s)/2], 3: [(t_c - t_s)/2, t_c/2].
#
# Leg law (eq. 12-13): at liftoff the left (stance) leg's body-frame angle
# arccos(z0) + theta0 fixes the clock time t_LO = phi_L^{-1}(arccos(z0) +
# theta0); in flight the right leg follows the clock, inertial angle
# phi(t, x0) = phi_R(t + t_LO) - theta(t) (eq. 8: phi_B = phi + theta), which
# has the form eq. 13: omega t + k (arccos(z0) + theta0) + alpha_r - theta(t).

REGION_PAIRS = ((1, 1), (1, 2), (2, 2), (1, 3), (2, 3), (3, 3))


def clock_rates(t_c: float, t_s: float, phi_s: float) -> tuple[float, float]:
    """(omega_s, omega_f) = (phi_s / t_s, (2 pi - phi_s) / (t_c - t_s))."""
    return phi_s / t_s, (2.0 * math.pi - phi_s) / (t_c - t_s)


def _g(t, t_c, t_s, phi_s):
    ws, wf = clock_rates(t_c, t_s, phi_s)
    n = math.floor((t + 0.5 * t_c) / t_c)
    r = t - n * t_c
    if abs(r) <= 0.5 * t_s:
        g0 = ws * r
    else:
        g0 = math.copysign(0.5 * phi_s + wf * (abs(r) - 0.5 * t_s), r)
    return 2.0 * math.pi * n + g0


def _g_inv(a, t_c, t_s, phi_s):
    ws, wf = clock_rates(t_c, t_s, phi_s)
    n = math.floor((a + math.pi) / (2.0 * math.pi))
    r = a - 2.0 * math.pi * n
    if abs(r) <= 0.5 * phi_s:
        t0 = r / ws
    else:
        t0 = math.copysign(0.5 * t_s + (abs(r) - 0.5 * phi_s) / wf, r)
    return n * t_c + t0


def clock_angle(t: float, leg: str, t_c: float, t_s: float, phi_s: float, phi_o: float) -> float:
    """Body-frame reference angle of the left ("L") or right ("R") tripod at clock time t (eq. 7)."""
    if leg == "L":
        return phi_o + _g(t, t_c, t_s, phi_s)
    if leg == "R":
        return phi_o + _g(t - 0.5 * t_c, t_c, t_s, phi_s)
    raise ValueError("leg must be 'L' or 'R'")


def clock_time(angle: float, t_c: float, t_s: float, phi_s: float, phi_o: float) -> float:
    """phi_L^{-1}: the clock time at which the left tripod has body-frame ``angle``
    (the branch with angle - phi_o in [-pi, pi))."""
    return _g_inv(angle - phi_o, t_c, t_s, phi_s)


def clock_region(t: float, t_c: float, t_s: float) -> int:
    """Region 1, 2 or 3 of a clock time in the half period [0, t_c/2] (Fig. 2);
    0 outside it (a backward or multi-revolution case)."""
    eps = 1e-12 * t_c
    if t < -eps or t > 0.5 * t_c + eps:
        return 0
    if t <= 0.5 * t_s:
        return 1
    if t <= 0.5 * (t_c - t_s):
        return 2
    return 3


def clock_leg_angle_coefficients(pair, t_c, t_s, phi_s, phi_o):
    """(omega, k, alpha_r) of AKH-clock eq. 13 for a liftoff/touchdown region pair (Table 1).

    Derived from eq. 7 and eq. 12 (the printed table is garbled):

    ========  ========  =================  ===============================================
    LO -> TD  omega     k                  alpha_r
    ========  ========  =================  ===============================================
    1 -> 1    omega_f   omega_f/omega_s    phi_o (1 - omega_f/omega_s) - pi
    1 -> 2    omega_f   omega_f/omega_s    phi_o (1 - omega_f/omega_s) - pi
    2 -> 2    omega_f   1                  -(phi_s/2)(1 - omega_f/omega_s) - pi
    1 -> 3    omega_s   1                  -(phi_s/2)(1 - omega_s/omega_f) - pi omega_s/omega_f
    2 -> 3    omega_s   omega_s/omega_f    phi_o (1 - omega_s/omega_f) - pi omega_s/omega_f
    3 -> 3    omega_s   omega_s/omega_f    phi_o (1 - omega_s/omega_f) - pi omega_s/omega_f
    ========  ========  =================  ===============================================
    """
    ws, wf = clock_rates(t_c, t_s, phi_s)
    pair = tuple(pair)
    if pair in ((1, 1), (1, 2)):
        return wf, wf / ws, phi_o * (1.0 - wf / ws) - math.pi
    if pair == (2, 2):
        return wf, 1.0, -0.5 * phi_s * (1.0 - wf / ws) - math.pi
    if pair == (1, 3):
        return ws, 1.0, -0.5 * phi_s * (1.0 - ws / wf) - math.pi * ws / wf
    if pair in ((2, 3), (3, 3)):
        return ws, ws / wf, phi_o * (1.0 - ws / wf) - math.pi * ws / wf
    raise ValueError(f"unknown region pair {pair!r}; pairs: {REGION_PAIRS}")


def clock_det_eq3(z0: float, zdot0: float, thetadot0: float, dphi_dz0: float,
                  dphi_dzdot0: float, dphi_dtheta0: float, dphi_dt: float) -> float:
    """AKH-clock eq. 3: |det(D R(x))| at a symmetric fixed point (hip at the COM).

    This is AKH-factored eq. 13 with d = 0 (the stance factor and the
    transition maps have |det| = 1 at a symmetric fixed point).  The
    extracted eq. 3 prints the operator as (d_zdot0 - zdot0 d_z0 - thetadot0
    d_theta0); with that sign k = 1 would not give |det| = 1 as Table 1
    says, so the sign of AKH-factored eq. 13 (re-derived from eq. 12) is used.
    """
    return abs(flight_det_eq13(z0, zdot0, 0.0, thetadot0, 0.0, dphi_dz0, dphi_dzdot0,
                               dphi_dtheta0, dphi_dt))


def clock_det_table1(pair, z0: float, zdot0: float, thetadot0: float,
                     t_c: float, t_s: float, phi_s: float, phi_o: float = 0.0) -> float:
    """AKH-clock Table 1: |det(D R(x))| for a region pair at a symmetric fixed
    point x = (z0, theta0, zdot0, thetadot0) at liftoff.

    Inserting eq. 13 (d_z0 phi = -k/s, d_zdot0 phi = 0, d_theta0 phi = k - 1,
    d_t phi = omega - thetadot0) into eq. 3 gives

        |det| = |1 + (k - 1)(zdot0 - s thetadot0) / (zdot0 + s (omega - thetadot0))|,
        s = sqrt(1 - z0^2),

    = 1 for (2 -> 2) and (1 -> 3) (k = 1).  The pitch-free case is eq. 17.
    The printed table's numerator reads (-zdot - thetadot s)(omega_s/omega_f - 1)
    for (2 -> 3): that is the same expression with zdot the vertical velocity at
    *touchdown* (= -zdot0 on a symmetric orbit); we use liftoff values
    throughout, checked against numerical Jacobians (tests/test_akh_models.py,
    ``test_rhex_table1``).
    theta0 does not enter.
    """
    omega, k, _ = clock_leg_angle_coefficients(pair, t_c, t_s, phi_s, phi_o)
    s = math.sqrt(max(0.0, 1.0 - z0 * z0))
    return abs(1.0 + (k - 1.0) * (zdot0 - s * thetadot0) / (zdot0 + s * (omega - thetadot0)))


def clock_side_condition(z0: float, zdot0: float, thetadot0: float) -> bool:
    """The side condition of AKH-clock sec. 2.2 in liftoff variables:
    zdot0 - sqrt(1 - z0^2) thetadot0 > 0, i.e. thetadot0 < zdot0 / sqrt(1 - z0^2).

    Under it (and a transversal touchdown, zdot0 + s (omega - thetadot0) > 0)
    Table 1 gives |det| < 1 exactly for k < 1, i.e. (2 -> 3) and (3 -> 3).  The
    paper writes it "thetadot < -zdot / sqrt(1 - z^2)", which is this
    condition with zdot the touchdown vertical velocity (-zdot0).
    """
    s = math.sqrt(max(0.0, 1.0 - z0 * z0))
    return bool(zdot0 - s * thetadot0 > 0.0)


def allowed_transitions(sign_phi_o: int) -> tuple:
    """AKH-clock Table 2: the region pairs symmetric orbits allow for sign(phi_o).

    Derivation (eq. 14): on a symmetric orbit the body-frame angles satisfy
    phi_L(t_LO) + phi_R(t_TD) = 0; with phi_R(t) = phi_L(t - t_c/2) and the
    odd symmetry of the clock about its slow-phase centre this reads
    g(t_LO) = g(t_c/2 - t_TD) - 2 phi_o, so (g increasing) phi_o > 0 <=>
    t_LO < t_c/2 - t_TD, phi_o = 0 <=> equality, phi_o < 0 <=> t_LO > t_c/2 - t_TD.
    The mirror time t_c/2 - t_TD lies in region 4 - j when t_TD lies in
    region j, which gives

    ========  ==========  ==========  ==========
    LO -> TD  phi_o < 0   phi_o = 0   phi_o > 0
    ========  ==========  ==========  ==========
    1 -> 1    no          no          yes
    1 -> 2    no          no          yes
    2 -> 2    yes         yes         yes
    1 -> 3    yes         yes         yes
    2 -> 3    yes         no          no
    3 -> 3    yes         no          no
    ========  ==========  ==========  ==========

    (Region boundaries are counted in both neighbours; a boundary fixed
    point is degenerate.)
    """
    if sign_phi_o > 0:
        return ((1, 1), (1, 2), (2, 2), (1, 3))
    if sign_phi_o == 0:
        return ((2, 2), (1, 3))
    return ((2, 2), (1, 3), (2, 3), (3, 3))


def transition_allowed(pair, phi_o: float, tol: float = 0.0) -> bool:
    """Whether Table 2 allows ``pair`` for this phi_o (|phi_o| <= tol counts as 0)."""
    sign = 0 if abs(phi_o) <= tol else (1 if phi_o > 0 else -1)
    return tuple(pair) in allowed_transitions(sign)


def clock_stability_condition(phi_o: float, z0: float, zdot0: float, thetadot0: float,
                              stable: bool) -> dict:
    """Check the AKH-clock sec. 2.2 condition on one fixed point.

    "phi_o < 0 is necessary for asymptotic stability provided the side
    condition holds" (and phi_o >= 0 with the side condition is sufficient
    for instability, neutral included).  Returns a dict with the side
    condition, whether it applies, and ``ok`` = False only when the side
    condition holds, phi_o >= 0 and the point was found asymptotically stable.
    """
    side = clock_side_condition(z0, zdot0, thetadot0)
    violated = bool(side and phi_o >= 0.0 and stable)
    return {"side_condition": side, "applies": side, "phi_o": float(phi_o), "stable": bool(stable),
            "ok": not violated}
