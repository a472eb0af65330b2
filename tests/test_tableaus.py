"""Butcher tableaus are checked data (as diffrax's ButcherTableau asserts)."""
import numpy as np
import pytest

from locomotor.engine import tableaus as tb

TABLEAUS = [
    ("dop853", tb.DOP853_A[:12, :12], tb.DOP853_B, tb.DOP853_C[:12]),
    ("dop853-dense", tb.DOP853_A[12:16, :16], None, tb.DOP853_C[12:16]),
    ("dopri5", tb.DOPRI5_A, tb.DOPRI5_B, tb.DOPRI5_C),
    ("rk4", tb.RK4_A, tb.RK4_B, tb.RK4_C),
]


@pytest.mark.parametrize("name,A,B,C", TABLEAUS, ids=[t[0] for t in TABLEAUS])
def test_row_sums_are_nodes_and_weights_sum_to_one(name, A, B, C):
    np.testing.assert_allclose(A.sum(axis=1), C, atol=1e-14)
    if B is not None:
        assert abs(B.sum() - 1.0) < 1e-14


def test_explicit():
    for A in (tb.DOP853_A, tb.DOPRI5_A, tb.RK4_A):
        assert np.all(np.triu(A[: A.shape[1], :]) == 0.0)


def test_error_estimators_vanish_on_constants():
    # an error estimate of a constant derivative must be zero
    assert abs(tb.DOP853_E5.sum()) < 1e-14 and abs(tb.DOP853_E3.sum()) < 1e-14
    assert abs(tb.DOPRI5_E.sum()) < 1e-14


# --- the coefficients are scipy's, to the bit ----------------------------------
def test_dop853_and_dopri5_are_scipys_coefficients():
    from scipy.integrate._ivp import dop853_coefficients as d
    from scipy.integrate._ivp.rk import RK45

    for ours, theirs in [(tb.DOP853_A, d.A), (tb.DOP853_B, d.B), (tb.DOP853_C, d.C), (tb.DOP853_D, d.D),
                         (tb.DOP853_E3, d.E3), (tb.DOP853_E5, d.E5), (tb.DOPRI5_A, RK45.A),
                         (tb.DOPRI5_B, RK45.B), (tb.DOPRI5_C, RK45.C), (tb.DOPRI5_E, RK45.E),
                         (tb.DOPRI5_P, RK45.P)]:
        np.testing.assert_array_equal(ours, theirs)
    assert tb.DOP853_N_STAGES == d.N_STAGES and tb.DOPRI5_N_STAGES == RK45.n_stages


def test_rk4_is_the_classical_tableau():
    np.testing.assert_array_equal(tb.RK4_C, [0.0, 0.5, 0.5, 1.0])
    np.testing.assert_array_equal(tb.RK4_B * 6.0, [1.0, 2.0, 2.0, 1.0])
    np.testing.assert_array_equal(tb.RK4_A, [[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]])


# --- each tableau has its order --------------------------------------------------
def _rk_step(A, B, C, f, t, y, h):
    k = np.zeros(len(B))
    for i in range(len(B)):
        k[i] = f(t + C[i] * h, y + h * np.dot(A[i, :i], k[:i]))
    return y + h * np.dot(B, k)


@pytest.mark.parametrize("name,A,B,C,order", [
    ("dop853", tb.DOP853_A[:12, :12], tb.DOP853_B, tb.DOP853_C[:12], 8),
    ("dopri5", tb.DOPRI5_A, tb.DOPRI5_B, tb.DOPRI5_C, 5),
    ("rk4", tb.RK4_A, tb.RK4_B, tb.RK4_C, 4),
], ids=["dop853", "dopri5", "rk4"])
def test_local_error_falls_with_the_methods_order(name, A, B, C, order):
    # y' = t y^2 (nonautonomous and nonlinear: every order condition counts),
    # y(t) = 2 / (2 - t^2); a step's error is O(h^(order+1)), so halving h
    # divides it by about 2^(order+1).  The steps must keep the error above
    # round-off, which for DOP853 leaves only steps where the next term still
    # shows (observed 9.7, 6.4, 5.1); one coefficient off by 1e-6 gives 2-4.
    def f(t, y):
        return t * y * y

    def exact(t):
        return 2.0 / (2.0 - t * t)

    t0 = 0.2
    hs = {"dop853": (0.4, 0.2), "dopri5": (0.1, 0.05), "rk4": (0.1, 0.05)}[name]
    errs = [abs(_rk_step(A, B, C, f, t0, exact(t0), h) - exact(t0 + h)) for h in hs]
    assert min(errs) > 1e-13  # above round-off, so the ratio measures the method
    observed = np.log2(errs[0] / errs[1])
    assert order + 0.5 < observed < order + 2.0, observed


def test_the_engines_rk4_converges_with_fourth_order(oscillator):
    # the harmonic oscillator x'' = -x from (1, 0): the global error at t = 3
    # divides by 2^4 when the fixed step halves
    import locomotor as lm

    errs = []
    for h in (0.1, 0.05):
        traj = lm.simulate(oscillator, t_end=3.0, method="rk4", h=h)
        errs.append(abs(traj.x[-1, 0] - np.cos(traj.t[-1])))
    observed = np.log2(errs[0] / errs[1])
    assert abs(observed - 4.0) < 0.3, observed
