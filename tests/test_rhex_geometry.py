"""The hexapod's dimensions, motor and flight legs against the RHex paper
(Saranli, Buehler & Koditschek, IJRR 20(7) 2001): sec. 5.1's measured
body, widths, leg length and stall torque, sec. 4.1's motor model."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.models.rhex import (STATES, rhex, rhex_contact_forces, rhex_leg_forces, rhex_standing_geometry,
                                   rhex_standing_state, rhex_state)


@pytest.fixture(scope="module")
def model():
    return rhex()


def test_parameter_table_dimensions_are_the_papers(model):
    geo = rhex_standing_geometry(model)
    # 39.4 cm across the front and back legs, 52 cm across the middle legs,
    # both at half leg length; the 53 x 20 x 15 cm body (x lateral, y long, z up)
    assert geo["width_front_rear"] == pytest.approx(0.394, abs=1e-5)
    assert geo["width_middle"] == pytest.approx(0.52, abs=1e-5)
    assert geo["body"] == pytest.approx((0.20, 0.53, 0.15), abs=1e-6)
    p = model.param_vector({})
    assert p.m == 7.0 and p.gear == pytest.approx(33.0, rel=0.01) and p.stall_torque == 6.0
    assert p.output_torque_limit == math.inf  # no flat cap: the motor line ends at the stall torque


def test_robot_stands_with_the_gear_shaft_at_17_5_cm(model):
    # standing (every hip held at theta = 0), let go with the toes under the
    # hips 4 mm below touchdown: the body settles where the six legs carry
    # it; RHex sec. 5.1 measures 17.5 cm there.  (From a drop the legs
    # bounce, lift off and land elsewhere, and it stands a little higher.)
    params = {"stand": 1.0, "phi_o": 0.0}
    assert rhex_standing_geometry(model, params)["standing_height"] == pytest.approx(0.175, abs=1e-6)
    tr = lm.simulate(model, rhex_standing_state(model, params, sink=0.004), "run", params, t_end=6.0,
                     record_every=0)
    assert tr.outcome.ok, tr.outcome
    assert all(tr.x_final[STATES.index(f"c{i}")] == 1.0 for i in range(6))
    assert tr.x_final[STATES.index("z")] == pytest.approx(0.175, abs=1e-5)
    # the rest length is longer than the standing height: the springs sag
    assert model.param_vector({}).rest_length > 0.175 + 0.008


def test_motor_constants_are_consistent_in_si(model):
    # K_tau = 1 / K_w: the stall torque of the 24 V line is K_tau V / r_a at
    # the motor; a hip at the no-load speed K_w V / k_g has no torque left
    p = model.param_vector({"stand": 1.0, "phi_o": 0.1})
    x = rhex_state(z=0.185)
    tr = lm.simulate(model, x, "run", {"stand": 1.0, "phi_o": 0.1}, t_end=3.0, record_every=0)
    legs = rhex_leg_forces(model, tr.x_final, p)
    assert len(legs) == 6
    line_stall = p.gear * 24.0 / (p.K_w * p.r_a)
    assert line_stall == pytest.approx(6.0, rel=1e-12)  # RHex sec. 5.1's stall torque: r_a is identified from it
    no_load_hip = p.K_w * 24.0 / p.gear
    assert no_load_hip == pytest.approx(40.2, abs=0.1)


def test_flight_leg_never_faster_than_the_motor_no_load_speed(model):
    # a fast clock asks more of a flight leg than the motor gives (the fast
    # phase sweeps 2 pi - phi_s in t_c - t_s: 2 pi - 0.5 in 0.1 s = 58 rad/s)
    params = {"t_c": 0.3, "t_s": 0.2, "phi_s": 0.5, "phi_o": 0.0, "mu": math.inf, "flight_motor": 1.0}
    p = model.param_vector(params)
    top = p.K_w * p.supply_voltage / p.gear
    tr = lm.simulate(model, rhex_state(z=0.25, params=params), "run", params, t_end=0.2)
    th = tr.x[:, STATES.index("th0"):STATES.index("th0") + 6]
    flying = tr.x[:, STATES.index("c0"):STATES.index("c0") + 6] < 0.5
    dt = np.diff(tr.t)[:, None]
    ok = flying[1:] & flying[:-1] & (dt > 1e-9)
    rate = np.diff(th, axis=0) / np.where(dt > 1e-9, dt, 1.0)
    assert np.max(np.abs(rate[ok])) <= top * (1 + 1e-9)
    assert np.max(np.abs(rate[ok])) > 0.99 * top  # the limit is reached: the leg runs late


def test_pwm_battery_current_of_a_stalled_hip(model):
    # standing on tilted legs every hip holds a constant torque at zero
    # speed: v = i r_a, duty v / V, so the battery current is sum i^2 r_a / V
    # (RHex sec. 4.2's PWM approximation) and C falls at Peukert's 1 / f of it
    params = {"stand": 1.0, "phi_o": 0.1, "battery_law": 1.0, "battery_ah": 0.05}
    p = model.param_vector(params)
    settled = lm.simulate(model, rhex_state(z=0.185), "run", params, t_end=10.0)
    x1 = settled.x_final
    amps = [abs(leg["tau_hip"]) * p.K_w / p.gear for leg in rhex_leg_forces(model, x1, p)]
    battery = sum(i * i * p.r_a for i in amps) / 24.0
    assert 0.05 < battery < 0.5 * sum(amps)  # the PWM current is well below the motor currents' sum
    hours = 20.0 * (0.05 / (battery * 20.0)) ** 1.2
    empty = lm.simulate(model, dict(zip(STATES, x1)), "run", params, t_end=50000.0, record_every=0)
    assert empty.outcome.reason == "the battery is empty"
    assert empty.t_final == pytest.approx(x1[STATES.index("charge")] * hours * 3600.0, rel=1e-6)


def test_contact_forces_by_name_are_the_legs_ground_forces(model):
    tr = lm.simulate(model, rhex_state(), "run", {"mu": math.inf}, t_end=1.0)
    cf = rhex_contact_forces(model, tr, {"mu": math.inf})
    p = model.param_vector({"mu": math.inf})
    k = len(tr.t) // 2
    legs = rhex_leg_forces(model, tr.x[k], p)
    assert sorted(leg["leg"] for leg in legs) == list(np.flatnonzero(cf["stance"][k]))
    q = tr.x[k, STATES.index("qw"):STATES.index("qw") + 4]
    w, a, b, c = q / np.linalg.norm(q)
    R = np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                  [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                  [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])
    for leg in legs:
        world = R @ np.array(leg["force_body"])
        i = leg["leg"]
        assert (cf["tangential_x"][k, i], cf["tangential_y"][k, i], cf["normal"][k, i]) == pytest.approx(
            tuple(world), abs=1e-12)
    # NaN in flight; the legs carry the body (some leg at least half a tripod share of m g)
    assert np.all(np.isnan(cf["normal"][~cf["stance"]]))
    assert np.nanmax(cf["normal"]) > 0.5 * p.m * p.g / 3
