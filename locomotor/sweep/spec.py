"""What a sweep computes: its specification, grid and chunks.

The specification is a plain JSON-able dict.  It is stored in the results'
attributes and compared when a sweep is started again on an existing store,
so it holds everything the stored numbers depend on (model, section, job,
the grid's values, the fixed settings, the solver options, the chunks) and
nothing that does not (the executor, the number of workers).
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import asdict
from typing import Callable, Mapping, Sequence

import numpy as np

from ..analysis import ReturnMap
from ..analysis.robustness import BASIN_ALGORITHM, VIABILITY_ALGORITHM
from ..engine import SolverOptions
from ..model import Model, ModelError
from ..suggest import did_you_mean
from ..models import get_model
from ..simulate import resolve_options

JOBS = ("fixed-point", "simulate", "both")
# the jobs of the robustness measures (lm.basin, lm.viability with a store):
# their specs are built from a return map, not by build_spec
MAP_JOBS = ("basin", "viability")
FORMAT = 1  # version of the store layout
MAX_CHUNK_POINTS = 4096


def _values(name: str, values) -> list[float]:
    arr = np.asarray(values, dtype=np.float64).ravel()
    if arr.size == 0:
        raise ModelError(f"grid {name!r} has no values; give at least one")
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"grid {name!r} has a value that is not finite")
    if np.unique(arr).size != arr.size:
        raise ModelError(f"grid {name!r} repeats a value; give distinct values")
    return [float(v) for v in arr]


def grid_kinds(model: Model, section_name: str | None, job: str) -> dict[str, tuple[str, str]]:
    """Each name a grid may sweep: (kind, unit); kinds are ``param``,
    ``fixed`` (section constant), ``coord`` (section coordinate: the Newton
    start) and ``state`` (initial state of a simulation)."""
    kinds: dict[str, tuple[str, str]] = {}
    if job == "simulate":
        mode = model.mode(model.initial_mode or model.modes[0].name)
        for s in mode.states:
            kinds[s] = ("state", "")
    else:
        sec = model.section(section_name)
        for c in sec.coords:
            kinds[c] = ("coord", "")
        for q in sec.fixed:
            kinds[q.name] = ("fixed", q.unit)
    for p in model.params:
        kinds[p.name] = ("param", p.unit)
    return kinds


def default_chunks(shape: Sequence[int]) -> list[int]:
    """Chunk sizes: about N/32 points (16 to 4096) per chunk, the last
    dimensions filled first (so a chunk is a block of whole rows)."""
    total = int(np.prod(shape))
    target = min(MAX_CHUNK_POINTS, max(16, math.ceil(total / 32)))
    sizes = [1] * len(shape)
    room = target
    for i in range(len(shape) - 1, -1, -1):
        sizes[i] = max(1, min(shape[i], room))
        room = max(1, room // sizes[i])
    return sizes


def _function_id(fn: Callable) -> str:
    if isinstance(fn, functools.partial):
        return f"{_function_id(fn.func)}(*{fn.args!r}, **{fn.keywords!r})"
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', type(fn).__qualname__)}"


def build_spec(model: Model | str, grid: Mapping[str, Sequence[float]], *, job: str = "fixed-point",
               section: str | None = None, params: Mapping[str, float] | None = None,
               preset: str | None = None, fixed: Mapping[str, float] | None = None,
               guess=None, x0: Mapping[str, float] | None = None,
               metrics: Mapping[str, Callable] | None = None, chunks=None,
               opts: SolverOptions | None = None, t_max: float = 1e3,
               tol: float = 1e-11, max_iter: int = 40, fd_step: float = 1e-6,
               noise_floor: float = 1e-8, stability_tol: float = 1e-6, warm_start: bool = True,
               t_end: float | None = None, crossings: int | None = None,
               **solver) -> tuple[dict, Model]:
    """The checked specification of a sweep and the model object."""
    model = get_model(model)
    if job not in JOBS:
        raise ModelError(f"job = {job!r}; allowed: {', '.join(repr(j) for j in JOBS)}")
    if not isinstance(grid, Mapping) or not grid:
        raise ModelError("grid must map at least one name to its values, e.g. grid={'k': [1e4, 2e4]}")
    kinds = grid_kinds(model, section, job)
    base = model.param_vector(params, preset)
    base_params = model.params_dict(base)
    dims = []
    for name, values in grid.items():
        if name not in kinds:
            raise ModelError(f"grid name {name!r} is not a parameter, section constant or "
                             f"{'initial state' if job == 'simulate' else 'section coordinate'} "
                             f"of {model.name!r}; allowed: {', '.join(kinds)}{did_you_mean(name, kinds)}")
        kind, unit = kinds[name]
        vals = _values(name, values)
        if kind == "param":
            par = next(p for p in model.params if p.name == name)
            for v in vals:
                par.check(v)
        elif kind == "fixed":
            q = next(q for q in model.section(section).fixed if q.name == name)
            for v in vals:
                q.check(v, "section constant")
        dims.append({"name": name, "kind": kind, "unit": unit, "values": vals})
    shape = [len(d["values"]) for d in dims]
    if chunks is None:
        chunk_sizes = default_chunks(shape)
    else:
        if isinstance(chunks, Mapping):
            unknown = [k for k in chunks if k not in grid]
            if unknown:
                raise ModelError(f"chunks name {unknown[0]!r} is not a grid name; grid: {', '.join(grid)}")
            chunk_sizes = [int(chunks.get(d["name"], n)) for d, n in zip(dims, shape)]
        else:
            chunk_sizes = [int(c) for c in np.broadcast_to(np.asarray(chunks), (len(dims),))]
        for d, c in zip(dims, chunk_sizes):
            if c < 1:
                raise ModelError(f"chunk size {c} of {d['name']!r} must be >= 1")
    chunk_sizes = [min(c, n) for c, n in zip(chunk_sizes, shape)]
    options = resolve_options(opts, **solver)
    metrics = dict(metrics or {})
    for name, fn in metrics.items():
        if not callable(fn):
            raise ModelError(f"metric {name!r} must be a function of the trajectory, got {fn!r}")
    if metrics and job == "fixed-point":
        raise ModelError("metrics need a simulation: use job='simulate' or job='both'")
    for value, label in ((tol, "tol"), (fd_step, "fd_step"), (noise_floor, "noise_floor"),
                         (stability_tol, "stability_tol"), (t_max, "t_max")):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ModelError(f"{label} = {value!r} must be a positive finite number")
    if not (isinstance(max_iter, (int, np.integer)) and max_iter >= 1):
        raise ModelError(f"max_iter = {max_iter!r} must be an integer >= 1")
    spec: dict = {
        "format": FORMAT,
        "model": model.name,
        "job": job,
        "grid": dims,
        "chunks": chunk_sizes,
        "params": base_params,
        "preset": preset,
        "solver": asdict(options),
        "t_max": float(t_max),
    }
    if job in ("fixed-point", "both"):
        rmap = ReturnMap(model, section, base_params, fixed, opts=options, t_max=t_max)
        start = rmap.default_guess() if guess is None else rmap.point(
            {**dict(zip(rmap.coords, rmap.default_guess())), **guess} if isinstance(guess, Mapping) else guess)
        spec.update({
            "section": rmap.section.name,
            "coords": list(rmap.coords),
            "fixed": rmap.fixed,
            "guess": [float(v) for v in start],
            "newton": {"tol": float(tol), "max_iter": int(max_iter), "fd_step": float(fd_step),
                       "noise_floor": float(noise_floor)},
            "stability_tol": float(stability_tol),
            # a swept Newton start is the point of the sweep: no warm start then
            "warm_start": bool(warm_start) and not any(d["kind"] == "coord" for d in dims),
        })
    if job in ("simulate", "both"):
        if crossings is not None and not (isinstance(crossings, (int, np.integer)) and crossings >= 1):
            raise ModelError(f"crossings = {crossings!r} must be an integer >= 1")
        sim = {"t_end": None if t_end is None else float(t_end),
               "crossings": None if crossings is None else int(crossings),
               "metrics": {k: _function_id(f) for k, f in metrics.items()}}
        if job == "simulate":
            mode = model.initial_mode or model.modes[0].name
            state = dict(model.x0)
            state.update(x0 or {})
            sim["mode"] = mode
            sim["x0"] = {k: float(v) for k, v in zip(model.mode(mode).states, model.state_vector(mode, state))}
        spec["simulate"] = sim
    taken = set(d["name"] for d in dims) | (set(variable_names(spec)) - set(metrics)) | {"done"}
    for name in metrics:
        if name in taken or name in ("coordinate", "coordinate_in", "eig"):
            raise ModelError(f"metric name {name!r} clashes with a grid name or result variable; rename it")
    return spec, model


def _map_spec(rmap: ReturnMap, job: str, dims: list[dict], chunks, algorithm: int) -> dict:
    """What a robustness job's stored numbers depend on, from its map:
    model, section and constants, parameters, solver, the grid, the chunks,
    and the version of the rule that computed them."""
    shape = [len(d["values"]) for d in dims]
    if chunks is None:
        sizes = default_chunks(shape)
    else:
        try:
            sizes = [int(c) for c in np.broadcast_to(np.asarray(chunks), (len(dims),))]
        except ValueError:
            raise ModelError(f"chunks = {chunks!r}; allowed: one size, or one per grid dimension "
                             f"({', '.join(d['name'] for d in dims)}), each >= 1") from None
        if any(c < 1 for c in sizes):
            raise ModelError(f"chunks = {chunks!r}; allowed: sizes >= 1")
    return {
        "format": FORMAT,
        "model": rmap.model.name,
        "job": job,
        "algorithm": {job: algorithm},
        "grid": dims,
        "chunks": [min(c, n) for c, n in zip(sizes, shape)],
        "params": dict(rmap.params),
        "preset": None,
        "solver": asdict(rmap.opts),
        "t_max": rmap.t_max,
        "section": rmap.section.name,
        "coords": list(rmap.coords),
        "fixed": dict(rmap.fixed),
    }


def _coordinate_dims(rmap: ReturnMap, axes) -> list[dict]:
    return [{"name": c, "kind": "coord", "unit": "", "values": [float(v) for v in ax]}
            for c, ax in zip(rmap.coords, axes)]


def basin_spec(rmap: ReturnMap, fixed_point: np.ndarray, axes, *, max_returns: int, tol: float,
               max_period: int, chunks=None) -> dict:
    """The spec of :func:`locomotor.sweep.robustness.basin`: a grid over the
    section's coordinates (checked by the caller), the fixed point and the
    classification's settings."""
    spec = _map_spec(rmap, "basin", _coordinate_dims(rmap, axes), chunks, BASIN_ALGORITHM)
    spec["fixed_point"] = [float(v) for v in fixed_point]
    spec["basin"] = {"max_returns": int(max_returns), "tol": float(tol), "max_period": int(max_period)}
    return spec


