"""The hybrid executor's Python face: :func:`simulate` and :class:`Trajectory`.

The compiled engine (:mod:`locomotor.engine.kernel`) does the work; this
module checks inputs at the boundary, turns statuses into outcomes with
messages, and returns plain objects.
"""
from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Sequence as SequenceABC
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .engine import RECORD_EVENTS, Interrupted, SolverOptions, engine_for, status as st
from .model import INT64_MAX, Model, ModelError, check_integer, check_number
from .models import get_model

__all__ = ["simulate", "Trajectory", "EventRecord", "Outcome", "resolve_options", "check_start_state",
           "solver_defaults"]


@dataclass(frozen=True)
class Outcome:
    """How a run ended: ``status`` is one of completed, fell, zeno,
    section_not_reached, step_limit, event_limit, step_too_small, nonfinite;
    ``reason`` names the terminal event for ``fell``.

    Attributes
    ----------
    status : str
        completed, fell, zeno, section_not_reached, step_limit, event_limit,
        step_too_small, nonfinite, out_of_memory or interrupted.
    message : str
        The status in words.
    reason : str or None
        The terminal event's reason, for ``fell``.
    ok : bool
        Whether the run completed.
    """

    status: str
    message: str
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.status == "completed"

    def __str__(self) -> str:
        return f"{self.status}: {self.message}" + (f" ({self.reason})" if self.reason else "")


@dataclass(frozen=True)
class EventRecord:
    """One logged event of a run.

    Attributes
    ----------
    t : float
        The event's time.
    name : str
        The event's name.
    from_mode : str
        The mode it happened in.
    to_mode : str or None
        The mode after it (its own for an observer, None for a terminal event).
    x_before : numpy.ndarray
        The state just before, in ``from_mode``'s layout.
    x_after : numpy.ndarray or None
        The state just after (the transition map's image), in ``to_mode``'s layout.
    """
    t: float
    name: str
    from_mode: str
    to_mode: str | None
    x_before: np.ndarray
    x_after: np.ndarray | None


class EventLog(SequenceABC):
    """The logged events of a run as a sequence of :class:`EventRecord`,
    made when read: a run that logged 10^5 events returns (and an
    interrupted one stops) without building 10^5 Python objects."""

    def __init__(self, model: Model, records, count: int):
        self._model, self._rec, self._count = model, records, int(count)

    def __len__(self) -> int:
        return self._count

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._count))]
        if i < 0:
            i += self._count
        if not 0 <= i < self._count:
            raise IndexError("event index out of range")
        model, rec = self._model, self._rec
        mi, k = divmod(int(rec.ev_id[i]), model.max_events)
        src = model.modes[mi]
        ev = src.events[k]
        to = ev.target if ev.kind == "transition" else (src.name if ev.kind == "observer" else None)
        xa = None if to is None else rec.ev_x_after[i, : model.mode(to).dim].copy()
        return EventRecord(float(rec.ev_t[i]), ev.name, src.name, to, rec.ev_x_before[i, : src.dim].copy(), xa)

    def __eq__(self, other):
        if isinstance(other, (EventLog, list, tuple)):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other))
        return NotImplemented

    def __repr__(self) -> str:
        return f"EventLog({self._count} events)"


