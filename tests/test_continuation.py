"""Pseudo-arclength continuation, bifurcation detection and location, branch
switching and two-parameter continuation, checked against published values,
closed forms and independent methods (bisection on the eigenvalues of
``lm.stability``, a double root of R(y) - y)."""
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.optimize import brentq, minimize_scalar

import locomotor as lm
from locomotor.analysis import closed_forms as cf
from locomotor.cli import main
from locomotor.models.rimless_wheel import closed_form_fixed_point
from strict_json import strict_json


@pytest.fixture(scope="module")
def walker():
    """The simplest walker's long-period gait from gamma = 0.009 to 0.0155."""
    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})
    return rm, lm.continuation(rm, "gamma", 0.009, 0.0155, [0.2, -0.2])


@pytest.fixture(scope="module")
def slip_band():
    """Seyfarth's SLIP (k = 20 kN/m, the apex energy of 1 m at 5 m/s), both
    ways from the 68 deg gait."""
    rm = lm.ReturnMap("slip")
    return rm, lm.continuation(rm, "alpha", 64.0, 72.0, [0.94], at=68.0, directions="both")


# ---------------------------------------------------------------- the simplest walker (Garcia et al. 1998)
def test_simplest_walker_period_doubling_at_garcias_slope(walker):
    rm, res = walker
    assert not res.failures and res.params[0] == 0.009 and res.params[-1] == 0.0155   # range ends hit exactly
    assert np.all(np.diff(res.params) > 0)
    pds = res.special("period-doubling")
    assert len(pds) == 1 and pds[0].located
    pd = pds[0]
    # Garcia, Chatterjee, Ruina & Coleman, "The simplest walking model: stability,
    # complexity, and scaling", J. Biomech. Eng. 120 (1998): the stable period-one
    # (long-period) gait loses stability by period doubling at gamma ~ 0.0151
    assert round(pd.param, 4) == 0.0151
    assert np.min(np.abs(pd.eigenvalues + 1.0)) < 1e-7
    # second method: bisection on the eigenvalues of lm.stability (jacobian_fd's step ladder)
    gamma_bis, _ = lm.locate_crossing(rm, "gamma", 0.0150, 0.0152, pd.z, lambda s: s.max_modulus - 1.0,
                                      xtol=1e-10)
    assert abs(pd.param - gamma_bis) < 1e-8            # the issue asks for 1e-6
    before = [p for p in res.points if p.param < pd.param]
    after = [p for p in res.points if p.param > pd.param]
    assert all(p.stable for p in before) and not any(p.stable for p in after)
    # the eigenvector of -1 is one of DR (from an independent Jacobian)
    J = lm.stability(rm.with_params(gamma=pd.param), pd.z).jacobian
    assert np.allclose(J @ pd.eigenvector, -pd.eigenvector, atol=1e-5)


def test_simplest_walker_complex_pair_becomes_real(walker):
    rm, res = walker
    (cr,) = res.special("complex-real")
    assert 0.01334 < cr.param < 0.01396          # complex at 0.01334, real at 0.01396
    assert abs(cr.eigenvalues[0] - cr.eigenvalues[1]) < 1e-3     # a double eigenvalue (sqrt-sensitive)

    def discriminant(s):
        J = s.jacobian
        return np.trace(J) ** 2 - 4 * np.linalg.det(J)

    g_bis, _ = lm.locate_crossing(rm, "gamma", 0.01334, 0.01396, cr.z, discriminant, xtol=1e-10)
    assert abs(cr.param - g_bis) < 1e-6


