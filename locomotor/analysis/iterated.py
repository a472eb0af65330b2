"""The n-th iterate R^n of a return map, usable wherever a :class:`ReturnMap`
is: fixed points of R^n are the period-n orbits of R (period-doubled gaits),
so :func:`find_fixed_point`, :func:`stability` (finite differences) and
:func:`continuation` work on them unchanged."""
from __future__ import annotations

import numpy as np

from ..engine import status as st
from ..model import ModelError
from .returnmap import Iterates, MapCalls, ReturnMap, ReturnMapError

__all__ = ["IteratedMap", "iterated_map"]


class IteratedMap(MapCalls):
    """R^n for a return map R; every batch is n compiled calls of R's batch
    (rows that fail stay failed: NaN image, the first failing status).

    Parameters
    ----------
    base : ReturnMap or IteratedMap
        The map R (an IteratedMap's own base and count are multiplied out).
    n : int
        The number of returns per step (>= 1).

    Raises
    ------
    ModelError
        ``n`` is not an integer >= 1, or ``base`` is not a return map.
    """

    def __init__(self, base, n: int):
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ModelError(f"n = {n!r} must be an integer >= 1")
        if isinstance(base, IteratedMap):
            base, n = base.base, base.n * int(n)
        if not isinstance(base, ReturnMap):
            raise ModelError(f"iterated_map needs a ReturnMap, got {type(base).__name__}")
        self.base = base
        self.n = int(n)

    # what the analysis layer reads from a map
    model = property(lambda self: self.base.model)
    section = property(lambda self: self.base.section)
    params = property(lambda self: self.base.params)
    fixed = property(lambda self: self.base.fixed)
    dim = property(lambda self: self.base.dim)
    coords = property(lambda self: self.base.coords)

    def __repr__(self) -> str:
        return f"IteratedMap({self.base.model.name!r}, section {self.base.section.name!r}, n={self.n})"

    def with_params(self, **values) -> "IteratedMap":
        return IteratedMap(self.base.with_params(**values), self.n)

    def point(self, z) -> np.ndarray:
        return self.base.point(z)

    def batch(self, Z: np.ndarray):
        Z = np.ascontiguousarray(Z, dtype=np.float64)
        out = Z.copy()
        periods = np.zeros(len(Z))
        statuses = np.full(len(Z), st.SECTION, dtype=np.int64)
        for _ in range(self.n):
            alive = np.flatnonzero(statuses == st.SECTION)
            if alive.size == 0:
                break
            o, p, s = self.base.batch(out[alive])
            out[alive] = o
            periods[alive] += p
            statuses[alive] = s
        failed = statuses != st.SECTION
        out[failed] = np.nan
        periods[failed] = np.nan
        return out, periods, statuses


    def iterate(self, z, n: int) -> Iterates:
        """``n`` applications of R^n (n * self.n returns of R)."""
        it = self.base.iterate(z, n * self.n)
        k = it.completed // self.n
        periods = it.periods[: k * self.n].reshape(k, self.n).sum(axis=1) if k else np.zeros(0)
        return Iterates(it.z[: k * self.n + 1: self.n], periods, k, it.outcome)

    def period(self, z) -> float:
        return self.step(z).period

    def orbit(self, z) -> np.ndarray:
        """The n points z, R(z), ..., R^(n-1)(z) of the orbit of R through z."""
        it = self.base.iterate(z, self.n - 1)
        if not it.outcome.ok:
            raise ReturnMapError(z, it.outcome)
        return it.z


def iterated_map(rmap, n: int) -> IteratedMap:
    """R^n: e.g. ``iterated_map(rmap, 2)`` for the period-2 gaits.

    Parameters
    ----------
    rmap : ReturnMap or IteratedMap
        The map R.
    n : int
        The number of returns per step (>= 1).

    Returns
    -------
    IteratedMap

    Raises
    ------
    ModelError
        ``n`` is not an integer >= 1, or ``rmap`` is not a return map.

    Examples
    --------
    >>> import locomotor as lm
    >>> r2 = lm.iterated_map(lm.ReturnMap("slip", "apex", fixed={"E": 1900.0}), 2)
    >>> r2, r2.step([1.0]).z.round(6)
    (IteratedMap('slip', section 'apex', n=2), array([0.935111]))
    """
    return IteratedMap(rmap, n)