@dataclass
class Trajectory:
    """Samples at the integrator's steps and events, the event log and the
    outcome.  ``x`` has one row per sample, padded with NaN to the largest
    mode dimension; ``mode`` holds mode indices (names in ``mode_names``).
    ``opts`` are the solver options the run was made with; :meth:`sample`
    re-integrates with them, so dense samples of an rk4 or loose-tolerance
    run come from the same integrator as its own samples.  ``events`` holds
    the logged events (the first ``record_events``), ``n_events`` counts
    every event fired.

    Attributes
    ----------
    model : Model
        The model that ran.
    params : numpy.ndarray
        The parameter vector of the run.
    t : numpy.ndarray
        The sample times.
    x : numpy.ndarray
        The samples, one row each, NaN-padded to the largest mode dimension.
    mode : numpy.ndarray
        The mode index of each sample.
    events : sequence of EventRecord
        The logged events.
    outcome : Outcome
        How the run ended.
    n_steps : int
        The integrator steps taken.
    crossings : int
        The section crossings counted (with ``crossings=``).
    mode_names : tuple of str
        The mode names, by index.
    opts : SolverOptions or None
        The solver options of the run.
    n_events : int
        Every event fired, logged or not.
    """

    model: Model
    params: np.ndarray
    t: np.ndarray
    x: np.ndarray
    mode: np.ndarray
    events: Sequence[EventRecord]
    outcome: Outcome
    n_steps: int
    crossings: int
    mode_names: tuple[str, ...] = field(default=())
    opts: SolverOptions | None = None
    n_events: int | None = None

    def __post_init__(self):
        if self.n_events is None:
            self.n_events = len(self.events)

    @property
    def t_final(self) -> float:
        return float(self.t[-1])

    @property
    def x_final(self) -> np.ndarray:
        n = self.model.modes[int(self.mode[-1])].dim
        return self.x[-1, :n].copy()

    @property
    def mode_final(self) -> str:
        return self.mode_names[int(self.mode[-1])]

    def mode_sequence(self) -> list[str]:
        """Modes in the order visited (consecutive repeats collapsed)."""
        seq: list[str] = []
        for m in self.mode:
            name = self.mode_names[int(m)]
            if not seq or seq[-1] != name:
                seq.append(name)
        return seq

    def events_named(self, name: str) -> list[EventRecord]:
        return [e for e in self.events if e.name == name]

    def state(self, name: str) -> np.ndarray:
        """The samples of the state called ``name`` (NaN in modes without it)."""
        out = np.full(len(self.t), np.nan)
        for i, mode in enumerate(self.model.modes):
            if name in mode.states:
                rows = self.mode == i
                out[rows] = self.x[rows, mode.states.index(name)]
        return out

    def sample(self, times: Sequence[float], opts: SolverOptions | None = None) -> tuple[np.ndarray, np.ndarray]:
        """States at the requested times (dense sampling): reruns the engine
        from the nearest earlier sample, mode by mode, with ``opts`` (default:
        the options the trajectory was made with).  Returns (x, mode)."""
        times = np.asarray(times, dtype=float)
        if times.size and (times.min() < self.t[0] or times.max() > self.t[-1]):
            raise ModelError(
                f"sample times must lie in [{self.t[0]:g}, {self.t[-1]:g}], got "
                f"[{times.min():g}, {times.max():g}]"
            )
        eng = engine_for(self.model)
        opts = opts or self.opts or SolverOptions()
        xs = np.full((times.size, self.x.shape[1]), np.nan)
        modes = np.zeros(times.size, dtype=np.int64)
        entry_time = _entry_times(self)
        for j, tq in enumerate(times):
            i = int(np.searchsorted(self.t, tq, side="right") - 1)
            # samples at an event time appear twice (before and after): take the later
            m = int(self.mode[i])
            n = self.model.modes[m].dim
            if tq == self.t[i]:
                xs[j, :n] = self.x[i, :n]
                modes[j] = m
                continue
            t_e, x_e = entry_time[i]
            out, _ = eng.run(self.x[i, :n], m, self.params, x_entry=x_e, tau0=self.t[i] - t_e,
                             t0=self.t[i], t_end=float(tq), opts=opts)
            xs[j, :n] = out.records.x[out.n_rec - 1, :n]
            modes[j] = out.records.mode[out.n_rec - 1]
        return xs, modes

    def __repr__(self) -> str:
        seq = self.mode_sequence()
        modes = " > ".join(seq[:8]) + (f" > ... ({len(seq)} visits)" if len(seq) > 8 else "")
        final = ", ".join(f"{n}={v:.6g}" for n, v in zip(self.model.modes[int(self.mode[-1])].states, self.x_final))
        return (f"<Trajectory {self.model.name}: {self.outcome.status}, t = {float(self.t[0]):.6g} to "
                f"{self.t_final:.6g}, {len(self.t)} samples, {len(self.events)} events, "
                f"{self.crossings} crossings>\n  modes: {modes}\n  final ({self.mode_final}): {final}"
                + ("" if self.outcome.ok else f"\n  {self.outcome}"))

    def _state_names(self) -> list[str]:
        names: list[str] = []
        for mode in self.model.modes:
            for s in mode.states:
                if s not in names:
                    names.append(s)
        return names

    def to_dataframe(self):
        """Samples as a pandas DataFrame indexed by time ``t``: the mode
        (categorical) and every state (NaN in modes without it).  A sample
        at an event appears twice, before and after it, so the index
        repeats there (``df[~df.index.duplicated(keep="last")]`` keeps the
        state after each event)."""
        pd = _pandas()
        cols = {"mode": pd.Categorical([self.mode_names[int(m)] for m in self.mode], categories=self.mode_names)}
        for s in self._state_names():
            cols[s] = self.state(s)
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t"))

    def to_xarray(self):
        """Samples as an xarray Dataset along ``t``: ``mode`` (names) and
        every state (NaN in modes without it), the model, its parameters
        and the outcome as attributes.  As in :meth:`to_dataframe`, a time
        repeats at each event (before and after), so select with
        ``ds.drop_duplicates("t", keep="last").sel(t=..., method="nearest")``."""
        try:
            import xarray as xr  # the optional 'sweep' extra
        except ImportError as exc:  # pragma: no cover - depends on the extra
            raise ImportError("to_xarray needs xarray: pip install 'locomotor[sweep]'") from exc
        data = {"mode": ("t", np.array([self.mode_names[int(m)] for m in self.mode]), {"long_name": "mode"})}
        for s in self._state_names():
            data[s] = ("t", self.state(s))
        return xr.Dataset(data, coords={"t": ("t", self.t.copy(), {"long_name": "time"})},
                          attrs={"model": self.model.name, "outcome": str(self.outcome),
                                 "events": len(self.events), "crossings": int(self.crossings),
                                 **{f"param_{k}": float(v) for k, v in self.model.params_dict(self.params).items()}})

    def events_dataframe(self):
        """The event log as a pandas DataFrame (t, event, from, to)."""
        return _pandas().DataFrame(
            {
                "t": [e.t for e in self.events],
                "event": [e.name for e in self.events],
                "from": [e.from_mode for e in self.events],
                "to": [e.to_mode for e in self.events],
            }
        )


