"""Random-descent eigenvalue optimisation (Steinkamp-hopper sec. 5.2:
Stiesberg, van Oijen & Ruina, ASME J. Mechanisms Robotics 9(1), 2017).

Minimise an objective of a return map's fixed point, by default the largest
eigenvalue modulus, over some of the model's parameters, while tracking the
periodic root: from the current parameters P_n,

* every ``refresh`` trials, the gradient dF/dP by central differences (each
  evaluation a fixed point found from the current one, and its Jacobian);
* a random direction r (seeded), scaled to dP = r dF / (r . dF/dP) so that
  the linear prediction of the change is the requested ``delta_f`` (< 0),
  its size bounded by ``max_step`` (in units of each parameter's scale);
* the fixed point at P_n + dP by Newton from the current one;
* accepted only if the root is found, the parameters lie within their
  bounds and the objective is lower; otherwise P_{n+1} = P_n.

It stops after ``max_rejections`` consecutive rejections or ``max_trials``
trials.  Every trial is recorded (accepted or not), as in the paper's
Fig. 10.  The objective, being a maximum of smooth functions, is
continuous but not differentiable where the largest eigenvalue changes
hands; the random directions keep the search moving there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ..model import INT64_MAX, LocomotorRuntimeError, ModelError, check_integer, check_number
from .returnmap import ReturnMap
from .stability import find_fixed_point, stability

__all__ = ["DescentTrial", "DescentResult", "eigenvalue_descent", "max_modulus"]


def max_modulus(eigenvalues: np.ndarray) -> float:
    """The default objective: the largest |lambda|."""
    return float(np.max(np.abs(eigenvalues)))


@dataclass(frozen=True)
class DescentTrial:
    """One trial step of :func:`eigenvalue_descent`, accepted or not.

    Attributes
    ----------
    params : dict
        The trial parameters.
    objective : float
        The objective there (NaN where no fixed point was found).
    accepted : bool
        Whether the step was taken.
    eigenvalues : numpy.ndarray
        The fixed point's eigenvalues there.
    reason : str
        Why a rejected step was rejected.
    """
    params: dict
    objective: float          # nan where no fixed point was found
    accepted: bool
    eigenvalues: np.ndarray
    reason: str = ""


@dataclass(frozen=True)
class DescentResult:
    """The outcome of :func:`eigenvalue_descent`.

    Attributes
    ----------
    params : dict
        The best parameters found.
    z : numpy.ndarray
        The fixed point there.
    objective : float
        The objective there.
    eigenvalues : numpy.ndarray
        The fixed point's eigenvalues there.
    start_objective : float
        The objective at the start.
    trials : list of DescentTrial
        Every trial, in order.
    stop_reason : str
        Why the search stopped.
    """
    params: dict
    z: np.ndarray
    objective: float
    eigenvalues: np.ndarray
    start_objective: float
    trials: list = field(default_factory=list)
    stop_reason: str = ""

    @property
    def accepted(self) -> list:
        return [t for t in self.trials if t.accepted]


def _evaluate(rmap: ReturnMap, z_guess, objective, method):
    fp = find_fixed_point(rmap, z_guess)
    if not fp.converged:
        return None, None, math.nan
    st = stability(rmap, fp, method=method)
    return fp.z, st.eigenvalues, float(objective(st.eigenvalues))


def eigenvalue_descent(rmap: ReturnMap, z0, names: Sequence[str], *,
                       bounds: Mapping[str, tuple[float, float]] | None = None,
                       delta_f: float = -1e-3, refresh: int = 20, max_step: float = 0.05,
                       scales: Mapping[str, float] | None = None, max_rejections: int = 200,
                       max_trials: int = 1000, seed: int = 0, method: str = "fd",
                       objective: Callable[[np.ndarray], float] = max_modulus,
                       grad_step: float = 1e-4) -> DescentResult:
    """Random descent on ``objective`` of the eigenvalues of ``rmap``'s
    fixed point near ``z0``, over the parameters ``names`` (module docstring).

    ``bounds`` (name -> (low, high)) is the box searched, by default each
    parameter's own range; ``scales`` (name -> size, default max(|P|, 1e-3))
    make the parameters comparable: ``max_step`` and ``grad_step`` are in
    those units.  ``seed`` makes the run reproducible.

    Parameters
    ----------
    rmap : ReturnMap
        The map at the starting parameters.
    z0 : array_like
        A point near the gait's fixed point.
    names : sequence of str
        The parameters varied.
    bounds : mapping of str to (float, float), optional
        The box searched (default: each parameter's range).
    delta_f : float, optional
        The change of the objective a step aims for (< 0).
    refresh : int, optional
        Trials between gradient evaluations.
    max_step : float, optional
        The largest step, in units of ``scales``.
    scales : mapping of str to float, optional
        Each parameter's size (default max(|P|, 1e-3)).
    max_rejections : int, optional
        Stop after this many rejections in a row.
    max_trials : int, optional
        Stop after this many trials.
    seed : int, optional
        The random directions' seed.
    method : {"fd", "variational"}, optional
        How the Jacobians are computed.
    objective : callable, optional
        A function of the eigenvalues (default: max |lambda|).
    grad_step : float, optional
        The gradient's difference step, in units of ``scales``.

    Returns
    -------
    DescentResult

    Raises
    ------
    ModelError
        No or unknown parameter names, bad bounds, or a setting out of range.
    LocomotorRuntimeError
        No fixed point near ``z0`` at the start.
    """
    names = tuple(names)
    if not names:
        raise ModelError("names: give at least one parameter to vary")
    for n in names:
        if n not in rmap.params:
            raise ModelError(f"names: {n!r} is not a parameter of {rmap.model.name!r}; "
                             f"parameters: {', '.join(rmap.params)}")
    delta_f = check_number("delta_f", delta_f, -math.inf, 0.0)
    refresh = check_integer("refresh", refresh, 1, INT64_MAX)
    max_step = check_number("max_step", max_step, 0.0, math.inf)
    max_rejections = check_integer("max_rejections", max_rejections, 1, INT64_MAX)
    max_trials = check_integer("max_trials", max_trials, 1, INT64_MAX)
    grad_step = check_number("grad_step", grad_step, 0.0, 1.0)
    seed = check_integer("seed", seed, 0, INT64_MAX)
    decl = {q.name: q for q in rmap.model.params}
    box = {}
    for n in names:
        lo, hi = (bounds or {}).get(n, (decl[n].low, decl[n].high))
        lo, hi = float(lo), float(hi)
        if not lo < hi:
            raise ModelError(f"bounds[{n!r}] = ({lo}, {hi}); allowed: low < high")
        box[n] = (lo, hi)
    scale = np.array([float((scales or {}).get(n, max(abs(rmap.params[n]), 1e-3))) for n in names])
    rng = np.random.default_rng(seed)

    P = np.array([rmap.params[n] for n in names])
    z, eig, F = _evaluate(rmap, z0, objective, method)
    if z is None:
        raise LocomotorRuntimeError("eigenvalue_descent: no fixed point near z0 at the start")
    start_F = F
    trials: list[DescentTrial] = []

    def at(Pv):
        return rmap.with_params(**dict(zip(names, map(float, Pv))))

    def inside(Pv):
        return all(box[n][0] <= v <= box[n][1] for n, v in zip(names, Pv))

    grad = None
    rejections = 0
    stop = f"{max_trials} trials"
    for trial in range(max_trials):
        if grad is None or trial % refresh == 0:
            grad = np.zeros(len(names))
            for i in range(len(names)):
                h = grad_step * scale[i]
                Fs = []
                for sgn in (1.0, -1.0):
                    Pt = P.copy()
                    Pt[i] += sgn * h
                    Fs.append(_evaluate(at(Pt), z, objective, method)[2] if inside(Pt) else math.nan)
                if all(math.isfinite(v) for v in Fs):
                    grad[i] = (Fs[0] - Fs[1]) / (2 * h) * scale[i]     # dF per unit scaled step
        r = rng.standard_normal(len(names))
        rg = float(r @ grad)
        step = r * (delta_f / rg) if rg != 0.0 else r
        size = float(np.max(np.abs(step)))
        if size > max_step or not math.isfinite(size):
            step = step * (max_step / size) if math.isfinite(size) and size > 0 else r / np.max(np.abs(r)) * max_step
        Pn = P + step * scale
        params_n = dict(zip(names, map(float, Pn)))
        if not inside(Pn):
            trials.append(DescentTrial(params_n, math.nan, False, np.array([]), "outside the bounds"))
            accepted = False
        else:
            try:
                zn, eign, Fn = _evaluate(at(Pn), z, objective, method)
            except (ModelError, LocomotorRuntimeError) as err:
                zn, eign, Fn = None, None, math.nan
                why = str(err)
            else:
                why = "no fixed point found" if zn is None else ""
            accepted = zn is not None and Fn < F
            if zn is not None and not accepted:
                why = "objective not lowered"
            trials.append(DescentTrial(params_n, Fn, accepted, eign if eign is not None else np.array([]), why))
            if accepted:
                P, z, eig, F = Pn, zn, eign, Fn
        rejections = 0 if accepted else rejections + 1
        if rejections >= max_rejections:
            stop = f"{max_rejections} consecutive rejections"
            break
    final = {**rmap.params, **dict(zip(names, map(float, P)))}
    return DescentResult(final, z, F, eig, start_F, trials, stop)