def viability_spec(rmap: ReturnMap, axes, action: str, actions: np.ndarray, *, chunks=None) -> dict:
    """The spec of :func:`locomotor.sweep.robustness.viability`: a grid over
    the section's coordinates and the action's values (its last dimension)."""
    unit = next(q.unit for q in rmap.model.params if q.name == action)
    dims = _coordinate_dims(rmap, axes) + [{"name": action, "kind": "param", "unit": unit,
                                            "values": [float(v) for v in actions]}]
    return _map_spec(rmap, "viability", dims, chunks, VIABILITY_ALGORITHM)


def variable_names(spec: dict) -> list[str]:
    if spec["job"] == "basin":
        return ["label", "returns", "period", "status"]
    if spec["job"] == "viability":
        return ["next_index"]
    names = []
    if spec["job"] in ("fixed-point", "both"):
        names += ["fixed_point", "jacobian", "eigenvalues", "max_modulus", "abs_det", "verdict", "period",
                  "residual", "iterations", "outcome", "map_status", "warm_start"]
    if spec["job"] in ("simulate", "both"):
        metrics = list(spec["simulate"]["metrics"])
        # each metric's value, then why it is missing where it failed
        names += ["sim_outcome", "sim_time"] + metrics + [f"{m}_error" for m in metrics]
    return names


