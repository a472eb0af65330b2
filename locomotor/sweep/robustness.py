"""Basins of attraction and viability kernels on the sweep machinery: the
grid split into chunks, computed by local processes, Dask or this process,
and kept in a zarr store that a rerun resumes (:func:`run_chunks`).

The rules are :mod:`locomotor.analysis.robustness`'s, point by point: a
basin point's label depends on that point alone and a viability image on
its state and action alone, so a grid computed in chunks, on any executor,
resumed after any interruption, has the bits of the grid computed whole.
The store's spec names the rule's version (``algorithm``), so a store
written under another rule is refused, as is one of another model, grid or
setting.
"""
from __future__ import annotations

import json
import os
from typing import Mapping, Sequence

import numpy as np

from ..analysis import ReturnMap
from ..analysis import robustness as rb
from ..model import ModelError
from ..models import get_model, model_names
from . import EXECUTORS, run_chunks
from .spec import basin_spec, viability_spec
from .store import SPEC_ATTR

__all__ = ["basin", "viability", "basin_of_store", "viability_of_store"]


def _distributed(store, executor, workers) -> bool:
    """Whether the sweep machinery runs the job (else the in-memory rule)."""
    if executor is not None and executor not in EXECUTORS:
        raise ModelError(f"executor = {executor!r}; allowed: {', '.join(repr(e) for e in EXECUTORS)}")
    if workers is not None and not (isinstance(workers, (int, np.integer)) and workers >= 1):
        raise ModelError(f"workers = {workers!r}; allowed: an integer >= 1")
    return store is not None or executor is not None


def _model_arg(rmap: ReturnMap):
    # a registered model travels to the workers by name (they build it once);
    # any other by value (pickled)
    name = rmap.model.name
    return name if name in model_names() and get_model(name) is rmap.model else rmap.model


def basin(rmap: ReturnMap, fixed_point, grid: Mapping[str, Sequence[float]], *, max_returns: int = 50,
          tol: float = 1e-6, max_period: int = 8, store: str | os.PathLike | None = None,
          executor: str | None = None, workers: int | None = None, address: str | None = None,
          retries: int = 3, progress: bool | None = None, chunks=None) -> rb.BasinResult:
    """The basin of attraction of ``fixed_point`` on ``grid``, classified
    as :func:`locomotor.analysis.robustness.basin` does (the same arguments
    and result).

    With ``store`` (a zarr folder) the grid is computed chunk by chunk and
    each chunk saved as it finishes: a call with the same arguments on a
    complete store computes nothing and returns the stored result, one on
    an interrupted store computes only the chunks it lacks, and one with
    other arguments (model, parameters, grid, settings, the rule's version)
    is refused.  ``executor`` ("local" processes, the default with a store;
    "dask", at ``address``; "serial"), ``workers``, ``retries``,
    ``progress`` and ``chunks`` (points per chunk along each coordinate)
    are :func:`locomotor.sweep`'s.  Without store and executor, the whole
    grid is computed in this process, one batch per return.

    Parameters
    ----------
    rmap : ReturnMap
        The return map (model, section, parameters, solver) whose points are iterated.
    fixed_point : FixedPointResult, mapping of str to float, or sequence of float
        The gait's fixed point on the section (a result of the fixed-point search, or its coordinates
        by name or in the section's order).
    grid : mapping of str to sequence of float
        Every section coordinate -> its values (at least 2 finite, increasing); the grid is their product.
    max_returns : int, optional
        Returns iterated per point at most (an integer >= 1; default 50); a point not decided by then
        is undecided.
    tol : float, optional
        Convergence tolerance, 0 < tol < 1 (max norm, relative to max(1, |z*|); default 1e-6); an other
        orbit closes to tol / 100.
    max_period : int, optional
        The longest other orbit recognised, 1 to 1000 returns (default 8).
    store : str or os.PathLike, optional
        A zarr folder to save to and resume from (default: none, the result is kept in memory).
    executor : {"local", "dask", "serial"}, optional
        Who computes the chunks: "local" processes (the default when ``store`` is given), "dask" (at
        ``address``) or "serial" (this process).  With neither ``store`` nor ``executor`` the grid is
        computed whole in this process by :func:`locomotor.analysis.robustness.basin`, and ``address``,
        ``retries``, ``progress`` and ``chunks`` are not used.
    workers : int, optional
        Processes (an integer >= 1; default: one per core), checked even without ``store`` or ``executor``.
    address, retries, progress : optional
        As for :func:`locomotor.sweep.run_chunks`: the Dask scheduler, the reruns of a chunk whose
        worker was lost (default 3), progress on stderr (default: when stderr is a terminal).
    chunks : int or sequence of int, optional
        Points per chunk: one size for every coordinate, or one per coordinate, each >= 1 (default: the
        sweep's default chunking).

    Returns
    -------
    BasinResult
        Each grid point's label, returns, period and status, with the settings; ``store`` and
        ``points_computed`` (the points this call computed: 0 on a complete store) say where it came from.

    Raises
    ------
    ModelError
        An unknown or missing coordinate in ``grid`` or ``fixed_point``, a grid axis that is not at least
        2 finite increasing values, a setting out of range, an unknown ``executor``, ``workers`` not an
        integer >= 1, bad ``chunks``, a store that holds another job
        (other model, parameters, grid, settings or rule version), or the Dask executor without
        dask.distributed or with a scheduler that cannot be reached.
    LocomotorRuntimeError
        The local workers died ``retries`` + 1 times, or another run created the same store meanwhile.
    SweepInterrupted
        Ctrl-C with ``store`` or ``executor``: what was done is stored (a ``KeyboardInterrupt``; without
        them, Ctrl-C raises a plain ``KeyboardInterrupt``).
    """
    if not _distributed(store, executor, workers):
        return rb.basin(rmap, fixed_point, grid, max_returns=max_returns, tol=tol, max_period=max_period)
    max_returns, tol, max_period = rb.check_basin_settings(max_returns, tol, max_period)
    zstar = rb.point_of(rmap, fixed_point)
    axes, _ = rb.grid_axes(rmap, grid)
    spec = basin_spec(rmap, zstar, axes, max_returns=max_returns, tol=tol, max_period=max_period, chunks=chunks)
    ds, computed = run_chunks(spec, rmap.model, _model_arg(rmap), store=store, executor=executor or "local",
                              workers=workers, address=address, retries=retries, progress=progress, what="basin")
    return basin_of_store(ds, rmap, store=store, points_computed=computed)


