"""Robustness measures (issue 29) against independent computations: closed
forms, plain loops over ``simulate`` and ``ReturnMap.step`` written here,
and finite differences of re-solved fixed points."""
from __future__ import annotations

import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.analysis import robustness as rb


# --- basins -----------------------------------------------------------------

def wheel_closed_form(omega, n, gamma, l, g):
    """The rimless wheel's step-to-step map (r = 0): energy from theta0 =
    gamma - alpha to gamma + alpha, the top passed only if omega^2 > 2 g/l
    (1 - cos theta0), then the impact's cos(2 alpha).  None: it rocks back."""
    alpha = math.pi / n
    c = g / l
    theta0, theta1 = gamma - alpha, gamma + alpha
    if omega ** 2 + 2 * c * (math.cos(theta0) - 1.0) <= 0:
        return None
    return math.cos(2 * alpha) * math.sqrt(omega ** 2 + 2 * c * (math.cos(theta0) - math.cos(theta1)))


def test_the_rimless_wheels_basin_is_its_closed_forms():
    rm = lm.ReturnMap("rimless-wheel", "impact")
    p = rm.params
    assert p["r"] == 0.0
    fp = lm.find_fixed_point(rm, [2.5])
    assert fp.converged and fp.iterations > 2
    mu2 = math.cos(2 * math.pi / p["n"]) ** 2
    K = 2 * p["g"] / p["l"] * (math.cos(p["gamma"] - math.pi / p["n"]) - math.cos(p["gamma"] + math.pi / p["n"]))
    assert fp.z[0] == pytest.approx(math.sqrt(mu2 * K / (1 - mu2)), rel=1e-9)
    omegas = np.linspace(0.05, 3.0, 120)
    tol = 1e-6
    b = rb.basin(rm, fp, {"omega": omegas}, max_returns=60, tol=tol)
    omega_min = math.sqrt(2 * p["g"] / p["l"] * (1 - math.cos(p["gamma"] - math.pi / p["n"])))
    mismatched = 0
    for i, w in enumerate(omegas):
        ref_label, ref_returns, v = rb.FAILS, None, w
        for k in range(1, 61):
            v = wheel_closed_form(v, p["n"], p["gamma"], p["l"], p["g"])
            if v is None:
                ref_returns = k
                break
            if abs(v - fp.z[0]) <= tol * max(1.0, fp.z[0]):
                ref_label, ref_returns = rb.CONVERGES, k
                break
        if abs(w - omega_min) < 1e-3:
            continue
        assert b.label[i] == ref_label, (w, b.outcome(i))
        mismatched += int(b.returns[i] != ref_returns)
        assert abs(int(b.returns[i]) - ref_returns) <= 1
    assert mismatched <= 3   # a return count may differ by one where an iterate lands on the tolerance
    conv = omegas[b.label == rb.CONVERGES]
    assert conv.min() > omega_min and (omegas[omegas > omega_min].min() == conv.min())
    assert b.boundary_distance == pytest.approx(fp.z[0] - omegas[omegas < omega_min].max())
    assert "fell" in b.outcome((0,))
    assert b.fraction == pytest.approx(np.mean(omegas > omega_min))


def walker_reference_label(model, z, zstar, gamma, returns, tol):
    """A plain loop over simulate: the state after heelstrike from eq. 2.3
    (phi = 2 theta, phi' = (1 - cos 2 theta) theta'), then each heelstrike's
    (theta, theta') compared with the fixed point."""
    theta, theta_dot = z
    if np.max(np.abs(np.asarray(z) - zstar)) <= tol:
        return rb.CONVERGES, 0
    x0 = {"theta": theta, "theta_dot": theta_dot, "phi": 2 * theta, "phi_dot": (1 - math.cos(2 * theta)) * theta_dot}
    traj = lm.simulate(model, x0, "stance", {"gamma": gamma}, section="heelstrike", crossings=returns, t_end=1e3)
    strikes = [e for e in traj.events if e.name == "heelstrike"]
    for k, e in enumerate(strikes, start=1):
        zk = np.array(e.x_after[:2])
        if np.max(np.abs(zk - zstar)) <= tol:
            return rb.CONVERGES, k
    if len(strikes) < returns:
        return rb.FAILS, len(strikes) + 1
    return rb.UNDECIDED, -1


