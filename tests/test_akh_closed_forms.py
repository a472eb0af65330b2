"""Closed forms of AKH-factored (eq. 12-17) and AKH-clock (eq. 3, Tables 1-2)."""
import math

import numpy as np
import pytest

from locomotor.analysis import closed_forms as cf


def test_eq17_is_eq16_with_l0_and_orders_in_k():
    z0, zd0, w = 0.875, 0.0911, 14.0
    for k in (1 / 6, 0.5, 1.0, 2.0, 3.3):
        assert cf.flight_det_eq17(z0, zd0, k, w) == pytest.approx(cf.flight_det_eq16(z0, zd0, k, 0.0, w), abs=1e-15)
    assert cf.flight_det_eq17(z0, zd0, 0.5, w) < 1.0
    assert cf.flight_det_eq17(z0, zd0, 1.0, w) == 1.0
    assert cf.flight_det_eq17(z0, zd0, 2.0, w) > 1.0


def test_fixed_angle_and_retraction_give_rank_one():
    assert cf.flight_det_eq16(0.9, 0.3, 0.0, 0.0, 0.0) == 0.0
    for w in (0.0, 1.0, 5.0):
        assert cf.flight_det_eq16(0.9, 0.3, 0.0, 1.0, w) == pytest.approx(0.0, abs=1e-15)
    assert cf.akh_policy_det("retraction", 0.9, 0.3, {"omega": 3.0}) == pytest.approx(0.0, abs=1e-15)


def test_eq14_against_finite_differences_of_the_flight_map():
    """Eq. 14 (d = 0, no pitch) at a pseudosymmetric flight (touchdown at the
    liftoff height, t_TD = 2 zdot0) against the determinant of the numerically
    differentiated flight map (z0, zdot0) -> (z, zdot) at touchdown."""
    z0, zd0, w, c1, c2 = 0.88, 0.07, 9.0, 0.7, -0.2
    # the offset puts the touchdown of the base point at t = 2 zdot0, z = z0
    c0 = 2 * math.pi - math.acos(z0) - (c1 * math.acos(z0) + c2 * zd0 + w * 2 * zd0)

    def phi(t, a, b, th, thd):
        return c0 + c1 * math.acos(a) + c2 * b + w * t

    assert _touchdown_time(z0, zd0, 0.0, 0.0, 0.0, phi) == pytest.approx(2 * zd0, abs=1e-12)

    def flight(q):
        t = _touchdown_time(q[0], q[1], 0.0, 0.0, 0.0, phi)
        return np.array([q[0] + q[1] * t - t * t / 2, q[1] - t])

    h = 1e-6
    x0 = np.array([z0, zd0])
    J = np.column_stack([(flight(x0 + e) - flight(x0 - e)) / (2 * h) for e in np.eye(2) * h])
    det14 = cf.flight_det_eq14(z0, zd0, -c1 / math.sqrt(1 - z0 * z0), c2, w)
    assert np.linalg.det(J) == pytest.approx(det14, abs=1e-7)
    assert abs(det14 - 1.0) > 0.02


def _touchdown_time(z0, zd0, th0, thd0, d, phi):
    """First root of z + d cos(theta) - cos(phi(t)) after liftoff."""
    def h(t):
        return z0 + zd0 * t - t * t / 2 + d * math.cos(th0 + thd0 * t) - math.cos(phi(t, z0, zd0, th0, thd0))
    from scipy.optimize import brentq
    ts = np.linspace(1e-3, 2.0, 2000)
    hs = np.array([h(t) for t in ts])
    i = int(np.flatnonzero(np.sign(hs[1:]) != np.sign(hs[:-1]))[0])
    return brentq(h, ts[i], ts[i + 1], xtol=1e-15)


def test_eq12_matches_finite_differences_of_the_flight_map():
    # a leg law with all dependences, d = 0: the general det formula is exact anywhere
    def phi(t, z0, zd0, th0, thd0):
        return 0.7 * math.acos(z0) + math.pi + 9.0 * (t - 0.2 * zd0) + 0.3 * th0 - (th0 + thd0 * t)

    x0 = np.array([0.9, 0.02, 0.1, -0.05])  # (z, theta, zdot, thetadot)

    def T(x):
        return _touchdown_time(x[0], x[2], x[1], x[3], 0.0, phi)

    def flight(x):
        t = T(x)
        return np.array([x[0] + x[2] * t - t * t / 2, x[1] + x[3] * t, x[2] - t, x[3]])

    h = 1e-6
    J = np.column_stack([(flight(x0 + e) - flight(x0 - e)) / (2 * h) for e in np.eye(4) * h])
    g = np.array([(T(x0 + e) - T(x0 - e)) / (2 * h) for e in np.eye(4) * h])
    det12 = cf.flight_det_eq12(x0[2], g[2], g[0], x0[3], g[1])
    assert np.linalg.det(J) == pytest.approx(det12, abs=1e-7)


def test_flight_det_from_leg_angle_is_eq17():
    z0, zd0 = 0.877, 0.0764
    for k in (0.5, 2.0):
        def phi(t, a, b, c, d, k=k):
            return k * math.acos(a) + math.pi + 14.0 * t

        assert cf.flight_det_from_leg_angle(phi, z0, zd0) == pytest.approx(cf.flight_det_eq17(z0, zd0, k, 14.0), abs=1e-8)


