"""Steinkamp-hopper (Stiesberg, van Oijen & Ruina 2017) variants: the slot
in the leg against the slot in the body (sec. 4.2, Fig. 8), and the hand
launch of sec. 6.1 (eq. 4)."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.reproduce.steinkamp import SOLVER, format_fig8, steinkamp_fig8


def test_slot_variants_agree_to_first_order_in_zero_g_flight():
    """Delta/delta falls linearly with delta: the two models differ at second
    order only (a first-order difference would leave Delta/delta constant,
    identical models would give Delta = 0)."""
    r = steinkamp_fig8(None, deltas=[1e-4, 1e-5, 1e-6], t_end=1.0)
    ratios = [row["ratio"] for row in r["rows"]]
    assert r["slope_small_delta"] == pytest.approx(1.0, abs=0.05)
    assert ratios[0] / ratios[1] == pytest.approx(10.0, rel=0.1)
    assert 1e-7 < ratios[-1] < 1e-3
    assert "slope 1" in format_fig8(r)


def test_slot_in_leg_gait_is_near_the_slot_in_body_gait():
    """Both variants hop the identified gait's way (period within 1 %) and are both
    slightly unstable (sec. 4.2: both simulations predict |lambda|max > 1)."""
    from locomotor.models.steinkamp_hopper import IDENTIFIED

    out = {}
    for name in ("steinkamp-hopper", "steinkamp-hopper-slot-leg"):
        rm = lm.ReturnMap(name, "strike", **SOLVER)
        fp = lm.find_fixed_point(rm, IDENTIFIED["z"])
        assert fp.converged
        out[name] = (fp, lm.stability(rm, fp.z).max_modulus)
    (fb, mb), (fl, ml) = out.values()
    assert fl.iterations >= 2 and fl.period == pytest.approx(fb.period, rel=0.01)
    assert 1.0 < ml < 1.2 and 1.0 < mb < 1.2 and abs(ml - mb) > 1e-3


# --------------------------------------------------------------- the hand launch (sec. 6.1)
@pytest.fixture(scope="module")
def held():
    from locomotor.reproduce.steinkamp import held_gait

    rm, fp = held_gait()
    assert fp.converged and fp.iterations >= 2
    return rm, fp


def test_release_from_the_held_orbit_gives_the_free_hopper(held):
    """With the hand's spring and damper at zero the held model is the free
    one: one hop from the held gait's state, released, is the free hop, and
    the hand has moved on at v_l."""
    from locomotor.models.steinkamp_hopper import release

    rm, fp = held
    free = lm.ReturnMap("steinkamp-hopper", "strike", **SOLVER)
    loose = lm.ReturnMap("steinkamp-hopper-held", "strike", {"k_l": 0.0, "c_l": 0.0}, **SOLVER)
    a, b = loose.step(fp.z), free.step(release(fp.z))
    assert np.max(np.abs(a.z[:6] - b.z)) < 1e-10 and a.period == pytest.approx(b.period, rel=1e-10)
    hop = lm.simulate("steinkamp-hopper", np.concatenate([release(fp.z), [0.0]]), "stance", section="strike",
                      crossings=1, **SOLVER)
    step = hop.events_named("strike")[-1].x_after[6]     # the contact point's advance
    assert a.z[6] == pytest.approx(fp.z[6] + rm.params["v_l"] * a.period - step, abs=1e-11)
    # held, the hop differs (the hand acts), and the held gait is not the free one
    assert np.max(np.abs(rm.step(fp.z).z[:6] - b.z)) > 1e-4


def test_hand_impulse_balances_momentum_in_flight(held):
    """Over each flight the hopper's momentum along the ramp changes by
    gravity's impulse plus the hand's (the impulse state), and its energy
    (no leaf-spring damping) by the hand's work."""
    from locomotor.models.steinkamp_hopper import body_positions, energy

    rm, fp = held
    params = {**rm.params, "c1": 0.0, "c2": 0.0, "k_l": 2.0, "c_l": 0.5}
    p = rm.model.param_vector(params)
    mode, x0 = rm.lift(fp.z)
    traj = lm.simulate(rm.model, x0, mode, params, section="strike", crossings=2, rtol=1e-13, atol=1e-14)
    lifts, strikes = traj.events_named("liftoff"), traj.events_named("strike")
    assert len(lifts) == 2
    mtot = p.m0 + p.m1
    for lo, st in zip(lifts, strikes):
        def px(x):
            _, v0, _, _, v1, _ = body_positions(x[:10], p, "flight")
            return p.m0 * v0[0] + p.m1 * v1[0]

        xa, xb = lo.x_after, st.x_before
        gravity = mtot * p.g_x * (st.t - lo.t)
        hand = xb[11] - xa[11]
        assert abs(hand) > 1e-4 * abs(gravity)
        assert px(xb) - px(xa) == pytest.approx(gravity + hand, abs=1e-11)
        rows = np.flatnonzero((traj.t >= lo.t) & (traj.t <= st.t) & (traj.mode == rm.model.mode_index("flight")))
        E = np.array([energy(traj.x[i, :10], p, "flight") for i in rows])
        power = []
        for i in rows:
            x = traj.x[i]
            c, s = math.cos(x[2]), math.sin(x[2])
            rmx, rmy = c * p.tail_bx - s * p.tail_by, s * p.tail_bx + c * p.tail_by
            vm = x[5] - x[7] * rmy
            f = -(p.k_l_si * (x[0] + rmx - x[10]) + p.c_l_si * (vm - p.v_l))
            power.append(f * vm)
        t = traj.t[rows]
        work = np.concatenate([[0.0], np.cumsum(0.5 * (np.array(power[1:]) + power[:-1]) * np.diff(t))])
        assert np.max(np.abs((E - E[0]) - work)) < 1e-3 * np.max(np.abs(work)) + 1e-9


