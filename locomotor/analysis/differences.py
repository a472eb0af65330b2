"""Central finite differences: the one place the analysis layer takes them.

Step of coordinate j: ``step * max(1, |x_j|)`` (``relative=True``, the
default) or ``step`` itself.  Stencils:

* ``"second"``: (f(x + d e_j) - f(x - d e_j)) / (2 d), error O(d^2);
* ``"fourth"``: (8 f(x + d e_j) - 8 f(x - d e_j) - f(x + 2 d e_j) + f(x - 2 d e_j)) / (12 d),
  error O(d^4), summed in that order (the engine's saltation derivatives use
  the same stencil).

A perturbed point differs from ``x`` in entry j only.  Callers that
evaluate many points in one compiled call build them with
:func:`central_points` and take the columns with :func:`columns_from_rows`.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from ..model import ModelError

__all__ = ["central_jacobian", "central_steps", "central_points", "columns_from_rows"]

# the points of each stencil, in steps from x (evaluated in this order)
_OFFSETS = {"second": (1.0, -1.0), "fourth": (1.0, -1.0, 2.0, -2.0)}
_FOURTH_WEIGHTS = (8.0, -8.0, -1.0, 1.0)


def central_steps(x, step: float, relative: bool = True) -> np.ndarray:
    """The step of every coordinate: ``step * max(1, |x_j|)``, or ``step``."""
    x = np.asarray(x, dtype=float)
    if relative:
        return step * np.maximum(1.0, np.abs(x))
    return np.full(x.shape, float(step))


def central_jacobian(fun: Callable, x, step: float = 1e-6, *, relative: bool = True,
                     stencil: str = "second") -> np.ndarray:
    """Jacobian (m, n) of ``fun`` (R^n -> R^m; a scalar counts as m = 1) at ``x``."""
    if stencil not in _OFFSETS:
        raise ModelError(f"stencil = {stencil!r}; allowed: {', '.join(map(repr, _OFFSETS))}")
    x = np.asarray(x, dtype=float)
    h = central_steps(x, step, relative)
    cols = []
    for j in range(len(x)):
        d = h[j]
        values = []
        for off in _OFFSETS[stencil]:
            xx = x.copy()
            xx[j] += off * d
            values.append(np.atleast_1d(np.asarray(fun(xx), dtype=float)))
        if stencil == "second":
            cols.append((values[0] - values[1]) / (2.0 * d))
        else:
            acc = 0.0
            for w, v in zip(_FOURTH_WEIGHTS, values):
                acc = acc + w * v
            cols.append(acc / (12.0 * d))
    if not cols:
        return np.empty((np.atleast_1d(np.asarray(fun(x), dtype=float)).size, 0))
    return np.column_stack(cols)


def central_points(x, h) -> np.ndarray:
    """The second-order stencil's points (2n, n) for the steps ``h`` (one per
    coordinate, e.g. :func:`central_steps`): rows x + h_j e_j and x - h_j e_j
    for j = 0 .. n-1, one batch for callers that evaluate them all in one
    compiled call."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    rows = np.empty((2 * n, n))
    for j in range(n):
        for r, sign in ((2 * j, 1.0), (2 * j + 1, -1.0)):
            rows[r] = x
            rows[r, j] += sign * h[j]
    return rows


def columns_from_rows(values, h) -> np.ndarray:
    """The Jacobian from the images of the rows of :func:`central_points`
    (``values[2j]`` at +d_j, ``values[2j + 1]`` at -d_j)."""
    values = np.asarray(values, dtype=float)
    n = len(h)
    J = np.empty((values.shape[1], n))
    for j in range(n):
        J[:, j] = (values[2 * j] - values[2 * j + 1]) / (2 * h[j])
    return J
