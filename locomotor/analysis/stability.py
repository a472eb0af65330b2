"""Fixed points, Jacobians and stability of return maps.

Two independent Jacobians of a return map:

* :func:`jacobian_fd`: central differences, the step chosen automatically
  from a ladder of steps (the pair of neighbouring steps that agree best),
  with the disagreement as the error estimate;
* :func:`jacobian_variational`: the variational equations integrated along
  the orbit, with a saltation matrix at every transition (the event-time
  shift of thresholds that depend on the state, the entry state and the time
  since entry, AKH-factored sec. 2), guard and transition-map derivatives by
  central differences of the compiled functions.

Finite differences near a touchdown singularity are limited by their step,
not the tolerance (docs/design.md, two Jacobians); the variational Jacobian is not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..engine import status as st
from ..engine.batch import STALLED_ITERATIONS
from ..model import INT64_MAX, ModelError, check_integer, check_number
from .differences import central_jacobian, central_points, central_steps, columns_from_rows
from .returnmap import ReturnMap, ReturnMapError, outcome_of_return

__all__ = [
    "FixedPointResult", "Stability", "find_fixed_point", "jacobian_fd",
    "jacobian_variational", "stability", "verdict_of",
]


@dataclass(frozen=True)
class FixedPointResult:
    """``z`` with residual |R(z) - z| (max norm); ``converged`` is False
    with a ``message`` saying why when no fixed point was found.

    Attributes
    ----------
    z : numpy.ndarray
        The point found (the last iterate when not converged).
    residual : float
        max |R(z) - z|.
    iterations : int
        Newton iterations taken.
    converged : bool
        Whether the residual reached the tolerance.
    message : str
        How the search ended, in words.
    period : float
        The time of the return from ``z`` (NaN when not evaluated).
    coords : tuple of str
        The section's coordinate names (``as_dict`` pairs them with ``z``).
    """

    z: np.ndarray
    residual: float
    iterations: int
    converged: bool
    message: str
    period: float = math.nan
    coords: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        return dict(zip(self.coords, map(float, self.z)))

    def __repr__(self) -> str:
        point = ", ".join(f"{c}={v:.8g}" for c, v in zip(self.coords or range(len(self.z)), self.z))
        head = (f"converged in {self.iterations} iterations" if self.converged
                else f"NOT converged after {self.iterations} iterations")
        out = f"<FixedPointResult {head}, residual {self.residual:.3g}"
        if math.isfinite(self.period):
            out += f", period {self.period:.8g}"
        return out + f">\n  z: {point}" + ("" if self.converged else f"\n  {self.message}")


def _complex_text(e) -> str:
    e = complex(e)
    return f"{e.real:.6g}" if e.imag == 0 else f"{e.real:.6g}{e.imag:+.6g}j"


def find_fixed_point(rmap: ReturnMap, guess, *, tol: float = 1e-11, max_iter: int = 40,
                     fd_step: float = 1e-6, noise_floor: float = 1e-8) -> FixedPointResult:
    """A fixed point of a return map: Newton's method on R(z) - z with a
    finite-difference Jacobian.

    Each iteration is one compiled batch: the iterate and its central
    differences.  A step that makes the residual grow is halved (up to 12
    times) before the next Jacobian is taken.  Converged when the residual
    is below ``tol`` (relative to max(1, |z|)), or when the residual is
    already below ``noise_floor`` and either no step reduces it or
    STALLED_ITERATIONS iterations in a row fail to halve the least residual
    so far (the best iterate is returned): the map's own integration error
    (an unstable eigenvalue amplifies it) then limits the fixed point, and
    the message says so.

    Parameters
    ----------
    rmap : ReturnMap
        The map, on its section's coordinates (``rmap.coords``).
    guess : array_like
        The starting point, one value per coordinate.
    tol : float, optional
        Residual |R(z) - z| (max norm, relative to max(1, |z|)) at which
        Newton stops; in [0, 1].
    max_iter : int, optional
        Newton iterations at most; at least 1.
    fd_step : float, optional
        Relative step of the central differences, in (0, 1).
    noise_floor : float, optional
        A residual below which a step that no longer helps still counts as
        converged (the map's accuracy); in [0, 1).

    Returns
    -------
    FixedPointResult
        The point, its residual and period; ``converged`` False with a
        ``message`` saying why when no fixed point was found (the map
        undefined at an iterate, no step reducing the residual).

    Raises
    ------
    ModelError
        A tolerance or count out of its range, or a guess of the wrong
        length.

    See Also
    --------
    stability : the eigenvalues and verdict at the point found.

    Examples
    --------
    Seyfarth et al. 2002's SLIP, from a 1 m apex:

    >>> import locomotor as lm
    >>> rm = lm.ReturnMap("slip", "apex")
    >>> fp = lm.find_fixed_point(rm, [1.0])
    >>> fp.converged, round(float(fp.z[0]), 6), round(fp.period, 4)
    (True, 0.940267, 0.2525)
    """
    tol = check_number("tol", tol, 0.0, 1.0)
    max_iter = check_integer("max_iter", max_iter, 1, INT64_MAX)
    fd_step = check_number("fd_step", fd_step, 0.0, 1.0)
    noise_floor = check_number("noise_floor", noise_floor, 0.0, 1.0, "low")
    z = rmap.point(guess)
    d = rmap.dim
    h = central_steps(z, fd_step)        # from the guess, kept for every iteration
    res_prev, z_prev, dz_prev = math.inf, None, None
    halvings = 0
    period = math.nan
    stalled = 0
    for it in range(1, max_iter + 1):
        out, periods, statuses = rmap.batch(np.vstack([z, central_points(z, h)]))
        ok = statuses[0] == st.SECTION
        res = float(np.max(np.abs(out[0] - z))) if ok else math.inf
        # a residual wandering at the map's noise: stop at the best iterate,
        # this one or the last accepted (accepted residuals only fall)
        stalled = 0 if res <= 0.5 * res_prev else stalled + 1
        if stalled >= STALLED_ITERATIONS:
            best = (z, res, float(periods[0])) if res < res_prev else (z_prev, res_prev, period)
            if best[1] <= noise_floor * max(1.0, float(np.max(np.abs(best[0])))):
                return FixedPointResult(best[0], best[1], it, True,
                                        f"converged to the map's accuracy (residual {best[1]:.1e})",
                                        best[2], rmap.coords)
        if not res < res_prev * (1 + 1e-9) + 1e-300 and z_prev is not None:
            # the last step made things worse: halve it and try again
            halvings += 1
            if halvings > 12:
                zscale = max(1.0, float(np.max(np.abs(z_prev))))
                if res_prev <= noise_floor * zscale:
                    return FixedPointResult(z_prev, res_prev, it, True,
                                            f"converged to the map's accuracy (residual {res_prev:.1e})",
                                            period, rmap.coords)
                return FixedPointResult(z_prev, res_prev, it, False, "no step reduced the residual",
                                        math.nan, rmap.coords)
            dz_prev = 0.5 * dz_prev
            z = z_prev + dz_prev
            continue
        if not ok:
            return FixedPointResult(z, math.nan, it, False,
                                    f"return map undefined at iterate {it}: "
                                    f"{outcome_of_return(rmap.model, int(statuses[0]))}",
                                    coords=rmap.coords)
        halvings = 0
        period = float(periods[0])
        if res <= tol * max(1.0, float(np.max(np.abs(z)))):
            return FixedPointResult(z, res, it, True, "converged", period, rmap.coords)
        if np.any(statuses[1:] != st.SECTION):
            return FixedPointResult(z, res, it, False,
                                    "return map undefined next to the iterate (finite-difference step)",
                                    period, rmap.coords)
        J = columns_from_rows(out[1:], h)
        try:
            dz = np.linalg.solve(J - np.eye(d), z - out[0])
        except np.linalg.LinAlgError:
            return FixedPointResult(z, res, it, False,
                                    "DR - I is singular: an eigenvalue is 1 (a family of fixed points?)",
                                    period, rmap.coords)
        res_prev, z_prev, dz_prev = res, z, dz
        z = z + dz
    out, periods, statuses = rmap.batch(z[None, :])
    res = float(np.max(np.abs(out[0] - z))) if statuses[0] == st.SECTION else math.nan
    return FixedPointResult(z, res, max_iter, False, f"no convergence in {max_iter} iterations",
                            float(periods[0]), rmap.coords)


def jacobian_fd(rmap: ReturnMap, z, *, steps=None) -> tuple[np.ndarray, float]:
    """The Jacobian of a return map by central differences, the step chosen
    automatically.

    Central differences at a ladder of relative steps 10^-3 ... 10^-7; the
    neighbouring pair that agrees best is taken (truncation error falls and
    round-off grows along the ladder) and its disagreement is returned as the
    error estimate (max norm).

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    z : array_like
        The point, one value per coordinate of ``rmap``.
    steps : array_like, optional
        The ladder of relative steps, at least 2, each in (0, 1).

    Returns
    -------
    jacobian : ndarray, shape (d, d)
        DR(z), from the best-agreeing pair's smaller step.
    error : float
        That pair's disagreement (max norm): the estimate of its error.

    Raises
    ------
    ModelError
        ``steps`` not a list of at least 2 relative steps in (0, 1).
    ReturnMapError
        The map undefined at every step of the ladder.

    See Also
    --------
    jacobian_variational : the same Jacobian, independently.

    Examples
    --------
    >>> import locomotor as lm
    >>> rm = lm.ReturnMap("slip", "apex")
    >>> J, error = lm.jacobian_fd(rm, [0.940267144])
    >>> round(float(J[0, 0]), 4), bool(error < 1e-6)
    (-0.1613, True)
    """
    z = rmap.point(z)
    d = rmap.dim
    if steps is None:
        steps = 10.0 ** -np.arange(3, 8)
    else:
        try:
            steps = np.asarray(steps, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"steps = {steps!r} must be relative steps in (0, 1)") from None
        if steps.ndim != 1 or steps.size < 2:
            raise ModelError(f"steps = {steps.tolist()!r}: allowed: at least 2 relative steps in (0, 1) "
                             "(neighbours are compared)")
        for h in steps:
            check_number("steps entry", float(h), 0.0, 1.0)
    ladder = [central_steps(z, float(h)) for h in steps]
    out, _, statuses = rmap.batch(np.vstack([central_points(z, hk) for hk in ladder]))
    out[statuses != st.SECTION] = np.nan     # a column with a failed row is NaN, not a number
    Js = np.stack([columns_from_rows(out[2 * d * k: 2 * d * (k + 1)], hk) for k, hk in enumerate(ladder)])
    diffs = np.array([np.max(np.abs(Js[k] - Js[k + 1])) for k in range(len(steps) - 1)])
    if not np.any(np.isfinite(diffs)):
        raise ReturnMapError(z, outcome_of_return(rmap.model, int(statuses[0])))
    k = int(np.nanargmin(diffs))
    return Js[k + 1], float(diffs[k])


def jacobian_variational(rmap: ReturnMap, z) -> np.ndarray:
    """The Jacobian of a return map from the variational equations, with a
    saltation matrix at every transition.

    Independent of :func:`jacobian_fd`: the flow's derivative is integrated
    along the orbit (its first crossing of the section), corrected at each
    event for the shift of the event time, and composed with the
    derivatives of the section's lift and reduce.

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    z : array_like
        The point, one value per coordinate of ``rmap``.

    Returns
    -------
    ndarray, shape (d, d)
        DR(z).

    Raises
    ------
    ReturnMapError
        The run from ``z`` does not reach the section (it falls, stalls or
        runs out of time).

    See Also
    --------
    jacobian_fd : the same Jacobian by central differences.
    stability : ``method="variational"`` uses this one.
    """
    z = rmap.point(z)
    eng, sec = rmap.engine, rmap.section_index
    mode0, x0 = eng.lift(sec, z, rmap.p, rmap.s)
    n0 = rmap.model.modes[mode0].dim
    out, y = eng.run_variational(
        x0[:n0], mode0, rmap.p, t_end=rmap.t_max,
        section=(rmap._sec_mode, rmap._sec_event), crossings=1, opts=rmap.opts,
    )
    if out.status != st.SECTION:
        raise ReturnMapError(z, outcome_of_return(rmap.model, out.status))
    n = rmap.model.modes[out.mode].dim
    phi = y[n: n + n * n0].reshape(n, n0)
    x_out = y[:n]
    d = rmap.dim
    # the fourth-order stencil and step of the engine's saltation derivatives
    D_lift = central_jacobian(lambda zz: eng.lift(sec, zz, rmap.p, rmap.s)[1][:n0], z, 1e-5, stencil="fourth")
    D_red = central_jacobian(lambda xx: eng.reduce(sec, xx, rmap.p, rmap.s, d), x_out, 1e-5, stencil="fourth")
    return D_red @ phi @ D_lift


def verdict_of(eigenvalues: np.ndarray, tol: float) -> str:
    m = float(np.max(np.abs(eigenvalues))) if len(eigenvalues) else 0.0
    if m < 1.0 - tol:
        return "stable"
    if m > 1.0 + tol:
        return "unstable"
    return "neutral"


@dataclass(frozen=True)
class Stability:
    """Linear stability of a fixed point of a return map.

    ``verdict``: stable (all |lambda| < 1 - tol), unstable (some > 1 + tol) or
    neutral.  ``characteristic_time`` = period / ln|lambda_max| (Steinkamp-
    hopper sec. 6): the time for the worst mode to grow by e (negative: to
    decay by e).

    Attributes
    ----------
    z : numpy.ndarray
        The fixed point.
    jacobian : numpy.ndarray
        DR(z), the return map's Jacobian.
    eigenvalues : numpy.ndarray
        Its eigenvalues (complex).
    det : float
        Its determinant.
    verdict : {"stable", "unstable", "neutral"}
        From the largest modulus and ``tol``.
    tol : float
        The margin around |lambda| = 1 that counts as neutral.
    period : float
        The gait's period (one return).
    method : {"fd", "variational"}
        How the Jacobian was computed.
    jacobian_error : float
        An estimate of the Jacobian's error (NaN when not estimated).
    coords : tuple of str
        The section's coordinate names.
    abs_det, max_modulus : float
        |det| and max |lambda|.
    characteristic_time : float
        period / ln max|lambda| (negative for a stable gait).
    """

    z: np.ndarray
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    det: float
    verdict: str
    tol: float
    period: float
    method: str
    jacobian_error: float = math.nan
    coords: tuple[str, ...] = field(default=())

    @property
    def abs_det(self) -> float:
        return abs(self.det)

    @property
    def max_modulus(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def characteristic_time(self) -> float:
        ln = math.log(self.max_modulus) if self.max_modulus > 0 else -math.inf
        return self.period / ln if ln != 0 else math.inf

    @property
    def e_folding_time(self) -> float:
        """period / |ln max|lambda||: the time in which the slowest-decaying
        mode of a stable gait shrinks by a factor e, or the fastest-growing
        mode of an unstable one grows by e (inf when neutral); never negative,
        unlike ``characteristic_time``, whose sign says which."""
        return abs(self.characteristic_time)

    def characteristic_time_text(self, unit: str = "time units") -> str:
        """The characteristic time in words, the sign's meaning spelt out."""
        ct = self.characteristic_time
        if not math.isfinite(ct):
            return "none: max |lambda| = 1, a perturbation neither grows nor decays to first order"
        what = ("a perturbation along the slowest mode decays by a factor e" if ct < 0 else
                "a perturbation along the fastest-growing mode grows by a factor e")
        return f"{abs(ct):.6g} {unit} ({what} in that time; period / |ln max|lambda||)"

    def __repr__(self) -> str:
        ev = ", ".join(_complex_text(e) for e in self.eigenvalues)
        return (f"<Stability {self.verdict}: max |lambda| = {self.max_modulus:.6g}, |det| = {self.abs_det:.6g}, "
                f"period {self.period:.6g}>\n  eigenvalues: {ev}")

    def as_dict(self) -> dict:
        return {
            "fixed_point": dict(zip(self.coords, map(float, self.z))),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "abs_det": float(self.abs_det),
            "det": float(self.det),
            "verdict": self.verdict,
            "tolerance": self.tol,
            "period": float(self.period),
            "characteristic_time": float(self.characteristic_time),
            "jacobian": self.jacobian.tolist(),
            "jacobian_method": self.method,
            "jacobian_error": float(self.jacobian_error),
        }


def stability(rmap: ReturnMap, z, *, method: str = "fd", tol: float = 1e-6,
              period: float | None = None) -> Stability:
    """The linear stability of a fixed point: eigenvalues, determinant and
    verdict of the return map's Jacobian there.

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    z : array_like or FixedPointResult
        The fixed point; a :class:`FixedPointResult`'s period is reused.
    method : {"fd", "variational"}, optional
        The Jacobian: :func:`jacobian_fd` or :func:`jacobian_variational`.
    tol : float, optional
        The band around |lambda| = 1 that is called neutral; in [0, 1).
    period : float, optional
        The orbit's period, for the characteristic time; computed (one run
        of the map) when not given.

    Returns
    -------
    Stability
        Eigenvalues, determinant, verdict (stable, unstable or neutral) and
        characteristic time.

    Raises
    ------
    ModelError
        ``method`` not one of the two, ``tol`` or ``period`` out of range.
    ReturnMapError
        The map undefined at ``z``.

    Examples
    --------
    >>> import locomotor as lm
    >>> rm = lm.ReturnMap("slip", "apex")
    >>> st = lm.stability(rm, lm.find_fixed_point(rm, [1.0]))
    >>> st.verdict, round(st.max_modulus, 4)
    ('stable', 0.1613)
    """
    tol = check_number("tol", tol, 0.0, 1.0, "low")
    if isinstance(z, FixedPointResult):
        period = z.period if period is None else period
        z = z.z
    if period is not None and not (isinstance(period, float) and math.isnan(period)):
        period = check_number("period", period, 0.0, math.inf)
    z = rmap.point(z)
    if method == "fd":
        J, err = jacobian_fd(rmap, z)
    elif method == "variational":
        J, err = jacobian_variational(rmap, z), math.nan
    else:
        raise ModelError(f"method = {method!r}; allowed: 'fd', 'variational'")
    eig = np.linalg.eigvals(J)
    if period is None or not math.isfinite(period):
        period = rmap.period(z)
    return Stability(z, J, eig, float(np.linalg.det(J)), verdict_of(eig, tol), tol,
                     period, method, err, rmap.coords)
