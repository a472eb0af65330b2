"""The Dilmac-thesis models (issue 4): their equations, checked on the plain
model functions (no engine): derivations, limits, transition maps, tables."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from locomotor.model import Model, ModelError
from locomotor.models import bar_robot as BR
from locomotor.models import bslip as BS
from locomotor.models import compass_gait as CG
from locomotor.models import slip_motor as SM

FACTORIES = {
    "compass-gait": CG.compass_gait,
    "slip-motor": SM.slip_motor,
    "bslip": BS.bslip,
    "bar-robot": BR.bar_robot,
}

RNG = np.random.default_rng(4)


def flow(mode, p):
    def f(t, y):
        dx = np.zeros(mode.dim)
        mode.flow(t, mode.named(y), p, mode.named(dx))
        return dx

    return f


def reset(model, mode, event_name, x, p):
    ev = next(e for e in model.mode(mode).events if e.name == event_name)
    xn = np.full(model.mode(ev.target).dim, np.nan)
    ev.reset(model.mode(mode).named(np.asarray(x, float)), p, model.mode(ev.target).named(xn))
    assert np.all(np.isfinite(xn)), "transition map left entries unset"
    return xn


# -- all four ---------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_factory_presets_and_x0(name):
    model = FACTORIES[name]()
    assert isinstance(model, Model) and model.name == name
    for preset in model.presets:
        model.param_vector(preset=preset)
    model.state_vector(model.initial_mode, model.x0)
    assert model.sections, "every model has a Poincare section"
    terminal = [e for m in model.modes for e in m.events if e.terminal]
    assert {m.name for m in model.modes} == {
        m.name for m in model.modes if any(e.terminal for e in m.events)
    }, "every mode can end with a fall"
    assert terminal
    for p in model.params:
        assert p.unit, f"{name}: parameter {p.name} has no unit"


@pytest.mark.parametrize("name", sorted(FACTORIES))
def test_out_of_range_preset_is_refused_by_name(name):
    model = FACTORIES[name]()
    victim = model.params[0].name
    bad = dataclasses.replace(model, presets={"bad": {victim: -1.0}})
    with pytest.raises(ModelError, match=repr(victim)):
        bad.param_vector(preset="bad")


# -- compass gait -------------------------------------------------------------
def cg_energy(x, p):
    mh, m, a, b, gamma, g = p
    l = a + b
    st, sw, wst, wsw = x[:4]
    T = 0.5 * (mh * l * l + m * a * a) * wst**2 + 0.5 * m * (l * l * wst**2 + b * b * wsw**2) \
        - m * l * b * wst * wsw * math.cos(sw - st)
    V = g * (m * a * math.cos(st) + mh * l * math.cos(st) + m * (l * math.cos(st) - b * math.cos(sw)))
    return T + V


def point_masses(x, p):
    """(mass, position, velocity) of the three point masses, stance foot at 0."""
    mh, m, a, b, gamma, g = p
    l = a + b
    st, sw, wst, wsw = x[:4]
    e1 = np.array([math.sin(st), math.cos(st)])
    e2 = np.array([math.sin(sw), math.cos(sw)])
    d1 = np.array([math.cos(st), -math.sin(st)])
    d2 = np.array([math.cos(sw), -math.sin(sw)])
    return [
        (m, a * e1, a * wst * d1),
        (mh, l * e1, l * wst * d1),
        (m, l * e1 - b * e2, l * wst * d1 - b * wsw * d2),
    ]


def ang_mom(masses, about):
    return sum(mi * ((r - about)[0] * v[1] - (r - about)[1] * v[0]) for mi, r, v in masses)


def cg_collision_state(p, alpha=None):
    gamma = p[4]
    alpha = RNG.uniform(0.1, 0.4) if alpha is None else alpha
    return np.array([gamma + alpha, gamma - alpha, RNG.uniform(0.3, 1.5), RNG.uniform(-1, 1), 0.0])


def test_compass_gait_flow_conserves_energy():
    model = CG.compass_gait()
    p = model.param_vector()
    x0 = np.array([-0.3, 0.4, 1.0, 0.5, 0.0])
    sol = solve_ivp(flow(model.mode("stance"), p), (0, 1.0), x0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert abs(cg_energy(sol.y[:, -1], p) - cg_energy(x0, p)) < 1e-9


def drake_collision(x, p):
    """Drake's CollisionDynamics (floating-base impulse), as numpy."""
    mh, m, a, b, gamma, g = p
    l = a + b
    st, sw, wst, wsw = x[:4]
    cst, csw, sst, ssw = math.cos(st), math.cos(sw), math.sin(st), math.sin(sw)
    c = math.cos(sw - st)
    k = m * a + m * l + mh * l
    Mf = np.array([
        [2 * m + mh, 0, k * cst, -m * b * csw],
        [0, 2 * m + mh, -k * sst, m * b * ssw],
        [k * cst, -k * sst, m * a * a + (m + mh) * l * l, -m * l * b * c],
        [-m * b * csw, m * b * ssw, -m * l * b * c, m * b * b],
    ])
    J = np.array([[1, 0, l * cst, -l * csw], [0, 1, -l * sst, l * ssw]])
    v = np.array([0, 0, wst, wsw])
    Mi = np.linalg.inv(Mf)
    vp = v - Mi @ J.T @ np.linalg.solve(J @ Mi @ J.T, J @ v)
    return np.array([sw, st, vp[3], vp[2]])