def test_the_simplest_walkers_basin_matches_a_loop_over_simulate():
    """Schwab & Wisse (2001): the simplest walker's basin is thin; on a
    coarse grid around the stable gait at gamma = 0.009 the classification
    and the returns to converge equal those of plain simulations."""
    rm = lm.ReturnMap("simplest-walker", "heelstrike", params={"gamma": 0.009})
    fp = lm.find_fixed_point(rm, [0.19, -0.19])
    assert fp.converged and fp.iterations > 2
    thetas = fp.z[0] + np.linspace(-0.012, 0.012, 5)
    rates = fp.z[1] + np.linspace(-0.012, 0.012, 5)
    b = rb.basin(rm, fp, {"theta": thetas, "theta_dot": rates}, max_returns=40, tol=1e-6)
    counts = b.counts()
    assert counts["converges"] >= 3 and counts["fails"] >= 3      # both sides of a thin basin on this grid
    for i, th in enumerate(thetas):
        for j, rate in enumerate(rates):
            ref = walker_reference_label("simplest-walker", (th, rate), fp.z, 0.009, 40, 1e-6)
            assert (int(b.label[i, j]), int(b.returns[i, j])) == ref, b.outcome((i, j))


def test_a_basin_finds_another_orbit_where_the_map_has_one():
    """Past the walker's period doubling (gamma about 0.0151 on the
    long-period branch) the period-1 gait is unstable and iterates near it
    settle on the stable period-2 orbit: labelled other, period 2, never
    'converges'; the period-2 orbit's own points are fixed points of the
    twice-iterated map."""
    z = [0.2, -0.2]
    for gamma in np.arange(0.009, 0.01601, 0.0005):   # along the branch from Garcia's stable gait
        rm = lm.ReturnMap("simplest-walker", "heelstrike", params={"gamma": gamma})
        fp = lm.find_fixed_point(rm, z)
        z = fp.z
    assert fp.converged and lm.stability(rm, fp).verdict == "unstable"
    b = rb.basin(rm, fp, {"theta": fp.z[0] + np.array([-1e-3, 1e-3]), "theta_dot": fp.z[1] + np.array([-1e-3, 1e-3])},
                 max_returns=400, tol=1e-7)
    other = b.label == rb.OTHER_ORBIT
    assert other.any() and not (b.label == rb.CONVERGES).any()
    assert set(b.period[other].tolist()) == {2}
    i, j = np.argwhere(other)[0]
    it = rm.iterate([b.axes[0][i], b.axes[1][j]], int(b.returns[i, j]) + 2)
    assert np.max(np.abs(it.z[-1] - it.z[-3])) < 1e-6 < np.max(np.abs(it.z[-1] - it.z[-2]))


def test_basin_input_errors_name_the_argument():
    rm = lm.ReturnMap("rimless-wheel", "impact")
    with pytest.raises(lm.ModelError, match="coordinate 'theta'"):
        rb.basin(rm, [1.1], {"theta": [1, 2]})
    with pytest.raises(lm.ModelError, match="increasing"):
        rb.basin(rm, [1.1], {"omega": [2, 1]})
    with pytest.raises(lm.ModelError, match="max_returns"):
        rb.basin(rm, [1.1], {"omega": [1, 2]}, max_returns=0)


# --- viability ---------------------------------------------------------------

