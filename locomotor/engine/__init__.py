"""The compiled layer: tableaus, the engine template, code generation and
:class:`Engine`, the one way into compiled code.

Everything crossing into and out of the compiled engine is named in
:mod:`locomotor.engine.layout`; statuses are :mod:`locomotor.engine.status`.

The files are of four kinds.  The *compiled template* is copied as text
into a generated module and compiled there, never used where it lies; a
*compiled library* is imported by compiled code (its njit functions compile
into its callers); a *generator* writes source text that joins a generated
module; *Python runtime* runs in the interpreter.  The engine module is
kernel.py with the text of unrolled.py and batch.py appended
(``codegen.engine_module``); a model's module is codegen's text with
specialised.py's stages (``codegen.generate_source``).  Each is cached under
a hash of its whole text, the engine's files' text (``_ENGINE_SOURCES``) and
the numba and Python versions, so an edit of one of those files, comments
included, compiles the engine and every model's module again.

==============  =================  ==============================================
file            kind               what
==============  =================  ==============================================
kernel.py       compiled template  integrators, step control, the event locator,
                                   the hybrid executor, the return-map loops
crossing.py     compiled library   the crossing rule (the engine's and the
                                   specialised stages')
callbacks.py    compiled library   calls into a model's C callbacks by address,
                                   and their signatures
layout.py       compiled library   the named data crossing the boundary
                                   (workspace rows, slots, options, tables)
status.py       compiled library   the executor's statuses and their messages
tableaus.py     compiled library   Butcher tableaus as checked data
unrolled.py     generator          the unrolled DOP853 / Dormand-Prince steppers,
                                   appended to kernel.py
batch.py        generator          the batched fixed-point Newton, appended to
                                   kernel.py
specialised.py  generator          a small mode's own stages and scans, and the
                                   one dispatch emitter (``dispatch_chain``)
codegen.py      generator          a model's module (its functions, callbacks,
                                   tables); loads and caches both modules
__init__.py     Python runtime     :class:`Engine`, :class:`SolverOptions`
cache.py        Python runtime     the on-disk cache of generated modules
background.py   Python runtime     a generated module compiled in a process of
                                   its own
notice.py       Python runtime     the "compiling ..." lines on stderr
==============  =================  ==============================================
"""
from __future__ import annotations

import ctypes
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..model import INT64_MAX, LocomotorRuntimeError, Model, ModelError, check_integer, check_number
from . import layout, status
from . import codegen
from .codegen import compiled_module, debug_enabled, engine_module, specialisation_enabled, structure_key
from .layout import MAX_EVENT_SAMPLES, METHOD_NAMES, RunResult

METHODS = {name: code for code, name in enumerate(METHOD_NAMES)}

# Steps of one compiled call before control returns to Python, which then
# acts on Ctrl-C: a few milliseconds of a SLIP run, well under a second for
# any model here, and a per-call overhead of a fraction of a per cent.
STEP_BUDGET = 50_000
# Events of one compiled call before control returns to Python: a step that
# fires many observers costs more than one that fires none, and a run that
# logs many events must still return well within a second.
EVENT_BUDGET = 5_000
# rows of a return-map batch per compiled call, for the same reason
BATCH_ROWS = 1024
# events logged by default: as many as a run may fire by default (max_events);
# a run allowed more counts the later ones without logging them, so its
# memory stays bounded unless it asks for them (record_events)
RECORD_EVENTS = 100_000

__all__ = ["Engine", "SolverOptions", "METHODS", "status", "engine_for", "Interrupted", "RunResult",
           "CallbackError"]


class CallbackError(LocomotorRuntimeError):
    """A model's compiled function (a flow, threshold, condition, transition
    map, lift or reduce) raised an exception while the engine ran it.

    numba cannot pass an exception out of a C callback: it reports each
    through ``sys.unraisablehook`` ("Exception ignored in ...") and returns
    whatever the function had written, so every number computed from that
    call on is meaningless.  The engine keeps the first such exception of a
    compiled call, counts the rest, prints none, and raises this after the
    call instead of returning its results; its message says what was
    raised and how often.
    """


