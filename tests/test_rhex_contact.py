"""The hexapod's toe contact (RHex: Saranli, Buehler & Koditschek, IJRR
20(7) 2001, sec. 2.2): Coulomb friction, exact (a toe sticks inside the
cone and slides on its edge, stick/slide as events), and a unilateral
contact (a leg leaves the ground when its normal force reaches zero)."""

import numpy as np
import pytest

import locomotor as lm
from locomotor.models.rhex import STATES, rhex, rhex_contact_forces, rhex_energy, rhex_standing_state, rhex_state

INF = float("inf")


@pytest.fixture(scope="module")
def model():
    return rhex()


def standing_on_toes(model, params, vy=0.0):
    """Every leg in stance under its hip (theta = 0, psi0), the body at the
    height where the six radial springs carry its weight, moving at vy."""
    p = model.param_vector(params)
    sag = p.m * p.g / (2.0 * (p.k_front + p.k_middle + p.k_rear))
    return rhex_standing_state(model, params, length=p.rest_length - sag, vy=vy)


def test_a_pushed_robot_slides_like_a_block_and_stops_where_coulomb_says(model):
    # standing (every hip held at theta = 0) and pushed forward at v0: all
    # six toes slide against the motion, so the ground's horizontal impulse
    # is mu times the weight's: the robot stops after v0 / (mu g), as a
    # block would (the body's small bounce changes the normal force's
    # timing, not its mean, so the stop time holds to a few per cent where
    # the distance would not)
    mu, v0 = 0.3, 0.6
    params = {"stand": 1.0, "phi_o": 0.0, "mu": mu}
    x0 = standing_on_toes(model, params, vy=v0)
    # the push puts every toe's force at rest outside the cone: all slide
    assert [x0[f"c{i}"] for i in range(6)] == [2.0] * 6
    tr = lm.simulate(model, x0, "run", params, t_end=0.6)
    assert tr.outcome.ok, tr.outcome
    # a stop is a flag going from slide (2) to stick (1); mirror legs stop
    # together, in one event named after one of them
    flags = [STATES.index(f"c{i}") for i in range(6)]
    first_stops = {}
    for e in tr.events:
        for i, f in enumerate(flags):
            if e.x_before[f] == 2.0 and e.x_after[f] == 1.0:
                first_stops.setdefault(i, e.t)
    assert sorted(first_stops) == list(range(6))
    assert max(first_stops.values()) == pytest.approx(v0 / (mu * 9.81), rel=0.03)
    # still sliding, every toe, a tenth of the way before
    n = np.searchsorted(tr.t, 0.9 * v0 / (mu * 9.81))
    assert tr.x[n, STATES.index("vy")] > 0.0
    assert list(tr.x[n, flags]) == [2.0] * 6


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
        # (a lift-off sample, at N = 0, has no direction to check)
        moving = slide & (speed > 1e-6) & (n > 1e-6)
        cos = (cf["tangential_x"] * cf["slide_x"] + cf["tangential_y"] * cf["slide_y"])[moving] / (
            ft[moving] * speed[moving])
        assert np.all(cos < -1.0 + 1e-6)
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
    # costs nothing, and the energy is conserved through every contact.
    # (Later the run turns Zeno: a massless leg with no joint stiffness has
    # no flight angle of its own, and one whose held angle moves its toe
    # down touches down again at once; the window ends before that.)
    params = {"c_front": 0.0, "c_middle": 0.0, "c_rear": 0.0, "kpsi_front": 0.0, "kpsi_middle": 0.0,
              "kpsi_rear": 0.0, "cpsi_front": 0.0, "cpsi_middle": 0.0, "cpsi_rear": 0.0, "kp": 0.0, "kd": 0.0,
              "mu": INF, "stand": 1.0, "phi_o": 0.0}
    x0 = rhex_state(z=0.25, wx=0.8, wy=-0.6, wz=0.2, params=params)
    tr = lm.simulate(model, x0, "run", params, t_end=0.45, rtol=1e-12, atol=1e-13)
    assert tr.outcome.ok, tr.outcome
    lifts = [e for e in tr.events if e.name.startswith("liftoff")]
    touches = [e for e in tr.events if e.name.startswith("touchdown")]
    assert len(lifts) >= 6 and len(touches) >= 6
    p = model.param_vector(params)
    e = np.array([rhex_energy(model, r[:len(STATES)], p) for r in tr.x])
    assert np.max(np.abs(e - e[0])) < 1e-8 * e[0]
    # and the same drop with the stance legs' default dampers loses energy
    damped = {k: v for k, v in params.items() if not k.startswith("c_")}
    tr = lm.simulate(model, x0, "run", damped, t_end=0.45)
    e = np.array([rhex_energy(model, r[:len(STATES)], model.param_vector(damped)) for r in tr.x])
    assert e[-1] < e[0] - 0.05


@pytest.mark.parametrize("gait", [
    {},                                                                     # the default gait
    {"t_c": 0.5, "t_s": 0.25, "phi_s": 0.8, "phi_o": 0.0},                  # a Fig. 6 point
    {"t_c": 0.24, "t_s": 0.24 * 0.56, "phi_s": 0.94, "phi_o": -0.06},       # an App. A point
])
def test_the_ground_never_pulls(model, gait):
    # a running start, as App. A's runs have (a drop at rest falls at the App. A point)
    tr = lm.simulate(model, rhex_state(vy=1.2, params=gait), "run", gait, t_end=4.0)
    assert tr.outcome.ok, tr.outcome
    cf = rhex_contact_forces(model, tr, gait)
    n = cf["normal"][cf["stance"]]
    assert n.size > 1000
    # zero to the event location's tolerance (a lift-off sample is at N = 0)
    assert np.min(n) > -1e-6