def test_clock_is_continuous_monotone_and_inverts():
    t_c, t_s, phi_s, phi_o = 2.0, 0.8, 1.0, -0.1
    ts = np.linspace(-3, 3, 2001)
    L = np.array([cf.clock_angle(t, "L", t_c, t_s, phi_s, phi_o) for t in ts])
    assert np.all(np.diff(L) > 0)
    assert cf.clock_angle(t_c / 2, "L", t_c, t_s, phi_s, phi_o) == pytest.approx(phi_o + math.pi)
    assert cf.clock_angle(0.0, "R", t_c, t_s, phi_s, phi_o) == pytest.approx(phi_o - math.pi)
    # printed eq. 7 on [0, t_c/2]
    ws, wf = cf.clock_rates(t_c, t_s, phi_s)
    assert cf.clock_angle(0.3, "R", t_c, t_s, phi_s, phi_o) == pytest.approx(-math.pi + wf * 0.3 + phi_o)
    assert cf.clock_angle(0.9, "R", t_c, t_s, phi_s, phi_o) == pytest.approx(ws * (0.9 - t_c / 2) + phi_o)
    for a in (0.2, 0.5, 2.0, -0.3):
        t = cf.clock_time(a, t_c, t_s, phi_s, phi_o)
        assert cf.clock_angle(t, "L", t_c, t_s, phi_s, phi_o) == pytest.approx(a)


def test_table1_coefficients_match_the_leg_law():
    """eq. 13 coefficients (omega, k, alpha_r) against the clock itself, every pair."""
    t_c, t_s, phi_s, phi_o = 2.0, 0.6, 0.7, 0.05
    cases = {(1, 1): (0.1, 0.2), (1, 2): (0.1, 0.5), (2, 2): (0.4, 0.6), (1, 3): (0.1, 0.8),
             (2, 3): (0.5, 0.8), (3, 3): (0.75, 0.9)}
    for pair, (tlo, ttd) in cases.items():
        assert cf.clock_region(tlo, t_c, t_s) == pair[0] and cf.clock_region(ttd, t_c, t_s) == pair[1]
        a = cf.clock_angle(tlo, "L", t_c, t_s, phi_s, phi_o)  # = arccos(z0) + theta0
        tau = ttd - tlo
        direct = cf.clock_angle(tlo + tau, "R", t_c, t_s, phi_s, phi_o)
        w, k, al = cf.clock_leg_angle_coefficients(pair, t_c, t_s, phi_s, phi_o)
        assert w * tau + k * a + al == pytest.approx(direct, abs=1e-12), pair


def test_table1_unit_for_k1_and_side_condition():
    args = (0.88, 0.08, -0.006, 2.0, 0.9, 0.3, -0.4)
    assert cf.clock_det_table1((2, 2), *args) == pytest.approx(1.0)
    assert cf.clock_det_table1((1, 3), *args) == pytest.approx(1.0)
    assert cf.clock_side_condition(0.88, 0.08, -0.006)
    assert cf.clock_det_table1((3, 3), *args) < 1.0 and cf.clock_det_table1((2, 3), *args) < 1.0
    assert cf.clock_det_table1((1, 1), *args) > 1.0 and cf.clock_det_table1((1, 2), *args) > 1.0
    # no pitch: Table 1 is eq. 17 with k = omega_s/omega_f, omega = omega_s
    ws, wf = cf.clock_rates(2.0, 0.9, 0.3)
    assert cf.clock_det_table1((3, 3), 0.88, 0.08, 0.0, 2.0, 0.9, 0.3, -0.4) == pytest.approx(
        cf.flight_det_eq17(0.88, 0.08, ws / wf, ws))


def _symmetric_region_pairs(phi_o, t_c, t_s, phi_s, n=499):
    """Region pairs (liftoff, touchdown) that the clock itself (eq. 7) allows
    on a symmetric orbit: phi_L(t_LO) + phi_R(t_TD) = 0 with t_LO < t_TD in
    the half period."""
    from scipy.optimize import brentq

    out = set()
    for tlo in np.linspace(5e-4, t_c / 2 - 5e-4, n):
        a = cf.clock_angle(tlo, "L", t_c, t_s, phi_s, phi_o)

        def gap(t):
            return cf.clock_angle(t, "R", t_c, t_s, phi_s, phi_o) + a

        if gap(0.0) * gap(t_c / 2) > 0:
            continue
        ttd = brentq(gap, 0.0, t_c / 2, xtol=1e-14)
        if ttd > tlo:
            out.add((cf.clock_region(tlo, t_c, t_s), cf.clock_region(ttd, t_c, t_s)))
    return out


def test_table2():
    """AKH-clock Table 2 against the pairs the clock allows, over several clocks."""
    clocks = ((0.7, 0.9), (0.9, 0.3), (0.8, 0.8), (0.8, 1.0))
    for sign in (1, -1):
        found = set()
        for t_s, phi_s in clocks:
            for size in (0.05, 0.4, 0.8):
                found |= _symmetric_region_pairs(sign * size, 2.0, t_s, phi_s)
        assert found == set(cf.allowed_transitions(sign)), sign
    assert _symmetric_region_pairs(0.0, 2.0, 0.7, 0.9) == set(cf.allowed_transitions(0))
    assert not cf.transition_allowed((3, 3), 0.1) and cf.transition_allowed((3, 3), -0.1)
    r = cf.clock_stability_condition(0.1, 0.88, 0.08, -0.006, stable=True)
    assert r["side_condition"] and not r["ok"]
    assert cf.clock_stability_condition(-0.1, 0.88, 0.08, -0.006, stable=True)["ok"]
