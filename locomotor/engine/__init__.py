"""The compiled layer: tableaus, the engine template, code generation and
the thin wrapper that calls the compiled executor with plain arrays."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Model, ModelError
from . import status
from .codegen import compiled_module, engine_module, specialisation_enabled

METHODS = {"dop853": 0, "dopri5": 1, "rk4": 2}

__all__ = ["Engine", "SolverOptions", "METHODS", "status", "engine_for"]


@dataclass(frozen=True)
class SolverOptions:
    """Integrator and event settings shared by simulate and the return maps.

    ``event_samples``: thresholds are checked at this many points inside each
    step (on the dense output), so sign changes inside a step are found, not
    only those between its ends.  ``h`` is the fixed step of ``rk4``.
    ``zeno_dwell``/``zeno_count``: that many consecutive transitions, each
    after less than ``zeno_dwell * (1 + |t|)`` in its mode, end the run as Zeno.
    ``specialise``: DOP853 runs each mode's own compiled stages and threshold
    scan, generated with the model (the engine's arithmetic, term for term,
    so the results are the same bits); ``False`` takes the generic path.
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

    def __post_init__(self):
        # allowed: rtol in [1e-14, 1e-2] (above, no correct digit is left
        # in events or return maps; below, more than float64 holds), atol, h
        # and zeno_dwell positive and finite, the counts int64 integers >= 1,
        # event_samples at most 10^4 (the event log grows by that per step)
        import math

        from ..model import INT64_MAX, check_integer, check_number

        if self.method not in METHODS:
            raise ModelError(f"method = {self.method!r} is unknown; allowed: {', '.join(METHODS)}")
        check_number("rtol", self.rtol, 1e-14, 1e-2, "both")
        check_number("atol", self.atol, 0.0, math.inf)
        check_number("h", self.h, 0.0, math.inf)
        check_number("zeno_dwell", self.zeno_dwell, 0.0, math.inf)
        for name in ("max_steps", "max_events", "zeno_count"):
            check_integer(name, getattr(self, name), 1, INT64_MAX)
        check_integer("event_samples", self.event_samples, 1, 10_000)
        if not isinstance(self.specialise, (bool, np.bool_)):
            raise ModelError(f"specialise = {self.specialise!r} must be True or False")

    @property
    def code(self) -> int:
        return METHODS[self.method]


class Engine:
    """A model bound to its compiled module."""

    def __init__(self, model: Model, specialise: bool | None = None):
        self.model = model
        self.module = compiled_module(model, specialise)
        self.kernel = engine_module()
        self.tables = self.module.TABLES

    def workspace(self, var: bool) -> np.ndarray:
        return np.empty(self.kernel.workspace_shape(self.tables, var))

    @staticmethod
    def option_arrays(opts: SolverOptions, t_max: float = np.inf):
        fopts = np.array([opts.rtol, opts.atol, opts.h, opts.zeno_dwell, t_max], dtype=np.float64)
        iopts = np.array([opts.code, opts.max_steps, opts.max_events, opts.event_samples,
                          opts.zeno_count, int(opts.specialise)], dtype=np.int64)
        return fopts, iopts

    def padded(self, x, var=False) -> np.ndarray:
        nmax = self.module.NMAX
        buf = np.zeros(self.kernel.workspace_shape(self.tables, var)[1])
        buf[: len(x)] = x
        return buf

    def simulate(self, x0, mode: int, p, *, x_entry=None, tau0=0.0, t0=0.0, t_end=np.inf,
                 section=(-1, -1), crossings=0, opts: SolverOptions = SolverOptions()):
        fopts, iopts = self.option_arrays(opts)
        W = self.workspace(False)
        out = self.kernel.simulate(
            self.tables, self.padded(x0), int(mode),
            self.padded(x0 if x_entry is None else x_entry), float(tau0), float(t0),
            np.asarray(p, dtype=np.float64), float(t_end), int(section[0]), int(section[1]),
            int(crossings), fopts, iopts, W,
        )
        return out, W[0].copy()

    def simulate_variational(self, x0, mode: int, p, *, t_end=np.inf, section=(-1, -1),
                             crossings=0, opts: SolverOptions = SolverOptions()):
        fopts, iopts = self.option_arrays(opts)
        W = self.workspace(True)
        out = self.kernel.simulate_variational(
            self.tables, self.padded(x0, True), int(mode), np.asarray(p, dtype=np.float64),
            float(t_end), int(section[0]), int(section[1]), int(crossings), fopts, iopts, W,
        )
        return out, W[0].copy()


_engines: dict[tuple[int, bool], Engine] = {}


def engine_for(model: Model) -> Engine:
    """One Engine per model object and LOCOMOTOR_SPECIALISE setting (the
    module cache is keyed by content)."""
    key = (id(model), specialisation_enabled())
    eng = _engines.get(key)
    if eng is None or eng.model is not model:
        eng = Engine(model, key[1])
        _engines[key] = eng
    return eng
