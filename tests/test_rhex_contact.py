"""The hexapod's toe contact (RHex: Saranli, Buehler & Koditschek, IJRR
20(7) 2001, sec. 2.2): Coulomb friction, exact (a toe sticks inside the
cone and slides on its edge, stick/slide as events), and a unilateral
contact (a leg leaves the ground when its normal force reaches zero)."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.models.rhex import STATES, rhex, rhex_contact_forces, rhex_energy, rhex_state

INF = float("inf")


@pytest.fixture(scope="module")
def model():
    return rhex()


def standing_on_toes(model, params, vy=0.0):
    """Every leg in stance under its hip (theta = 0, psi0), the body at the
    height where the six radial springs carry its weight, moving at vy."""
    p = model.param_vector(params)
    hips = [(p.hip_x_front, p.hip_y_front, p.k_front), (p.hip_x_middle, p.hip_y_middle, p.k_middle),
            (p.hip_x_rear, p.hip_y_rear, p.k_rear)]
    sag = p.m * p.g / (2.0 * sum(h[2] for h in hips))
    length = p.rest_length - sag
    x = rhex_state(z=length * math.cos(p.psi0), vy=vy, params=params)
    for i in range(6):
        side = 1.0 if i < 3 else -1.0
        ax, ay, k = hips[i % 3]
        x[f"c{i}"] = 1.0
        x[f"fx{i}"] = side * (ax + length * math.sin(p.psi0))
        x[f"fy{i}"] = ay
    return x


def test_a_pushed_robot_slides_like_a_block_and_stops_where_coulomb_says(model):
    # standing (every hip held at theta = 0) and pushed forward at v0: all
    # six toes slide against the motion, so the ground's horizontal force is
    # mu times the weight and the robot decelerates like a block at mu g:
    # it stops after v0 / (mu g) having slid v0^2 / (2 mu g).  The legs give
    # a little as the friction loads them, so toes and body do not move
    # quite together: a few per cent
    mu, v0 = 0.3, 0.6
    params = {"stand": 1.0, "phi_o": 0.0, "mu": mu}
    x0 = standing_on_toes(model, params, vy=v0)
    tr = lm.simulate(model, x0, "run", params, t_end=0.6)
    assert tr.outcome.ok, tr.outcome
    starts = [e for e in tr.events if e.name.startswith("slide-")]
    # every toe started sliding at once (the push) and stopped once
    assert {e.name for e in starts} == {f"slide-{i}" for i in range(6)}
    n = len(STATES)
    stops = [e for e in starts if e.x_before[13 + int(e.name[-1])] == 2.0 and e.x_after[13 + int(e.name[-1])] == 1.0]
    assert len(stops) >= 6
    t_stop = v0 / (mu * 9.81)
    last_stop = max(e.t for e in stops)
    assert last_stop == pytest.approx(t_stop, rel=0.05)
    travel = tr.x_final[STATES.index("fy1")] - x0["fy1"]
    assert travel == pytest.approx(v0 ** 2 / (2 * mu * 9.81), rel=0.05)
    # after the stop the body sits still on sticking toes
    assert abs(tr.x_final[STATES.index("vy")]) < 0.05 and np.all(tr.x_final[13:19] == 1.0)
    del n


def test_sliding_toes_are_on_the_cone_edge_against_their_motion(model):
    # the Coulomb law itself, in every sample of the default gait (mu = 0.5)
    # and of the pushed robot: a sliding toe's ground force has |F_t| = mu N,
    # opposite to its slide; a sticking toe's is inside the cone
    for params, x0, t_end in (({}, rhex_state(), 3.0),
                              ({"stand": 1.0, "phi_o": 0.0, "mu": 0.3},
                               standing_on_toes(model, {"stand": 1.0, "phi_o": 0.0, "mu": 0.3}, vy=0.6), 0.3)):
        tr = lm.simulate(model, x0, "run", params, t_end=t_end)
        assert tr.outcome.ok, tr.outcome
        mu = model.param_vector(params).mu
        cf = rhex_contact_forces(model, tr, params)
        slide, stick = cf["sliding"], cf["stance"] & ~cf["sliding"]
        assert slide.sum() > 20 and stick.sum() > 20
        ft = np.hypot(cf["tangential_x"], cf["tangential_y"])
        n = cf["normal"]
        assert np.all(np.abs(ft[slide] - mu * n[slide]) <= 1e-8 * (1.0 + n[slide]))
        speed = np.hypot(cf["slide_x"], cf["slide_y"])
        moving = slide & (speed > 1e-6)
        cos = (cf["tangential_x"] * cf["slide_x"] + cf["tangential_y"] * cf["slide_y"])[moving] / (
            ft[moving] * speed[moving])
        assert np.all(cos < -1.0 + 1e-8)
        assert np.all(ft[stick] <= mu * n[stick] + 1e-7)


def test_default_gait_at_mu_half_runs_ten_seconds(model):
    assert model.param_vector({}).mu == 0.5
    tr = lm.simulate(model, rhex_state(), "run", {}, t_end=10.0, record_every=0)
    assert tr.outcome.ok, tr.outcome
    assert tr.x_final[STATES.index("y")] / 10.0 > 0.2
    assert tr.events_named("slide-1") and tr.events_named("liftoff-1")


def test_passive_drop_with_roll_and_pitch_rates_conserves_energy(model):
    # conservative legs: radial springs only (no dampers, no lateral spring,
    # no hip torque), toes that never slide.  The force of such a leg is
    # along it, so its normal force is zero only at rest length: a lift-off
    # at zero normal force releases nothing, a touchdown at rest length
    # costs nothing, and the energy is conserved through every contact
    params = {"c_front": 0.0, "c_middle": 0.0, "c_rear": 0.0, "kpsi_front": 0.0, "kpsi_middle": 0.0,
              "kpsi_rear": 0.0, "cpsi_front": 0.0, "cpsi_middle": 0.0, "cpsi_rear": 0.0, "kp": 0.0, "kd": 0.0,
              "mu": INF, "flight_motor": 1.0}
    x0 = rhex_state(z=0.22, wx=0.8, wy=-0.6, wz=0.2, vy=0.3, params=params)
    tr = lm.simulate(model, x0, "run", params, t_end=1.5, rtol=1e-12, atol=1e-13)
    assert tr.outcome.ok, tr.outcome
    lifts = [e for e in tr.events if e.name.startswith("liftoff")]
    touches = [e for e in tr.events if e.name.startswith("touchdown")]
    assert len(lifts) >= 6 and len(touches) >= 6
    p = model.param_vector(params)
    e = np.array([rhex_energy(model, r[:len(STATES)], p) for r in tr.x])
    assert np.max(np.abs(e - e[0])) < 1e-8 * e[0]


@pytest.mark.parametrize("gait", [
    {},                                                                     # the default gait
    {"t_c": 0.5, "t_s": 0.25, "phi_s": 0.8, "phi_o": 0.0},                  # a Fig. 6 point
    {"t_c": 0.24, "t_s": 0.24 * 0.56, "phi_s": 0.94, "phi_o": -0.06},       # an App. A point
])
def test_the_ground_never_pulls(model, gait):
    tr = lm.simulate(model, rhex_state(params=gait), "run", gait, t_end=4.0)
    assert tr.outcome.ok, tr.outcome
    cf = rhex_contact_forces(model, tr, gait)
    n = cf["normal"][cf["stance"]]
    assert n.size > 1000
    # zero to the event location's tolerance (a lift-off sample is at N = 0)
    assert np.min(n) > -1e-6