def test_the_slips_viability_kernel_matches_a_brute_force_loop():
    """Seyfarth's SLIP at its default energy, apex height x touchdown angle:
    the kernel from a plain loop of ReturnMap.step calls and a kernel by
    repeated elimination written here."""
    rm = lm.ReturnMap("slip", "apex", t_max=5.0)
    ys = np.linspace(0.8, 1.3, 14)
    alphas = np.linspace(60.0, 76.0, 9)
    v = rb.viability(rm, {"y": ys}, "alpha", alphas)
    nxt = np.full((len(ys), len(alphas)), rb.FAILS_AT_ONCE)
    for j, a in enumerate(alphas):
        m = lm.ReturnMap("slip", "apex", params={"alpha": a}, t_max=5.0)
        for i, y in enumerate(ys):
            try:
                res = m.step([y])
            except lm.ModelError:   # no apex at this height for this angle: the leg is in the ground
                continue
            if res.outcome.ok:
                y1 = res.z[0]
                k = int(np.argmin(np.abs(ys - y1)))
                half = (ys[1] - ys[0]) / 2
                nxt[i, j] = k if ys[0] - half <= y1 <= ys[-1] + half else rb.LEAVES_GRID
    assert np.array_equal(v.next_index, nxt)
    assert (nxt == rb.FAILS_AT_ONCE).any() and (nxt == rb.LEAVES_GRID).any() and (nxt >= 0).any()
    alive = set(range(len(ys)))
    changed = True
    while changed:
        keep = {i for i in alive if any(nxt[i, j] in alive for j in range(len(alphas)))}
        changed, alive = keep != alive, keep
    assert set(np.flatnonzero(v.kernel).tolist()) == alive
    assert 0 < len(alive) < len(ys)           # some states fall whatever the angle, some never need to
    for i in range(len(ys)):
        share = sum(nxt[i, j] in alive for j in range(len(alphas))) / len(alphas) if i in alive else 0.0
        assert v.measure[i] == pytest.approx(share)


# --- the gait sensitivity norm --------------------------------------------------

def test_the_gait_sensitivity_norm_of_a_scalar_map_is_its_closed_form():
    a, b, c, d = 0.6, 1.5, -2.0, 0.25
    norm, per = rb.gait_sensitivity_norm([[a]], [b], [[c]], [d])
    assert norm == pytest.approx(math.sqrt(d ** 2 + c ** 2 * b ** 2 / (1 - a ** 2)), rel=1e-12)


def test_the_gait_sensitivity_norm_of_a_linear_system_sums_its_impulse_response():
    A = np.array([[0.5, 0.4], [-0.3, 0.2]])
    B = np.array([1.0, -0.5])
    C = np.array([[1.0, 0.0], [0.3, 2.0]])
    D = np.array([0.1, 0.0])
    norm, per = rb.gait_sensitivity_norm(A, B, C, D)
    e, dz = [], np.zeros(2)
    for k in range(400):
        e.append(C @ dz + D * (k == 0))
        dz = A @ dz + B * (k == 0)
    e = np.array(e)
    assert norm == pytest.approx(math.sqrt(np.sum(e ** 2)), rel=1e-12)
    assert per == pytest.approx(np.sqrt(np.sum(e ** 2, axis=0)), rel=1e-12)
    with pytest.raises(lm.ModelError, match="stable"):
        rb.gait_sensitivity_norm([[1.2]], [1.0], [[1.0]], [0.0])


def test_the_walkers_gait_sensitivity_equals_its_nonlinear_response():
    """A slope step for one step on the simplest walker: the linear norm
    equals the nonlinear response (step times and theta, from iterating the
    map after one step at gamma + delta) divided by delta."""
    rm = lm.ReturnMap("simplest-walker", "heelstrike", params={"gamma": 0.009})
    fp = lm.find_fixed_point(rm, [0.2, -0.2])
    gs = rb.gait_sensitivity(rm, fp, "gamma", ["period", "theta"])
    delta = 1e-6
    bumped = rm.with_params(gamma=0.009 + delta).step(fp.z)
    e = [[bumped.period - fp.period, bumped.z[0] - fp.z[0]]]
    z = bumped.z
    for _ in range(200):
        r = rm.step(z)
        e.append([r.period - fp.period, r.z[0] - fp.z[0]])
        z = r.z
    nonlinear = math.sqrt(np.sum(np.square(e))) / delta
    assert gs.norm == pytest.approx(nonlinear, rel=2e-3)
    assert gs.response(201) == pytest.approx(np.array(e) / delta, rel=5e-3, abs=1e-3 * gs.norm)


