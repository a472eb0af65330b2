"""AKH models: time-reversal symmetries, the Fig. 2 numbers, Table 1, LLS, factorisation.

Everything here runs on the reference executor (locomotor.analysis.reference,
scipy), so it does not depend on the compiled engine."""
import math

import numpy as np
import pytest

from locomotor.model import Event, Mode, Model, ModelError, Param
from locomotor.analysis import closed_forms as cf
from locomotor.analysis import reference as ref
from locomotor.analysis.symmetry import (check_model_symmetries, check_time_reversal, factorise,
                                         pseudosymmetric_orbit)
from locomotor.analysis.symmetric_orbits import symmetric_fixed_points
from locomotor.models.lls import lls
from locomotor.models.rhex_slip import rhex_slip
from locomotor.models.slip_akh import slip_akh
from locomotor.models.slip_pitch import slip_pitch

# AKH-factored Fig. 2 (E = 2.1, gamma = 13, alpha_A = pi, omega = 14): symmetric fixed
# points (z0, zdot0) at liftoff found by this package (reproduce/akh.py prints them)
FIG2 = {1 / 6: (0.875000209605, 0.091143067740), 1.0: (0.877159505266, 0.076422472440),
        3.3: (0.883536749101, 0.037343529955)}


@pytest.mark.parametrize("factory", [lambda: slip_akh("fixed"), lambda: slip_akh("retraction"),
                                     lambda: slip_akh("recirculation"), lambda: slip_pitch(d=0.1, c_tp=0.5),
                                     lambda: slip_pitch("fixed", d=0.2), lambda: rhex_slip(), lambda: lls()])
def test_time_reversal_holds_for_every_mode(factory):
    m = factory()
    checks = check_model_symmetries(m, low=0.2, high=1.2)
    assert checks and all(c.passed for c in checks.values()), [str(c) for c in checks.values()]


def test_time_reversal_of_the_dimensional_slip():
    from locomotor.models.slip import slip

    m = slip()
    assert check_time_reversal(m, "flight", low=0.2, high=1.2).passed
    # its stance declares no symmetry; the reflection x -> -x (xf too) with t -> -t is one
    assert check_time_reversal(m, "stance", symmetry=(-1.0, 1.0, 1.0, -1.0, -1.0), low=0.2, high=1.2).passed


def _damped_stance(t, x, p, dx):
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = x[0] * x[3] * x[3] - math.cos(x[1]) - p[0] * (x[0] - 1.0) - p[1] * x[2]
    dx[3] = (math.sin(x[1]) - 2.0 * x[2] * x[3]) / x[0]


def _never(x, xe, tau, p):
    return 1.0


def test_time_reversal_fails_with_damping():
    mode = Mode("stance", ("zeta", "psi", "zetadot", "psidot"), _damped_stance,
                events=(Event("never", _never, 1),), symmetry=(1.0, -1.0, -1.0, 1.0))
    m = Model("damped", (Param("gamma", 13.0), Param("c", 0.5)), (mode,))
    bad = check_time_reversal(m, "stance", low=0.2, high=1.2)
    assert not bad.passed and bad.max_error > 1e-3
    assert check_time_reversal(m, "stance", {"c": 0.0}, low=0.2, high=1.2).passed
    with pytest.raises(ModelError):
        check_time_reversal(m, "stance", symmetry=(1.0, -1.0, 0.5, 1.0))


@pytest.mark.parametrize("k", sorted(FIG2))
def test_fig2_fixed_point_eigenvalues_and_eq17(k):
    m = slip_akh("recirculation")
    z = np.array(FIG2[k])
    orbit = ref.reference_return_map(m, z, {"k": k}, var=True)
    assert np.max(np.abs(orbit.z_next - z)) < 1e-10
    ev = np.linalg.eigvals(orbit.jacobian)
    assert np.all(np.abs(ev.imag) > 0.1)              # complex pair
    det = np.linalg.det(orbit.jacobian)
    assert abs(det - cf.flight_det_eq17(z[0], z[1], k, 14.0)) < 1e-7
    r = np.abs(ev)
    if k < 1:
        assert np.all(r < 1)
    elif k > 1:
        assert np.all(r > 1)
    else:
        assert np.allclose(r, 1.0, atol=1e-8)


def test_fig2_fixed_point_is_found_by_shooting():
    fps = symmetric_fixed_points(slip_akh(), {"k": 1 / 6}, 2.1, np.linspace(0.83, 0.86, 4))
    assert len(fps) == 1
    assert np.allclose(fps[0].z, FIG2[1 / 6], atol=1e-10)