def _pandas():
    try:
        import pandas  # pandas: the optional 'data' extra
    except ImportError as exc:  # pragma: no cover - depends on the extra
        raise ImportError("data frames need pandas: pip install 'locomotor[data]'") from exc
    return pandas


def _entry_times(traj: Trajectory) -> list[tuple[float, np.ndarray]]:
    """For each sample, the time and state at which its mode was entered."""
    out = []
    t_e, x_e = traj.t[0], traj.x[0]
    for i in range(len(traj.t)):
        if i > 0 and (traj.mode[i] != traj.mode[i - 1] or
                      (traj.t[i] == traj.t[i - 1] and not np.array_equal(traj.x[i], traj.x[i - 1], equal_nan=True))):
            t_e, x_e = traj.t[i], traj.x[i]
        n = traj.model.modes[int(traj.mode[i])].dim
        out.append((float(t_e), x_e[:n].copy()))
    return out


_DEFAULT_OPTIONS = SolverOptions()


@contextlib.contextmanager
def solver_defaults(**settings):
    """Within the block, the solver settings that a run, a return map or a
    sweep uses where it is given none (the defaults of
    :class:`~locomotor.SolverOptions`) are ``settings``.

    A run that sets its own keeps them: a reproduction that fixes a
    paper's tolerance keeps it.  Sweeps store the settings in their
    specification, so their worker processes use them too.

    Parameters
    ----------
    **settings
        Solver settings by name (``rtol=1e-8``); a None value keeps the default.

    Yields
    ------
    SolverOptions
        The defaults in force within the block.

    Raises
    ------
    ModelError
        A keyword is not a solver setting, or a value is out of its range.

    Examples
    --------
    >>> import locomotor as lm
    >>> from locomotor.simulate import solver_defaults
    >>> with solver_defaults(rtol=1e-6, method="rk4"):
    ...     rm = lm.ReturnMap("slip")
    ...     inner = lm.ReturnMap("slip", rtol=1e-12)
    >>> rm.opts.rtol, rm.opts.method, inner.opts.rtol, inner.opts.method
    (1e-06, 'rk4', 1e-12, 'rk4')
    >>> lm.ReturnMap("slip").opts.rtol
    1e-10
    """
    global _DEFAULT_OPTIONS
    previous = _DEFAULT_OPTIONS
    _DEFAULT_OPTIONS = resolve_options(previous, **settings)
    try:
        yield _DEFAULT_OPTIONS
    finally:
        _DEFAULT_OPTIONS = previous