# --- eigenvalue gradients -----------------------------------------------------

def eigenvalues_at(rm, guess, **params):
    m = rm.with_params(**params)
    fp = lm.find_fixed_point(m, guess)
    assert fp.converged
    return np.sort_complex(np.linalg.eigvals(lm.jacobian_variational(m, fp.z)))


@pytest.mark.parametrize("model, section, guess, params, names", [
    ("slip", "apex", [0.97], {}, ["k", "alpha"]),
    ("simplest-walker", "heelstrike", [0.2, -0.2], {"gamma": 0.009}, ["gamma"]),
    ("rimless-wheel", "impact", [1.0], {}, ["n"]),
])
def test_eigenvalue_gradients_equal_finite_differences_of_resolved_fixed_points(model, section, guess, params, names):
    rm = lm.ReturnMap(model, section, params=params)
    fp = lm.find_fixed_point(rm, guess)
    g = rb.eigenvalue_gradients(rm, fp, names)
    lam = np.sort_complex(g.eigenvalues)
    order = [int(np.argmin(np.abs(g.eigenvalues - li))) for li in lam]
    for j, name in enumerate(names):
        p0 = rm.params[name]
        h = 1e-4 * max(1.0, abs(p0))
        fd = (eigenvalues_at(rm, fp.z, **{name: p0 + h}) - eigenvalues_at(rm, fp.z, **{name: p0 - h})) / (2 * h)
        scale = max(1e-3, float(np.max(np.abs(fd))))
        assert np.max(np.abs(g.gradients[order, j] - fd)) <= 2e-3 * scale, (name, g.gradients[order, j], fd)
        assert np.max(np.abs(fd)) > 0    # the parameter moves the eigenvalues: the check has something to check


def test_the_rimless_wheels_eigenvalue_and_its_gradient_are_closed_forms():
    """The derivative of the closed-form map at its fixed point is
    lambda = mu^2 = cos^2(2 pi / n): independent of the slope and the spoke
    length, so d lambda / d gamma = 0 and d lambda / d n = 4 pi sin(2 pi/n)
    cos(2 pi/n) / n^2."""
    rm = lm.ReturnMap("rimless-wheel", "impact")
    fp = lm.find_fixed_point(rm, [1.0])
    n = rm.params["n"]
    g = rb.eigenvalue_gradients(rm, fp, ["gamma", "n"])
    assert g.eigenvalues[0].real == pytest.approx(math.cos(2 * math.pi / n) ** 2, rel=1e-8)
    assert abs(g.gradients[0, 0]) < 1e-5     # zero, to the integration error over the step
    exact = 4 * math.pi * math.sin(2 * math.pi / n) * math.cos(2 * math.pi / n) / n ** 2
    assert g.gradients[0, 1].real == pytest.approx(exact, rel=1e-5)
    assert g.dz_dp[0, 0] > 0          # a steeper slope: a faster gait