@pytest.mark.parametrize("preset", ["drake", "goswami"])
def test_compass_gait_heelstrike(preset):
    model = CG.compass_gait()
    p = model.param_vector(preset=preset)
    l = p[2] + p[3]
    for _ in range(5):
        x = cg_collision_state(p)
        ev = model.mode("stance").events[0]
        st = model.mode("stance").named
        assert abs(ev.threshold(st(x), st(x), 0.0, p)) < 1e-14 and ev.when(st(x), st(x), 0.0, p)
        xn = reset(model, "stance", "heelstrike", x, p)
        np.testing.assert_allclose(xn[:4], drake_collision(x, p), rtol=1e-12, atol=1e-12)
        # angular momentum of the walker about the new stance foot ...
        foot = l * (np.array([math.sin(x[0]), math.cos(x[0])]) - np.array([math.sin(x[1]), math.cos(x[1])]))
        pre = point_masses(x, p)
        post = [(mi, r + foot, v) for mi, r, v in point_masses(xn, p)]
        assert ang_mom(pre, foot) == pytest.approx(ang_mom(post, foot), rel=1e-12)
        # ... and of the old stance leg (new swing leg) about the hip
        hip = pre[1][1]
        assert ang_mom(pre[:1], hip) == pytest.approx(ang_mom(post[2:], hip), rel=1e-12, abs=1e-14)
        assert xn[4] == pytest.approx(2 * l * math.sin(0.5 * (x[0] - x[1])))
        assert abs(ev.threshold(st(xn), st(xn), 0.0, p)) < 1e-14 and not ev.when(st(xn), st(xn), 0.0, p)


def garcia_rhs(theta, theta_dot, phi, phi_dot, gamma):
    """Garcia et al.'s simplest walker, Dilmac-thesis eq. 2.1-2.2."""
    thdd = math.sin(theta - gamma)
    phdd = thdd + theta_dot**2 * math.sin(phi) - math.cos(theta - gamma) * math.sin(phi)
    return thdd, phdd