def deprecated_keyword(function: str, old: str, old_value, new: str, new_value, default):
    """The value of keyword ``new`` of ``function`` where a caller may still
    use its deprecated name ``old``: ``old_value`` (with a
    DeprecationWarning) when given, else ``new_value``; both given is an error."""
    if old_value is None:
        return new_value
    warnings.warn(f"{function}: the keyword {old}= is deprecated; use {new}=", DeprecationWarning, stacklevel=3)
    if new_value is not None and new_value != default:
        raise ModelError(f"{function}: give {new}= or its deprecated name {old}=, not both")
    return old_value


def resolve_options(opts: SolverOptions | None, **overrides) -> SolverOptions:
    """``opts`` (or the defaults) with the keyword settings that are not None put in.

    Parameters
    ----------
    opts : SolverOptions or None
        The options to start from (None: the defaults).
    **overrides
        Solver settings by name (``rtol=1e-8``); a None value keeps the setting.

    Returns
    -------
    SolverOptions

    Raises
    ------
    ModelError
        A keyword is not a solver setting, or a value is out of its range.

    Examples
    --------
    >>> from locomotor.simulate import resolve_options
    >>> resolve_options(None, rtol=1e-8, atol=None).rtol
    1e-08
    """
    base = opts or _DEFAULT_OPTIONS
    if not overrides:
        return base
    allowed = SolverOptions.__dataclass_fields__
    unknown = sorted(k for k in overrides if k not in allowed)
    if unknown:
        raise ModelError(f"{unknown[0]} is not an option of simulate; allowed: the solver settings "
                         f"{', '.join(allowed)} and the arguments of simulate")
    merged = {**base.__dict__, **{k: v for k, v in overrides.items() if v is not None}}
    return SolverOptions(**merged)


def outcome_of(model: Model, status: int, term_event: int = -1, n_cross_wanted: int = 0,
               hits: int = 0) -> Outcome:
    """The Outcome of an engine status; ``term_event`` (an engine event id,
    -1 when unknown) names the terminal event, ``n_cross_wanted`` and
    ``hits`` tell a run that ran out of time from one that never reached its
    section."""
    if status == st.TERMINAL:
        if term_event < 0:
            return Outcome("fell", "a terminal event fired")
        mode_index, k = divmod(term_event, model.max_events)
        mode = model.modes[mode_index]
        ev = mode.events[k]
        return Outcome("fell", f"terminal event {ev.name!r} in mode {mode.name!r}", ev.terminal)
    if status == st.TIME and n_cross_wanted > 0 and hits < n_cross_wanted:
        name, msg = st.SECTION_NOT_REACHED
        return Outcome(name, f"{msg} ({hits} of {n_cross_wanted} crossings)")
    name, msg = st.OUTCOMES[status]
    return Outcome(name, msg)


