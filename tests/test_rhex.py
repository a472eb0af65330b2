"""Physics of the rhex hexapod (RHex: Saranli, Buehler & Koditschek, IJRR
20(7) 2001, sec. 2.2-4.1): conservation laws, statics and symmetry checked
against closed forms computed here independently of the model's code."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import locomotor as lm
from locomotor.analysis.stability import jacobian_fd
from locomotor.models.rhex import STATES, rhex, rhex_energy, rhex_leg_forces, rhex_standing_state, rhex_state
from locomotor.reproduce.rhex import rhex_gait_guess

INF = float("inf")


@pytest.fixture(scope="module")
def model():
    return rhex()


def idx(name):
    return STATES.index(name)


def rotation(q):
    w, a, b, c = np.asarray(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                     [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                     [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])


def test_free_flight_conserves_momenta_and_unit_quaternion(model):
    # g = 0, far above the ground: no leg touches; tumbling near the
    # intermediate axis (Iyy < Ixx < Izz: x is intermediate) is the hard case
    params = {"g": 0.0}
    x0 = rhex_state(z=100.0, vx=0.3, vy=-0.2, vz=0.1, wx=2.0, wy=0.05, wz=0.3)
    tr = lm.simulate(model, x0, "run", params, t_end=2.0)
    assert tr.outcome.ok and not tr.events_named("touchdown-0")
    p = model.param_vector(params)
    I = np.diag([p.Ixx, p.Iyy, p.Izz])
    x = tr.x[:, :len(STATES)]
    L = np.array([rotation(r[3:7]) @ (I @ r[7:10]) for r in x])
    assert np.max(np.abs(L - L[0])) < 1e-9 * np.linalg.norm(L[0])
    assert np.max(np.abs(x[:, 10:13] - x[0, 10:13])) < 1e-12
    assert np.allclose(x[-1, 0:3], x[0, 0:3] + 2.0 * x[0, 10:13], atol=1e-10)
    # the body did tumble: the orientation moved far from the start
    assert abs(x[-1, idx("qw")]) < 0.9
    # the orientation used (R of q/|q|) is on SO(3) to rounding; |q| itself
    # stays within the integrator's tolerance of 1, pulled back by quat_gain
    for r in x[:: max(1, len(x) // 50)]:
        R = rotation(r[3:7])
        assert np.max(np.abs(R.T @ R - np.eye(3))) < 1e-12
    assert np.max(np.abs(np.linalg.norm(x[:, 3:7], axis=1) - 1.0)) < 1e-9


def conservative(**extra):
    # no damping, no hip actuation, no friction limit
    base = {"c_front": 0.0, "c_middle": 0.0, "c_rear": 0.0, "cpsi_front": 0.0, "cpsi_middle": 0.0,
            "cpsi_rear": 0.0, "kp": 0.0, "kd": 0.0, "mu": INF}
    base.update(extra)
    return base


def test_energy_conserved_in_stance_with_lateral_and_hip_springs(model):
    # the torsional terms of the leg force (tau_psi / rho, tau_theta / (rho cos psi))
    # are conservative only if they are the exact Jacobian transpose
    params = conservative(stand=1.0, phi_o=0.0, k_hip_passive=20.0)
    x0 = rhex_standing_state(model, params, sink=0.004)
    x0.update(wx=0.3, wy=-0.5, wz=0.4, vx=0.02, vy=-0.03)
    tr = lm.simulate(model, x0, "run", params, t_end=2.0)
    assert tr.outcome.ok and not [e for e in tr.events if e.name.startswith(("touchdown", "liftoff"))]
    p = model.param_vector(params)
    e = np.array([rhex_energy(model, r[:len(STATES)], p) for r in tr.x])
    assert np.ptp(tr.x[:, idx("qz")]) > 1e-3  # it did rock and yaw
    assert np.max(np.abs(e - e[0])) < 1e-8 * e[0]


def test_standing_height_from_the_spring_stiffnesses(model):
    # the static height minimises V(z) = m g z + sum k/2 (rho - L0)^2 + k_psi/2 (psi - psi0)^2
    # with each toe fixed a distance L0 sin(psi0) outside its hip
    params = {"stand": 1.0, "phi_o": 0.0, "mu": INF}
    p = model.param_vector(params)
    h = p.rest_length * math.sin(p.psi0)
    legs = [(p.k_front, p.kpsi_front), (p.k_middle, p.kpsi_middle), (p.k_rear, p.kpsi_rear)] * 2

    def dV(z):
        rho = math.hypot(h, z)
        psi = math.atan2(h, z)
        total = p.m * p.g
        for k, kpsi in legs:
            total += k * (rho - p.rest_length) * z / rho + kpsi * (psi - p.psi0) * (-h / rho ** 2)
        return total

    z_static = brentq(dV, 0.1, p.rest_length * math.cos(p.psi0))
    # let go 4 mm below touchdown (half the sag): the damped bounce never
    # unloads a leg, so the toes stay where the equation puts them
    tr = lm.simulate(model, rhex_standing_state(model, params, sink=0.004), "run", params, t_end=5.0)
    assert tr.outcome.ok, tr.outcome
    assert not [e for e in tr.events if e.name.startswith(("touchdown", "liftoff", "slide"))]
    assert all(tr.x_final[idx(f"c{i}")] == 1.0 for i in range(6))
    assert tr.x_final[idx("z")] == pytest.approx(z_static, abs=1e-7)
    # the stiffnesses alone (vertical legs) would give L0 cos(psi0) - m g / sum k: 8.6 mm of sag
    assert z_static < p.rest_length - 0.008


def test_left_right_symmetric_pronk_has_no_yaw_or_sideways_drift(model):
    # all six legs together: the legs recirculate at the motor's speed,
    # slower than the body drops, so the pronk falls; up to the fall, through
    # touchdowns, slides and lift-offs, it stays exactly symmetric
    params = {"tripod_lag": 0.0, "t_c": 0.5, "t_s": 0.25, "phi_s": 0.8, "phi_o": -0.1}
    tr = lm.simulate(model, rhex_state(z=0.19, params=params), "run", params, t_end=3.0)
    assert tr.outcome.status == "fell", tr.outcome
    assert tr.x_final[idx("y")] > 0.1  # it moved forward
    assert len([e for e in tr.events if e.name.startswith(("touchdown", "liftoff", "slide"))]) >= 6
    for name in ("x", "qy", "qz", "wy", "wz", "vx"):
        assert np.max(np.abs(tr.x[:, idx(name)])) < 1e-9, name


def test_hip_torque_never_exceeds_the_motor_line(model):
    tr = lm.simulate(model, rhex_state(), "run", {}, t_end=2.0)
    assert tr.outcome.ok, tr.outcome
    p = model.param_vector({})
    unlimited = model.param_vector({"motor_limit": 0.0})
    # RHex sec. 5.1's 6 N m intermittent stall torque is the line's end
    assert p.gear * p.supply_voltage / (p.K_w * p.r_a) == pytest.approx(6.0, rel=1e-12)
    worst, over = -INF, 0
    for r in tr.x:
        x = r[:len(STATES)]
        for leg, free in zip(rhex_leg_forces(model, x, p), rhex_leg_forces(model, x, unlimited)):
            # the motor line for 24 V through the gear, K_tau = 1 / K_w
            w_m = p.gear * leg["hip_rate"]
            hi = p.gear * (24.0 - w_m / p.K_w) / (p.K_w * p.r_a)
            lo = p.gear * (-24.0 - w_m / p.K_w) / (p.K_w * p.r_a)
            worst = max(worst, leg["tau_hip"] - hi, lo - leg["tau_hip"])
            over += not (lo <= free["tau_hip"] <= hi)
    assert worst <= 1e-12
    # the PD alone would exceed the line: the limit is active (measured: 5
    # samples in 2 s at mu 0.5, where sliding toes bound the torque demand)
    assert over >= 3


def test_default_gait_runs_forward(model):
    tr = lm.simulate(model, rhex_state(), "run", {}, t_end=5.0, record_every=0)
    assert tr.outcome.ok
    speed = tr.x_final[idx("y")] / 5.0
    assert 0.2 < speed < 0.8
    assert tr.x_final[idx("charge")] < 1.0 and tr.x_final[idx("energy")] > 0.0


def test_bad_parameter_is_a_model_error(model):
    with pytest.raises(lm.ModelError, match="phi_s"):
        model.param_vector({"phi_s": 7.0})
    with pytest.raises(lm.ModelError, match="section"):
        rhex_gait_guess(model, {}, "restart")
    with pytest.raises(lm.ModelError, match="stance"):
        lm.ReturnMap(model, "apex", {}, {"stance": 2.5})


def test_battery_at_constant_current_drains_in_the_peukert_time(model):
    # standing on tilted legs, each hip holds a constant torque: a constant
    # battery current I = sum |tau| / (K_tau k_g), so C falls at 1 / f(I)
    # and the battery event comes C f(I) after the settled state
    # (the motor-current law as RHex sec. 4.2 prints it; K_tau = 1 / K_w)
    params = {"stand": 1.0, "phi_o": 0.1, "battery_law": 0.0}
    p = model.param_vector(params)
    settled = lm.simulate(model, rhex_state(z=0.185), "run", params, t_end=10.0)
    x1 = settled.x_final
    amps = sum(abs(leg["tau_hip"]) * 55.37 / 33.0625 for leg in rhex_leg_forces(model, x1, p))
    hours = 20.0 * (2.2 / (amps * 20.0)) ** 1.2  # Peukert: 2.2 Ah at the 20 h rate, exponent 1.2
    assert 1.0 < amps < 10.0
    x_start = dict(zip(STATES, x1))
    empty = lm.simulate(model, x_start, "run", params, t_end=20000.0, record_every=0)
    assert empty.outcome.status == "fell" and empty.outcome.reason == "the battery is empty"
    assert empty.t_final == pytest.approx(x1[idx("charge")] * hours * 3600.0, rel=1e-6)


def yaw_of(x):
    w, a, b, c = np.asarray(x[3:7]) / np.linalg.norm(x[3:7])
    return math.atan2(-2.0 * (a * b - w * c), 1.0 - 2.0 * (a * a + c * c))


def test_turning_in_place_turns_without_translating(model):
    # RHex sec. 3.2: the left legs run the clock backwards.  Running at the
    # same (t_c, phi_s) covers 1.8 m in 5 s from a drop; turning must yaw steadily (the
    # running gait's own yaw drift is below 0.03 rad/s) and stay near home
    gait = {"t_c": 0.4, "t_s": 0.2, "phi_s": 0.2, "phi_o": 0.0}
    run = lm.simulate(model, rhex_state(), "run", gait, t_end=5.0, record_every=0)
    turn = lm.simulate(model, rhex_state(), "run", {**gait, "turn": 1.0}, t_end=5.0)
    assert run.outcome.ok and turn.outcome.ok, (run.outcome, turn.outcome)
    ran = math.hypot(run.x_final[idx("x")], run.x_final[idx("y")])
    moved = math.hypot(turn.x_final[idx("x")], turn.x_final[idx("y")])
    yaw = np.unwrap([yaw_of(r) for r in turn.x])
    assert ran > 1.5
    assert moved < 0.1 * ran
    assert (yaw[-1] - yaw[0]) / 5.0 > 0.1


def leading(eigenvalues, n=5):
    """The n largest in modulus, a conjugate pair in a fixed order (negative imaginary part first)."""
    return sorted(eigenvalues, key=lambda v: (-round(abs(v), 4), v.imag))[:n]


def test_strobe_and_apex_fixed_points_of_the_running_gait_and_their_eigenvalues(model):
    # the gait's stroboscopic map (clock = n t_c), x, y and yaw factored
    # out.  Guess: the state after 3 strides of running from a drop
    # (residual ~5e-3): Newton must do the rest
    gait = {"t_c": 0.5, "t_s": 0.25, "phi_s": 0.8, "phi_o": 0.0}
    rm = lm.ReturnMap(model, "strobe", gait)
    guess, _ = rhex_gait_guess(model, gait, "strobe", strides=3)
    guess = rm.point(guess)
    assert np.max(np.abs(rm(guess) - guess)) > 1e-3
    fp = lm.find_fixed_point(rm, guess)
    assert fp.converged and fp.iterations >= 3, fp
    assert np.max(np.abs(rm(fp.z) - fp.z)) < 5e-10
    assert fp.period == pytest.approx(0.5, abs=1e-9)
    # a forward-running gait: about 0.43 m/s, the stance tripod's toes where
    # the hips put them (legs 3, 1, 5 on the left, right, left)
    z = dict(zip(rm.coords, fp.z))
    assert 0.3 < z["v_fore"] < 0.7 and 0.12 < z["height"] < 0.175
    assert z["toe_x3"] < 0 < z["toe_x1"] and z["toe_x5"] < 0
    # x, y and yaw factored out: the lifted fixed point turned by 2 rad and
    # moved still returns to itself after one period of the full model
    _, x = rm.engine.lift(rm.section_index, fp.z, rm.p, rm.s)
    x = np.array(x[:len(STATES)])
    yaw, shift = 2.0, np.array([0.7, -1.3])
    turn = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    w, a, b, c = x[3:7]
    qz = (math.cos(yaw / 2), math.sin(yaw / 2))
    x[3:7] = (qz[0] * w - qz[1] * c, qz[0] * a - qz[1] * b, qz[0] * b + qz[1] * a, qz[0] * c + qz[1] * w)
    x[10:12] = turn @ x[10:12]
    for leg in range(6):
        x[19 + 2 * leg: 21 + 2 * leg] = turn @ x[19 + 2 * leg: 21 + 2 * leg] + shift
    x[0:2] = shift
    stride = lm.simulate(model, x, "run", gait, section="strobe", crossings=1, record_every=0)
    assert stride.outcome.ok, stride.outcome
    back = rm.engine.reduce(rm.section_index, stride.x_final[:len(STATES)], rm.p, rm.s, rm.dim)
    # to the integration error: the turned run takes other steps (measured 1.4e-8)
    assert np.max(np.abs(back - fp.z)) < 1e-7
    assert np.linalg.norm(stride.x_final[0:2] - shift) > 0.2  # it did run a stride
    # eigenvalues by central differences at two step ladders agree
    st = lm.stability(rm, fp)
    J2, _ = jacobian_fd(rm, fp.z, steps=[3e-6, 1e-6])
    big = leading(st.eigenvalues)
    other = leading(np.linalg.eigvals(J2))
    # the two leading pairs (measured 1.5e-3 and 2.1e-3 apart); the fifth, a
    # real 0.21, moves by 1e-2 between ladders: the map's noise (Newton's
    # residual floor is 1e-10 here) over the smaller step
    assert np.max(np.abs(np.array(big[:4]) - np.array(other[:4]))) < 5e-3
    assert st.verdict == "stable" and 0.2 < abs(big[0]) < 0.6
    # the variational Jacobian (saltation matrices at every event) agrees
    # with the differences on the leading pair to 1e-2 only (measured: moduli
    # 0.3675 against 0.3701, the next pair 0.284 against 0.280): the flow's
    # kinks (the motor line's ends) are not events
    var = leading(lm.stability(rm, fp, method="variational").eigenvalues)
    assert abs(abs(var[0]) - abs(big[0])) < 1e-2 and abs(abs(var[2]) - abs(big[2])) < 1e-2

    # this gait has a flight phase: its apexes are in the air, where the
    # apex section has no stance toes to measure from
    with pytest.raises(lm.ModelError, match="in flight"):
        rhex_gait_guess(model, gait, "apex", strides=6)


@pytest.fixture(scope="module")
def default_apex(model):
    """The apex map at the default gait and its fixed point: two legs of a
    tripod are down at each apex (legs 2 and 4, then their mirror images 1
    and 5), every other apex mirrored, so a return is half a clock period.
    Guess: the last apex of 6 strides from a drop."""
    guess, fixed = rhex_gait_guess(model, {}, "apex", strides=6)
    assert fixed == {"stance": 20.0}
    ra = lm.ReturnMap(model, "apex", {}, fixed)
    guess = ra.point(guess)
    assert np.max(np.abs(ra(guess) - guess)) > 1e-4
    return ra, lm.find_fixed_point(ra, guess)


def test_apex_fixed_point_at_the_defaults_and_its_eigenvalues(model, default_apex):
    ra, fa = default_apex
    assert fa.converged and fa.iterations >= 3, fa
    assert np.max(np.abs(ra(fa.z) - fa.z)) < 5e-10
    assert fa.period == pytest.approx(0.5 * model.param_vector({}).t_c, abs=1e-9)
    apex = dict(zip(ra.coords, fa.z))
    assert apex["toe_x2"] > 0 > apex["toe_x4"]
    assert all(apex[f"toe_x{i}"] == apex[f"toe_y{i}"] == 0.0 for i in (0, 1, 3, 5))
    # stable, with a complex leading pair: its square is the strobe map's
    # (measured there: 0.1109 +- 0.2339 i by differences and variationally)
    fd = leading(lm.stability(ra, fa).eigenvalues)
    assert 0.3 < abs(fd[0]) < 0.7 and abs(fd[0].imag) > 0.05
    assert fd[0] ** 2 == pytest.approx(complex(0.1109, -0.2339), abs=2e-3)


# the clock's branch (slow or fast) is read from the phase flag within a
# tenth of a phase of a switch: with 1e-9 t_c the flow's finite-difference
# stencil straddled the switch just after a phase event, and this map's
# variational eigenvalues were 0.59 and -0.56 (measured) against 0.430 +- 0.272i
def test_apex_variational_eigenvalues_at_the_defaults_match_the_differences(default_apex):
    ra, fa = default_apex
    fd = leading(lm.stability(ra, fa).eigenvalues)
    var = leading(lm.stability(ra, fa, method="variational").eigenvalues)
    assert np.max(np.abs(np.array(fd[:4]) - np.array(var[:4]))) < 5e-3   # measured 1e-4 and 2.3e-3
