"""Natural-parameter continuation of fixed points, with a secant predictor
and step halving so that the branch is not lost (the failure users of
Remy's MATLAB framework report), and location of eigenvalue crossings."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..model import ModelError
from .returnmap import ReturnMap
from .stability import Stability, find_fixed_point, stability

__all__ = ["Branch", "continue_fixed_points", "locate_crossing"]


@dataclass
class Branch:
    """Fixed points along a parameter: values, points, eigenvalues, verdicts."""

    param: str
    values: list[float] = field(default_factory=list)
    points: list[np.ndarray] = field(default_factory=list)
    stabilities: list[Stability] = field(default_factory=list)
    message: str = "completed"

    @property
    def eigenvalues(self) -> list[np.ndarray]:
        return [s.eigenvalues for s in self.stabilities]

    @property
    def verdicts(self) -> list[str]:
        return [s.verdict for s in self.stabilities]


def continue_fixed_points(rmap: ReturnMap, param: str, values: Sequence[float], guess, *,
                          method: str = "fd", min_step: float = 1e-9) -> Branch:
    """Follow a fixed point of ``rmap`` over ``values`` of ``param``.

    Each point starts from a secant prediction of the last two; when Newton
    fails the parameter step is halved (down to ``min_step``) before giving
    up, and the branch so far is kept.
    """
    if param not in rmap.model.param_names:
        raise ModelError(f"unknown parameter {param!r}; valid: {', '.join(rmap.model.param_names)}")
    branch = Branch(param)
    z_prev = None
    z_guess = rmap.point(guess)
    v_prev = None
    targets = [float(v) for v in values]
    i = 0
    current = targets[0] if targets else None
    while i < len(targets):
        v = current
        rm = rmap.with_params(**{param: v})
        if len(branch.points) >= 2 and v_prev is not None:
            (v1, z1), (v2, z2) = (branch.values[-2], branch.points[-2]), (branch.values[-1], branch.points[-1])
            z_try = z2 + (z2 - z1) * (v - v2) / (v2 - v1) if v2 != v1 else z2
        else:
            z_try = z_prev if z_prev is not None else z_guess
        fp = find_fixed_point(rm, z_try)
        if not fp.converged:
            if v_prev is None or abs(v - v_prev) < min_step:
                branch.message = f"lost the branch at {param} = {v:.10g}: {fp.message}"
                return branch
            current = v_prev + 0.5 * (v - v_prev)
            continue
        branch.values.append(v)
        branch.points.append(fp.z)
        branch.stabilities.append(stability(rm, fp.z, method=method))
        z_prev, v_prev = fp.z, v
        if v == targets[i]:
            i += 1
            if i < len(targets):
                current = targets[i]
        else:
            current = targets[i]
    return branch


def locate_crossing(rmap: ReturnMap, param: str, low: float, high: float, guess,
                    indicator: Callable[[Stability], float], *, xtol: float = 1e-7) -> tuple[float, np.ndarray]:
    """Bisect ``param`` in [low, high] for a sign change of ``indicator``
    (e.g. ``lambda s: min(s.eigenvalues.real) + 1`` for period doubling),
    continuing the fixed point from ``guess``.  Returns (value, point)."""
    def evaluate(v, z0):
        rm = rmap.with_params(**{param: v})
        fp = find_fixed_point(rm, z0)
        if not fp.converged:
            raise ModelError(f"no fixed point at {param} = {v:.10g}: {fp.message}")
        return indicator(stability(rm, fp.z)), fp.z

    f_lo, z_lo = evaluate(low, guess)
    f_hi, z_hi = evaluate(high, z_lo)
    if np.sign(f_lo) == np.sign(f_hi):
        raise ModelError(f"the indicator does not change sign on [{low}, {high}]")
    while high - low > xtol:
        mid = 0.5 * (low + high)
        f_mid, z_mid = evaluate(mid, z_lo)
        if np.sign(f_mid) == np.sign(f_lo):
            low, f_lo, z_lo = mid, f_mid, z_mid
        else:
            high, f_hi, z_hi = mid, f_mid, z_mid
    return 0.5 * (low + high), z_lo
