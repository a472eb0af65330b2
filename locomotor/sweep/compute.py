"""One chunk of a sweep, computed where a worker runs it.

A chunk depends on the specification and its index only (warm starts stay
inside the chunk), so any executor, in any order, after any interruption,
computes the same bits for it.
"""
from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from ..engine.batch import (
    FP_CONVERGED, FP_MAP_ACCURACY, FP_MAP_UNDEFINED, FP_MAX_ITER, FP_NO_DECREASE, FP_SINGULAR,
    FP_STENCIL_UNDEFINED,
)
from ..analysis import ReturnMap
from ..analysis.robustness import (
    BASIN_LABELS, classify_basin_points, grid_axes, viability_next_indices,
)
from ..engine import SolverOptions, status as st
from ..model import Model
from ..models import get_model
from ..simulate import simulate
from .spec import chunk_slices, serpentine

# coded variables: code -> (name, message)
OUTCOMES = {
    FP_CONVERGED: ("converged", "converged"),
    FP_MAP_ACCURACY: ("converged_to_map_accuracy",
                      "converged to the map's accuracy (a residual below the noise floor stopped falling)"),
    FP_MAP_UNDEFINED: ("map_undefined", "return map undefined at an iterate (see map_status)"),
    FP_STENCIL_UNDEFINED: ("stencil_undefined",
                           "return map undefined next to the iterate (finite-difference step)"),
    FP_NO_DECREASE: ("no_decrease", "no step reduced the residual"),
    FP_SINGULAR: ("singular", "DR - I is singular: an eigenvalue is 1 (a family of fixed points?)"),
    FP_MAX_ITER: ("max_iterations", "no convergence in max_iter iterations"),
}
MAP_STATUSES = {0: ("none", "no return failed")}
MAP_STATUSES.update({code: (f"{name}" if code != st.TIME else "section_not_reached",
                            msg if code != st.TIME else st.SECTION_NOT_REACHED[1])
                     for code, (name, msg) in st.OUTCOMES.items() if code != st.SECTION})
VERDICTS = {-1: ("none", "no fixed point, or no Jacobian at it"), 0: ("stable", "all |lambda| < 1 - tol"),
            1: ("unstable", "some |lambda| > 1 + tol"), 2: ("neutral", "max |lambda| within tol of 1")}
SIM_OUTCOMES = {-1: ("not_run", "no simulation (no fixed point to start from)"),
                0: ("completed", "completed"), 1: ("fell", "a terminal event fired"),
                2: ("zeno", "transitions accumulate (Zeno)"), 3: ("section_not_reached", "section not reached"),
                4: ("step_limit", "step limit reached"), 5: ("event_limit", "event limit reached"),
                6: ("step_too_small", "step size below resolution"), 7: ("nonfinite", "NaN or infinite state"),
                8: ("out_of_memory", "memory ran out for the run's records")}
BASIN_CODES = {code: (name.replace(" ", "_"), name) for code, name in BASIN_LABELS.items()}
_SIM_CODE = {name: code for code, (name, _) in SIM_OUTCOMES.items()}
# a metric's failure is a per-point outcome, as a Newton failure is
METRIC_ERRORS = {-1: ("not_run", "no simulation at this point"), 0: ("none", "the metric returned a number"),
                 1: ("value_error", "the metric raised ValueError"), 2: ("type_error", "the metric raised TypeError"),
                 3: ("arithmetic_error", "the metric raised ArithmeticError (e.g. a division by zero)"),
                 4: ("index_error", "the metric raised IndexError or KeyError (e.g. a run too short for it)"),
                 5: ("other_error", "the metric raised another exception"),
                 6: ("not_a_number", "the metric returned something that is not a real number")}
# the message of each metric's first failure in a chunk travels with the
# chunk's arrays under this key (it is reported, not stored)
FIRST_FAILURES = "__metric_failures__"


def _metric_error_code(exc: BaseException) -> int:
    for code, kind in ((1, ValueError), (2, TypeError), (3, ArithmeticError), (4, LookupError)):
        if isinstance(exc, kind):
            return code
    return 5

_cache: dict = {}


def _setup(spec: dict, model):
    """The model and return map of a spec, once per process."""
    key = (spec["model"], id(model) if isinstance(model, Model) else model, repr(spec.get("section")),
           repr(spec["params"]), repr(spec.get("fixed")), repr(spec["solver"]), spec["t_max"])
    hit = _cache.get(key)
    if hit is None:
        m = get_model(model)
        opts = SolverOptions(**spec["solver"])
        rmap = None
        if "section" in spec:
            rmap = ReturnMap(m, spec["section"], spec["params"], spec["fixed"], opts=opts, t_max=spec["t_max"])
        hit = _cache[key] = (m, opts, rmap)
    return hit


