"""Branch switching at a period doubling: the period-2 branch (fixed points
of R o R) born there, started off the old branch along the eigenvector of
the -1 eigenvalue and then continued like any branch."""
from __future__ import annotations

import math

import numpy as np

from ...engine import status as st
from ...model import ModelError
from ..iterated import iterated_map
from .corrector import (
    _check_step_options, _correct, _fixed_point_system, _MapFamily, _march, _param_reporter, _Raw,
    _StepOptions, _tangent, _unscale_message,
)
from .results import ContinuationResult, SpecialPoint
from .special import _assemble, _detect_kinds

def switch_at_period_doubling(result: ContinuationResult, special: SpecialPoint | None = None, *,
                              eps: float = 1e-3, start: float | None = None, stop: float | None = None,
                              **options) -> ContinuationResult:
    """The period-2 branch born at a period doubling of ``result``.

    R o R has a pitchfork there: the branch of R's fixed point and the
    period-2 branch through it, along the eigenvector v of the -1 eigenvalue.
    The first point solves R(R(z)) = z with the projection of z - z* on v
    fixed at ``eps`` (the parameter free, so a sub- or supercritical
    doubling are found alike); the branch is then continued away from z*
    over [start, stop] (default: ``result``'s range).  ``special``: one of
    ``result.special("period-doubling")`` (default the first).
    ``options``: as for :func:`continuation`.

    Parameters
    ----------
    result : ContinuationResult
        The branch with the period doubling.
    special : SpecialPoint, optional
        The period doubling to switch at (default the first of ``result``).
    eps : float, optional
        The projection on v of the first point's offset from the doubling,
        nonzero; -``eps`` is tried when ``eps`` finds no period-2 point.
    start, stop : float, optional
        The parameter's range for the new branch, containing the doubling
        (default ``result.start``, ``result.stop``).
    **options
        ``ds``, ``ds_min``, ``ds_max``, ``max_points``, ``tol``,
        ``noise_floor``, ``fd_step``, ``detect``, ``param_xtol``,
        ``verdict_tol``, ``progress``: as for :func:`continuation`, with its
        defaults.

    Returns
    -------
    ContinuationResult
        The period-2 branch, of ``iterated_map(result.rmap, 2)``, from its
        first point away from the doubling (direction ``"forward"``), with
        ``origin`` the doubling; no points, with ``failures["start"]``,
        when the map is undefined at the doubling or no period-2 point is
        found next to it.

    Raises
    ------
    ModelError
        ``result`` has no period doubling, ``special`` is not one (or has no
        eigenvector), ``eps`` zero or not finite, the doubling outside
        [start, stop], an unknown option, a step option or ``fd_step`` out
        of range, an unknown kind in ``detect``, or a parameter value the
        branch (or a difference around it) reaches outside the parameter's
        own range.
    """
    pds = result.special("period-doubling")
    if special is None:
        if not pds:
            raise ModelError("the branch has no period doubling to switch at")
        special = pds[0]
    if special.kind != "period-doubling" or special.eigenvector is None:
        raise ModelError(f"switching needs a period-doubling point, got a {special.kind}")
    if not (isinstance(eps, (int, float)) and eps != 0 and math.isfinite(eps)):
        raise ModelError(f"eps = {eps!r} must be a nonzero finite number")
    start = result.start if start is None else float(start)
    stop = result.stop if stop is None else float(stop)
    lo, hi = min(start, stop), max(start, stop)
    if not lo <= special.param <= hi:
        raise ModelError(f"the period doubling at {result.param} = {special.param:g} is outside [{lo:g}, {hi:g}]")
    ds = options.pop("ds", 0.02)
    ds_min = options.pop("ds_min", 1e-7)
    ds_max = options.pop("ds_max", 0.1)
    max_points = options.pop("max_points", 400)
    tol = options.pop("tol", 1e-10)
    noise_floor = options.pop("noise_floor", 1e-8)
    fd_step = options.pop("fd_step", 1e-6)
    detect = options.pop("detect", True)
    param_xtol = options.pop("param_xtol", 1e-10)
    verdict_tol = options.pop("verdict_tol", 1e-6)
    progress = options.pop("progress", None)
    if options:
        raise ModelError(f"unknown option {next(iter(options))!r}")
    _check_step_options(ds, ds_min, ds_max, max_points)
    r2 = iterated_map(result.rmap, 2)
    d = r2.dim
    scale = hi - lo
    fam = _MapFamily(r2, [result.param], [scale], fd_step)
    fam.edges = ((lo, hi),)
    evaluate = _fixed_point_system(fam)
    opts = _StepOptions(ds, ds_min, ds_max, max_points, np.full(d, tol), np.full(d, noise_floor),
                        on_point=_param_reporter(fam, progress))
    w_star = np.append(special.z, special.param / scale)
    empty = ContinuationResult(r2, result.param, start, stop, [], [], {}, {})
    # the hyperplane that fixes the new branch's distance from z* is taken
    # orthogonal to the old branch, so that it cuts the old branch nowhere near
    ev_old = _fixed_point_system(_MapFamily(result.rmap, [result.param], [scale], fd_step))(w_star)
    if isinstance(ev_old, str):
        empty.failures["start"] = empty.messages["start"] = ev_old
        return empty
    t_old = np.linalg.svd(ev_old.A)[2][-1]
    v = np.append(special.eigenvector, 0.0)
    v = v - (v @ t_old) * t_old
    v /= np.linalg.norm(v)
    why = []
    for e in (eps, -eps):
        corr = _correct(evaluate, w_star + e * v, v, v @ w_star + e, opts.tol, opts.noise, 12)
        if not corr.ok:
            why.append(f"eps = {e:g}: {corr.message}")
            continue
        mu_first = float(corr.w[d] * scale)
        img, _, sts = result.rmap.with_params(**{result.param: mu_first}).batch(corr.w[None, :d])
        gap = float(np.max(np.abs(img[0] - corr.w[:d]))) if sts[0] == st.SECTION else math.inf
        if gap > 1e-3 * abs(e):
            break
        why.append(f"eps = {e:g}: the corrector fell back onto the old branch (|R(z) - z| = {gap:.1e})")
    else:
        empty.failures["start"] = empty.messages["start"] = ("no period-2 point next to the doubling: "
                                                             + "; ".join(why))
        return empty
    t_ref = corr.w - w_star
    t0 = _tangent(corr.ev.A, t_ref / np.linalg.norm(t_ref))
    first = _Raw(corr.w, corr.ev, t0, corr.iterations, corr.residual)
    pts, msg, failed = _march(evaluate, first, t0, {d: (lo / scale, hi / scale)}, opts,
                              list(r2.coords) + [result.param])
    msgs = {"forward": _unscale_message(msg, pts, d, fam, result.param)}
    fails = {"forward": msgs["forward"]} if failed else {}
    out = _assemble(r2, result.param, start, stop, [first] + pts, evaluate, fam, _detect_kinds(detect),
                    param_xtol, verdict_tol, msgs, fails, opts)
    out.origin = special
    return out
