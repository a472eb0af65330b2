"""Natural-parameter stepping, the API kept from before :func:`continuation`:
:func:`continue_fixed_points` (deprecated; Newton at each listed value) and
:func:`locate_crossing` (bisection of a stability indicator, independent of
the test functions of :mod:`.special`)."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ...model import ModelError
from ...suggest import did_you_mean
from ..returnmap import ReturnMap
from ..stability import Stability, find_fixed_point, stability

@dataclass
class Branch:
    """Fixed points along a list of parameter values: values, points,
    eigenvalues, verdicts (:func:`continue_fixed_points`).

    Attributes
    ----------
    param : str
        The parameter stepped.
    values : list of float
        The parameter values solved, in order; the halved steps taken after
        a failed Newton are among them.
    points : list of numpy.ndarray
        The fixed point at each value.
    stabilities : list of Stability
        The stability of each point.
    message : str
        "completed", or where and why the branch was lost.
    eigenvalues : list of numpy.ndarray
        Each point's eigenvalues (from ``stabilities``).
    verdicts : list of str
        Each point's verdict: stable, unstable or neutral.
    """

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

    def __repr__(self) -> str:
        out = f"<Branch in {self.param}: {len(self.values)} fixed points"
        if self.values:
            stable = sum(v == "stable" for v in self.verdicts)
            out += f" from {min(self.values):.8g} to {max(self.values):.8g} ({stable} stable)"
        return out + f">\n  {self.message}"

    def to_dataframe(self):
        """One row per value of the parameter (the index): the fixed point
        by coordinate (``z0``, ``z1``... without names), max |lambda|, the
        verdict and each eigenvalue (needs pandas).

        Returns
        -------
        pandas.DataFrame
            Indexed by ``param``; columns the coordinates, ``max_modulus``,
            ``verdict`` and ``lambda0``, ``lambda1``... (complex).

        Raises
        ------
        ModelError
            pandas is not installed.
        """
        try:
            import pandas as pd  # pandas: the optional 'data' extra
        except ImportError:  # pragma: no cover - depends on the environment
            raise ModelError("to_dataframe needs pandas (pip install pandas)") from None
        rows = []
        for v, z, s in zip(self.values, self.points, self.stabilities):
            names = s.coords or tuple(f"z{i}" for i in range(len(z)))
            row = {self.param: v, **dict(zip(names, map(float, z))), "max_modulus": s.max_modulus,
                   "verdict": s.verdict}
            for i, e in enumerate(s.eigenvalues):
                row[f"lambda{i}"] = complex(e)
            rows.append(row)
        return pd.DataFrame(rows, columns=None if rows else [self.param]).set_index(self.param)


def continue_fixed_points(rmap: ReturnMap, param: str, values: Sequence[float], guess, *,
                          method: str = "fd", min_step: float = 1e-9) -> Branch:
    """Deprecated: use :func:`continuation` (pseudo-arclength, which follows
    a branch through folds and finds its bifurcations), or
    :func:`find_fixed_point` at each value.

    Fixed points of ``rmap`` at each of ``values`` of ``param`` (natural-
    parameter stepping).  Each point starts from a secant prediction of the
    last two; when Newton fails the parameter step is halved (down to
    ``min_step``) before giving up, and the branch so far is kept.

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    param : str
        The parameter to step.
    values : sequence of float
        The parameter values, in the order they are stepped through.
    guess : array_like or mapping of str to float
        The start of Newton at the first value, one value per coordinate
        (or by coordinate name).
    method : {"fd", "variational"}, optional
        The Jacobian of each point's :func:`stability`.
    min_step : float, optional
        The parameter step below which a failed Newton ends the branch
        rather than halving it.

    Returns
    -------
    Branch
        The fixed points found, in order; ``message`` "completed", or where
        the branch was lost and Newton's message there.

    Raises
    ------
    ModelError
        An unknown ``param``, a ``guess`` that is not a point of the map's
        section, a value out of the parameter's range, or ``method`` not one
        of the two.

    Warns
    -----
    DeprecationWarning
        At every call.
    """
    warnings.warn("continue_fixed_points is deprecated: use locomotor.continuation(rmap, param, start, stop, "
                  "guess), which follows the branch through folds and locates its bifurcations",
                  DeprecationWarning, stacklevel=2)
    if param not in rmap.model.param_names:
        raise ModelError(f"unknown parameter {param!r}; valid: {', '.join(rmap.model.param_names)}"
                         + did_you_mean(param, rmap.model.param_names))
    branch = Branch(param)
    z_guess = rmap.point(guess)
    v_prev = None
    targets = [float(v) for v in values]
    i = 0
    current = targets[0] if targets else None
    while i < len(targets):
        v = current
        rm = rmap.with_params(**{param: v})
        if len(branch.points) >= 2:
            (v1, z1), (v2, z2) = (branch.values[-2], branch.points[-2]), (branch.values[-1], branch.points[-1])
            z_try = z2 + (z2 - z1) * (v - v2) / (v2 - v1) if v2 != v1 else z2
        else:
            z_try = branch.points[-1] if branch.points else z_guess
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
        v_prev = v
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
    solving the fixed point from ``guess`` at each trial value and taking
    the eigenvalues from :func:`stability` (independent of the test
    functions of :func:`continuation`).  Returns (value, point).

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    param : str
        The parameter to bisect.
    low, high : float
        The bracket, ``low < high``; ``indicator`` must differ in sign at
        its ends.
    guess : array_like or mapping of str to float
        The start of Newton at ``low``; each later trial value starts from
        the fixed point at the bracket's low end.
    indicator : callable
        Stability -> float, whose sign change is sought.
    xtol : float, optional
        The bracket's width at which bisection stops.

    Returns
    -------
    value : float
        The middle of the last bracket.
    point : numpy.ndarray
        The fixed point at the last bracket's low end.

    Raises
    ------
    ModelError
        No fixed point found at a trial value, ``indicator`` of one sign at
        ``low`` and ``high``, an unknown ``param`` or a value out of its
        range, or a ``guess`` that is not a point of the map's section.
    """
    def evaluate(v, z0):
        rm = rmap.with_params(**{param: v})
        fp = find_fixed_point(rm, z0)
        if not fp.converged:
            raise ModelError(f"no fixed point at {param} = {v:.10g}: {fp.message}")
        return indicator(stability(rm, fp.z)), fp.z

    f_lo, z_lo = evaluate(low, guess)
    f_hi, _ = evaluate(high, z_lo)
    if np.sign(f_lo) == np.sign(f_hi):
        raise ModelError(f"the indicator does not change sign on [{low}, {high}]")
    while high - low > xtol:
        mid = 0.5 * (low + high)
        f_mid, z_mid = evaluate(mid, z_lo)
        if np.sign(f_mid) == np.sign(f_lo):
            low, f_lo, z_lo = mid, f_mid, z_mid
        else:
            high, f_hi = mid, f_mid
    return 0.5 * (low + high), z_lo