class _CallbackErrors:
    """Collects what numba reports through ``sys.unraisablehook`` from a
    model's callbacks while compiled code runs (other reports go to the hook
    in place); on leaving, raises :class:`CallbackError` if there were any."""

    __slots__ = ("first", "count", "_old")

    def __init__(self):
        self.first = None
        self.count = 0
        self._old = None

    def _note(self, report):
        if "numba" not in repr(report.object):
            self._old(report)
            return
        if self.first is None:
            self.first = report.exc_value if report.exc_value is not None else report.exc_type
        self.count += 1

    def __enter__(self):
        self._old = sys.unraisablehook
        sys.unraisablehook = self._note
        return self

    def __exit__(self, exc_type, exc, tb):
        sys.unraisablehook = self._old
        # an error of the engine's own after a callback failed (a division
        # by an error norm of garbage, say) is that failure's consequence
        if self.first is not None and (exc_type is None or issubclass(exc_type, Exception)):
            what = (f"{type(self.first).__name__}: {self.first}" if isinstance(self.first, BaseException)
                    else getattr(self.first, "__name__", str(self.first)))
            times = "once" if self.count == 1 else f"{self.count} times"
            raise CallbackError(f"the model's compiled code raised {what} ({times}) in a call from the engine; "
                                "numba cannot pass it on, so the results of that call are not returned") from exc
        return False


