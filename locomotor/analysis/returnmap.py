"""Return (Poincare) maps on a model's sections.

A :class:`ReturnMap` lifts a reduced point to a full state, runs the compiled
engine to the next occurrence of the section's event and reduces the state
there.  Batches of points and iterates run inside compiled code, so Newton
steps and finite-difference Jacobians cross from Python once per batch.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..engine import SolverOptions, engine_for
from ..model import INT64_MAX, LocomotorRuntimeError, Model, ModelError, check_integer, check_number
from ..models import get_model
from ..simulate import Outcome, section_event, outcome_of, resolve_options, simulate
from ..suggest import did_you_mean

__all__ = ["ReturnMap", "MapResult", "Iterates", "ReturnMapError", "outcome_of_return"]


class ReturnMapError(LocomotorRuntimeError):
    """The map could not be evaluated at a point (the model fell, stalled...):
    a runtime failure at a valid point, not bad input (:class:`ModelError`).

    Parameters
    ----------
    z : array_like
        The reduced point at which the map is undefined.
    outcome : Outcome
        How the run from it ended.
    """

    def __init__(self, z, outcome: Outcome):
        super().__init__(f"return map undefined at z = {np.array2string(np.asarray(z), precision=12)}: {outcome}")
        self.z = np.asarray(z)
        self.outcome = outcome


@dataclass(frozen=True)
class MapResult:
    """One return of a map: the image, the time it took and how the run ended.

    Attributes
    ----------
    z : numpy.ndarray
        The image R(z) (NaN where the return failed).
    period : float
        The time of the return.
    outcome : Outcome
        How the run ended (``completed`` for a return).
    """
    z: np.ndarray
    period: float
    outcome: Outcome


@dataclass(frozen=True)
class Iterates:
    """Rows of ``z`` are z_0 ... z_k (k = ``completed``); periods per return.

    Attributes
    ----------
    z : numpy.ndarray
        The iterates, one row each, from the start (``completed + 1`` rows).
    periods : numpy.ndarray
        The time of each return.
    completed : int
        The returns completed.
    outcome : Outcome
        How the last run ended.
    """

    z: np.ndarray
    periods: np.ndarray
    completed: int
    outcome: Outcome

    def __repr__(self) -> str:
        def row(k):
            return "(" + ", ".join(f"{v:.8g}" for v in self.z[k]) + ")"

        return (f"<Iterates: {self.completed} returns, {self.outcome}>\n  z_0 = {row(0)}"
                + (f"\n  z_{self.completed} = {row(self.completed)}" if self.completed else ""))


def outcome_of_return(model: Model, status: int) -> Outcome:
    """The outcome of one return (batches report statuses only)."""
    return outcome_of(model, status, n_cross_wanted=1)


class MapCalls:
    """What every map offers on top of its ``point`` and ``batch``: one
    return as a result, and the map as a function."""

    def step(self, z) -> MapResult:
        """One return; never raises for a failed return (see ``outcome``)."""
        z = self.point(z)
        out, periods, statuses = self.batch(z[None, :])
        return MapResult(out[0], float(periods[0]), outcome_of_return(self.model, int(statuses[0])))

    def __call__(self, z) -> np.ndarray:
        res = self.step(z)
        if not res.outcome.ok:
            raise ReturnMapError(z, res.outcome)
        return res.z


class ReturnMap(MapCalls):
    """The return map of ``section`` of ``model`` at fixed parameters.

    ``fixed`` sets the section's own constants (e.g. the energy ``E`` of the
    SLIP apex section); ``t_max`` bounds the time of one return.

    Parameters
    ----------
    model : Model or str
        The model, or a registered model's name.
    section : str, optional
        The section's name (default: the model's first section).
    params : mapping of str to float, optional
        Parameter values by name; the others keep their defaults.
    fixed : mapping of str to float, optional
        The section's own constants by name.
    preset : str, optional
        One of the model's presets, applied before ``params``.
    opts : SolverOptions, optional
        The solver options; keyword settings in ``solver`` override them.
    t_max : float, optional
        The longest a return may take (> 0).
    **solver
        Solver settings of :class:`~locomotor.SolverOptions` by name.

    Raises
    ------
    ModelError
        An unknown model, section, parameter or constant (with "did you mean"),
        a value out of range, or constants that leave no point to lift.

    Examples
    --------
    >>> import locomotor as lm
    >>> rm = lm.ReturnMap("slip", "apex", fixed={"E": 1900.0})
    >>> rm.coords, rm.default_guess()
    (('y',), array([1.]))
    >>> step = rm.step([1.0])
    >>> step.z.round(6), round(step.period, 6), step.outcome.status
    (array([0.936513]), 0.363944, 'completed')
    >>> rm.iterate([1.0], 3).z[:, 0].round(6)
    array([1.      , 0.936513, 0.935111, 0.93598 ])
    """

    def __init__(
        self,
        model: Model | str,
        section: str | None = None,
        params: Mapping[str, float] | None = None,
        fixed: Mapping[str, float] | None = None,
        *,
        preset: str | None = None,
        opts: SolverOptions | None = None,
        t_max: float = 1e3,
        **solver,
    ):
        self.model = get_model(model)
        self.section = self.model.section(section)
        self.section_index = self.model.sections.index(self.section)
        self.p = self.model.param_vector(params, preset)
        self.params = self.model.params_dict(self.p)
        self.s = self.model.fixed_vector(self.section, fixed)
        self.fixed = dict(zip((q.name for q in self.section.fixed), self.s.tolist()))
        self.opts = resolve_options(opts, **solver)
        t_max = check_number("t_max", t_max, 0.0, math.inf)
        if self.section.check_fixed is not None:
            self.section.check_fixed(self.params, self.fixed)
        self.engine = engine_for(self.model)
        self._sec_mode, self._sec_event = section_event(self.model, self.section.name)
        self.fopts, self.iopts = self.engine.option_arrays(self.opts, float(t_max))
        self.t_max = float(t_max)

    def __repr__(self) -> str:
        defaults = {q.name: q.default for q in self.model.params}
        changed = {k: v for k, v in self.params.items() if v != defaults.get(k)}
        lines = [f"<ReturnMap {self.model.name}, section {self.section.name} "
                 f"({self.section.mode}.{self.section.event}): z = ({', '.join(self.coords)})>"]
        if self.fixed:
            lines.append("  section constants: " + ", ".join(f"{k} = {v:.10g}" for k, v in self.fixed.items()))
        lines.append("  parameters: " + (", ".join(f"{k} = {v:.10g}" for k, v in changed.items()) + " (others default)"
                                         if changed else "the model's defaults"))
        lines.append(f"  solver: {self.opts.method}, rtol {self.opts.rtol:g}; t_max {self.t_max:g}")
        return "\n".join(lines)

    # ------------------------------------------------------------------
    @property
    def dim(self) -> int:
        return self.section.dim

    @property
    def coords(self) -> tuple[str, ...]:
        return self.section.coords

    def with_params(self, **values) -> "ReturnMap":
        """A copy at other parameter values."""
        params = {**self.params, **values}
        return ReturnMap(self.model, self.section.name, params, self.fixed, opts=self.opts, t_max=self.t_max)

    def point(self, z: Mapping[str, float] | Sequence[float]) -> np.ndarray:
        """A reduced point from a mapping by coordinate name or a sequence; checked."""
        if isinstance(z, Mapping):
            unknown = [k for k in z if k not in self.coords]
            if unknown:
                raise ModelError(
                    f"unknown coordinate {unknown[0]!r} of section {self.section.name!r}; "
                    f"coordinates: {', '.join(self.coords)}{did_you_mean(unknown[0], self.coords)}"
                )
            missing = [c for c in self.coords if c not in z]
            if missing:
                raise ModelError(f"section {self.section.name!r} needs a value for {missing[0]!r}")
            arr = np.array([check_number(f"coordinate {c!r}", z[c]) for c in self.coords])
        elif isinstance(z, np.ndarray) and z.dtype == np.float64 and z.shape == (self.dim,):
            arr = z
        else:
            try:
                arr = np.atleast_1d(np.asarray(z, dtype=np.float64)).ravel()
            except (TypeError, ValueError):
                raise ModelError(f"z = {z!r} must be {self.dim} numbers ({', '.join(self.coords)})") from None
            if arr.size != self.dim:
                raise ModelError(
                    f"section {self.section.name!r} has {self.dim} coordinates "
                    f"({', '.join(self.coords)}), got {arr.size} values"
                )
        values = arr.tolist()
        for name, v in zip(self.coords, values):
            if not math.isfinite(v):
                raise ModelError(f"coordinate {name!r} must be finite, got {v}")
        if self.section.check is not None:
            self.section.check(dict(zip(self.coords, values)), self.params, self.fixed)
        return arr

    def lift(self, z) -> tuple[str, np.ndarray]:
        """The full state (and its mode) of a reduced point."""
        z = self.point(z)
        mode, x = self.engine.lift(self.section_index, z, self.p, self.s)
        return self.model.modes[mode].name, x[: self.model.modes[mode].dim]

    def default_guess(self) -> np.ndarray:
        """The model's default state reduced onto the section (when it lies
        in the section's start mode), else ones.  A section with
        ``warm_up`` crossings (its model's ``x0`` is a drop, not a gait)
        runs the model from ``x0`` at this map's parameters for that many
        crossings and takes the last crossing that reduces to a point (one
        whose contact pattern is the section's, say); where the run ends
        early or no crossing reduces, the reduced ``x0``."""
        model = self.model
        start = model.section_start_mode(self.section).name
        if model.x0 and (model.initial_mode or model.modes[0].name) == start:
            x = model.state_vector(start, model.x0)
            reduced = self.engine.reduce(self.section_index, x, self.p, self.s, self.dim)
            if self.section.warm_up:
                return self._warmed_up(start, x, reduced)
            return reduced
        return np.ones(self.dim)

    def _warmed_up(self, start: str, x0: np.ndarray, fallback: np.ndarray) -> np.ndarray:
        # the section's own crossings of a run from x0, the latest first
        sec = self.section
        tr = simulate(self.model, x0, start, self.params, section=f"{sec.mode}.{sec.event}",
                      crossings=sec.warm_up, record_every=0, opts=self.opts, t_end=self.t_max * sec.warm_up)
        for event in reversed(tr.events_named(sec.event)):
            if event.from_mode != sec.mode or event.x_after is None:
                continue
            z = self.engine.reduce(self.section_index, np.asarray(event.x_after, dtype=np.float64), self.p, self.s,
                                   self.dim)
            if np.all(np.isfinite(z)):
                return z
        return fallback

    # ------------------------------------------------------------------

    def batch(self, Z: np.ndarray):
        """Images, periods and raw statuses at every row of Z (an (n, dim)
        array; its values unchecked, failed rows are NaN): one call into
        compiled code."""
        try:
            Z = np.ascontiguousarray(Z, dtype=np.float64)
        except (TypeError, ValueError):
            raise ModelError(f"Z must be an array of numbers of shape (n, {self.dim})") from None
        if Z.ndim != 2 or Z.shape[1] != self.dim:
            raise ModelError(
                f"Z has shape {Z.shape}; allowed: (n, {self.dim}), one row per point of section "
                f"{self.section.name!r} ({', '.join(self.coords)})"
            )
        return self.engine.return_map_batch(
            Z, self.p, self.s, self.section_index, self._sec_mode, self._sec_event, self.fopts, self.iopts,
        )

    def iterate(self, z, n: int) -> Iterates:
        """``n`` returns from ``z`` (compiled loop); stops early on failure."""
        n = check_integer("n", n, 0, INT64_MAX)
        z = self.point(z)
        zs, periods, status, done = self.engine.return_map_iterate(
            z, int(n), self.p, self.s, self.section_index, self._sec_mode, self._sec_event,
            self.fopts, self.iopts,
        )
        outcome = (Outcome("completed", f"{n} returns") if status == 0
                   else outcome_of_return(self.model, int(status)))
        return Iterates(zs[: done + 1], periods[:done], int(done), outcome)

    def period(self, z) -> float:
        return self.step(z).period