def test_factorisation_of_slip_isolates_the_flight_factor():
    m = slip_akh()
    z = np.array(FIG2[3.3])
    f = factorise(m, z, {"k": 3.3}, backend="reference")
    assert f.pseudosymmetric
    fl, st = f.flows
    assert fl.det == pytest.approx(cf.flight_det_eq17(z[0], z[1], 3.3, 14.0), abs=1e-8)
    assert st.det == pytest.approx(1.0, abs=1e-8) and abs(st.partial_det) == pytest.approx(1.0, abs=1e-8)
    assert all(t.det == pytest.approx(1.0, abs=1e-8) for t in f.transitions)
    assert f.det == pytest.approx(fl.det, abs=1e-8)
    assert st.symmetry.threshold_invariant and not fl.symmetry.threshold_invariant
    g = factorise(m, np.array(FIG2[1.0]), {"k": 1.0}, backend="reference")
    assert g.flows[0].symmetry.threshold_invariant      # AKH-factored appendix: k = 1, l = 0
    # off the fixed point the charts are not pseudosymmetric
    assert not any(c.pseudosymmetric for c in pseudosymmetric_orbit(m, z + [0.0, 0.01], {"k": 3.3},
                                                                 backend="reference"))


def test_fixed_policy_and_retraction_have_rank_one():
    fps = symmetric_fixed_points(slip_akh("fixed"), {"beta": 0.5}, 2.1, np.linspace(0.7, 0.95, 11))
    assert fps
    J = ref.reference_return_map(slip_akh("fixed"), fps[0].z, {"beta": 0.5}, var=True).jacobian
    assert abs(np.linalg.det(J)) < 1e-7 and np.linalg.matrix_rank(J, tol=1e-6) == 1


# rhex-slip (c_tt, c_tp, c_pp) = (2, 4, 2): symmetric fixed points per region pair
RHEX = [
    ((1, 1), dict(t_c=2.0, t_s=0.9, phi_s=0.3, phi_o=0.4)),
    ((1, 2), dict(t_c=2.0, t_s=0.8, phi_s=0.8, phi_o=0.15)),
    ((2, 3), dict(t_c=2.0, t_s=0.8, phi_s=1.0, phi_o=-0.1)),
    ((3, 3), dict(t_c=2.0, t_s=0.9, phi_s=0.3, phi_o=-0.4)),
]


@pytest.mark.parametrize("pair,clock", RHEX)
def test_rhex_table1(pair, clock):
    m = rhex_slip(c_tt=2.0, c_tp=4.0, c_pp=2.0)
    fps = symmetric_fixed_points(m, clock, 2.1, np.linspace(0.84, 0.875, 4))
    assert fps
    fp = fps[0]
    p = m.param_vector(clock)
    a = math.acos(fp.z[0]) + fp.z[1]
    tlo = cf.clock_time(a, p[6], p[7], p[8], p[9])
    got = (cf.clock_region(tlo, p[6], p[7]), cf.clock_region(tlo + fp.flight_time, p[6], p[7]))
    assert got == pair and cf.transition_allowed(got, clock["phi_o"])
    orbit = ref.reference_return_map(m, fp.z, clock, var=True)
    assert np.max(np.abs(orbit.z_next - fp.z)) < 1e-10
    det = abs(np.linalg.det(orbit.jacobian))
    t1 = cf.clock_det_table1(pair, fp.z[0], fp.z[2], fp.z[3], *(p[6:10]))
    assert det == pytest.approx(t1, abs=1e-7)
    assert cf.clock_side_condition(fp.z[0], fp.z[2], fp.z[3])


def test_slip_pitch_with_hip_offset_matches_eq13():
    m = slip_pitch(d=0.1, c_tt=2.0, c_tp=4.0, c_pp=2.0, k=0.5)
    fps = symmetric_fixed_points(m, None, 2.1, np.linspace(0.7, 0.8, 11))
    assert fps
    z0, th0, zd0, thd0 = fps[0].z
    p = m.param_vector()
    orbit = ref.reference_return_map(m, fps[0].z, None, var=True)
    assert np.max(np.abs(orbit.z_next - fps[0].z)) < 1e-10
    d, k, w = p[2], p[6], p[9]
    s = math.sqrt(1 - (z0 + d * math.cos(th0)) ** 2)
    # phi = k arccos(z0 + d cos theta0) + pi + omega t: partials for eq. 13
    det13 = cf.flight_det_eq13(z0, zd0, th0, thd0, d, -k / s, 0.0, k * d * math.sin(th0) / s, w)
    assert abs(np.linalg.det(orbit.jacobian)) == pytest.approx(abs(det13), abs=1e-7)