def test_held_hopper_is_stable_over_most_of_the_plane_and_neutral_as_k_goes_to_zero(held):
    """Fig. 11: the hand stabilises the barely unstable gait over most of
    (k_l, c_l); without the spring the hand's offset is neutral, so max
    |lambda| -> 1 as k_l -> 0 (from below where the damper alone holds the
    other modes, here for 0.03 <~ c_l <~ 2), with 1 - |lambda| proportional to k_l."""
    rm, fp = held
    ds = lm.sweep("steinkamp-hopper-held", {"k_l": [0.5, 1.0, 2.0], "c_l": [0.1, 0.3, 1.0]}, guess=list(fp.z),
                  section="strike", executor="serial", progress=False, **SOLVER)
    lam = ds["max_modulus"].values
    assert np.all(ds["outcome"].values == 0)
    free = lm.stability(lm.ReturnMap("steinkamp-hopper", "strike", **SOLVER),
                        lm.find_fixed_point(lm.ReturnMap("steinkamp-hopper", "strike", **SOLVER), fp.z[:6]).z)
    assert free.max_modulus > 1.03 and lam.max() < 0.98
    gaps = []
    for k in (1e-2, 1e-3):
        rmk = lm.ReturnMap("steinkamp-hopper-held", "strike", {"k_l": k, "c_l": 1.0}, **SOLVER)
        fpk = lm.find_fixed_point(rmk, fp.z)
        assert fpk.converged
        gaps.append(1.0 - lm.stability(rmk, fpk.z).max_modulus)
    assert 0 < gaps[1] < gaps[0] < 0.01
    assert gaps[0] / gaps[1] == pytest.approx(10.0, rel=0.2)