def spec_json(spec: dict) -> str:
    return json.dumps(spec, sort_keys=True)


def spec_difference(stored: dict, wanted: dict) -> str | None:
    """A short description of the first difference, or None: the model's
    and the job's first (a store of another model differs in much else)."""
    keys = sorted(set(stored) | set(wanted))
    for key in [k for k in ("model", "job") if k in keys] + [k for k in keys if k not in ("model", "job")]:
        a, b = stored.get(key), wanted.get(key)
        if json.dumps(a, sort_keys=True) != json.dumps(b, sort_keys=True):
            if key == "grid" and isinstance(a, list) and isinstance(b, list):
                na, nb = [d["name"] for d in a], [d["name"] for d in b]
                if na != nb:
                    return f"grid names {na} vs {nb}"
                for da, db in zip(a, b):
                    if da != db:
                        return f"the values of grid {da['name']!r} differ"
            if isinstance(a, dict) and isinstance(b, dict):
                for sub in sorted(set(a) | set(b)):
                    if json.dumps(a.get(sub), sort_keys=True) != json.dumps(b.get(sub), sort_keys=True):
                        return f"{key}.{sub}: stored {a.get(sub)!r}, now {b.get(sub)!r}"
            return f"{key}: stored {a!r}, now {b!r}"
    return None


# ---------------------------------------------------------------- chunks
def shape_of(spec: dict) -> tuple[int, ...]:
    return tuple(len(d["values"]) for d in spec["grid"])


def chunk_grid(spec: dict) -> tuple[int, ...]:
    return tuple(math.ceil(n / c) for n, c in zip(shape_of(spec), spec["chunks"]))


def n_chunks(spec: dict) -> int:
    return int(np.prod(chunk_grid(spec)))


def chunk_slices(spec: dict, index: int) -> tuple[slice, ...]:
    """The grid slices of chunk ``index`` (C order over the chunk grid)."""
    pos = np.unravel_index(index, chunk_grid(spec))
    return tuple(slice(int(i) * c, min((int(i) + 1) * c, n))
                 for i, c, n in zip(pos, spec["chunks"], shape_of(spec)))


def serpentine(shape: Sequence[int]) -> np.ndarray:
    """Indices (rows) of a block visited so that consecutive points are
    grid neighbours: every dimension runs back and forth (boustrophedon)."""
    order = np.arange(shape[-1])[:, None]
    for n in reversed(shape[:-1]):
        rows = []
        for i in range(n):
            sub = order if i % 2 == 0 else order[::-1]
            rows.append(np.column_stack([np.full(len(sub), i), sub]))
        order = np.vstack(rows)
    return order