def basin_of_store(ds, rmap: ReturnMap, *, store=None, points_computed: int | None = None) -> rb.BasinResult:
    """The :class:`BasinResult` of a complete basin dataset (a store's, or
    one kept in memory) of the map ``rmap``."""
    spec = _spec_of(ds, "basin")
    axes = tuple(np.asarray(d["values"]) for d in spec["grid"])
    b = spec["basin"]
    return rb.BasinResult(rmap, tuple(spec["coords"]), axes, np.array(spec["fixed_point"]),
                          *(np.asarray(ds[name].values) for name in ("label", "returns", "period", "status")),
                          b["max_returns"], b["tol"], b["max_period"],
                          store=None if store is None else os.fspath(store), points_computed=points_computed)


def viability(rmap: ReturnMap, grid: Mapping[str, Sequence[float]], action: str, actions: Sequence[float], *,
              store: str | os.PathLike | None = None, executor: str | None = None, workers: int | None = None,
              address: str | None = None, retries: int = 3, progress: bool | None = None,
              chunks=None) -> rb.ViabilityResult:
    """The viability kernel of :func:`locomotor.analysis.robustness.viability`
    (the same arguments and result), its images computed on the sweep
    machinery when ``store`` or ``executor`` is given (see :func:`basin`:
    stored, resumed, refused on another spec).  The store holds each
    state's image under each action (``next_index``, states x action); the
    kernel is computed from them when the store is complete.

    Parameters
    ----------
    rmap : ReturnMap
        The return map (model, section, parameters, solver); its value of ``action`` is replaced by each
        of ``actions``.
    grid : mapping of str to sequence of float
        Every section coordinate -> its values (at least 2 finite, increasing); the states are their product.
    action : str
        The parameter of the model chosen anew at every return.
    actions : sequence of float
        Its values (at least one, finite), in the parameter's unit.
    store, executor, workers, address, retries, progress : optional
        As for :func:`basin` (with neither ``store`` nor ``executor`` the grid is computed whole in this
        process by :func:`locomotor.analysis.robustness.viability`).
    chunks : int or sequence of int, optional
        Points per chunk: one size for every dimension, or one per coordinate and one for the action
        (last), each >= 1 (default: the sweep's default chunking).

    Returns
    -------
    ViabilityResult
        The images (``next_index``), the kernel and each state's share of viable actions; ``store`` and
        ``points_computed`` (the (state, action) points this call computed) say where it came from.

    Raises
    ------
    ModelError
        ``action`` not a parameter of the model, ``actions`` not finite numbers, an unknown or missing
        coordinate in ``grid``, a grid axis that is not at least 2 finite increasing values, an unknown
        ``executor``, ``workers`` not an integer >= 1, bad ``chunks``, or a store or executor refused
        as by :func:`basin`.
    LocomotorRuntimeError, SweepInterrupted
        As for :func:`basin`.
    """
    if not _distributed(store, executor, workers):
        return rb.viability(rmap, grid, action, actions)
    acts = rb.check_actions(rmap, action, actions)
    axes, _ = rb.grid_axes(rmap, grid)
    spec = viability_spec(rmap, axes, action, acts, chunks=chunks)
    ds, computed = run_chunks(spec, rmap.model, _model_arg(rmap), store=store, executor=executor or "local",
                              workers=workers, address=address, retries=retries, progress=progress,
                              what="viability")
    return viability_of_store(ds, rmap, store=store, points_computed=computed)


def viability_of_store(ds, rmap: ReturnMap, *, store=None, points_computed: int | None = None) -> rb.ViabilityResult:
    """The :class:`ViabilityResult` of a complete viability dataset of ``rmap``."""
    spec = _spec_of(ds, "viability")
    axes = tuple(np.asarray(d["values"]) for d in spec["grid"][:-1])
    action = spec["grid"][-1]
    nxt = np.asarray(ds["next_index"].values).reshape(-1, len(action["values"]))
    return rb.viability_kernel(rmap, axes, action["name"], np.asarray(action["values"]), nxt,
                               store=None if store is None else os.fspath(store), points_computed=points_computed)


def _spec_of(ds, job: str) -> dict:
    spec = json.loads(ds.attrs[SPEC_ATTR])
    if spec["job"] != job:
        raise ModelError(f"the store holds a {spec['job']} job, not a {job}")
    if not bool(np.all(ds["done"].values)):
        raise ModelError(f"the {job} store is not complete ({int(np.sum(ds['done'].values))} of "
                         f"{ds['done'].size} points); run the same {job} again to complete it")
    return spec
