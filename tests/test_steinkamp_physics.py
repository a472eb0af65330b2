"""Physics of the Steinkamp-hopper model (Stiesberg, van Oijen & Ruina 2017):
energy between collisions without damping, angular momentum about the
contact point through the plastic strike, the normal force at lift-off,
and the kinematic consistency of the strike and lift-off maps."""

import numpy as np
import pytest

import locomotor as lm
from locomotor.models import get_model
from locomotor.models.steinkamp_hopper import (
    body_positions, clamped_leg_modes, damping_matrix, energy, flight_view, momentum_about, nondimensional,
    sk_foot_centre_flight, sk_vectors, stance_accel, stiffness_matrix, swing_mode_damping,
)

TIGHT = dict(rtol=1e-13, atol=1e-14)


@pytest.fixture(scope="module", params=["steinkamp-hopper", "steinkamp-hopper-slot-leg"])
def model(request):
    """Both slot variants (the paper's GS and TvO models) obey the same physics."""
    return get_model(request.param)


def _drop_state(p, height=0.002, speed=0.5, theta=0.15):
    """A flight state with the foot ``height`` above the ramp, leg swung forward."""
    x = np.array([0.0, 0.0, 0.0, 0.0, theta, speed, -0.3, 0.0, 0.0, 0.0])
    fc = np.empty(2)
    sk_foot_centre_flight(flight_view(x), p, fc)
    x[1] += -fc[1] + p.r_f + height
    return x


def _run(model, params, t_end=0.25, **opts):
    # the unfitted start of sec. 3.2 (softer spring): hops from a hand-made drop
    p = model.param_vector(params, preset="initial")
    traj = lm.simulate(model, _drop_state(p), "flight", model.params_dict(p), t_end=t_end,
                       **{**TIGHT, **opts})
    return p, traj


def test_energy_conserved_between_collisions_without_damping(model):
    p, traj = _run(model, {"c1": 0.0, "c2": 0.0})
    assert len(traj.events_named("strike")) >= 2 and len(traj.events_named("liftoff")) >= 2
    # segments between events: energy constant to 1e-10 relative to the weight times a leg length
    scale = (p.m0 + p.m1) * p.g * p.l
    times = [0.0] + [e.t for e in traj.events] + [traj.t_final]
    checked = 0
    for a, b in zip(times[:-1], times[1:]):
        rows = np.flatnonzero((traj.t > a) & (traj.t < b))
        if rows.size < 3:
            continue
        name = traj.mode_names[int(traj.mode[rows[0]])]
        n = model.mode(name).dim
        E = np.array([energy(traj.x[i, :n], p, name) for i in rows])
        assert np.max(np.abs(E - E[0])) / scale < 1e-10, name
        checked += 1
    assert checked >= 4


def test_damping_dissipates(model):
    p, traj = _run(model, {"c1": 0.3, "c2": 0.3})
    seg = [i for i in range(len(traj.t)) if traj.mode_names[int(traj.mode[i])] == "flight"
           and traj.t[i] < traj.events[0].t]
    E = np.array([energy(traj.x[i, :10], p, "flight") for i in seg])
    assert np.all(np.diff(E) <= 1e-12) and E[-1] < E[0] - 1e-9


def test_strike_conserves_angular_momentum_about_contact_point(model):
    p, traj = _run(model, {"c1": 0.02, "c2": 0.1})
    strikes = traj.events_named("strike")
    assert len(strikes) >= 2
    for e in strikes:
        fc = np.empty(2)
        sk_foot_centre_flight(flight_view(e.x_before), p, fc)
        contact = (fc[0], 0.0)
        H_before = momentum_about(e.x_before, p, "flight", contact)
        H_after = momentum_about(e.x_after, p, "stance", contact)
        assert abs(H_after - H_before) < 1e-12 * max(1.0, abs(H_before))
        # the strike is dissipative and the foot stops dead (plastic in both directions)
        assert energy(e.x_after, p, "stance") < energy(e.x_before, p, "flight")
        # the body's momentum along the slot and its angular momentum about the pin are
        # unchanged: the slot transmits impulse only across itself, no impulsive moment
        R0b, v0b, w0b, *_ = body_positions(e.x_before, p, "flight")
        R0a, v0a, w0a, *_ = body_positions(e.x_after, p, "stance")
        v = np.empty(10)
        sk_vectors(e.x_before[2], e.x_before[3], e.x_before[4], p, v)
        slot = v[6:8]
        assert abs(p.m0 * (v0a - v0b) @ slot) < 1e-12
        # COM -> where the slot's impulse acts on the body: the leg's pin (slot in the body) or
        # the body's own hinge point, which slides in the leg's slot (slot in the leg)
        lever = v[0:2] - p.slot_in_leg * e.x_before[3] * slot
        dH = p.I0 * (w0a - w0b) - p.m0 * (lever[0] * (v0a - v0b)[1] - lever[1] * (v0a - v0b)[0])
        assert abs(dH) < 1e-12
        # impulsive changes bigger than the tolerances above: the checks have teeth (the light
        # leg stops; the body feels the impulse only across the slot)
        _, _, _, _, v1b, _ = body_positions(e.x_before, p, "flight")
        _, _, _, _, v1a, _ = body_positions(e.x_after, p, "stance")
        assert np.linalg.norm(v1a - v1b) > 0.1 and np.linalg.norm(v0a - v0b) > 1e-5