def test_period_two_branch_from_switching_and_the_cascade(walker):
    rm, res = walker
    two = lm.switch_at_period_doubling(res, stop=0.0185)
    assert two.period == 2 and not two.failures and len(two.points) > 4
    assert two.params[-1] == 0.0185
    assert two.params[0] > res.special("period-doubling")[0].param     # supercritical: born past the doubling
    R = lambda g: rm.with_params(gamma=g)                                     # noqa: E731
    for p in (two.points[0], two.points[len(two.points) // 2]):
        z1 = R(p.param)(p.z)
        assert np.max(np.abs(z1 - p.z)) > 1e-4                 # not a fixed point of R ...
        assert np.max(np.abs(R(p.param)(z1) - p.z)) < 1e-9     # ... but of R o R
    # just past the doubling the period-2 gait is stable (Garcia et al. 1998, their Fig. 5)
    assert two.points[1].stable
    # the same orbit from find_fixed_point and stability on iterated_map
    mid = two.points[len(two.points) // 2]
    r2 = lm.iterated_map(rm.with_params(gamma=mid.param), 2)
    fp = lm.find_fixed_point(r2, mid.z + [2e-3, -2e-3])
    assert fp.converged and fp.iterations > 1 and np.allclose(fp.z, mid.z, atol=1e-9)
    ev = np.sort_complex(lm.stability(r2, fp.z).eigenvalues)
    assert np.allclose(ev, np.sort_complex(mid.eigenvalues), atol=1e-5)
    # the period-2 branch doubles in turn: a period-4 orbit
    (pd2,) = two.special("period-doubling")
    assert pd2.param > two.params[0]
    four = lm.switch_at_period_doubling(two, pd2, stop=0.0185, max_points=6)
    assert four.period == 4 and four.points
    p = four.points[0]
    z2 = lm.iterated_map(R(p.param), 2)(p.z)
    assert np.max(np.abs(z2 - p.z)) > 1e-4
    assert np.max(np.abs(lm.iterated_map(R(p.param), 2)(z2) - p.z)) < 1e-9


# ---------------------------------------------------------------- AKH-factored Fig. 2: Neimark-Sacker at k = 1
def test_recirculation_slip_neimark_sacker_at_k_one():
    # slip-akh's default policy is the leg recirculation of AKH-factored eq. 15 (l = 0,
    # alpha_A = pi, omega = 14, gamma = 13), at E-bar = 2.1 on the liftoff section
    rm = lm.ReturnMap("slip-akh", "liftoff", {"k": 0.5, "gamma": 13.0, "l": 0.0, "alpha_A": math.pi,
                                             "omega": 14.0}, {"E": 2.1}, rtol=1e-12, atol=1e-12)
    res = lm.continuation(rm, "k", 0.5, 2.0, [0.87, 0.09])
    assert not res.failures and res.params[-1] == 2.0
    (ns,) = res.special("neimark-sacker")
    assert not res.special("period-doubling") and not res.special("fold")
    # eq. 17: det DR = 1 - zdot0 (1 - k) / (zdot0 + omega sqrt(1 - z0^2)) is 1 only at k = 1,
    # and det = |lambda|^2 for the complex pair
    assert abs(ns.param - 1.0) < 5e-7
    assert np.all(np.abs(ns.eigenvalues.imag) > 0.1) and np.allclose(np.abs(ns.eigenvalues), 1.0, atol=1e-9)
    assert ns.as_dict(res.coords)["angle"] > 0
    for p in res.points:
        det17 = cf.flight_det_eq17(p.z[0], p.z[1], p.param, 14.0)
        assert abs(np.prod(p.eigenvalues).real - det17) < 1e-6
        assert np.all(np.abs(p.eigenvalues.imag) > 0)                 # spirals throughout (Fig. 2)
        if p.param < 1 - 1e-6:
            assert p.stable
        elif p.param > 1 + 1e-6:
            assert p.verdict == "unstable"


# ---------------------------------------------------------------- the rimless wheel: closed form along the branch
def test_rimless_wheel_branch_matches_its_closed_form():
    rm = lm.ReturnMap("rimless-wheel")
    omega0, _ = closed_form_fixed_point(dict(rm.params, gamma=0.1))
    res = lm.continuation(rm, "gamma", 0.1, 0.4, [1.3 * omega0])
    assert not res.failures and res.params[0] == 0.1 and res.params[-1] == 0.4
    assert len(res.points) > 8 and not res.special_points
    for p in res.points:
        omega, lam = closed_form_fixed_point(dict(rm.params, gamma=p.param))
        assert abs(p.z[0] - omega) < 1e-8
        assert abs(p.eigenvalues[0].real - lam) < 1e-6 and p.stable


def test_a_start_that_fails_is_recorded_not_raised():
    res = lm.continuation(lm.ReturnMap("rimless-wheel", params={"gamma": 0.01}), "gamma", 0.01, 0.02, [0.05])
    assert not res.points and "fell" in res.failures["start"]
    json.dumps(res.as_dict(), allow_nan=False)


# ---------------------------------------------------------------- Seyfarth's SLIP: the band of stable angles
def test_slip_band_of_stable_touchdown_angles(slip_band):
    rm, res = slip_band
    (fold,) = res.special("fold")
    (pd,) = res.special("period-doubling")
    assert 66.0 < fold.param < 66.6 and 68.6 < pd.param < 69.1
    # inside the band the gait is stable, outside it is not
    for p in res.points:
        if fold.param + 1e-6 < p.param < pd.param - 1e-6 and p.z[0] < fold.z[0]:
            assert p.stable
        elif p.param > pd.param + 1e-6 and p.z[0] < 1.2:
            assert not p.stable
    # the period-doubling end: bisection on max|lambda| - 1 with lm.stability
    a_pd, _ = lm.locate_crossing(rm, "alpha", 68.5, 69.2, [0.94], lambda s: s.max_modulus - 1.0, xtol=1e-9)
    assert abs(a_pd - pd.param) < 1e-7
    # the fold end: at a fold R(y) - y has a double root, so its minimum over y
    # crosses zero there (no eigenvalue, no continuation: an independent method)
    def lowest(alpha):
        r = rm.with_params(alpha=alpha)
        return minimize_scalar(lambda y: r([y])[0] - y, bounds=(0.99, 1.1), method="bounded",
                               options={"xatol": 1e-10}).fun

    a_fold = brentq(lowest, 66.0, 66.6, xtol=1e-10)
    assert abs(a_fold - fold.param) < 1e-7
    assert abs(fold.eigenvalues[0].real - 1.0) < 1e-6
    # the continuation turns at the fold (the branch runs back up to 72 on its upper, unstable half)
    assert res.params[0] == 72.0 and res.fixed_points[0, 0] > fold.z[0]
    # towards larger angles the branch ends where the apex height meets the touchdown height
    # L0 sin(alpha) (the map's derivative blows up there): a failure of that direction, not raised
    assert "forward" in res.failures and 70.5 < res.params[-1] < 71.0
    assert 0 < res.fixed_points[-1, 0] - math.sin(math.radians(res.params[-1])) < 1e-4


def test_two_parameter_curves_of_the_band_ends(slip_band):
    from locomotor.plots import plot_bifurcation_curve, pyplot

    rm, res = slip_band
    curves = []
    for kind in ("period-doubling", "fold"):
        (sp,) = res.special(kind)
        curve = lm.continue_bifurcation(res, sp, "k", 16000.0, 26000.0)
        assert not curve.failures and len(curve.points) > 5
        P = curve.params
        assert P[:, 1].min() <= 16000.0 + 1e-6 or P[:, 0].min() <= 64.0 + 1e-9
        # a point on the curve, checked by a one-parameter continuation in alpha at that k
        alpha_c, k_c = P[len(P) // 2]
        z_c = curve.points[len(P) // 2].z
        one = lm.continuation(rm.with_params(k=k_c), "alpha", alpha_c - 0.4, alpha_c + 0.4, z_c,
                              at=alpha_c - 0.2 if kind == "period-doubling" else alpha_c + 0.2,
                              directions="both", ds=0.05)
        found = [s.param for s in one.special(kind)]
        assert found and min(abs(f - alpha_c) for f in found) < 1e-5
        curves.append(curve)
    # the two curves bound the stable band in the (alpha, k) plane
    ax = plot_bifurcation_curve(curves)
    assert len(ax.lines) == 2 and ax.get_xlabel() == "alpha" and ax.get_ylabel() == "k"
    pyplot().close(ax.figure)


# ---------------------------------------------------------------- API and CLI
def test_bad_arguments_name_themselves():
    rm = lm.ReturnMap("rimless-wheel")
    with pytest.raises(lm.ModelError, match="directions"):
        lm.continuation(rm, "gamma", 0.1, 0.2, [1.5], directions="sideways")
    with pytest.raises(lm.ModelError, match="unknown parameter"):
        lm.continuation(rm, "slope", 0.1, 0.2, [1.5])
    with pytest.raises(lm.ModelError, match="ds_min <= ds <= ds_max"):
        lm.continuation(rm, "gamma", 0.1, 0.2, [1.5], ds=1.0)
    with pytest.raises(lm.ModelError, match="range is empty"):
        lm.continuation(rm, "gamma", 0.1, 0.1, [1.5])
    with pytest.raises(lm.ModelError, match="n = 0"):
        lm.iterated_map(rm, 0)


def test_cli_continue_json_is_strict_and_plot_is_written(tmp_path):
    png = tmp_path / "branch.png"
    out = CliRunner().invoke(main, ["continue", "slip", "alpha", "--from", "66", "--to", "69.5",
                                    "--at", "68", "--directions", "both", "--json", "--plot", str(png)])
    assert out.exit_code == 0, out.output
    data = strict_json(out.stdout)   # messages go to stderr
    assert f"wrote {png}" in out.stderr
    assert data["model"] == "slip" and data["param"] == "alpha"
    assert len(data["points"]) > 5 and {"param", "fixed_point", "eigenvalues", "max_modulus", "verdict",
                                        "residual"} <= set(data["points"][0])
    kinds = {s["kind"] for s in data["special_points"]}
    assert kinds == {"fold", "period-doubling"}
    assert png.stat().st_size > 5000
    bad = CliRunner().invoke(main, ["continue", "slip", "beta", "--from", "1", "--to", "2"])
    assert bad.exit_code == 2 and "unknown parameter 'beta'" in bad.output


def test_branch_point_of_the_doubled_map_is_the_period_doubling(walker):
    # the period-1 gait is also a branch of fixed points of R o R, which the period-2
    # branch crosses at the doubling: a pitchfork, so a branch point of R o R there
    rm, res = walker
    pd = res.special("period-doubling")[0]
    near = min(res.points, key=lambda p: abs(p.param - 0.0148))
    doubled = lm.continuation(lm.iterated_map(rm, 2), "gamma", near.param, 0.0154, near.z)
    (bp,) = doubled.special("branch-point")
    assert abs(bp.param - pd.param) < 1e-6
    assert np.allclose(bp.z, pd.z, atol=1e-5)
    assert not doubled.special("period-doubling")        # R o R has the eigenvalue +1 there, not -1
    assert np.min(np.abs(bp.eigenvalues - 1.0)) < 1e-5


def test_directions_from_a_range_end_and_from_inside():
    rm = lm.ReturnMap("rimless-wheel")
    omega0, _ = closed_form_fixed_point(dict(rm.params, gamma=0.2))
    back = lm.continuation(rm, "gamma", 0.2, 0.3, [1.2 * omega0], directions="backward")
    assert len(back.points) == 1 and "range end" in back.messages["backward"] and not back.failures
    both = lm.continuation(rm, "gamma", 0.1, 0.3, [1.2 * omega0], at=0.2, directions="both")
    assert both.params[0] == 0.1 and both.params[-1] == 0.3 and np.all(np.diff(both.params) > 0)
    assert {"forward", "backward"} == set(both.messages) and not both.failures


def test_cli_continue_without_a_first_fixed_point_exits_5_and_says_why():
    out = CliRunner().invoke(main, ["continue", "simplest-walker", "gamma", "--from", "0.009", "--to", "0.012",
                                    "--guess", "theta=0.9", "--guess", "theta_dot=0.9"])
    assert out.exit_code == 5, out.output
    assert "0 points" in out.output and "no fixed point at gamma = 0.009" in out.output
    assert "max|lambda|" not in out.output