def simulate(
    model: Model | str,
    x0: Mapping[str, float] | Sequence[float] | None = None,
    mode: str | None = None,
    params: Mapping[str, float] | None = None,
    *,
    preset: str | None = None,
    initial: str | None = None,
    t_end: float | None = None,
    section: str | None = None,
    crossings: int | None = None,
    opts: SolverOptions | None = None,
    record_every: int = 1,
    record_events: int = RECORD_EVENTS,
    **solver,
) -> Trajectory:
    """Simulate ``model`` from ``x0`` in ``mode``.

    Stops at ``t_end``, after ``crossings`` occurrences of the event of
    ``section`` (a section name, or an event name ``"mode.event"``), or at a
    terminal outcome, whichever comes first.  With neither ``t_end`` nor
    ``crossings``, runs 10 time units.  Solver settings (``method``,
    ``rtol``, ``atol``, ``h``, ``max_steps``, ...) are those of
    :class:`~locomotor.engine.SolverOptions`.  ``initial`` names one of the
    model's ``initial_conditions`` (mode and state) instead of x0 and mode.

    ``record_every``: keep every n-th integrator step as a sample (0: only
    the samples at events, the start and the end); ``record_events``: log
    the first n events (default 100,000, all that the default ``max_events``
    allows) with their samples, and only count the later ones
    (``Trajectory.n_events``).  Together they bound a long run's memory; a
    run whose records outgrow memory ends with outcome ``out_of_memory``,
    keeping what it recorded.  ``max_step`` (a solver setting) caps the
    step, for thresholds that are not polynomial in time along the flow.

    Ctrl-C stops the run within a fraction of a second and raises
    :class:`~locomotor.Interrupted`, whose ``partial`` is the trajectory up
    to then (outcome ``interrupted``).

    Parameters
    ----------
    model : Model or str
        The model, or a registered model's name.
    x0 : mapping or sequence of float, optional
        The start state, by name or in order (default: the model's ``x0``).
    mode : str, optional
        The start mode (default: the model's initial mode).
    params : mapping of str to float, optional
        Parameter values by name; the others keep their defaults.
    preset : str, optional
        One of the model's presets, applied before ``params``.
    initial : str, optional
        One of the model's initial conditions, instead of ``x0`` and ``mode``.
    t_end : float, optional
        The end time (> 0; default 10, or none with ``crossings``).
    section : str, optional
        A section name or ``"mode.event"`` whose crossings are counted.
    crossings : int, optional
        Stop after this many crossings of ``section`` (>= 1).
    opts : SolverOptions, optional
        The solver options; keyword settings in ``solver`` override them.
    record_every : int, optional
        Keep every n-th step as a sample (0: only the events, start and end).
    record_events : int, optional
        Log the first n events (default 100,000); later ones are counted only.
    **solver
        Solver settings of :class:`~locomotor.SolverOptions` by name
        (``method``, ``rtol``, ``atol``, ``max_step``, ...).

    Returns
    -------
    Trajectory
        The samples, events and outcome.

    Raises
    ------
    ModelError
        An unknown name, a value out of range, a start state past a terminal
        event, or ``section`` without ``crossings``.
    Interrupted
        Ctrl-C; its ``partial`` is the trajectory so far.

    Examples
    --------
    >>> import locomotor as lm
    >>> traj = lm.simulate("slip", section="apex", crossings=2)
    >>> traj.outcome.status, traj.crossings, round(traj.t_final, 6)
    ('completed', 2, 0.678016)
    >>> [e.name for e in traj.events]
    ['touchdown', 'liftoff', 'apex', 'touchdown', 'liftoff', 'apex']
    """
    model = get_model(model)
    p = model.param_vector(params, preset)
    if initial is not None:
        if x0 is not None or mode is not None:
            raise ModelError("give either initial or x0 and mode, not both")
        mode, x = model.initial_condition(initial)
    else:
        if mode is not None and not isinstance(mode, str):
            raise ModelError(f"mode = {mode!r} must be a mode name; modes: "
                             f"{', '.join(m.name for m in model.modes)}")
        mode = mode or model.initial_mode or model.modes[0].name
        x = model.state_vector(mode, model.x0 if x0 is None else x0)
    opts = resolve_options(opts, **solver)
    sec = (-1, -1)
    if crossings is not None:
        crossings = check_integer("crossings", crossings, 1, INT64_MAX)
        if section is not None and not isinstance(section, str):
            raise ModelError(f"section = {section!r} must be a section name or 'mode.event'")
        sec = section_event(model, section)
    elif section is not None:
        raise ModelError("section needs crossings (how many crossings to stop after)")
    if t_end is None:
        t_end = math.inf if crossings is not None else 10.0
    t_end = check_number("t_end", t_end, 0.0, math.inf, "high")
    record_every = check_integer("record_every", record_every, 0, INT64_MAX)
    record_events = check_integer("record_events", record_events, 0, INT64_MAX)
    eng = engine_for(model)
    check_start_state(model, mode, x, p, eng)
    try:
        out, _ = eng.run(x, model.mode_index(mode), p, t_end=t_end, section=sec,
                         crossings=crossings or 0, opts=opts, record_every=record_every,
                         record_events=record_events)
    except Interrupted as exc:
        if exc.partial is None:
            raise
        raise Interrupted(_trajectory(model, p, opts, exc.partial, crossings or 0, interrupted=True)) from None
    return _trajectory(model, p, opts, out, crossings or 0)