def test_normal_force_on_the_gait_is_positive_and_vanishes_at_liftoff(model):
    """On the identified gait the ramp pushes through the whole stance (the model
    has no bounce: a strike leaving a negative normal force would keep a
    pulling contact, and the gait does not do that) and lets go at zero."""
    from locomotor.models.steinkamp_hopper import IDENTIFIED

    p = model.param_vector()
    x = np.array(IDENTIFIED["z"] + [0.0])
    traj = lm.simulate(model, x, "stance", section="strike", crossings=2, **TIGHT)
    lifts = traj.events_named("liftoff")
    assert len(lifts) == 2
    weight = (p.m0 + p.m1) * p.g
    for e in lifts:
        assert abs(stance_accel(e.x_before, p)[1]) < 1e-9 * weight
    rows = np.flatnonzero((traj.mode == model.mode_index("stance")) & (traj.t < lifts[0].t))
    forces = np.array([stance_accel(traj.x[i, :7], p)[1] for i in rows])
    assert forces.min() > 0.0 and forces.max() > 3 * weight


def test_normal_force_vanishes_at_liftoff(model):
    p, traj = _run(model, {"c1": 0.02, "c2": 0.1})
    lifts = traj.events_named("liftoff")
    assert len(lifts) >= 2
    weight = (p.m0 + p.m1) * p.g
    for e in lifts:
        _, n_at = stance_accel(e.x_before, p)
        assert abs(n_at) < 1e-9 * weight
    # and it was positive (the ground pushing) through the stance before
    entry = traj.events_named("strike")[0]
    rows = np.flatnonzero((traj.t > entry.t) & (traj.t < lifts[0].t))
    forces = [stance_accel(traj.x[i, :7], p)[1] for i in rows]
    assert min(forces) > 0.0 and max(forces) > weight


def test_liftoff_state_matches_contact_geometry(model):
    """The lift-off map puts the foot's lowest point on the ramp where the
    rolling contact left it, and the strike map the reverse: no drift from
    the constraints, which hold by construction in both modes, over 100 hops."""
    p = model.param_vector({"c1": 0.02, "c2": 0.1}, preset="initial")
    fc = np.empty(2)
    worst = 0.0
    traj = lm.simulate(model, _drop_state(p), "flight", model.params_dict(p), t_end=0.4, **TIGHT)
    for e in traj.events_named("liftoff"):
        sk_foot_centre_flight(flight_view(e.x_after), p, fc)
        worst = max(worst, abs(fc[1] - p.r_f), abs(fc[0] - (e.x_before[6] - p.r_f * (e.x_before[0] + e.x_before[2]))))
    for e in traj.events_named("strike"):
        sk_foot_centre_flight(flight_view(e.x_before), p, fc)
        worst = max(worst, abs(fc[0] - (e.x_after[6] - p.r_f * (e.x_after[0] + e.x_after[2]))))
    assert traj.events_named("liftoff") and worst < 1e-12


def test_spring_matrices_and_modes(model):
    q = model.params_dict(model.param_vector({"c1": 0.3, "c2": 0.2, "c3": 0.4}))
    K = stiffness_matrix(q)
    k = q["EI"] / q["L"]
    assert K[0, 0] == pytest.approx(12 * k / q["L"] ** 2) and K[1, 1] == pytest.approx(4 * k)
    assert K[0, 1] == pytest.approx(-6 * q["b"] * k / q["L"])
    C = damping_matrix(q, dimensional=False)
    assert np.allclose(np.sort(np.linalg.eigvalsh(C)), sorted([0.3 ** 2, 0.2 ** 2]))
    # c1 from the 6.5 s decay: integrate the damped clamped-leg modal equation
    c1, c3 = swing_mode_damping(q, 6.5)
    q2 = {**q, "c1": c1, "c2": 0.0, "c3": c3}
    w, V = clamped_leg_modes(q2)
    from locomotor.models.steinkamp_hopper import clamped_leg_mass
    M, K, Cd = clamped_leg_mass(q2), stiffness_matrix(q2), damping_matrix(q2)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, Cd)]])
    lam = np.linalg.eigvals(A)
    swing = lam[np.argmin(np.abs(np.abs(lam.imag) - w[0]))]
    assert -1.0 / swing.real == pytest.approx(6.5, rel=1e-3)
    # the identification's decay target: the exact damped eigenvalue (no light-damping formula)
    from locomotor.models.steinkamp_hopper import clamped_leg_decay_times
    assert clamped_leg_decay_times(q2)[0] == pytest.approx(-1.0 / swing.real, rel=1e-12)
    nd = nondimensional(q)
    assert nd["r_f"] == pytest.approx(0.016 / q["l"]) and nd["I0"] == pytest.approx(q["I0"] / (0.403 * q["l"] ** 2))
