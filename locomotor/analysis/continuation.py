"""Pseudo-arclength continuation of fixed points of return maps, with
detection and location of their bifurcations.

The branch is the solution curve of F(z, mu) = R(z; mu) - z in (z, mu).
From a point on it the predictor steps along the tangent (the null vector of
[DzF, DmuF]); the corrector is Newton on F = 0 bordered by the arclength
condition, so it passes folds, where natural-parameter stepping in mu loses
the branch.  The step adapts: halved when Newton fails or the tangent turns
too far, shrunk when Newton needs many iterations, grown after easy steps.
The parameter is measured in units of the range (|stop - start|) so that
``ds`` is comparable across models.  Derivatives are central differences of
the map: one compiled batch at mu (DzR) and one point at each of mu +- h.

Test functions, evaluated at every point, change sign between consecutive
points at a special point (Kuznetsov, *Elements of Applied Bifurcation
Theory*, 3rd ed., Springer 2004, sec. 10.2-10.3 and 10.7):

* fold (limit point): the parameter component of the tangent;
* branch point: det of the bordered Jacobian [DzF, DmuF; tangent];
* period doubling: det(DR + I) (a real eigenvalue through -1);
* Neimark-Sacker: the bialternate-product determinant
  prod_{i<j} (lambda_i lambda_j - 1) (a complex pair through |lambda| = 1;
  a real pair with lambda_i lambda_j = 1, a neutral saddle, is discarded);
* complex-real: the discriminant prod_{i<j} (lambda_i - lambda_j)^2 of the
  characteristic polynomial, whose sign is (-1)^(number of complex pairs).

Each is then located by Brent's method on the test function along the chord
between the two points, every trial point corrected back onto the branch.

Also here: branch switching at a period doubling onto the period-2 branch
(fixed points of R o R), and the continuation of a fold or period doubling
in two parameters (the fixed-point equations plus a minimally augmented test
function, Govaerts, *Numerical Methods for Bifurcations of Dynamical
Equilibria*, SIAM 2000, ch. 3).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..engine import status as st
from ..model import ModelError
from ..suggest import did_you_mean
from .differences import central_jacobian, central_points, central_steps, columns_from_rows
from .iterated import IteratedMap, iterated_map
from .returnmap import ReturnMap, outcome_of_return
from .stability import Stability, find_fixed_point, stability, verdict_of

__all__ = [
    "continuation", "ContinuationResult", "ContinuationPoint", "SpecialPoint",
    "switch_at_period_doubling", "continue_bifurcation", "BifurcationCurve", "BifurcationCurvePoint",
    "SPECIAL_KINDS", "Branch", "continue_fixed_points", "locate_crossing",
]

# kind -> short label used in figures and the CLI
SPECIAL_KINDS = {
    "fold": "LP",
    "branch-point": "BP",
    "period-doubling": "PD",
    "neimark-sacker": "NS",
    "complex-real": "CR",
}


# ---------------------------------------------------------------- results
@dataclass(frozen=True)
class ContinuationPoint:
    """One point of a branch: ``param`` value, fixed point ``z``, the
    eigenvalues of DR there, max |lambda|, verdict and residual |R(z) - z|."""

    param: float
    z: np.ndarray
    eigenvalues: np.ndarray
    residual: float
    iterations: int
    tangent: np.ndarray = field(repr=False)
    test_values: dict = field(repr=False, default_factory=dict)
    verdict_tol: float = 1e-6

    @property
    def max_modulus(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def verdict(self) -> str:
        return verdict_of(self.eigenvalues, self.verdict_tol)

    @property
    def stable(self) -> bool:
        return self.verdict == "stable"

    def __repr__(self) -> str:
        z = ", ".join(f"{v:.8g}" for v in self.z)
        return (f"<ContinuationPoint at {self.param:.10g}: z = ({z}), max |lambda| = {self.max_modulus:.6g}, "
                f"{self.verdict}>")

    def as_dict(self, coords: Sequence[str]) -> dict:
        return {
            "param": float(self.param),
            "fixed_point": dict(zip(coords, map(float, self.z))),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "max_modulus": self.max_modulus,
            "verdict": self.verdict,
            "residual": _finite(self.residual),
            "corrector_iterations": int(self.iterations),
        }


@dataclass(frozen=True)
class SpecialPoint:
    """A located bifurcation between points ``index`` and ``index + 1``.

    ``located`` is False (with ``message`` saying why) when the accurate
    location failed; ``param`` and ``z`` are then interpolated.
    ``eigenvector``: for a period doubling, the eigenvector of the -1
    eigenvalue; for a fold, of the +1 eigenvalue (real, unit length)."""

    kind: str
    index: int
    param: float
    z: np.ndarray
    eigenvalues: np.ndarray
    test_value: float
    located: bool
    message: str
    eigenvector: np.ndarray | None = None

    @property
    def label(self) -> str:
        return SPECIAL_KINDS[self.kind]

    def __repr__(self) -> str:
        ev = ", ".join(_complex_text(e) for e in self.eigenvalues)
        return (f"<SpecialPoint {self.label} ({self.kind}) at {self.param:.10g}"
                + ("" if self.located else f", not located: {self.message}") + f"; eigenvalues {ev}>")

    def as_dict(self, coords: Sequence[str]) -> dict:
        out = {
            "kind": self.kind, "label": self.label, "index": int(self.index), "param": float(self.param),
            "fixed_point": dict(zip(coords, map(float, self.z))),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "test_value": _finite(self.test_value), "located": bool(self.located), "message": self.message,
        }
        if self.kind == "neimark-sacker":
            pair = self.eigenvalues[np.argmax(np.abs(self.eigenvalues.imag))]
            out["angle"] = float(abs(np.angle(pair)))
        return out


@dataclass
class ContinuationResult:
    """A branch of fixed points: ``points`` in order along the branch (for
    ``directions="both"`` the backward half reversed, then the forward
    half), the ``special_points`` found between them, and per direction the
    reason it stopped (``messages``); ``failures`` lists the directions that
    ended on a failure rather than at a range end."""

    rmap: object
    param: str
    start: float
    stop: float
    points: list[ContinuationPoint]
    special_points: list[SpecialPoint]
    messages: dict[str, str]
    failures: dict[str, str]
    origin: SpecialPoint | None = None   # the period doubling a switched branch was born at

    @property
    def coords(self) -> tuple[str, ...]:
        return self.rmap.coords

    @property
    def params(self) -> np.ndarray:
        return np.array([p.param for p in self.points])

    @property
    def fixed_points(self) -> np.ndarray:
        return np.array([p.z for p in self.points]).reshape(len(self.points), self.rmap.dim)

    @property
    def max_modulus(self) -> np.ndarray:
        return np.array([p.max_modulus for p in self.points])

    @property
    def stable(self) -> np.ndarray:
        return np.array([p.stable for p in self.points], dtype=bool)

    @property
    def period(self) -> int:
        """How many returns of the underlying map one point of this branch is."""
        return self.rmap.n if isinstance(self.rmap, IteratedMap) else 1

    def special(self, kind: str) -> list[SpecialPoint]:
        if kind not in SPECIAL_KINDS:
            raise ModelError(f"kind = {kind!r}; allowed: {', '.join(SPECIAL_KINDS)}")
        return [s for s in self.special_points if s.kind == kind]

    def as_dict(self) -> dict:
        """Everything as plain JSON-safe values (NaN and inf become None)."""
        return {
            "model": self.rmap.model.name, "section": self.rmap.section.name, "param": self.param,
            "start": float(self.start), "stop": float(self.stop), "period": self.period,
            "params": {k: _finite(v) for k, v in self.rmap.params.items()},
            "fixed": {k: _finite(v) for k, v in self.rmap.fixed.items()},
            "coords": list(self.coords),
            "points": [p.as_dict(self.coords) for p in self.points],
            "special_points": [s.as_dict(self.coords) for s in self.special_points],
            "messages": dict(self.messages), "failures": dict(self.failures),
            "born_at": None if self.origin is None else self.origin.as_dict(self.coords),
        }

    def __repr__(self) -> str:
        head = (f"<ContinuationResult {self.rmap.model.name}, section {self.rmap.section.name}: period-{self.period} "
                f"branch in {self.param}, {len(self.points)} points")
        if self.points:
            head += (f" from {float(np.min(self.params)):.8g} to {float(np.max(self.params)):.8g} "
                     f"({int(np.sum(self.stable))} stable)")
        lines = [head + ">"]
        if self.special_points:
            lines.append("  special points: " + ", ".join(f"{s.label} at {self.param} = {s.param:.8g}"
                                                          for s in self.special_points))
        if self.origin is not None:
            lines.append(f"  born at the {self.origin.kind} at {self.param} = {self.origin.param:.8g}")
        lines += [f"  {direction}: {msg}" for direction, msg in self.messages.items()]
        return "\n".join(lines)

    def to_dataframe(self):
        """One row per point (needs pandas)."""
        try:
            import pandas as pd  # pandas: the optional 'data' extra
        except ImportError:  # pragma: no cover - depends on the environment
            raise ModelError("to_dataframe needs pandas (pip install pandas)") from None
        rows = []
        for p in self.points:
            row = {self.param: p.param, **dict(zip(self.coords, p.z)), "max_modulus": p.max_modulus,
                   "verdict": p.verdict, "residual": p.residual}
            for i, e in enumerate(p.eigenvalues):
                row[f"lambda{i}"] = complex(e)
            rows.append(row)
        return pd.DataFrame(rows)


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _complex_text(e) -> str:
    e = complex(e)
    return f"{e.real:.6g}" if e.imag == 0 else f"{e.real:.6g}{e.imag:+.6g}j"


# ---------------------------------------------------------------- the maps at other parameters
class _MapFamily:
    """A return map at any values of some parameters, with central
    differences of R in z (one batch) and in each parameter."""

    def __init__(self, rmap, names: Sequence[str], scales: Sequence[float], fd_step: float):
        for name in names:
            if name not in rmap.model.param_names:
                raise ModelError(f"unknown parameter {name!r}; valid: {', '.join(rmap.model.param_names)}"
                                 + did_you_mean(name, rmap.model.param_names))
        if not (isinstance(fd_step, float) or isinstance(fd_step, int)) or not 0 < fd_step < 0.1:
            raise ModelError(f"fd_step = {fd_step!r} is out of range; allowed: (0, 0.1)")
        self.rmap, self.names, self.scales = rmap, tuple(names), np.asarray(scales, float)
        self.d = rmap.dim
        self.fd_step = float(fd_step)
        self._cache: dict[tuple, object] = {}

    def at(self, mus) -> object:
        key = tuple(float(m) for m in mus)
        rm = self._cache.get(key)
        if rm is None:
            if len(self._cache) > 64:
                self._cache.clear()
            rm = self.rmap.with_params(**dict(zip(self.names, key)))
            self._cache[key] = rm
        return rm

    edges: tuple = ()

    def mus(self, w) -> np.ndarray:
        """The parameters of the scaled unknowns w; a range end that the
        scaling rounds (u = mu / scale) comes back exactly."""
        m = w[self.d:] * self.scales
        for k, ends in enumerate(self.edges):
            for e in ends:
                if abs(m[k] - e) <= 8 * np.finfo(float).eps * max(abs(e), self.scales[k]):
                    m[k] = e
        return m

    def z_points(self, z, rel=None) -> tuple[np.ndarray, np.ndarray]:
        """The central-difference points around z and their steps."""
        h = central_steps(z, self.fd_step if rel is None else rel)
        return central_points(z, h), h



@dataclass
class _Eval:
    H: np.ndarray          # residuals
    A: np.ndarray          # their Jacobian in the scaled unknowns
    DR: np.ndarray         # DzR at the point


class _Undefined(Exception):
    """A return map undefined at a difference point (its message says where)."""


def _fixed_point_system(fam: _MapFamily) -> Callable:
    """w = (z, mu / scale) -> F = R(z) - z and [DzF, DmuF * scale]."""
    d = fam.d

    def evaluate(w):
        z = w[:d]
        mus = fam.mus(w)
        pts, h = fam.z_points(z)
        out, _, sts = fam.at(mus).batch(np.vstack([z, pts]))
        if np.any(sts != st.SECTION):
            bad = int(sts[np.flatnonzero(sts != st.SECTION)[0]])
            return f"return map undefined at or next to the point: {outcome_of_return(fam.rmap.model, bad)}"
        DR = columns_from_rows(out[1:], h)
        A = np.zeros((d, d + len(mus)))
        A[:, :d] = DR - np.eye(d)

        def image(m2):
            o, _, s = fam.at(m2).batch(z[None, :])
            if s[0] != st.SECTION:
                k = int(np.flatnonzero(m2 != mus)[0])
                raise _Undefined(f"return map undefined at {fam.names[k]} = {m2[k]:.10g} "
                                 f"(parameter difference): {outcome_of_return(fam.rmap.model, int(s[0]))}")
            return o[0]

        if len(mus):
            try:
                A[:, d:] = central_jacobian(image, mus, fam.fd_step) * fam.scales
            except _Undefined as exc:
                return str(exc)
        return _Eval(out[0] - z, A, DR)

    return evaluate


# ---------------------------------------------------------------- the corrector and the stepper
@dataclass
class _Correction:
    ok: bool
    w: np.ndarray
    ev: _Eval | None
    iterations: int
    residual: float
    message: str


def _correct(evaluate, w, c, b, tol, noise, max_iter) -> _Correction:
    """Newton on [H(w); c.w - b] = 0 from w (c.w = b holds after each step:
    the condition is linear)."""
    res_prev = math.inf
    for it in range(max_iter + 1):
        ev = evaluate(w)
        if isinstance(ev, str):
            return _Correction(False, w, None, it, math.nan, ev)
        res = np.abs(ev.H)
        scale = max(1.0, float(np.max(np.abs(w))))
        r = float(np.max(res / tol))
        if r <= scale:
            return _Correction(True, w, ev, it, float(np.max(res)), "converged")
        if it > 0 and r > 0.5 * res_prev:
            # no longer contracting: the map's own noise is the limit when small enough
            if np.all(res <= noise * scale):
                return _Correction(True, w, ev, it, float(np.max(res)),
                                   f"converged to the map's accuracy (residual {np.max(res):.1e})")
            if r > 4.0 * res_prev or it >= 3:
                return _Correction(False, w, ev, it, float(np.max(res)),
                                   f"Newton corrector stalled (residual {np.max(res):.2e})")
        if it == max_iter:
            break
        res_prev = r
        M = np.vstack([ev.A, c])
        try:
            dw = np.linalg.solve(M, -np.concatenate([ev.H, [c @ w - b]]))
        except np.linalg.LinAlgError:
            return _Correction(False, w, ev, it, float(np.max(res)), "singular bordered Jacobian")
        w = w + dw
    return _Correction(False, w, None, max_iter, math.nan,
                       f"Newton corrector did not converge in {max_iter} iterations")


def _tangent(A, ref) -> np.ndarray:
    M = np.vstack([A, ref])
    rhs = np.zeros(len(ref))
    rhs[-1] = 1.0
    try:
        t = np.linalg.solve(M, rhs)
    except np.linalg.LinAlgError:
        t = np.linalg.svd(A)[2][-1]
        t = t if t @ ref >= 0 else -t
    return t / np.linalg.norm(t)


def _null_vector(A, sign_index, sign) -> np.ndarray:
    t = np.linalg.svd(A)[2][-1]
    if t[sign_index] * sign < 0 or (t[sign_index] == 0 and sign < 0):
        t = -t
    return t


@dataclass
class _Raw:
    w: np.ndarray
    ev: _Eval
    t: np.ndarray
    iterations: int
    residual: float


@dataclass
class _StepOptions:
    ds: float
    ds_min: float
    ds_max: float
    max_points: int
    tol: np.ndarray
    noise: np.ndarray
    max_corrector: int = 8
    min_cos: float = 0.9
    on_point: Callable | None = None   # called with each accepted point's w (progress)


def _march(evaluate, first: _Raw, t0, bounds, opts: _StepOptions, names) -> tuple[list[_Raw], str, bool]:
    """Pseudo-arclength steps from ``first`` along ``t0`` until a parameter
    leaves its range (the last point then lies exactly on the range end),
    ``max_points`` or a failure.  ``bounds``: {index in w: (lo, hi)} in the
    scaled unknowns.  Returns (points after ``first``, message, failed)."""
    pts: list[_Raw] = []
    prev, t = first, t0
    ds = opts.ds
    n = len(first.w)
    tiny_steps = 0
    while len(pts) + 1 < opts.max_points:
        ds_try = ds
        while True:
            w_pred = prev.w + ds_try * t
            landing = None
            frac = 1.0
            for j, (lo, hi) in bounds.items():
                if lo < w_pred[j] < hi:
                    continue
                edge = lo if w_pred[j] <= lo else hi
                f = (edge - prev.w[j]) / (w_pred[j] - prev.w[j])
                if f < frac:
                    frac, landing = max(f, 0.0), (j, edge)
            if landing is not None:
                j, edge = landing
                if frac <= 1e-12:
                    return pts, f"at the range end of {names[j]}", False
                w_pred = prev.w + frac * ds_try * t
                w_pred[j] = edge
                c = np.zeros(n)
                c[j] = 1.0
                b = edge
            else:
                c, b = t, t @ w_pred
            corr = _correct(evaluate, w_pred, c, b, opts.tol, opts.noise, opts.max_corrector)
            if corr.ok:
                t_new = _tangent(corr.ev.A, t)
                if t_new @ t >= opts.min_cos or ds_try <= 2 * opts.ds_min:
                    break
                turn = math.degrees(math.acos(max(-1.0, min(1.0, float(t_new @ t)))))
                corr = _Correction(False, corr.w, corr.ev, corr.iterations, corr.residual,
                                   f"the tangent turned by {turn:.0f} degrees")
            ds_try *= 0.5
            if ds_try < opts.ds_min:
                return pts, f"step size below ds_min = {opts.ds_min:g}: {corr.message}", True
        raw = _Raw(corr.w, corr.ev, t_new, corr.iterations, corr.residual)
        pts.append(raw)
        if opts.on_point is not None:
            opts.on_point(raw.w)
        # steps pinned at ds_min: the branch runs into an edge of the map's domain
        # (e.g. a touchdown that becomes tangent) where its derivatives blow up
        tiny_steps = tiny_steps + 1 if ds_try <= max(4 * opts.ds_min, 1e-3 * opts.ds) else 0
        if tiny_steps >= 8:
            return pts, (f"the step size stayed below {max(4 * opts.ds_min, 1e-3 * opts.ds):g} for {tiny_steps} steps "
                         f"(max |lambda| = {np.max(np.abs(np.linalg.eigvals(corr.ev.DR))):.3g}): "
                         "the branch ends at an edge of the map's domain"), True
        prev, t = raw, t_new
        if corr.iterations <= 2:
            ds = min(1.5 * ds_try, opts.ds_max)
        elif corr.iterations >= 5:
            ds = max(0.5 * ds_try, opts.ds_min)
        else:
            ds = ds_try
        if landing is not None:
            return pts, "reached the range end", False
    return pts, f"stopped after max_points = {opts.max_points} points", False


# ---------------------------------------------------------------- test functions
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


# ---------------------------------------------------------------- the public continuation
_DIRECTIONS = ("forward", "backward", "both")


def _check_step_options(ds, ds_min, ds_max, max_points):
    for name, v in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ModelError(f"{name} = {v!r} must be a positive number")
    if not ds_min <= ds <= ds_max:
        raise ModelError(f"need ds_min <= ds <= ds_max, got {ds_min:g}, {ds:g}, {ds_max:g}")
    if not (isinstance(max_points, (int, np.integer)) and max_points >= 2):
        raise ModelError(f"max_points = {max_points!r} must be an integer >= 2")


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


def _param_reporter(fam, progress):
    if progress is None:
        return None
    return lambda w: progress(float(fam.mus(w)[0]))


def _unscale_message(msg, pts, d, fam, param):
    if pts:
        return f"{msg} (last point at {param} = {fam.mus(pts[-1].w)[0]:.10g})"
    return msg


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


# ---------------------------------------------------------------- branch switching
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


# ---------------------------------------------------------------- two-parameter continuation
@dataclass(frozen=True)
class BifurcationCurvePoint:
    params: tuple[float, float]
    z: np.ndarray
    eigenvalues: np.ndarray
    residual: float

    def as_dict(self, names, coords) -> dict:
        return {**{n: float(v) for n, v in zip(names, self.params)},
                "fixed_point": dict(zip(coords, map(float, self.z))),
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "residual": _finite(self.residual)}


@dataclass
class BifurcationCurve:
    """The curve of a fold or period doubling in the plane of two parameters."""

    rmap: object
    kind: str
    names: tuple[str, str]
    points: list[BifurcationCurvePoint]
    messages: dict[str, str]
    failures: dict[str, str]

    @property
    def params(self) -> np.ndarray:
        return np.array([p.params for p in self.points]).reshape(len(self.points), 2)

    def __repr__(self) -> str:
        out = (f"<BifurcationCurve {SPECIAL_KINDS[self.kind]} ({self.kind}) of {self.rmap.model.name} in "
               f"({self.names[0]}, {self.names[1]}): {len(self.points)} points")
        if self.points:
            P = self.params
            out += "; " + ", ".join(f"{n} {P[:, k].min():.8g} to {P[:, k].max():.8g}" for k, n in enumerate(self.names))
        return out + ">" + "".join(f"\n  {d}: {m}" for d, m in self.messages.items())

    def as_dict(self) -> dict:
        return {"model": self.rmap.model.name, "section": self.rmap.section.name, "kind": self.kind,
                "label": SPECIAL_KINDS[self.kind], "names": list(self.names),
                "points": [p.as_dict(self.names, self.rmap.coords) for p in self.points],
                "messages": dict(self.messages), "failures": dict(self.failures)}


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


# ---------------------------------------------------------------- natural-parameter stepping (kept API)
@dataclass
class Branch:
    """Fixed points along a list of parameter values: values, points,
    eigenvalues, verdicts (:func:`continue_fixed_points`)."""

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
        verdict and each eigenvalue (needs pandas)."""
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
    functions of :func:`continuation`).  Returns (value, point)."""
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
