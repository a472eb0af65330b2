"""The models of the foundation against closed forms, physics and papers."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.models.rimless_wheel import closed_form_fixed_point
from locomotor.models.slip import energy


def test_slip_energy_conserved_over_100_strides():
    traj = lm.simulate("slip", section="apex", crossings=100)
    assert traj.outcome.ok and traj.crossings == 100
    params = traj.model.params_dict(traj.params)
    e0 = energy(traj.x[0], params, "flight")
    worst = 0.0
    for i in range(len(traj.t)):
        mode = traj.mode_names[int(traj.mode[i])]
        worst = max(worst, abs(energy(traj.x[i], params, mode) - e0) / e0)
    assert worst < 1e-9


def test_slip_foot_fixed_in_stance_and_dimension_change():
    traj = lm.simulate("slip", section="apex", crossings=2)
    stance = traj.mode == traj.mode_names.index("stance")
    xf = traj.x[stance, 4]
    td = traj.events_named("touchdown")
    assert len(td) == 2 and len(td[0].x_after) == 5 and len(traj.events_named("liftoff")[0].x_after) == 4
    for e in td:
        assert abs(e.x_after[4] - (e.x_before[0] + math.cos(math.radians(68.0)))) < 1e-10
    assert len(np.unique(np.round(xf, 12))) == 2


@pytest.mark.parametrize("n,gamma,r", [(8, 0.08, 0.0), (6, 0.2, 0.3), (12, 0.05, 0.5)])
def test_rimless_wheel_fixed_point_and_eigenvalue_closed_forms(n, gamma, r):
    rm = lm.ReturnMap("rimless-wheel", params={"n": n, "gamma": gamma, "r": r}, rtol=1e-12, atol=1e-12)
    omega, lam = closed_form_fixed_point(rm.params)
    fp = lm.find_fixed_point(rm, [omega * 1.3])
    assert fp.converged
    assert abs(fp.z[0] - omega) < 1e-10
    s = lm.stability(rm, fp.z, method="variational")
    assert abs(s.eigenvalues[0] - lam) < 1e-10
    assert s.verdict == "stable"


def test_rimless_wheel_that_stops_is_an_outcome():
    rm = lm.ReturnMap("rimless-wheel", params={"gamma": 0.01})
    assert rm.step([0.05]).outcome.status == "fell"
    fp = lm.find_fixed_point(rm, [0.05])
    assert not fp.converged and "fell" in fp.message


def test_simplest_walker_stable_gait_and_period_doubling():
    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})
    fp = lm.find_fixed_point(rm, [0.2, -0.2])
    assert fp.converged
    # Garcia et al. (1998): theta = 0.20031, theta' = -0.19983 at gamma = 0.009
    np.testing.assert_allclose(fp.z, [0.20031, -0.19983], atol=1e-5)
    assert lm.stability(rm, fp.z).verdict == "stable"
    with pytest.warns(DeprecationWarning, match="use locomotor.continuation"):
        branch = lm.continue_fixed_points(rm, "gamma", np.linspace(0.009, 0.0152, 11), fp.z)
    assert branch.message == "completed", branch.message
    low = dict(zip(branch.values, branch.stabilities))
    min_real = {v: float(np.min(s.eigenvalues.real)) for v, s in low.items()}
    at_0150 = lm.stability(rm.with_params(gamma=0.0150),
                           lm.find_fixed_point(rm.with_params(gamma=0.0150), branch.points[-2]).z)
    assert np.min(at_0150.eigenvalues.real) > -1.0 and abs(at_0150.eigenvalues).max() < 1.0
    assert min_real[branch.values[-1]] < -1.0   # gamma = 0.0152: period doubling has happened
    assert np.all(np.isreal(low[branch.values[-1]].eigenvalues))


def _garcia_reference_map(z, gamma):
    """The simplest walker's heelstrike-to-heelstrike map written afresh with
    scipy's solve_ivp (Garcia et al. 1998, eq. 2.1-2.3 of Dilmac-thesis):
    the first crossing of phi = 2 theta with phi - 2 theta increasing and
    theta < 0, then the leg swap."""
    from scipy.integrate import solve_ivp

    def flow(t, x):
        th, thd, ph, phd = x
        return [thd, math.sin(th - gamma), phd,
                math.sin(ph) * (thd * thd - math.cos(th - gamma)) + math.sin(th - gamma)]

    def gap(t, x):
        return x[2] - 2.0 * x[0]

    gap.direction = 1
    x0 = [z[0], z[1], 2.0 * z[0], (1.0 - math.cos(2.0 * z[0])) * z[1]]
    sol = solve_ivp(flow, (0.0, 8.0), x0, method="DOP853", rtol=1e-12, atol=1e-12, events=gap)
    hits = [(t, x) for t, x in zip(sol.t_events[0], sol.y_events[0]) if x[0] < 0.0]
    t, x = hits[0]
    return np.array([-x[0], math.cos(2.0 * x[0]) * x[1]]), t


# Garcia, Chatterjee, Ruina & Coleman (1998) at gamma = 0.009: the long- and
# short-period gaits, theta* and theta_dot* just after heelstrike, the step
# time and the eigenvalues of the reduced map (the paper's 4x4 Jacobian has
# these two and two zeros).  Long period: the paper's 15-digit fixed point
# (the model's x0).  Short period, step times and eigenvalues: the scipy
# reference above (fsolve on it, central differences), which agrees with the
# paper to the digits we know of it (short gait 0.19394, -0.20387; long-period
# eigenvalues with real part -0.19, |lambda| 0.59; short period unstable).
GARCIA_GAITS = {
    "long": ((0.200310900544287, -0.199832473004977), 3.88246, [-0.19010 + 0.55760j, -0.19010 - 0.55760j]),
    "short": ((0.193937369810, -0.203866927442), 3.09611, [4.00386, 0.45959]),
}


@pytest.mark.parametrize("gait", list(GARCIA_GAITS))
def test_simplest_walker_finds_both_garcia_gaits(gait):
    z_paper, period_ref, eig_ref = GARCIA_GAITS[gait]
    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009}, rtol=1e-12, atol=1e-12)
    guess = np.array(z_paper) + [1e-3, -1e-3]
    fp = lm.find_fixed_point(rm, guess)
    assert fp.converged and fp.iterations >= 2, fp.message
    np.testing.assert_allclose(fp.z, z_paper, rtol=0, atol=1e-9)
    assert abs(fp.period - period_ref) < 1e-5
    # the independent map returns the engine's fixed point to itself
    z_ref, t_ref = _garcia_reference_map(fp.z, 0.009)
    np.testing.assert_allclose(z_ref, fp.z, rtol=0, atol=1e-9)
    assert abs(t_ref - fp.period) < 1e-8
    for method in ("fd", "variational"):
        eig = lm.stability(rm, fp.z, method=method).eigenvalues
        eig = sorted(eig, key=lambda e: (-abs(e), e.imag))
        np.testing.assert_allclose(eig, sorted(eig_ref, key=lambda e: (-abs(e), e.imag)), rtol=0, atol=2e-5)
    verdict = lm.stability(rm, fp.z).verdict
    assert verdict == ("stable" if gait == "long" else "unstable")


JACOBIAN_CASES = [
    ("slip", "apex", None, [0.94]),
    ("slip", "apex-state", None, [0.96, 5.0]),
    ("simplest-walker", "heelstrike", None, [0.2003, -0.1998]),
    ("rimless-wheel", "impact", {"r": 0.2}, [1.1]),
]


@pytest.mark.parametrize("name,section,params,z", JACOBIAN_CASES, ids=[c[0] + ":" + c[1] for c in JACOBIAN_CASES])
def test_finite_difference_and_variational_jacobians_agree(name, section, params, z):
    rm = lm.ReturnMap(name, section, params)
    J_fd, err = lm.jacobian_fd(rm, z)
    J_var = lm.jacobian_variational(rm, z)
    assert err < 1e-6
    np.testing.assert_allclose(J_var, J_fd, atol=1e-6, rtol=0)


def test_bouncing_ball_example(ball):
    rm = lm.ReturnMap(ball)
    np.testing.assert_allclose(rm([3.0]), [2.4], rtol=1e-12)
    np.testing.assert_allclose(lm.jacobian_variational(rm, [3.0]), [[0.8]], atol=1e-9)


def test_slip_seyfarth_flagship_numbers():
    from locomotor.reproduce import slip_seyfarth

    r = slip_seyfarth()
    assert r["verdict"] == "stable"
    assert abs(r["eigenvalues"][0][0] - r["eigenvalues_variational"][0][0]) < 1e-6
    y, v = r["fixed_point"]["apex_height_m"], r["fixed_point"]["apex_speed_m_s"]
    assert r["iterations"] >= 2 and abs(y - 1.0) > 0.05
    # an independent stride (scipy solve_ivp, SLIP written afresh) returns the apex
    y_next, t_stride = _scipy_slip_stride(y, v)
    assert abs(y_next - y) < 1e-8
    assert abs(t_stride - r["period_s"]) < 1e-8
    assert abs(r["iterates_m"][-1] - y) < 1e-6


def _scipy_slip_stride(y0, vx0, m=80.0, k=20000.0, l0=1.0, alpha_deg=68.0, g=9.81):
    """Apex to apex: ballistic fall to y = l0 sin(alpha), stance on the spring
    from a foot l0 cos(alpha) ahead, liftoff at l = l0, rise to vy = 0."""
    from scipy.integrate import solve_ivp

    y_td = l0 * math.sin(math.radians(alpha_deg))
    t_fall = math.sqrt(2.0 * (y0 - y_td) / g)
    x, y, vx, vy = vx0 * t_fall, y_td, vx0, -g * t_fall
    xf = x + l0 * math.cos(math.radians(alpha_deg))

    def stance(t, s):
        dxs, ys = s[0] - xf, s[1]
        leg = math.hypot(dxs, ys)
        f = k * (l0 - leg) / (m * leg)
        return [s[2], s[3], f * dxs, f * ys - g]

    def liftoff(t, s):
        return math.hypot(s[0] - xf, s[1]) - l0

    liftoff.terminal, liftoff.direction = True, 1
    sol = solve_ivp(stance, (0.0, 2.0), [x, y, vx, vy], method="DOP853", rtol=1e-12, atol=1e-12,
                    events=liftoff, first_step=1e-6)
    t_stance = sol.t_events[0][0]
    _, y1, _, vy1 = sol.y_events[0][0]
    return y1 + vy1 * vy1 / (2.0 * g), t_fall + t_stance + vy1 / g


def test_dense_sampling_and_dataframe():
    traj = lm.simulate("slip", {"x": 0.0, "y": 1.0, "vx": 5.0, "vy": 0.0}, t_end=0.1)
    ts = np.linspace(0.0, 0.1, 7)
    xs, modes = traj.sample(ts)
    np.testing.assert_allclose(xs[:, 1], 1.0 - 0.5 * 9.81 * ts ** 2, atol=1e-13)
    np.testing.assert_allclose(xs[:, 0], 5.0 * ts, atol=1e-13)
    full = lm.simulate("slip", section="apex", crossings=1)
    df = full.to_dataframe()
    assert df.index.name == "t" and list(df.columns) == ["mode", "x", "y", "vx", "vy", "xf"]
    np.testing.assert_array_equal(df.index.values, full.t)
    assert set(df["mode"]) == {"flight", "stance"}
    assert list(full.events_dataframe()["event"]) == [e.name for e in full.events]
    # sampling inside stance reruns the engine from the last sample
    mid = 0.5 * (full.events_named("touchdown")[0].t + full.events_named("liftoff")[0].t)
    xs, modes = full.sample([mid])
    assert full.mode_names[modes[0]] == "stance" and 0.8 < xs[0, 1] < 0.93


def test_sample_keeps_the_options_of_the_run(oscillator):
    traj = lm.simulate(oscillator, t_end=3.0, method="rk4", h=0.1)
    assert traj.opts.method == "rk4" and traj.opts.h == 0.1
    steps = np.diff(traj.t)
    i = int(np.argmax(steps))          # a whole step, no event inside
    # just before the end of that step the rerun from sample i is the run's
    # own step (shortened by 1e-12); a default DOP853 rerun is not
    tq = traj.t[i + 1] - 1e-12
    xs, _ = traj.sample([tq])
    np.testing.assert_allclose(xs[0, :2], traj.x[i + 1, :2], rtol=0, atol=1e-10)
    tight, _ = traj.sample([tq], opts=lm.SolverOptions())
    assert np.max(np.abs(tight[0, :2] - traj.x[i + 1, :2])) > 1e-8
    # mid-step: one classical RK4 step of half the length from sample i
    x, half = traj.x[i, :2], 0.5 * steps[i]

    def f(y):
        return np.array([y[1], -y[0]])

    k1 = f(x)
    k2 = f(x + 0.5 * half * k1)
    k3 = f(x + 0.5 * half * k2)
    k4 = f(x + half * k3)
    by_hand = x + half / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    xs, _ = traj.sample([traj.t[i] + half])
    np.testing.assert_allclose(xs[0, :2], by_hand, rtol=0, atol=1e-14)


def test_bad_inputs_raise_model_errors():
    with pytest.raises(lm.ModelError, match="out of range; allowed"):
        lm.ReturnMap("slip", params={"alpha": 95.0})
    with pytest.raises(lm.ModelError, match="apex height"):
        lm.ReturnMap("slip")([0.5])
    with pytest.raises(lm.ModelError, match="has 1 coordinates"):
        lm.ReturnMap("slip")([0.95, 5.0])
    with pytest.raises(lm.ModelError, match="must be finite"):
        lm.simulate("slip", [0.0, float("nan"), 5.0, 0.0])
    with pytest.raises(lm.ModelError, match="unknown state"):
        lm.simulate("slip", {"x": 0, "y": 1, "vx": 5, "vy": 0, "z": 1})
    with pytest.raises(lm.ModelError, match="method"):
        lm.simulate("slip", method="euler")
    with pytest.raises(lm.ModelError, match="rtol"):
        lm.simulate("slip", rtol=-1.0)
    with pytest.raises(lm.ModelError, match="preset"):
        lm.simulate("slip", preset="nope")


def test_dimensional_slip_recirculation_is_akh_fig2_in_units():
    """slip(policy="recirculation") in SI units at the Fig. 2 point k = 1
    (gamma = 13, E-bar = 2.1, alpha_A = pi, omega-bar = 14) has the fixed
    point of the dimensionless slip-akh, scaled, and det DR = 1 (eq. 17)."""
    from locomotor.models.slip import slip

    m, L0, g = 80.0, 1.3, 9.81
    params = dict(m=m, L0=L0, g=g, k=13.0 * m * g / L0, k_rec=1.0, l_rec=0.0, alpha_A=math.pi,
                  omega=14.0 * math.sqrt(g / L0))
    rm = lm.ReturnMap(slip(policy="recirculation"), "liftoff", params, {"E": 2.1 * m * g * L0},
                      rtol=1e-12, atol=1e-12)
    scale = np.array([L0, math.sqrt(g * L0)])
    fp = lm.find_fixed_point(rm, np.array([0.8772, 0.0764]) * scale)
    assert fp.converged
    np.testing.assert_allclose(fp.z / scale, [0.877159505266, 0.076422472440], atol=1e-9)
    st = lm.stability(rm, fp.z, method="variational")
    assert abs(st.det - 1.0) < 1e-7 and np.all(np.abs(st.eigenvalues.imag) > 0.1)


def test_dimensional_slip_retraction_policy():
    from locomotor.models.slip import slip

    model = slip(policy="retraction")
    rm = lm.ReturnMap(model, "apex")
    fp = lm.find_fixed_point(rm, [0.96])
    assert fp.converged and fp.iterations >= 2
    assert abs(fp.z[0] - 0.96) > 0.01
    # another integrator (Dormand-Prince 5(4)) runs the lifted point back to its apex height
    mode, x0 = rm.lift(fp.z)
    run = lm.simulate(model, x0, mode, section="apex", crossings=1, method="dopri5", rtol=1e-12, atol=1e-12)
    assert run.outcome.ok and abs(run.events_named("apex")[0].x_before[1] - fp.z[0]) < 1e-9
    st = lm.stability(rm, fp.z)
    assert st.verdict == "stable"
    np.testing.assert_allclose(lm.jacobian_variational(rm, fp.z), st.jacobian, atol=1e-6)


def test_physics_tests_run_on_the_path_they_name(engine_path):
    from locomotor.engine import engine_for

    # table 9: which modes run their own compiled stages (none on the generic path)
    own = engine_for(lm.get_model("slip")).tables.own_code.tolist()
    assert own == ([1, 1] if engine_path == "default" else [0, 0])