def test_compass_gait_reduces_to_simplest_walker():
    """a = 0, m/mh -> 0, g = l = 1: eq. 2.1-2.3 (the dilmac-ch2 preset)."""
    model = CG.compass_gait()
    gamma = 0.009
    errs = []
    for ratio in (1e-3, 1e-5, 1e-7):
        p = model.param_vector({"m": ratio, "gamma": gamma}, preset="dilmac-ch2")
        worst = 0.0
        for _ in range(20):
            th, thd, ph, phd = RNG.uniform(-0.4, 0.4), RNG.uniform(-1, 1), RNG.uniform(-0.8, 0.8), RNG.uniform(-1, 1)
            x = np.array(list(CG.from_simplest(th, thd, ph, phd, gamma).values()))
            dx = np.zeros(5)
            stance = model.mode("stance")
            stance.flow(0.0, stance.named(x), p, stance.named(dx))
            # stance = gamma - theta, swing = gamma - theta + phi
            thdd, phdd = -dx[2], dx[3] - dx[2]
            g_thdd, g_phdd = garcia_rhs(th, thd, ph, phd, gamma)
            worst = max(worst, abs(thdd - g_thdd), abs(phdd - g_phdd))
        errs.append(worst)
    assert errs[-1] < 1e-6 and errs[0] > errs[1] > errs[2]
    # heelstrike, eq. 2.3
    p = model.param_vector({"gamma": gamma}, preset="dilmac-ch2")
    th, thd = -0.2, -0.25  # just before heelstrike: phi = 2 theta
    x = np.array(list(CG.from_simplest(th, thd, 2 * th, 0.3, gamma).values()))
    xn = reset(model, "stance", "heelstrike", x, p)
    th1, thd1, ph1, phd1 = CG.to_simplest(xn, gamma)
    c2 = math.cos(2 * th)
    np.testing.assert_allclose(
        [th1, thd1, ph1, phd1], [-th, c2 * thd, -2 * th, c2 * (1 - c2) * thd], atol=1e-6
    )


def test_simplest_coordinates_round_trip():
    x = CG.from_simplest(0.1534, -0.1561, 0.33, -0.0073, 0.004, g=9.81, l=2.0)
    back = CG.to_simplest(list(x.values()), 0.004, g=9.81, l=2.0)
    np.testing.assert_allclose(back, (0.1534, -0.1561, 0.33, -0.0073), rtol=1e-14)


# -- slip-motor ---------------------------------------------------------------
def test_motor_transfer_function_and_the_eq_3_16_discrepancy():
    model = SM.slip_motor()
    num, den = SM.motor_transfer_function(model.param_vector(preset="dilmac"))
    np.testing.assert_allclose(num, [0.05])
    np.testing.assert_allclose(den, [3.75e-7, 1.2515e-4, 2.55e-3, 0.0], rtol=1e-12)
    # eq. 3.16 prints 3.75e-6 s^3 + 1.265e-4 s^2 + 2.55e-3 s: L = 0.015 H
    num, den = SM.motor_transfer_function(model.param_vector(preset="dilmac-eq3.16"))
    np.testing.assert_allclose(den, [3.75e-6, 1.265e-4, 2.55e-3, 0.0], rtol=1e-12)


@pytest.mark.parametrize("preset,expect", [
    ("dilmac", [-293.17, -20.010 + 9.2946j, -20.010 - 9.2946j, -0.54188]),
    ("dilmac-gains-per-deg", [-153.48 + 543.96j, -153.48 - 543.96j, -26.244, -0.52855]),
])
def test_pid_loop_poles(preset, expect):
    """Linearising the flight flow's (theta, omega, I, e_int) block gives the
    roots of J L s^4 + (J R + b L) s^3 + (b R + km^2 + km Kd) s^2 + km Kp s + km Ki."""
    model = SM.slip_motor()
    p = model.param_vector(preset=preset)
    mode = model.mode("flight")
    x = np.array([0.0, 1.0, 1.0, 0.0, 1.2, 0.3, 0.1, 0.01])
    A = np.zeros((4, 4))
    for j in range(4):
        h = 1e-6
        xp, xm = x.copy(), x.copy()
        xp[4 + j] += h
        xm[4 + j] -= h
        dp, dm = np.zeros(8), np.zeros(8)
        mode.flow(0, mode.named(xp), p, mode.named(dp))
        mode.flow(0, mode.named(xm), p, mode.named(dm))
        A[:, j] = (dp[4:] - dm[4:]) / (2 * h)
    ev = np.sort_complex(np.linalg.eigvals(A))
    np.testing.assert_allclose(ev, np.sort_complex(np.array(expect)), rtol=1e-4)


def test_slip_motor_flows():
    model = SM.slip_motor()
    p = model.param_vector(preset="dilmac")
    for _ in range(10):
        x = RNG.normal(size=8)
        dx = np.zeros(8)
        flight = model.mode("flight")
        flight.flow(0.0, flight.named(x), p, flight.named(dx))
        # body ballistic whatever the motor and controller do
        np.testing.assert_array_equal(dx[:4], [x[2], x[3], 0.0, -p[3]])
        xs = np.array([0.1, 0.45, 1.0, -1.0, 0.05])
        ds = np.zeros(5)
        stance = model.mode("stance")
        stance.flow(0.0, stance.named(xs), p, stance.named(ds))
        assert ds[4] == 0.0  # the foot does not move


