"""Two-parameter continuation of a fold or period doubling: the fixed-point
equations plus a minimally augmented test function (Govaerts, *Numerical
Methods for Bifurcations of Dynamical Equilibria*, SIAM 2000, ch. 3),
followed by pseudo-arclength in the plane of the two parameters."""
from __future__ import annotations

from typing import Callable

import numpy as np

from ...engine import status as st
from ...model import ModelError
from ...suggest import did_you_mean
from ..differences import central_jacobian, central_points, central_steps, columns_from_rows
from ..stability import stability
from .corrector import (
    _DIRECTIONS, _check_step_options, _correct, _Eval, _fixed_point_system, _MapFamily, _march, _null_vector,
    _Raw, _StepOptions, _Undefined,
)
from .results import BifurcationCurve, BifurcationCurvePoint, ContinuationResult, SpecialPoint

def _augmented_system(fam: _MapFamily, target: float, b: np.ndarray, c: np.ndarray, g_step: float) -> Callable:
    """w = (z, mu1/s1, mu2/s2) -> [R(z) - z; g] with g the minimally
    augmented test function of M = DzR - target I:
    [[M, b], [c^T, 0]] (v, g) = (0, 1); g = 0 exactly where M is singular."""
    d = fam.d
    base = _fixed_point_system(fam)

    def g_of(DR):
        M = np.zeros((d + 1, d + 1))
        M[:d, :d] = DR - target * np.eye(d)
        M[:d, d] = b
        M[d, :d] = c
        rhs = np.zeros(d + 1)
        rhs[d] = 1.0
        return float(np.linalg.solve(M, rhs)[d])

    def dr_at(mus, Z):
        """DzR at every row of Z (one batch)."""
        rows, hs = [], []
        for z in Z:
            pts, h = fam.z_points(z)
            rows.append(pts)
            hs.append(h)
        out, _, sts = fam.at(mus).batch(np.vstack(rows))
        if np.any(sts != st.SECTION):
            return None
        return [columns_from_rows(out[2 * d * k: 2 * d * (k + 1)], hs[k]) for k in range(len(Z))]

    def evaluate(w):
        ev = base(w)
        if isinstance(ev, str):
            return ev
        z, mus = w[:d], fam.mus(w)
        g0 = g_of(ev.DR)
        hz = central_steps(z, g_step)
        Zs = central_points(z, hz)
        DRs = dr_at(mus, Zs)
        if DRs is None:
            return "return map undefined next to the point (test-function difference)"
        row = np.zeros(d + len(mus))
        row[:d] = columns_from_rows([[g_of(DR)] for DR in DRs], hz)[0]

        def g_at(m2):
            DR2 = dr_at(m2, [z])
            if DR2 is None:
                raise _Undefined("return map undefined next to the point (test-function difference)")
            return g_of(DR2[0])

        if len(mus):
            try:
                row[d:] = central_jacobian(g_at, mus, g_step)[0] * fam.scales
            except _Undefined as exc:
                return str(exc)
        return _Eval(np.append(ev.H, g0), np.vstack([ev.A, row]), ev.DR)

    return evaluate


