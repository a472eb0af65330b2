"""One-parameter continuation: :func:`continuation` follows the branch of
fixed points F(z, mu) = R(z; mu) - z = 0 in (z, mu) from a fixed point found
by Newton, forward, backward or both, through folds where natural-parameter
stepping in mu loses the branch.  The parameter is measured in units of the
range (|stop - start|) so that ``ds`` is comparable across models."""
from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from ...model import ModelError
from ..stability import find_fixed_point
from .corrector import (
    _DIRECTIONS, _check_step_options, _fixed_point_system, _MapFamily, _march, _null_vector, _param_reporter,
    _Raw, _StepOptions, _unscale_message,
)
from .results import ContinuationResult
from .special import _assemble, _detect_kinds

def continuation(rmap, param: str, start: float, stop: float, guess, *, at: float | None = None,
                 ds: float = 0.02, ds_min: float = 1e-7, ds_max: float = 0.1, max_points: int = 400,
                 directions: str = "forward", tol: float = 1e-10, noise_floor: float = 1e-8,
                 fd_step: float = 1e-6, detect: bool | Sequence[str] = True,
                 param_xtol: float = 1e-10, verdict_tol: float = 1e-6,
                 progress: Callable[[float], None] | None = None) -> ContinuationResult:
    """Follow a branch of fixed points of ``rmap`` in ``param`` over [start, stop].

    ``rmap``: a :class:`ReturnMap` or an :func:`iterated_map`.  The first
    point is the fixed point at ``at`` (default ``start``) that
    :func:`find_fixed_point` finds from ``guess`` (a sequence, or a mapping
    by coordinate name).  ``directions``:
    ``"forward"`` (towards ``stop``), ``"backward"`` or ``"both"``; each
    direction ends where the branch leaves [start, stop] (its last point
    exactly on the end), after ``max_points`` points or at a failure (kept in
    ``failures`` with its message, never raised).

    ``ds``, ``ds_min``, ``ds_max``: arclength steps, the parameter measured
    in units of |stop - start|.  ``tol``: the corrector's residual
    |R(z) - z| (relative to max(1, |z|)); below ``noise_floor`` a corrector
    that stops contracting is accepted (the map's integration error).
    ``detect``: True, False or the kinds to look for (see SPECIAL_KINDS);
    special points are located to ``param_xtol`` in the parameter.
    ``progress``: called with the parameter value of each point found (a
    progress display).

    Parameters
    ----------
    rmap : ReturnMap or IteratedMap
        The map.
    param : str
        The parameter to follow the branch in.
    start, stop : float
        The parameter's range; ``"forward"`` heads towards ``stop``.
    guess : array_like or mapping of str to float
        The start of Newton for the first point.
    at : float, optional
        The parameter value of the first point, in [start, stop] (default
        ``start``).
    ds : float, optional
        The first arclength step; ``ds_min <= ds <= ds_max``.
    ds_min : float, optional
        The smallest step: a direction that needs a smaller one ends on a
        failure.
    ds_max : float, optional
        The largest step.
    max_points : int, optional
        The points of each direction at most, the first point included;
        at least 2.
    directions : {"forward", "backward", "both"}, optional
        Which way to follow the branch from the first point.
    tol : float, optional
        The corrector's residual at which a point is accepted.
    noise_floor : float, optional
        The residual below which a corrector that stops contracting is
        accepted.
    fd_step : float, optional
        The relative step of the central differences in z and ``param``, in
        (0, 0.1).
    detect : bool or sequence of str, optional
        True for every kind of SPECIAL_KINDS, False (or None) for none, or
        the kinds.
    param_xtol : float, optional
        The accuracy in ``param`` of the located special points.
    verdict_tol : float, optional
        The band around |lambda| = 1 that each point's verdict calls neutral.
    progress : callable, optional
        Called with the parameter value of each point after the first.

    Returns
    -------
    ContinuationResult
        The branch, its special points and why each direction stopped; no
        points, with ``failures["start"]``, when there is no fixed point at
        ``at`` from ``guess`` or the map is undefined next to it.

    Raises
    ------
    ModelError
        ``directions`` not one of the three; ``ds``, ``ds_min``, ``ds_max``
        not positive or out of order; ``max_points`` not an integer >= 2;
        ``start`` or ``stop`` not finite, or equal; ``at`` outside [start,
        stop]; an unknown kind in ``detect``; an unknown ``param``;
        ``fd_step`` out of range; a ``guess`` that is not a point of the
        map's section; a parameter value the branch (or a difference around
        it) reaches outside the parameter's own range.
    """
    if not isinstance(directions, str) or directions not in _DIRECTIONS:
        raise ModelError(f"directions = {directions!r}; allowed: {', '.join(_DIRECTIONS)}")
    _check_step_options(ds, ds_min, ds_max, max_points)
    for name, v in (("start", start), ("stop", stop)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)):
            raise ModelError(f"{name} = {v!r} must be a finite number")
    start, stop = float(start), float(stop)
    if start == stop:
        raise ModelError(f"start = stop = {start:g}: the range is empty")
    at = start if at is None else float(at)
    lo, hi = min(start, stop), max(start, stop)
    if not lo <= at <= hi:
        raise ModelError(f"at = {at:g} is out of range; allowed: [{lo:g}, {hi:g}]")
    kinds = _detect_kinds(detect)
    scale = hi - lo
    fam = _MapFamily(rmap, [param], [scale], fd_step)
    fam.edges = ((lo, hi),)
    evaluate = _fixed_point_system(fam)
    rm0 = fam.at([at])
    fp = find_fixed_point(rm0, rm0.point(guess))
    empty = ContinuationResult(rmap, param, start, stop, [], [], {}, {})
    if not fp.converged:
        empty.failures["start"] = empty.messages["start"] = (
            f"no fixed point at {param} = {at:.10g} from the guess: {fp.message}")
        return empty
    d = rmap.dim
    w0 = np.append(fp.z, at / scale)
    ev0 = evaluate(w0)
    if isinstance(ev0, str):
        empty.failures["start"] = empty.messages["start"] = ev0
        return empty
    sign = 1.0 if stop > start else -1.0
    t0 = _null_vector(ev0.A, d, sign)
    first = _Raw(w0, ev0, t0, fp.iterations, fp.residual)
    opts = _StepOptions(ds, ds_min, ds_max, max_points, np.full(d, tol), np.full(d, noise_floor),
                        on_point=_param_reporter(fam, progress))
    bounds = {d: (lo / scale, hi / scale)}
    names = list(rmap.coords) + [param]
    messages, failures = {}, {}
    fwd, bwd = [], []
    if directions in ("forward", "both"):
        fwd, msg, failed = _march(evaluate, first, t0, bounds, opts, names)
        messages["forward"] = _unscale_message(msg, fwd, d, fam, param)
        if failed:
            failures["forward"] = messages["forward"]
    if directions in ("backward", "both"):
        bwd, msg, failed = _march(evaluate, first, -t0, bounds, opts, names)
        messages["backward"] = _unscale_message(msg, bwd, d, fam, param)
        if failed:
            failures["backward"] = messages["backward"]
        for r in bwd:
            r.t = -r.t
    raws = bwd[::-1] + [first] + fwd
    return _assemble(rmap, param, start, stop, raws, evaluate, fam, kinds, param_xtol, verdict_tol,
                     messages, failures, opts)