class _DeferredInterrupt:
    """Ctrl-C held back while compiled code runs, acted on between slices.

    A KeyboardInterrupt raised by Python's own handler can land inside
    numba's dispatcher while it boxes a result, which crashes the process;
    so while a run is in flight SIGINT only sets ``requested`` (in the main
    thread, and only where Python's default handler is in place: an ignored
    SIGINT stays ignored, a program's own handler stays its own)."""

    def __init__(self):
        self.requested = False
        self._old = None
        self._callbacks = _CallbackErrors()

    def _note(self, signum, frame):
        self.requested = True

    def __enter__(self):
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._old = signal.signal(signal.SIGINT, self._note)
        self._callbacks.__enter__()
        return self

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return self._callbacks.__exit__(*exc)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a run.  ``partial`` holds what was computed until then
    (a :class:`RunResult` from the engine; a Trajectory with outcome
    ``interrupted`` from :func:`locomotor.simulate`).

    Parameters
    ----------
    partial : RunResult or Trajectory, optional
        What was computed before the interrupt.
    """

    def __init__(self, partial=None):
        super().__init__("interrupted")
        self.partial = partial


@dataclass(frozen=True)
class SolverOptions:
    """Integrator and event settings shared by simulate and the return maps.

    ``event_samples``: each step is split into this many sub-intervals,
    over which every threshold is modelled by the cubic of its values and
    time derivatives at their ends (:mod:`locomotor.engine.crossing` states
    the guarantee); more sub-intervals shrink the model's error by the
    fourth power.  ``h`` is the fixed step of ``rk4``.
    ``zeno_dwell``/``zeno_count``: that many consecutive transitions, each
    after less than ``zeno_dwell * (1 + |t|)`` in its mode, end the run as Zeno.
    ``max_steps``/``max_events``: a run ends with outcome step_limit or
    event_limit when it reaches either.  ``max_step``: the largest step (a
    mode may declare a smaller one, ``Mode.max_step``); set it to the time
    scale of a threshold that is not polynomial in time along the flow (a
    bump, a fast oscillation), which a longer step can hide.
    ``specialise``: DOP853 runs each mode's own compiled stages and threshold
    scan, generated with the model (the engine's arithmetic, term for term,
    so the results are the same bits); ``False`` takes the generic path.

    Parameters
    ----------
    method : {"dop853", "dopri5", "rk4"}, optional
        The integrator (rk4: fixed step ``h``).
    rtol : float, optional
        The relative tolerance, in [1e-14, 1e-2].
    atol : float, optional
        The absolute tolerance (> 0).
    h : float, optional
        The fixed step of ``rk4`` (> 0).
    max_steps : int, optional
        A run ends with ``step_limit`` after this many steps (>= 1).
    max_events : int, optional
        A run ends with ``event_limit`` after this many events (>= 1).
    event_samples : int, optional
        Sub-intervals per step for the threshold scan, 1 to 16.
    zeno_dwell : float, optional
        A transition sooner than ``zeno_dwell * (1 + |t|)`` after the last counts towards Zeno (> 0).
    zeno_count : int, optional
        That many such transitions in a row end the run as ``zeno`` (>= 1).
    specialise : bool, optional
        Use the model's own compiled stages (same results, faster).
    max_step : float, optional
        The largest step (> 0; default unbounded).

    Raises
    ------
    ModelError
        A setting is out of its range; the message names it and the range.

    Examples
    --------
    >>> import locomotor as lm
    >>> lm.SolverOptions(rtol=1e-8).rtol
    1e-08
    >>> lm.SolverOptions(rtol=1.0)
    Traceback (most recent call last):
    ...
    locomotor.model.ModelError: rtol = 1.0 is out of range; allowed: [1e-14, 0.01]
    """

    method: str = "dop853"
    rtol: float = 1e-10
    atol: float = 1e-10
    h: float = 1e-3
    max_steps: int = 1_000_000
    max_events: int = 100_000
    event_samples: int = 4
    zeno_dwell: float = 1e-9
    zeno_count: int = 8
    specialise: bool = True
    max_step: float = np.inf

    def __post_init__(self):
        # allowed: rtol in [1e-14, 1e-2] (above, no correct digit is left
        # in events or return maps; below, more than float64 holds), atol, h
        # and zeno_dwell positive and finite, max_step positive, the counts
        # int64 integers >= 1, event_samples at most MAX_EVENT_SAMPLES (16:
        # the thresholds at a step's samples live in rows of the workspace;
        # max_step, not more samples, is the way to look closer)
        if self.method not in METHODS:
            raise ModelError(f"method = {self.method!r} is unknown; allowed: {', '.join(METHODS)}")
        check_number("rtol", self.rtol, 1e-14, 1e-2, "both")
        check_number("atol", self.atol, 0.0, math.inf)
        check_number("h", self.h, 0.0, math.inf)
        check_number("zeno_dwell", self.zeno_dwell, 0.0, math.inf)
        check_number("max_step", self.max_step, 0.0, math.inf, "high")
        for name in ("max_steps", "max_events", "zeno_count"):
            check_integer(name, getattr(self, name), 1, INT64_MAX)
        check_integer("event_samples", self.event_samples, 1, MAX_EVENT_SAMPLES)
        if not isinstance(self.specialise, (bool, np.bool_)):
            raise ModelError(f"specialise = {self.specialise!r} must be True or False")

    @property
    def code(self) -> int:
        return METHODS[self.method]


class Engine:
    """A model bound to its compiled module: the one way into compiled code
    for the analysis layer and the interfaces.

    Runs go through the compiled executor in slices of ``STEP_BUDGET`` steps,
    so that Ctrl-C is acted on within a slice: it raises :class:`Interrupted`
    with what was computed until then.
    """

    def __init__(self, model: Model, specialise: bool | None = None, debug: bool | None = None):
        self.model = model
        self.debug = debug_enabled() if debug is None else debug
        self.module = compiled_module(model, specialise, self.debug)
        # the own-stages module compiling in the background meanwhile (codegen's tiers)
        self.pending = codegen.pending(model) if self.module.SPECIALISED.sum() == 0 else None
        self._pending_checked = time.monotonic()
        self.kernel = engine_module()
        self.tables: layout.ModelTables = self.module.TABLES
        # what the compiled entry points take (kernel.named_tables)
        self._tables = tuple(self.tables)
        self._option_arrays: dict[tuple, tuple[SolverOptions, np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------ buffers
    def workspace(self, var: bool) -> np.ndarray:
        return np.empty(self.kernel.workspace_shape(self._tables, var))

    def option_arrays(self, opts: SolverOptions, t_max: float = np.inf, *, step_budget: int = STEP_BUDGET,
                      record_every: int = 1, record_events: int = RECORD_EVENTS):
        """The ``fopts`` and ``iopts`` arrays the compiled code reads
        (layout.py); fopts ends with each mode's largest step.  The compiled
        code only reads them, so one pair serves every map and run with the
        same settings (a parameter loop builds none)."""
        # keyed by the options object itself (kept alive in the memo, so its
        # id is never reused): hashing the dataclass would cost more than
        # the lookup saves
        key = (id(opts), t_max, step_budget, record_every, record_events)
        memo = self._option_arrays.get(key)
        if memo is not None and memo[0] is opts:
            return memo[1], memo[2]
        fopts = np.empty(layout.N_FOPTS + len(self.model.modes))
        for i, mode in enumerate(self.model.modes):
            cap = opts.max_step if mode.max_step is None else min(opts.max_step, mode.max_step)
            fopts[layout.N_FOPTS + i] = cap
        fopts[layout.FOPT_RTOL] = opts.rtol
        fopts[layout.FOPT_ATOL] = opts.atol
        fopts[layout.FOPT_H] = opts.h
        fopts[layout.FOPT_ZENO_DWELL] = opts.zeno_dwell
        fopts[layout.FOPT_T_MAX] = t_max
        iopts = np.empty(layout.N_IOPTS, dtype=np.int64)
        iopts[layout.IOPT_METHOD] = opts.code
        iopts[layout.IOPT_MAX_STEPS] = opts.max_steps
        iopts[layout.IOPT_MAX_EVENTS] = opts.max_events
        iopts[layout.IOPT_EVENT_SAMPLES] = opts.event_samples
        iopts[layout.IOPT_ZENO_COUNT] = opts.zeno_count
        iopts[layout.IOPT_SPECIALISE] = int(opts.specialise)
        iopts[layout.IOPT_STEP_BUDGET] = step_budget
        iopts[layout.IOPT_RECORD_EVERY] = record_every
        iopts[layout.IOPT_EVENT_BUDGET] = EVENT_BUDGET
        iopts[layout.IOPT_RECORD_EVENTS] = record_events
        if len(self._option_arrays) >= 256:  # settings swept in a loop: keep the memo small
            self._option_arrays.clear()
        self._option_arrays[key] = (opts, fopts, iopts)
        return fopts, iopts

    def params(self, p) -> np.ndarray:
        """``p`` as the compiled code takes it; in debug mode followed by NaN,
        so that a read past the model's parameters shows."""
        p = np.asarray(p, dtype=np.float64)
        if self.debug:
            p = np.concatenate([p, np.full(64, np.nan)])
        return p

    def padded(self, x, var=False) -> np.ndarray:
        buf = np.zeros(self.kernel.workspace_shape(self._tables, var)[1])
        buf[: len(x)] = x
        return buf

    # ------------------------------------------------------------ runs
    def run(self, x0, mode: int, p, *, x_entry=None, tau0=0.0, t0=0.0, t_end=np.inf,
            section=(-1, -1), crossings=0, opts: SolverOptions = SolverOptions(),
            record_every: int = 1, record_events: int = RECORD_EVENTS,
            step_budget: int = STEP_BUDGET) -> tuple[RunResult, np.ndarray]:
        """A recorded run from (t0, x0) in ``mode`` (entered ``tau0`` ago in
        ``x_entry``); stops at ``t_end``, after ``crossings`` crossings of
        ``section`` = (mode, event), at a terminal event or on a failure.
        ``record_every``: keep every n-th step sample (0: events only);
        ``record_events``: log the first n events (and their samples), count
        the rest; ``step_budget``: steps per compiled call (0: the whole run
        in one).  The record buffers grow here, geometrically: when memory
        runs out the run ends with status OUT_OF_MEMORY and what was kept.
        Returns the RunResult and the final state row."""
        fopts, iopts = self.option_arrays(opts, record_every=record_every, record_events=record_events,
                                          step_budget=step_budget)
        W = self.workspace(False)
        p = self.params(p)
        args = (float(t_end), int(section[0]), int(section[1]), int(crossings), fopts, iopts, W)
        with _DeferredInterrupt() as ctrl_c:
            result = self.kernel.simulate(
                self._tables, self.padded(x0), int(mode),
                self.padded(x0 if x_entry is None else x_entry), float(tau0), float(t0), p, *args)
            while result.status == status.RUNNING:
                if ctrl_c.requested:
                    raise Interrupted(result)
                records = result.records
                if W[layout.R_S, layout.S_CORE_CODE] == layout.CORE_NEED_ROOM:
                    try:
                        records = _grown(records, result.n_rec, result.n_ev)
                    except MemoryError:
                        result = result._replace(status=status.OUT_OF_MEMORY)
                        break
                result = self.kernel.simulate_resume(self._tables, p, *args, records)
        return result, W[layout.R_Y].copy()

    def run_variational(self, x0, mode: int, p, *, t_end=np.inf, section=(-1, -1), crossings=0,
                        opts: SolverOptions = SolverOptions()) -> tuple[RunResult, np.ndarray]:
        """A run with the variational equations (Phi = I at the start, x_entry
        = x0); returns the RunResult and the final augmented state (x, Phi)."""
        fopts, iopts = self.option_arrays(opts)
        W = self.workspace(True)
        p = self.params(p)
        args = (float(t_end), int(section[0]), int(section[1]), int(crossings), fopts, iopts, W)
        with _DeferredInterrupt() as ctrl_c:
            result = self.kernel.simulate_variational(self._tables, self.padded(x0, True), int(mode), p, *args)
            while result.status == status.RUNNING:
                if ctrl_c.requested:
                    raise Interrupted()
                result = self.kernel.simulate_variational_resume(self._tables, p, *args)
        return result, W[layout.R_Y].copy()

    # ------------------------------------------------------------ return maps
    def return_map_batch(self, Z, p, s, section: int, sec_mode: int, sec_event: int, fopts, iopts):
        """Images, periods and statuses of the return map at every row of Z,
        in slices of BATCH_ROWS rows per compiled call."""
        Z = np.ascontiguousarray(Z, dtype=np.float64)
        p = self.params(p)
        if len(Z) <= BATCH_ROWS:
            with _CallbackErrors():
                return self.kernel.return_map_batch(self._tables, Z, p, s, section, sec_mode, sec_event, fopts,
                                                    iopts)
        parts = []
        with _DeferredInterrupt() as ctrl_c:
            for i in range(0, len(Z), BATCH_ROWS):
                if ctrl_c.requested:
                    raise Interrupted()
                parts.append(self.kernel.return_map_batch(self._tables, Z[i:i + BATCH_ROWS], p, s, section,
                                                          sec_mode, sec_event, fopts, iopts))
        return tuple(np.concatenate([part[c] for part in parts]) for c in range(3))

    def return_map_iterate(self, z0, n: int, p, s, section: int, sec_mode: int, sec_event: int,
                           fopts, iopts):
        """``n`` returns from z0 in slices of BATCH_ROWS returns: iterates,
        periods, the status of the first failed return and its index."""
        z0 = np.ascontiguousarray(z0, dtype=np.float64)
        p = self.params(p)
        zs_parts, period_parts = [z0[None, :]], []
        done = 0
        st = 0
        with _DeferredInterrupt() as ctrl_c:
            while done < n:
                if ctrl_c.requested:
                    raise Interrupted()
                zs, periods, st, k = self.kernel.return_map_iterate(
                    self._tables, zs_parts[-1][-1], min(BATCH_ROWS, n - done), p, s, section, sec_mode,
                    sec_event, fopts, iopts)
                zs_parts.append(zs[1:k + 1])
                period_parts.append(periods[:k])
                done += k
                if st != 0:
                    break
        zs = np.full((n + 1, len(z0)), np.nan)
        got = np.concatenate(zs_parts)
        zs[: len(got)] = got
        periods = np.full(n, np.nan)
        got_p = np.concatenate(period_parts) if period_parts else np.empty(0)
        periods[: len(got_p)] = got_p
        return zs, periods, st, done

    def fixed_point_batch(self, G, P, S, warm: bool, section: int, sec_mode: int, sec_event: int, fopts, iopts,
                          tol: float, max_iter: int, fd_step: float, noise_floor: float, neighbours=None):
        """Fixed points for every row of G (guesses), P (parameter vectors,
        derived entries included) and S (section constants) in one compiled
        call (locomotor/engine/batch.py); ``neighbours``: each row's grid
        neighbours among the earlier rows, nearest first, -1 padded (the warm
        starts' candidates; None: the previous row)."""
        P = np.ascontiguousarray(P, dtype=np.float64)
        if self.debug:
            P = np.hstack([P, np.full((len(P), 64), np.nan)])
        near = (np.arange(len(G)) - 1)[:, None] if neighbours is None else neighbours
        # fixed_point_batch: appended to the engine by batch.py (batch_source)
        with _CallbackErrors():
            return self.kernel.fixed_point_batch(
                self._tables, np.ascontiguousarray(G, dtype=np.float64), P, np.ascontiguousarray(S, dtype=np.float64),
                np.ascontiguousarray(near, dtype=np.int64), bool(warm), section, sec_mode, sec_event, fopts, iopts,
                tol, max_iter, fd_step, noise_floor)

    # ------------------------------------------------------------ model functions, compiled
    def _buffer(self, x) -> np.ndarray:
        buf = np.zeros(self.module.NX)
        buf[: len(x)] = x
        return buf

    @staticmethod
    def _ptr(a: np.ndarray):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def flow(self, mode: int, t: float, x, p) -> np.ndarray:
        """The compiled flow of ``mode`` at (t, x), called from Python."""
        xb, pb = self._buffer(x), self.params(p)
        dx = np.zeros(self.module.NX)
        # model_flow, model_threshold, model_when: the model's callbacks, written by codegen.generate_source
        with _CallbackErrors():
            self.module.model_flow.ctypes(int(mode), float(t), self._ptr(xb), self._ptr(pb), self._ptr(dx))
        return dx[: self.model.modes[mode].dim]

    def threshold(self, mode: int, k: int, x, x_entry, tau: float, p) -> float:
        """The compiled threshold of event k of ``mode``, called from Python."""
        xb, xeb, pb = self._buffer(x), self._buffer(x_entry), self.params(p)
        with _CallbackErrors():
            return self.module.model_threshold.ctypes(int(mode), int(k), self._ptr(xb), self._ptr(xeb),
                                                      float(tau), self._ptr(pb))

    def condition(self, mode: int, k: int, x, x_entry, tau: float, p) -> bool:
        """The compiled condition (``when``) of event k of ``mode``; True without one."""
        xb, xeb, pb = self._buffer(x), self._buffer(x_entry), self.params(p)
        with _CallbackErrors():
            return bool(self.module.model_when.ctypes(int(mode), int(k), self._ptr(xb), self._ptr(xeb),
                                                      float(tau), self._ptr(pb)))

    def lift(self, section: int, z, p, s) -> tuple[int, np.ndarray]:
        """(mode index, state padded to the largest dimension) of a reduced point."""
        with _CallbackErrors():
            return self.kernel.lift_state(self._tables, section, np.asarray(z, dtype=np.float64),
                                          self.params(p), s)

    def reduce(self, section: int, x, p, s, dz: int) -> np.ndarray:
        with _CallbackErrors():
            return self.kernel.reduce_state(self._tables, section, np.asarray(x, dtype=np.float64),
                                            self.params(p), s, dz)


