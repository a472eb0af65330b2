"""Special points of a branch: test functions, evaluated at every point,
that change sign between consecutive points at a special point (Kuznetsov,
*Elements of Applied Bifurcation Theory*, 3rd ed., Springer 2004, sec.
10.2-10.3 and 10.7), and their location.

* fold (limit point): the parameter component of the tangent;
* branch point: det of the bordered Jacobian [DzF, DmuF; tangent];
* period doubling: det(DR + I) (a real eigenvalue through -1);
* Neimark-Sacker: the bialternate-product determinant
  prod_{i<j} (lambda_i lambda_j - 1) (a complex pair through |lambda| = 1;
  a real pair with lambda_i lambda_j = 1, a neutral saddle, is discarded);
* complex-real: the discriminant prod_{i<j} (lambda_i - lambda_j)^2 of the
  characteristic polynomial, whose sign is (-1)^(number of complex pairs).

Each is located by Brent's method on the test function along the chord
between the two points, every trial point corrected back onto the branch.
:func:`_assemble` turns the corrector's raw points into a
:class:`ContinuationResult` with its located special points.
"""
from __future__ import annotations

import numpy as np

from ...model import ModelError
from .corrector import _correct, _Eval, _Raw, _tangent
from .results import SPECIAL_KINDS, ContinuationPoint, ContinuationResult, SpecialPoint

def _pairs(ev):
    n = len(ev)
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def _test_values(ev: _Eval, t: np.ndarray) -> dict:
    lam = np.linalg.eigvals(ev.DR)
    d = len(lam)
    out = {
        "fold": float(t[d]),
        "branch-point": float(np.linalg.det(np.vstack([ev.A, t]))),
        "period-doubling": float(np.real(np.prod(lam + 1.0))),
    }
    if d >= 2:
        out["neimark-sacker"] = float(np.real(np.prod([lam[i] * lam[j] - 1.0 for i, j in _pairs(lam)])))
        out["complex-real"] = float(np.real(np.prod([(lam[i] - lam[j]) ** 2 for i, j in _pairs(lam)])))
    return out


def _critical_vector(DR, target) -> np.ndarray:
    """Unit real null vector of DR - target I (smallest singular direction)."""
    v = np.linalg.svd(DR - target * np.eye(len(DR)))[2][-1]
    i = int(np.argmax(np.abs(v)))
    return v if v[i] > 0 else -v


def _has_unit_pair(lam, tol=1e-4) -> bool:
    return any(abs(e.imag) > 1e-9 and abs(abs(e) - 1.0) < tol for e in lam)


def _detect_kinds(detect) -> tuple[str, ...]:
    if detect is True:
        return tuple(SPECIAL_KINDS)
    if detect is False or detect is None:
        return ()
    kinds = tuple(detect)
    for k in kinds:
        if k not in SPECIAL_KINDS:
            raise ModelError(f"detect: unknown kind {k!r}; allowed: {', '.join(SPECIAL_KINDS)}")
    return kinds


def _point(raw: _Raw, d, fam, verdict_tol) -> ContinuationPoint:
    return ContinuationPoint(float(fam.mus(raw.w)[0]), raw.w[:d].copy(), np.linalg.eigvals(raw.ev.DR),
                             float(raw.residual), int(raw.iterations), raw.t.copy(),
                             _test_values(raw.ev, raw.t), verdict_tol)


def _assemble(rmap, param, start, stop, raws, evaluate, fam, kinds, param_xtol, verdict_tol,
              messages, failures, opts) -> ContinuationResult:
    d = rmap.dim
    scale = fam.scales[0]
    points = [_point(r, d, fam, verdict_tol) for r in raws]
    specials = []
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        for kind in kinds:
            ga, gb = a.test_values.get(kind), b.test_values.get(kind)
            if ga is None or gb is None or not (ga * gb < 0):
                continue
            sp = _locate(evaluate, raws[i], raws[i + 1], kind, i, d, scale, param_xtol, opts)
            if sp is not None:
                specials.append(sp)
    return ContinuationResult(rmap, param, start, stop, points, specials, messages, failures)


def _locate(evaluate, ra: _Raw, rb: _Raw, kind, index, d, scale, param_xtol, opts) -> SpecialPoint | None:
    """Brent's method on the test function along the chord from ra to rb,
    each trial point corrected onto the branch (constraint: its projection on
    the chord)."""
    chord = rb.w - ra.w
    length = float(np.linalg.norm(chord))
    c = chord / length
    cache = {}

    def on_branch(s):
        if s in cache:
            return cache[s]
        if s == 0.0:
            out = (ra.w, ra.ev, ra.t)
        elif s == length:
            out = (rb.w, rb.ev, rb.t)
        else:
            corr = _correct(evaluate, ra.w + s * c, c, c @ ra.w + s, opts.tol, opts.noise, opts.max_corrector)
            if not corr.ok:
                raise _LocateError(corr.message)
            out = (corr.w, corr.ev, _tangent(corr.ev.A, ra.t))
        cache[s] = out
        return out

    def g(s):
        w, ev, t = on_branch(s)
        return _test_values(ev, t)[kind]

    message = "located"
    located = True
    xtol = max(min(param_xtol / scale, 1e-6 * length), 1e-15)
    try:
        from scipy.optimize import brentq  # here: scipy.optimize costs 0.3 s of every start

        s_star = brentq(g, 0.0, length, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=100)
        w, ev, t = on_branch(s_star)
    except _LocateError as exc:
        located, message = False, f"location failed ({exc}); interpolated"
        ga, gb = g(0.0), g(length)
        s_star = length * ga / (ga - gb)
        w, ev, t = ra.w + s_star * c, ra.ev, ra.t
    lam = np.linalg.eigvals(ev.DR)
    if located and kind == "neimark-sacker" and not _has_unit_pair(lam):
        return None  # a neutral saddle: lambda_i lambda_j = 1 for a real pair, no bifurcation
    vec = None
    if kind == "period-doubling":
        vec = _critical_vector(ev.DR, -1.0)
    elif kind == "fold":
        vec = _critical_vector(ev.DR, 1.0)
    return SpecialPoint(kind, index, float(w[d] * scale), w[:d].copy(), lam,
                        _test_values(ev, t)[kind], located, message, vec)


class _LocateError(RuntimeError):
    pass