def test_lls_fixed_point_and_rank_four():
    m = lls()
    p = m.param_vector()
    z = np.array([0.2, 0.179925634, -4.16257543e-05, -1.09616048])
    from scipy.optimize import root

    def half(q):
        x = ref.lift_state(m, m.section("touchdown"), [0.2, *q], p, np.array([]))
        run = ref.run_chart(m, "left", x, p)
        xn, _ = ref.apply_transition(m, "left", run.event_index, run.exit, p)
        zz = np.empty(4)
        sec = m.section("touchdown")
        sec.reduce(m.section_start_mode(sec).named(xn), p, np.array([]), zz)
        return [zz[1] + q[0], zz[2] + q[1], zz[3] + q[2]]   # left-right mirror image

    z[1:] = root(half, z[1:], tol=1e-13).x
    orbit = ref.reference_return_map(m, z, None, "touchdown", var=True)
    assert np.max(np.abs(orbit.z_next - z)) < 1e-10
    ev = np.sort(np.abs(np.linalg.eigvals(orbit.jacobian)))
    assert np.allclose(ev[2:], 1.0, atol=1e-6)           # energy and heading
    assert np.all(ev[:2] < 1.0)                          # stable in (delta, omega) here
    # with beta as a state (eq. 18) the transition resets it: rank 4, det 0
    z5 = np.append(z, p[5])
    o5 = ref.reference_return_map(m, z5, None, "touchdown-beta", var=True)
    assert np.allclose(o5.z_next, z5, atol=1e-9)
    assert np.linalg.matrix_rank(o5.jacobian, tol=1e-8) == 4 and abs(np.linalg.det(o5.jacobian)) < 1e-10
    from locomotor.models.lls import lls_transition_5d
    T = np.array([[(np.array(lls_transition_5d(np.eye(5)[j] * h + z5, 1.0)) -
                    np.array(lls_transition_5d(z5, 1.0)))[i] / h for j in range(5)] for i in range(5)
                  for h in [1e-6]]).reshape(5, 5)
    assert np.linalg.matrix_rank(T) == 4


@pytest.mark.parametrize("factory,params,z", [
    (lambda: slip_akh(), {"k": 3.3}, FIG2[3.3]),
    (lambda: rhex_slip(c_tt=2.0, c_tp=4.0, c_pp=2.0), RHEX[3][1],
     (8.86257600e-01, 4.92590002e-04, 8.45731709e-02, -5.82442394e-03)),
])
def test_compiled_engine_agrees_with_reference(factory, params, z):
    pytest.importorskip("locomotor.engine")
    from locomotor.reproduce.akh import liftoff_jacobian

    m = factory()
    try:
        zn_e, J_e, src = liftoff_jacobian(m, z, params, 2.1, backend="engine")
    except ImportError:
        pytest.skip("engine not importable")
    zn_r, J_r, _ = liftoff_jacobian(m, z, params, 2.1, backend="reference")
    assert src == "engine"
    assert np.allclose(zn_e, zn_r, atol=1e-10)
    assert np.allclose(J_e, J_r, atol=1e-7)
    fe = factorise(m, np.asarray(z), params, backend="engine", invariance=False)
    assert fe.backend == "engine" and fe.det == pytest.approx(np.linalg.det(J_r), abs=1e-6)


def test_time_reversal_of_the_compiled_flows():
    pytest.importorskip("locomotor.engine")
    m = slip_akh()
    checks = check_model_symmetries(m, low=0.2, high=1.2, compiled=True)
    assert all(c.passed for c in checks.values())


def test_symmetric_orbits_need_the_models_declaration():
    from dataclasses import replace

    from locomotor.models.slip import slip

    with pytest.raises(ModelError, match="symmetric_orbit") as err:
        symmetric_fixed_points(slip(), None, 2.1, np.linspace(0.83, 0.86, 4))
    assert "\n" not in str(err.value)
    m = slip_akh()
    renamed = replace(m, symmetric_orbit=replace(m.symmetric_orbit, vertical_speed="zd"))
    with pytest.raises(ModelError, match="'zd'"):
        symmetric_fixed_points(renamed, {"k": 1 / 6}, 2.1, np.linspace(0.83, 0.86, 4))