def _grown(rec: layout.Records, n_rec: int, n_ev: int) -> layout.Records:
    """The record buffers, each twice as long plus 64 rows, holding their
    first n_rec samples and n_ev events (a MemoryError if memory is short)."""
    def grow(a, count):
        b = np.empty((2 * a.shape[0] + 64,) + a.shape[1:], dtype=a.dtype)
        b[:count] = a[:count]
        return b

    return layout.Records(grow(rec.t, n_rec), grow(rec.mode, n_rec), grow(rec.x, n_rec), grow(rec.ev_t, n_ev),
                          grow(rec.ev_id, n_ev), grow(rec.ev_x_before, n_ev), grow(rec.ev_x_after, n_ev))


_engines: dict[tuple, Engine] = {}


def engine_for(model: Model) -> Engine:
    """One Engine per model structure (:func:`codegen.structure_key`: all
    parameter sets of a model share it) and LOCOMOTOR_SPECIALISE and
    LOCOMOTOR_DEBUG setting; per model object where the structure cannot
    be keyed."""
    token = structure_key(model)
    key = ("structure" if token is not None else "object", token if token is not None else id(model),
           specialisation_enabled(), debug_enabled())
    eng = _engines.get(key)
    if eng is not None and eng.pending is not None and _own_stages_ready(eng):
        eng = None
    if eng is None or (token is None and eng.model is not model):
        eng = Engine(model, key[2], key[3])
        _engines[key] = eng
    return eng


def _own_stages_ready(eng: Engine) -> bool:
    """Whether the own stages that ``eng``'s model waits for have come out
    of their background compile (looked at once a second at most)."""
    now = time.monotonic()
    if now - eng._pending_checked < 1.0:
        return False
    eng._pending_checked = now
    if eng.pending.with_suffix(".compiling").exists():
        return False
    ready = codegen.entry_compiled(eng.pending)
    codegen.forget_pending(eng.model)
    eng.pending = None
    return ready
