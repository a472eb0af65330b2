"""The analysis layer's central differences against closed-form Jacobians."""
import math

import numpy as np
import pytest

from locomotor.analysis.differences import central_jacobian, central_points, central_steps, columns_from_rows
from locomotor.model import ModelError


def polar_to_cartesian(q):
    r, phi, w = q
    return np.array([r * math.cos(phi), r * math.sin(phi), r * w ** 3])


def polar_jacobian(q):
    r, phi, w = q
    return np.array([[math.cos(phi), -r * math.sin(phi), 0.0],
                     [math.sin(phi), r * math.cos(phi), 0.0],
                     [w ** 3, 0.0, 3.0 * r * w ** 2]])


Q = np.array([1.7, 0.6, -2.3])     # |w| > 1: the relative step is scaled there


def test_second_order_stencil_matches_the_closed_form_to_its_truncation_error():
    exact = polar_jacobian(Q)
    err = np.max(np.abs(central_jacobian(polar_to_cartesian, Q, 1e-4) - exact))
    # truncation h^2 f'''/6: w^3 has f''' = 6 r, step 1e-4 * 2.3: about 5e-8, not less than 1e-9
    assert 1e-9 < err < 1e-6
    assert np.max(np.abs(central_jacobian(polar_to_cartesian, Q, 1e-6) - exact)) < 1e-8


def test_fourth_order_stencil_is_exact_on_a_cubic_and_more_accurate():
    exact = polar_jacobian(Q)
    second = np.max(np.abs(central_jacobian(polar_to_cartesian, Q, 1e-3) - exact))
    fourth = np.max(np.abs(central_jacobian(polar_to_cartesian, Q, 1e-3, stencil="fourth") - exact))
    assert fourth < 1e-9 < 1e-6 < second


def test_absolute_step_and_scalar_functions():
    # d/dx of x^3 at x = 10 with an absolute step h: 300 + h^2 exactly (up to rounding)
    J = central_jacobian(lambda x: x[0] ** 3, [10.0], 1e-2, relative=False)
    assert J.shape == (1, 1) and J[0, 0] == pytest.approx(300.0 + 1e-4, abs=1e-9)
    J_rel = central_jacobian(lambda x: x[0] ** 3, [10.0], 1e-2)     # step 0.1 = 1e-2 * |x|
    assert J_rel[0, 0] == pytest.approx(300.0 + 1e-2, abs=1e-8)


def test_batched_points_give_the_same_bits_as_the_direct_stencil():
    h = central_steps(Q, 1e-6)
    assert np.array_equal(h, 1e-6 * np.array([1.7, 1.0, 2.3]))
    pts = central_points(Q, h)
    assert pts.shape == (6, 3)
    assert np.array_equal(pts[3], Q - [0.0, h[1], 0.0]) and np.array_equal(pts[4], Q + [0.0, 0.0, h[2]])
    J = columns_from_rows(np.array([polar_to_cartesian(q) for q in pts]), h)
    assert np.array_equal(J, central_jacobian(polar_to_cartesian, Q, 1e-6))


def test_unknown_stencil_is_refused():
    with pytest.raises(ModelError, match="stencil"):
        central_jacobian(polar_to_cartesian, Q, stencil="sixth")