def continue_bifurcation(result: ContinuationResult, special: SpecialPoint, param2: str,
                         start2: float, stop2: float, *, bounds1: tuple[float, float] | None = None,
                         ds: float = 0.02, ds_min: float = 1e-6, ds_max: float = 0.1, max_points: int = 200,
                         directions: str = "both", tol: float = 1e-10, noise_floor: float = 1e-7,
                         g_tol: float = 1e-8, g_noise: float = 1e-5, fd_step: float = 1e-6,
                         g_step: float = 1e-4) -> BifurcationCurve:
    """The curve of a located fold or period doubling of ``result`` in the
    plane of ``result.param`` and ``param2`` (over [start2, stop2] and
    ``bounds1``, default ``result``'s range).

    Unknowns (z, mu1, mu2); equations R(z) - z = 0 and g = 0, g the
    minimally augmented test function of DR - I (fold) or DR + I (period
    doubling), bordered by the null vectors at the located point; steps by
    pseudo-arclength in the plane, each parameter in units of its range.
    The derivatives of g are differences of finite-difference Jacobians
    (step ``g_step``), so its residual is only trusted to ``g_noise``.

    Parameters
    ----------
    result : ContinuationResult
        The branch the bifurcation was found on.
    special : SpecialPoint
        A fold or period doubling of ``result``.
    param2 : str
        The second parameter, not ``result.param``.
    start2, stop2 : float
        The second parameter's range, containing its value on the branch.
    bounds1 : (float, float), optional
        The range of ``result.param`` (default ``result``'s).
    ds, ds_min, ds_max : float, optional
        The first, smallest and largest arclength steps, as for
        :func:`continuation`.
    max_points : int, optional
        The points of each direction at most, as for :func:`continuation`.
    directions : {"both", "forward", "backward"}, optional
        Which way to follow the curve from the located point.
    tol, noise_floor : float, optional
        As for :func:`continuation`, for the fixed-point equations.
    g_tol, g_noise : float, optional
        The same for g.
    fd_step : float, optional
        The relative step of the central differences of R, in (0, 0.1).
    g_step : float, optional
        The relative step of the differences of g.

    Returns
    -------
    BifurcationCurve
        The curve's points in order (the backward half reversed, the
        refined point, the forward half) and why each direction stopped; no
        points, with ``failures["start"]``, when the located point could not
        be refined onto g = 0.

    Raises
    ------
    ModelError
        ``special`` neither a fold nor a period doubling, ``directions``
        not one of the three, ``param2`` the branch's parameter or unknown,
        its value outside [start2, stop2], ``start2 == stop2``, a step
        option or ``fd_step`` out of range, or a parameter value the curve
        (or a difference around it) reaches outside the parameter's own
        range.
    ReturnMapError
        The map undefined at or next to ``special``'s point (its Jacobian
        there borders g).
    """
    if special.kind not in ("fold", "period-doubling"):
        raise ModelError(f"two-parameter continuation of a {special.kind!r}; allowed: fold, period-doubling")
    if directions not in _DIRECTIONS:
        raise ModelError(f"directions = {directions!r}; allowed: {', '.join(_DIRECTIONS)}")
    if param2 == result.param:
        raise ModelError(f"param2 = {param2!r} must differ from the branch's parameter")
    _check_step_options(ds, ds_min, ds_max, max_points)
    rmap = result.rmap
    mu1 = float(special.param)
    mu2 = float(rmap.params[param2]) if param2 in rmap.params else None
    if mu2 is None:
        raise ModelError(f"unknown parameter {param2!r}; valid: {', '.join(rmap.model.param_names)}"
                         + did_you_mean(param2, rmap.model.param_names))
    lo2, hi2 = min(start2, stop2), max(start2, stop2)
    if not lo2 <= mu2 <= hi2:
        raise ModelError(f"{param2} = {mu2:g} (the branch's value) is outside [{lo2:g}, {hi2:g}]")
    lo1, hi1 = (min(result.start, result.stop), max(result.start, result.stop)) if bounds1 is None else \
        (min(bounds1), max(bounds1))
    s1, s2 = hi1 - lo1, hi2 - lo2
    if not s2 > 0:
        raise ModelError("start2 = stop2: the range of the second parameter is empty")
    target = -1.0 if special.kind == "period-doubling" else 1.0
    d = rmap.dim
    fam = _MapFamily(rmap, [result.param, param2], [s1, s2], fd_step)
    fam.edges = ((lo1, hi1), (lo2, hi2))
    rm = fam.at([mu1, mu2])
    J = np.linalg.svd(stability(rm, special.z).jacobian - target * np.eye(d))
    b, c = J[0][:, -1], J[2][-1]
    evaluate = _augmented_system(fam, target, b, c, g_step)
    opts = _StepOptions(ds, ds_min, ds_max, max_points, np.append(np.full(d, tol), g_tol),
                        np.append(np.full(d, noise_floor), g_noise))
    w_guess = np.concatenate([special.z, [mu1 / s1, mu2 / s2]])
    e2 = np.zeros(d + 2)
    e2[-1] = 1.0
    corr = _correct(evaluate, w_guess, e2, mu2 / s2, opts.tol, opts.noise, 12)
    curve = BifurcationCurve(rmap, special.kind, (result.param, param2), [], {}, {})
    if not corr.ok:
        curve.failures["start"] = curve.messages["start"] = f"could not refine the {special.kind}: {corr.message}"
        return curve
    t0 = _null_vector(corr.ev.A, d + 1, 1.0)
    first = _Raw(corr.w, corr.ev, t0, corr.iterations, corr.residual)
    bounds = {d: (lo1 / s1, hi1 / s1), d + 1: (lo2 / s2, hi2 / s2)}
    names = list(rmap.coords) + [result.param, param2]
    fwd, bwd = [], []
    if directions in ("forward", "both"):
        fwd, msg, failed = _march(evaluate, first, t0, bounds, opts, names)
        curve.messages["forward"] = msg
        if failed:
            curve.failures["forward"] = msg
    if directions in ("backward", "both"):
        bwd, msg, failed = _march(evaluate, first, -t0, bounds, opts, names)
        curve.messages["backward"] = msg
        if failed:
            curve.failures["backward"] = msg
    for r in bwd[::-1] + [first] + fwd:
        m = fam.mus(r.w)
        curve.points.append(BifurcationCurvePoint((float(m[0]), float(m[1])), r.w[:d].copy(),
                                                  np.linalg.eigvals(r.ev.DR), float(np.max(np.abs(r.ev.H[:d])))))
    return curve
