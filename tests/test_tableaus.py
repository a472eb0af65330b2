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