def test_launch_force_falls_through_zero_near_the_free_speed_and_release_there_goes_past_4_m():
    """Fig. 12-13: the hand's mean force on the hopper falls with the hand
    speed (the free speed mode is unstable) through zero near, not at, the
    free gait's speed v*; released from the held gait at v* and 2 % above it
    the hopper hops more than 4 m (the paper: more than 4 m for
    0.987-1.105 v*), 2 % below it less."""
    from locomotor.reproduce.steinkamp import format_fig12, steinkamp_fig12

    r = steinkamp_fig12(None, fractions=[0.98, 1.0, 1.02], max_hops=400)
    force = [row["mean_force_N"] for row in r["rows"]]
    dist = [row["distance_m"] for row in r["rows"]]
    assert force[0] > force[1] > 0.0 > force[2] and 1.0 < r["force_zero_fraction"] < 1.02
    assert r["force_zero_fraction"] != pytest.approx(1.0, abs=1e-3)
    assert dist[0] < 4.0 < min(dist[1], dist[2]) and all(row["outcome"] == "fell" for row in r["rows"])
    assert r["over_4m_fractions"] == [1.0, 1.02]
    assert "0.544" in format_fig12(r)


def test_self_intersections_finds_the_crossings_of_a_polyline():
    from locomotor.reproduce.steinkamp import self_intersections

    bowtie = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]])
    (i, j, point), = self_intersections(bowtie)
    assert (i, j) == (0, 2) and point == pytest.approx([1.0, 1.0])
    # a prolate trochoid over t in (pi, 5 pi) has two loops (at 2 pi and 4 pi), one crossing each
    t = np.linspace(np.pi, 5 * np.pi, 2001)
    assert len(self_intersections(np.column_stack([t - 2.0 * np.sin(t), -2.0 * np.cos(t)]))) == 2
    assert self_intersections(np.column_stack([t, np.sin(t)])) == []


def test_fig5_foot_path_loops_at_the_strike_and_lift_off():
    """Fig. 5: the landing path (the retracting foot) and the lift-off path
    cross a few millimetres above the ramp: a small loop, shorter than a step."""
    from locomotor.reproduce.steinkamp import format_fig5, steinkamp_fig5

    r = steinkamp_fig5(None, seeds=())
    (loop,) = r["loops"]
    assert loop["t_out_s"] < r["period_s"] < loop["t_back_s"]
    assert 0.0 < loop["height_m"] < 0.005 and 0.0 < loop["width_m"] < 0.5 * 0.0455
    assert r["theta_min_rad"] < r["theta_at_strike_rad"] < r["theta_max_rad"]
    assert "small loop" in format_fig5(r)


def test_fig11_entry_reports_the_held_map_on_a_grid():
    from locomotor.reproduce.steinkamp import format_fig11, steinkamp_fig11

    r = steinkamp_fig11(None, grid={"k_l": [0.5, 2.0], "c_l": [0.3, 1.0]})
    assert r["converged_share"] == 1.0 and r["stable_share"] == 1.0
    from locomotor.reproduce.steinkamp import free_speed
    assert r["v_l"] == pytest.approx(free_speed(), abs=1e-12)      # the identified gait's speed
    assert 0.9 < r["min_max_modulus"] < 1.0 and "0.551" in format_fig11(r)


def test_more_swing_damping_refitted_shortens_the_decay_and_hardly_moves_the_totter_pair():
    """steinkamp-damping: refitted to the observed gait at each step, a larger
    swing damping c1 shortens the clamped leg's swing decay below the
    measured 6.5 s, while the totter modulus moves by less than 0.005 over
    the first two steps (0.9686, 0.9703 from 0.9698: the identified set's
    totter pair is not held out by the swing damping); with b = -1 the
    identified set falls within its second hop and Newton finds no gait."""
    from locomotor.reproduce.steinkamp import c1_steps, format_damping, steinkamp_damping

    r = steinkamp_damping(None, c1_values=c1_steps()[:2])
    totter = [next(m["modulus"] for m in row["modes"] if m["label"] == "totter") for row in r["rows"]]
    assert len(totter) == 2 and all(abs(t - 0.9698) < 0.005 for t in totter) and totter[0] != totter[1]
    assert r["rows"][1]["decay_time_s"] < r["rows"][0]["decay_time_s"] < 6.49
    assert r["b_minus_one"]["hops"] <= 1 and not r["b_minus_one"]["converged"]
    assert "0.558" in format_damping(r)