def _trajectory(model: Model, p, opts: SolverOptions, out, crossings_wanted: int,
                interrupted: bool = False) -> Trajectory:
    """The Trajectory of an engine RunResult."""
    rec = out.records
    n_rec, n_ev = out.n_rec, out.n_ev
    names = tuple(m.name for m in model.modes)
    # the log keeps only the logged rows: the buffers' spare capacity is freed
    events = EventLog(model, type(rec)(*(a[:n_ev].copy() if j >= 3 else a[:0] for j, a in enumerate(rec))), n_ev)
    return Trajectory(
        model=model,
        params=p,
        t=rec.t[:n_rec].copy(),
        x=rec.x[:n_rec].copy(),
        mode=rec.mode[:n_rec].copy(),
        events=events,
        outcome=(outcome_of(model, st.INTERRUPTED) if interrupted
                 else outcome_of(model, out.status, out.term_event, crossings_wanted, out.hits)),
        n_steps=int(out.n_steps),
        crossings=int(out.hits),
        mode_names=names,
        opts=opts,
        n_events=int(out.n_events),
    )


def check_start_state(model: Model, mode: str, x: np.ndarray, p: np.ndarray, eng=None) -> None:
    """Reject a start state that lies beyond one of its mode's terminal
    events: its threshold already on the side the event fires towards (below
    zero for direction -1, above for +1, with its condition true).  Such a
    run never fires the event (a crossing needs both sides) and would go on
    in a state the model declares impossible, e.g. below the ground.  A
    threshold exactly zero is allowed (the half-open rule).

    Parameters
    ----------
    model : Model
        The model.
    mode : str
        The start mode's name.
    x : numpy.ndarray
        The start state, in that mode's layout.
    p : numpy.ndarray
        The parameter vector.
    eng : Engine, optional
        The model's engine (made when omitted).

    Raises
    ------
    ModelError
        The state is past one of the mode's terminal events; the message names
        the event, the state and the threshold's value.
    """
    eng = eng or engine_for(model)
    mi = model.mode_index(mode)
    m = model.modes[mi]
    terminal = [(k, ev) for k, ev in enumerate(m.events) if ev.terminal is not None and ev.direction != 0]
    if not terminal:
        return
    for k, ev in terminal:
        h = eng.threshold(mi, k, x, x, 0.0, p)
        if h == 0.0:
            # on the guard: invalid if the flow takes it through at once (the
            # half-open rule would let it pass unseen); judged a short way on
            dt = 1e-8
            h = eng.threshold(mi, k, x + dt * eng.flow(mi, 0.0, x, p), x, dt, p)
        if ev.direction * h > 0 and (ev.when is None or eng.condition(mi, k, x, x, 0.0, p)):
            state = ", ".join(f"{n}={v:g}" for n, v in zip(m.states, x))
            side = "below" if ev.direction < 0 else "above"
            raise ModelError(
                f"start state ({state}) of mode {m.name!r} is invalid: it is already past terminal event "
                f"{ev.name!r} ({ev.terminal}; its threshold is {h:.6g}, allowed: not {side} 0)"
            )


def section_event(model: Model, section: str | None) -> tuple[int, int]:
    """(mode index, event index) of a section name or ``"mode.event"``;
    kept on the model (an immutable declaration) once found."""
    found = model.__dict__.setdefault("_section_events", {})
    try:
        return found[section]
    except (KeyError, TypeError):
        pass
    where = _find_section_event(model, section)
    found[section] = where
    return where


def _find_section_event(model: Model, section: str | None) -> tuple[int, int]:
    if section is not None and "." in section:
        mname, ename = section.split(".", 1)
        m = model.mode(mname)
        names = [e.name for e in m.events]
        if ename not in names:
            raise ModelError(f"mode {mname!r} has no event {ename!r}; events: {', '.join(names)}")
        return model.mode_index(mname), names.index(ename)
    sec = model.section(section)
    m = model.mode(sec.mode)
    return model.mode_index(sec.mode), [e.name for e in m.events].index(sec.event)