def test_slip_motor_transitions_are_consistent():
    model = SM.slip_motor()
    p = model.param_vector(preset="dilmac")
    l0 = p[2]
    th = math.radians(97.0)
    xf = np.array([0.3, l0 * math.sin(th), 1.5, -2.0, th, 0.2, 0.1, 0.05])
    xs = reset(model, "flight", "touchdown", xf, p)
    assert math.hypot(xs[0] - xs[4], xs[1]) == pytest.approx(l0)  # foot on the ground at rest length
    assert xs[4] > xs[0]  # 97 deg: foot ahead
    # liftoff: motor angle and speed are the leg's
    lo = math.radians(83.0)
    xs = np.array([1.0, l0 * math.sin(lo), 1.5, 2.0, 1.0 - l0 * math.cos(lo)])
    xn = reset(model, "stance", "liftoff", xs, p)
    assert xn[4] == pytest.approx(lo)
    h = 1e-7
    v = np.r_[xs[2:4], 0.0, 0.0, 0.0]  # d/dt of the stance state's positions

    def ang(y):
        return math.atan2(y[1], y[0] - y[4])

    assert xn[5] == pytest.approx((ang(xs + h * v) - ang(xs - h * v)) / (2 * h), rel=1e-6)
    assert xn[6] == 0.0 and xn[7] == 0.0


# -- bslip ----------------------------------------------------------------------
def test_bslip_state_machine_declared():
    model = BS.bslip()
    nxt = {m.name: {e.name: e.target for e in m.events if e.target} for m in model.modes}
    # Fig. 4.2
    assert nxt["right_stance"]["liftoff_r"] == "left_flight"
    assert nxt["left_flight"]["touchdown_l"] == "left_stance"
    assert nxt["left_stance"]["liftoff_l"] == "right_flight"
    assert nxt["right_flight"]["touchdown_r"] == "right_stance"
    # double stance in and out
    assert nxt["right_stance"]["touchdown_l"] == "double_stance"
    assert nxt["left_stance"]["touchdown_r"] == "double_stance"
    assert nxt["double_stance"] == {"liftoff_r": "left_stance", "liftoff_l": "right_stance"}


def test_bslip_double_stance_is_the_sum_of_two_legs():
    model = BS.bslip()
    p = model.param_vector(preset="dilmac")
    xd = np.array([0.1, 0.42, 1.0, -0.5, 0.3, -0.15])
    dd = np.zeros(6)
    ds, rs, ls = (model.mode(m) for m in ("double_stance", "right_stance", "left_stance"))
    ds.flow(0, ds.named(xd), p, ds.named(dd))
    d1, d2 = np.zeros(8), np.zeros(8)
    rs.flow(0, rs.named(np.r_[xd[:5], 0, 0, 0]), p, rs.named(d1))
    ls.flow(0, ls.named(np.r_[xd[:4], xd[5], 0, 0, 0]), p, ls.named(d2))
    np.testing.assert_allclose(dd[2:4], d1[2:4] + d2[2:4] + [0, p[3]], rtol=1e-13)
    assert dd[4] == dd[5] == 0.0