def test_optimising_the_slips_eigenvalue_reaches_the_best_angle_of_a_scan():
    """Seyfarth's SLIP: from the unstable gait at alpha = 69 deg (lambda about
    -1.2) L-BFGS-B on the eigenvalue gradients reaches the near-deadbeat
    angle (lambda crosses 0 near 67.75 deg), as low as a fine scan."""
    rm = lm.ReturnMap("slip", "apex", params={"alpha": 69.0}, t_max=5.0)
    fp = lm.find_fixed_point(rm, [0.97])
    assert fp.converged
    start = abs(lm.stability(rm, fp).eigenvalues[0])
    assert start > 1
    opt = rb.optimise_eigenvalues(rm, fp, {"alpha": (66.8, 70.0)}, target=1e-3)
    scan, z = [], fp.z
    for a in np.linspace(69.0, 66.8, 45):
        m = rm.with_params(alpha=a)
        f = lm.find_fixed_point(m, z)
        assert f.converged
        z = f.z
        scan.append(abs(lm.stability(m, f).eigenvalues[0]))
    assert opt.start_max_modulus == pytest.approx(start, rel=1e-6)
    assert opt.max_modulus <= min(scan) + 1e-3
    assert 67.0 < opt.params["alpha"] < 68.5
    assert opt.converged and opt.evaluations < 20
    assert opt.history[0] == opt.start_max_modulus and opt.history[-1] == opt.max_modulus <= 1e-3


def test_the_optimiser_backs_off_from_a_trial_point_without_a_gait(monkeypatch):
    """The SLIP problem of test_robustness, with the second evaluation's
    fixed point made to fail: the search backs off and still reaches the
    target, and says how many trial points had no gait."""
    rm = lm.ReturnMap("slip", "apex", params={"alpha": 69.0}, t_max=5.0)
    fp = lm.find_fixed_point(rm, [0.97])
    found = rb.find_fixed_point
    calls = {"n": 0}

    def second_fails(m, z):
        calls["n"] += 1
        res = found(m, z)
        if calls["n"] in (2, 3):      # both of its guesses: the last fixed point, then the start
            return type(res)(**{**res.__dict__, "converged": False, "message": "made to fail"})
        return res

    monkeypatch.setattr(rb, "find_fixed_point", second_fails)
    opt = rb.optimise_eigenvalues(rm, fp, {"alpha": (66.8, 70.0)}, target=1e-3)
    assert calls["n"] > 3
    assert opt.converged and opt.max_modulus <= 1e-3 and 67.0 < opt.params["alpha"] < 68.5
    assert "1 trial points had no fixed point" in opt.message
    assert len(opt.history) == opt.evaluations - 1      # the failed point has no value of its own


# --- the command line ---------------------------------------------------------

def test_the_basin_and_viability_commands_report_what_the_api_computes(tmp_path):
    import json

    from click.testing import CliRunner

    from locomotor.cli import main

    runner = CliRunner()
    res = runner.invoke(main, ["basin", "rimless-wheel", "--grid", "omega=0.05:3:60", "--returns", "60",
                               "--plot", str(tmp_path / "b.png"), "--plot-returns", str(tmp_path / "r.svg"), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    rm = lm.ReturnMap("rimless-wheel", "impact")
    b = rb.basin(rm, lm.find_fixed_point(rm, rm.default_guess()), {"omega": np.linspace(0.05, 3, 60)}, max_returns=60)
    assert out["counts"] == b.counts() and out["fraction"] == b.fraction
    assert out["boundary_distance"] == pytest.approx(b.boundary_distance)
    assert (tmp_path / "b.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "r.svg").read_text().lstrip().startswith("<?xml")
    res = runner.invoke(main, ["viability", "slip", "--grid", "y=0.8:1.3:14", "--action", "alpha=60:76:9",
                               "--t-max", "5", "--plot", str(tmp_path / "v.png"), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    v = rb.viability(lm.ReturnMap("slip", "apex", t_max=5.0), {"y": np.linspace(0.8, 1.3, 14)}, "alpha",
                     np.linspace(60, 76, 9))
    assert out["kernel_states"] == int(v.kernel.sum()) and out["states"] == 14
    assert (tmp_path / "v.png").stat().st_size > 1000
    res = runner.invoke(main, ["basin", "slip", "--grid", "y=1:2:3", "--guess", "y=3.0"])
    assert res.exit_code == 2 and "apex height" in res.stderr