def chunk_points(spec: dict, index: int):
    """The chunk's slices, its local shape and its points in serpentine
    order (rows of local indices) with their grid values."""
    slices = chunk_slices(spec, index)
    shape = tuple(s.stop - s.start for s in slices)
    order = serpentine(shape)
    values = np.column_stack([np.asarray(d["values"])[sl][order[:, i]]
                              for i, (d, sl) in enumerate(zip(spec["grid"], slices))])
    return slices, shape, order, values


def earlier_neighbours(order: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """For each point of a chunk visited in ``order``: its grid neighbours
    visited before it (row numbers), nearest first, -1 padded.  The
    previous point comes first (serpentine order makes it a neighbour);
    the others (the row before, in a 2-D chunk) are kept for when it
    failed: a warm start then comes from a solved neighbour, not from the
    last solved point, which can lie a whole failed stretch back."""
    m, nd = order.shape
    rows = np.arange(m)
    pos = np.empty(shape, dtype=np.int64)
    pos[tuple(order.T)] = rows
    others = []
    for i in range(nd):
        for step in (-1, 1):
            nb = order.copy()
            nb[:, i] += step
            inside = (nb[:, i] >= 0) & (nb[:, i] < shape[i])
            q = np.full(m, -1, dtype=np.int64)
            q[inside] = pos[tuple(nb[inside].T)]
            q[(q >= rows) | (q == rows - 1)] = -1
            others.append(q)
    # all at grid distance 1: the one visited last first
    others = -np.sort(-np.column_stack(others), axis=1) if others else np.empty((m, 0), dtype=np.int64)
    return np.column_stack([rows - 1, others])


def compute_chunk(spec: dict, model, metrics: Mapping[str, Callable], index: int) -> dict[str, np.ndarray]:
    """Every result variable of chunk ``index``, shaped as the chunk."""
    m, opts, rmap = _setup(spec, model)
    if spec["job"] == "basin":
        return _basin_chunk(spec, rmap, index)
    if spec["job"] == "viability":
        return _viability_chunk(spec, rmap, index)
    slices, shape, order, values = chunk_points(spec, index)
    n = len(order)
    flat: dict[str, np.ndarray] = {}
    pnames = list(m.param_names)
    P = np.tile(np.array([spec["params"][k] for k in pnames]), (n, 1))
    for i, d in enumerate(spec["grid"]):
        if d["kind"] == "param":
            P[:, pnames.index(d["name"])] = values[:, i]
    if m.derived:
        # the compiled code reads derived parameters after the declared ones
        P = np.array([m.with_derived(row) for row in P])
    z = S = None
    if rmap is not None:
        coords, fnames = spec["coords"], [q for q in spec["fixed"]]
        G = np.tile(np.array(spec["guess"]), (n, 1))
        S = np.tile(np.array([spec["fixed"][q] for q in fnames], dtype=np.float64).reshape(1, -1), (n, 1))
        if S.shape[1] == 0:
            S = np.zeros((n, 1))
        for i, d in enumerate(spec["grid"]):
            if d["kind"] == "coord":
                G[:, coords.index(d["name"])] = values[:, i]
            elif d["kind"] == "fixed":
                S[:, fnames.index(d["name"])] = values[:, i]
        nw = spec["newton"]
        Z, J, residual, iterations, period, outcome, map_status, warm = rmap.engine.fixed_point_batch(
            G, P, S, bool(spec["warm_start"]), rmap.section_index, rmap._sec_mode, rmap._sec_event,
            rmap.fopts, rmap.iopts, nw["tol"], nw["max_iter"], nw["fd_step"], nw["noise_floor"],
            neighbours=earlier_neighbours(order, shape))
        dim = Z.shape[1]
        eig = np.full((n, dim), np.nan + 0j)
        good = np.all(np.isfinite(J.reshape(n, -1)), axis=1)
        if np.any(good):
            ev = np.linalg.eigvals(J[good])
            # largest modulus first, ties by real then imaginary part (a fixed layout)
            keys = np.lexsort((-ev.imag, -ev.real, -np.abs(ev)), axis=1)
            eig[good] = np.take_along_axis(ev, keys, axis=1).astype(np.complex128)
        max_mod = np.where(good, np.abs(eig[:, 0]), np.nan)
        abs_det = np.full(n, np.nan)
        if np.any(good):
            abs_det[good] = np.abs(np.linalg.det(J[good]))
        tol = spec["stability_tol"]
        verdict = np.full(n, -1, dtype=np.int8)
        verdict[good & (max_mod < 1 - tol)] = 0
        verdict[good & (max_mod > 1 + tol)] = 1
        verdict[good & (max_mod >= 1 - tol) & (max_mod <= 1 + tol)] = 2
        flat.update(fixed_point=Z, jacobian=J, eigenvalues=eig, max_modulus=max_mod, abs_det=abs_det,
                    verdict=verdict, period=period, residual=residual,
                    iterations=iterations.astype(np.int32), outcome=outcome.astype(np.int8),
                    map_status=map_status.astype(np.int8), warm_start=warm)
        z = np.where((outcome <= FP_MAP_ACCURACY)[:, None], Z, np.nan)
    if "simulate" in spec:
        flat.update(_simulate_points(spec, m, opts, rmap, P, S, values, z, metrics))
    failures = flat.pop(FIRST_FAILURES, None)
    out = {}
    for name, arr in flat.items():
        full = np.empty(shape + arr.shape[1:], dtype=arr.dtype)
        full[tuple(order.T)] = arr
        out[name] = full
    if failures:
        out[FIRST_FAILURES] = failures
    return out


def _chunk_axes(spec: dict, index: int):
    slices = chunk_slices(spec, index)
    return slices, [np.asarray(d["values"])[sl] for d, sl in zip(spec["grid"], slices)]


def _basin_chunk(spec: dict, rmap: ReturnMap, index: int) -> dict[str, np.ndarray]:
    """The basin's numbers of the chunk's points (in C order: no point
    depends on another, so no visiting order matters)."""
    slices, axes = _chunk_axes(spec, index)
    shape = tuple(len(ax) for ax in axes)
    Z = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    b = spec["basin"]
    arrays = classify_basin_points(rmap, np.array(spec["fixed_point"]), Z, b["max_returns"], b["tol"],
                                   b["max_period"])
    return {name: arr.reshape(shape) for name, arr in zip(("label", "returns", "period", "status"), arrays)}


def _viability_chunk(spec: dict, rmap: ReturnMap, index: int) -> dict[str, np.ndarray]:
    """The images of the chunk's states under the chunk's actions, as
    indices into the whole grid of states."""
    slices, axes = _chunk_axes(spec, index)
    states, action = spec["grid"][:-1], spec["grid"][-1]
    whole, _ = grid_axes(rmap, {d["name"]: d["values"] for d in states})
    Z = np.stack([g.ravel() for g in np.meshgrid(*axes[:-1], indexing="ij")], axis=1)
    nxt = viability_next_indices(rmap, whole, Z, action["name"], axes[-1])
    return {"next_index": nxt.reshape(tuple(len(ax) for ax in axes))}


def _simulate_points(spec, m: Model, opts, rmap, P, S, values, z, metrics) -> dict[str, np.ndarray]:
    """The simulation job: per point, a run and its metrics (Python per
    point: a trajectory is a Python object the metrics read)."""
    sim = spec["simulate"]
    n = len(P)
    out = {"sim_outcome": np.full(n, -1, dtype=np.int8), "sim_time": np.full(n, np.nan)}
    for name in sim["metrics"]:
        out[name] = np.full(n, np.nan)
        out[f"{name}_error"] = np.full(n, -1, dtype=np.int8)
    first: dict[str, str] = {}
    state_cols = {d["name"]: i for i, d in enumerate(spec["grid"]) if d["kind"] == "state"}
    t_end = sim["t_end"]
    for r in range(n):
        params = m.params_dict(P[r])
        if z is not None:
            if not np.all(np.isfinite(z[r])):
                continue
            mi, x = rmap.engine.lift(rmap.section_index, z[r], P[r], S[r])
            mode, x0 = m.modes[mi].name, x[: m.modes[mi].dim]
        else:
            mode = sim["mode"]
            state = dict(sim["x0"])
            for name, i in state_cols.items():
                state[name] = values[r, i]
            x0 = state
        traj = simulate(m, x0, mode, params, t_end=t_end, crossings=sim["crossings"],
                        section=spec.get("section") if sim["crossings"] else None, opts=opts)
        out["sim_outcome"][r] = _SIM_CODE[traj.outcome.status]
        out["sim_time"][r] = traj.t_final
        for name, fn in metrics.items():
            try:
                value = fn(traj)
            except Exception as exc:  # any failure of user code is this point's outcome, with its message
                out[f"{name}_error"][r] = _metric_error_code(exc)
                first.setdefault(name, f"{type(exc).__name__}: {' '.join(str(exc).split())}")
                continue
            try:
                out[name][r] = float(value)
                out[f"{name}_error"][r] = 0
            except (TypeError, ValueError):
                out[f"{name}_error"][r] = 6
                first.setdefault(name, f"returned {type(value).__name__} {str(value)[:60]!r}, not a number")
    if first:
        out[FIRST_FAILURES] = first
    return out


def legend(codes: dict) -> dict:
    """CF-style attributes of a coded variable."""
    return {"flag_values": [int(c) for c in codes], "flag_meanings": " ".join(v[0] for v in codes.values()),
            "messages": [v[1] for v in codes.values()]}