def test_bslip_references_and_transitions():
    model = BS.bslip()
    p = model.param_vector(preset="dilmac")
    td = p[10] - 2 * math.pi
    # at the reference and at rest, a leg's motor stays put; who goes where
    cases = {"left_flight": (4, p[11], 7, td), "right_flight": (4, td, 7, p[11])}
    for mode, (i, ref_i, j, ref_j) in cases.items():
        x = np.zeros(10)
        x[1] = 1.0
        x[i], x[j] = ref_i, ref_j
        dx = np.zeros(10)
        model.mode(mode).flow(0, model.mode(mode).named(x), p, model.mode(mode).named(dx))
        np.testing.assert_allclose(dx[4:], 0.0, atol=1e-12)
    for mode in ("right_stance", "left_stance"):
        x = np.array([0, 0.45, 1, 0, 0.05, td, 0, 0])
        dx = np.zeros(8)
        model.mode(mode).flow(0, model.mode(mode).named(x), p, model.mode(mode).named(dx))
        np.testing.assert_allclose(dx[5:], 0.0, atol=1e-12)
    # LS -> right touchdown -> DS -> left liftoff -> RS keeps the feet
    th = p[10]
    ls = np.array([0.0, p[2] * math.sin(th), 1.0, -0.3, -0.1, th - 2 * math.pi, -3.0, 0.2])
    ds = reset(model, "left_stance", "touchdown_r", ls, p)
    assert ds[5] == -0.1 and ds[4] == pytest.approx(-p[2] * math.cos(th))
    rs = reset(model, "double_stance", "liftoff_l", ds, p)
    assert rs[4] == ds[4] and rs[7] == 0.0
    assert rs[5] == pytest.approx(math.atan2(ds[1], ds[0] - ds[5]))


# -- bar robot ------------------------------------------------------------------
def test_bar_robot_table_5_3_matches_the_thesis():
    """Sec. 5.3.1: beta_f starts at 151.97 deg and l0 - l_f is about 2 m."""
    model = BR.bar_robot()
    p = model.param_vector(preset="table-5.3")
    mode, values = BR.INITIAL_CONDITIONS["table-5.3"]
    x = model.state_vector(mode, values)
    ds = model.mode("double_stance").named
    assert math.degrees(BR.br_beta_front(ds(x), x[6], p)) == pytest.approx(151.97, abs=0.005)
    assert p[2] + BR.br_len_f6_h(ds(x), ds(x), 0.0, p) == pytest.approx(3.01, abs=0.005)


@pytest.mark.parametrize("key", ["table-5.2", "table-5.3"])
def test_bar_robot_stance_conserves_energy(key):
    model = BR.bar_robot()
    p = model.param_vector(preset=key)
    mode, values = BR.INITIAL_CONDITIONS[key]
    x0 = model.state_vector(mode, values)
    sol = solve_ivp(flow(model.mode(mode), p), (0, 0.5), x0, method="DOP853", rtol=1e-12, atol=1e-12)
    e0 = BR.body_energy(x0, mode, p)
    assert BR.body_energy(sol.y[:, -1], mode, p) == pytest.approx(e0, rel=1e-10)
    assert np.all(sol.y[6:, -1] == x0[6:])  # pinned feet / frozen leg angles


def test_bar_robot_torque_sign():
    """A compressed front leg pushing up raises the front end."""
    model = BR.bar_robot()
    p = model.param_vector(preset="dilmac")
    x = np.array([0, 4.0, 0, 0, 0, 0, 3.0, math.pi / 2])  # front foot under the front hip
    dx = np.zeros(8)
    fs = model.mode("front_stance")
    fs.flow(0, fs.named(x), p, fs.named(dx))
    assert dx[5] > 0 and dx[4] > -p[3] and dx[3] == pytest.approx(0, abs=1e-12)
    # (d/2) k (l0 - l) / (m d^2 / 12)
    assert dx[5] == pytest.approx(3.0 * 50 * 1.0 / (10 * 36 / 12))


def test_bar_robot_transitions_round_trip():
    model = BR.bar_robot()
    p = model.param_vector(preset="dilmac")
    # flight with the front foot exactly at the ground -> front stance: foot at rest length
    fl = np.array([0.0, 5.0, -0.2, 1.0, -2.0, 0.1, math.pi / 4, 0.0])
    fl[7] = math.asin((fl[1] + 3 * math.sin(fl[2])) / p[2]) - fl[2]
    named = model.mode("flight").named
    assert BR.br_td_f7_h(named(fl), named(fl), 0, p) == pytest.approx(0, abs=1e-12)
    fs = reset(model, "flight", "touchdown_f", fl, p)
    named = model.mode("front_stance").named
    assert BR.br_len_f6_h(named(fs), named(fs), 0, p) == pytest.approx(0, abs=1e-12)
    back = reset(model, "front_stance", "liftoff_f", fs, p)
    np.testing.assert_allclose(back, fl, atol=1e-12)
