"""The pseudo-arclength machinery every branch is followed with.

* :class:`_MapFamily`: a return map at any values of the continued
  parameters, scaled by their ranges, with the central-difference points.
* :func:`_fixed_point_system`: w = (z, mu / scale) -> F = R(z) - z and its
  Jacobian [DzF, DmuF * scale] (one compiled batch at mu, one point at each
  mu +- h).
* :func:`_correct`: Newton on F = 0 bordered by a linear condition (the
  arclength hyperplane, or a range end).
* :func:`_march`: the predictor-corrector steps along the tangent, the step
  halved when Newton fails or the tangent turns too far, shrunk when Newton
  needs many iterations, grown after easy steps; the last point lands
  exactly on a range end.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ...engine import status as st
from ...model import ModelError
from ...suggest import did_you_mean
from ..differences import central_jacobian, central_points, central_steps, columns_from_rows
from ..returnmap import outcome_of_return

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


_DIRECTIONS = ("forward", "backward", "both")


def _check_step_options(ds, ds_min, ds_max, max_points):
    for name, v in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ModelError(f"{name} = {v!r} must be a positive number")
    if not ds_min <= ds <= ds_max:
        raise ModelError(f"need ds_min <= ds <= ds_max, got {ds_min:g}, {ds:g}, {ds_max:g}")
    if not (isinstance(max_points, (int, np.integer)) and max_points >= 2):
        raise ModelError(f"max_points = {max_points!r} must be an integer >= 2")


def _param_reporter(fam, progress):
    if progress is None:
        return None
    return lambda w: progress(float(fam.mus(w)[0]))


def _unscale_message(msg, pts, d, fam, param):
    if pts:
        return f"{msg} (last point at {param} = {fam.mus(pts[-1].w)[0]:.10g})"
    return msg