@pytest.mark.parametrize("name", ["steinkamp-hopper", "steinkamp-hopper-slot-leg"])
def test_kinematics_are_the_derivatives_of_the_positions(name):
    """The slot keeps the pin on the body's y axis (slot in the body) or the
    body's hinge on the leg's (slot in the leg); the COM Jacobians and the
    velocity-dependent accelerations of both modes are the first and second
    time derivatives of the COM positions (central differences along a
    straight path in the coordinates)."""
    from locomotor.models import get_model
    from locomotor.models.steinkamp_hopper import (
        flight_view, sk_flight_jacobians, sk_stance_jacobians, sk_vectors, stance_view,
    )

    model = get_model(name)
    p = model.param_vector()
    rng = np.random.default_rng(3)
    q = np.array([0.03, -0.01, 0.12, 0.004, 0.25])          # X0, Y0, phi, d, theta
    u = rng.normal(size=5)
    v = np.empty(10)

    def flight_positions(q):
        sk_vectors(q[2], q[3], q[4], p, v)
        hinge = q[:2] + v[:2] - q[3] * v[6:8]
        return q[:2].copy(), q[:2] + v[:2] + v[2:4], hinge, q[:2] + v[:2], v[6:8].copy()

    _, _, hinge, pin, e = flight_positions(q)
    psi = q[2] + q[4]
    slot_axis = np.array([np.cos(psi), np.sin(psi)]) if p.slot_in_leg else np.array([np.cos(q[2]), np.sin(q[2])])
    assert abs((pin - hinge) @ slot_axis) < 1e-15 and np.linalg.norm(pin - hinge) == pytest.approx(abs(q[3]))

    x = np.concatenate([q, u])
    J0, J1, b1 = np.empty((2, 5)), np.empty((2, 5)), np.empty(2)
    sk_flight_jacobians(flight_view(x), p, J0, J1, b1)
    h = 1e-5
    for j in range(5):
        dq = np.zeros(5)
        dq[j] = h
        d1 = (flight_positions(q + dq)[1] - flight_positions(q - dq)[1]) / (2 * h)
        assert np.allclose(J1[:, j], d1, atol=1e-9), j
    acc = (flight_positions(q + h * u)[1] - 2 * flight_positions(q)[1] + flight_positions(q - h * u)[1]) / h ** 2
    assert np.allclose(b1, acc, atol=1e-5)

    def stance_positions(s):
        sk_vectors(s[0], s[1], s[2], p, v)
        foot = np.array([s[3] - p.r_f * (s[0] + s[2]), p.r_f])
        return foot - v[4:6] - v[:2], foot - v[4:6] + v[2:4]

    s = np.array([0.12, 0.004, 0.25, 0.0])                   # phi, d, theta, xc
    w = rng.normal(size=3)
    xs = np.array([*s[:3], *w, s[3]])
    K0, K1, c0, c1 = np.empty((2, 3)), np.empty((2, 3)), np.empty(2), np.empty(2)
    sk_stance_jacobians(stance_view(xs), p, K0, K1, c0, c1)
    ws = np.array([*w, 0.0])
    for j in range(3):
        ds = np.zeros(4)
        ds[j] = h
        for k, J in enumerate((K0, K1)):
            d1 = (stance_positions(s + ds)[k] - stance_positions(s - ds)[k]) / (2 * h)
            assert np.allclose(J[:, j], d1, atol=1e-9), (k, j)
    for k, bias in enumerate((c0, c1)):
        acc = (stance_positions(s + h * ws)[k] - 2 * stance_positions(s)[k] + stance_positions(s - h * ws)[k]) / h ** 2
        assert np.allclose(bias, acc, atol=1e-5), k
