"""Parameter sweeps: a grid of fixed points with their stability, or of
simulations with user metrics, computed in chunks and saved as they finish.

:func:`sweep` runs a grid over any mix of model parameters, section
constants (the SLIP's energy ``E``), section coordinates (the Newton start)
or initial states (for simulations).  Results are an ``xarray.Dataset``
(dims: the swept names) kept in a zarr store, chunk by chunk, so a sweep
that dies is resumed by running it again; see :mod:`locomotor.sweep.store`.

Fixed points are found by the compiled batched Newton of
:mod:`locomotor.engine.batch`, one call per chunk; the points of a chunk
are visited in serpentine order, each warm-started from the last solved
one (and retried from the guess if that fails), so warm starts never cross
a chunk and a chunk's numbers do not depend on which worker, executor or
run computed it.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import signal
import sys
import threading
from typing import Callable, Iterator, Mapping, Sequence

import numpy as np

from ..model import LocomotorRuntimeError, ModelError
from .compute import MAP_STATUSES, OUTCOMES, SIM_OUTCOMES, VERDICTS, compute_chunk
from .spec import build_spec, chunk_slices, n_chunks, spec_json
from .store import done_chunks, in_memory, open_sweep, prepare, write_chunk

__all__ = ["sweep", "open_sweep", "messages", "SweepInterrupted", "OUTCOMES", "VERDICTS",
           "MAP_STATUSES", "SIM_OUTCOMES", "parse_range"]

EXECUTORS = ("local", "serial", "dask")


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: what was done is stored; ``message`` says how
    to resume."""

    def __init__(self, message: str, done: int, total: int):
        super().__init__(message)
        self.message, self.done, self.total = message, done, total


def parse_range(text: str) -> np.ndarray:
    """``START:STOP:N`` (N values, both ends included) or a comma list."""
    parts = text.split(":")
    try:
        if len(parts) == 3:
            start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1:
                raise ModelError(f"grid range {text!r}: N = {n} must be >= 1")
            return np.linspace(start, stop, n)
        if len(parts) == 1:
            return np.array([float(v) for v in text.split(",")])
    except ValueError:
        pass
    raise ModelError(f"grid range {text!r} must look like START:STOP:N or V1,V2,...")


def messages(ds):
    """The message of every point of a fixed-point sweep (the outcome's,
    with the failing return's reason where one failed; '' where not done),
    as a DataArray on the sweep's grid."""
    outcome = np.asarray(ds["outcome"].values)
    status = np.asarray(ds["map_status"].values)
    done = np.asarray(ds["done"].values)
    out = np.empty(outcome.shape, dtype=object)
    for idx in np.ndindex(outcome.shape):
        if not done[idx]:
            out[idx] = ""
            continue
        text = OUTCOMES[int(outcome[idx])][1]
        if int(status[idx]) != 0:
            text += f": {MAP_STATUSES[int(status[idx])][1]}"
        out[idx] = text
    done_var = ds["done"]
    return done_var.copy(data=out).rename("message").assign_attrs(long_name="outcome of the point, in words")


@contextlib.contextmanager
def _sigint_deferred():
    """Ctrl-C while a chunk is being written waits until it is written."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending = []
    previous = signal.signal(signal.SIGINT, lambda sig, frame: pending.append(sig))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if pending:
            raise KeyboardInterrupt


def _ignore_sigint():  # worker initializer: Ctrl-C is the parent's to handle
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_local(spec, model_arg, metrics, pending, workers, retries) -> Iterator[tuple[int, dict]]:
    """Chunks on a pool of processes; a pool broken by a lost worker is
    started again for the chunks not yet returned, ``retries`` times."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    todo = list(pending)
    for attempt in range(retries + 1):
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(method),
                                   initializer=_ignore_sigint)
        try:
            futures = {pool.submit(compute_chunk, spec, model_arg, metrics, i): i for i in todo}
            remaining = set(futures)
            while remaining:
                finished, remaining = wait(remaining, return_when=FIRST_COMPLETED)
                for fut in sorted(finished, key=futures.get):
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        if attempt == retries:
                            raise LocomotorRuntimeError(
                                f"sweep workers died {retries + 1} times; giving up (a script that calls "
                                "lm.sweep with process executors must call it under "
                                "`if __name__ == \"__main__\":`; executor=\"serial\" needs no guard)") from None
                        continue
                    todo.remove(futures[fut])
                    yield futures[fut], result
            if not todo:
                return
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(spec, model_arg, metrics, pending, workers, address, retries) -> Iterator[tuple[int, dict]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover
        raise ModelError("the Dask executor needs dask[distributed]: pip install 'locomotor[sweep]'") from None
    cluster = None
    if address in (None, "local"):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout=30)
        except OSError as exc:
            raise ModelError(f"dask scheduler {address!r} cannot be reached: {exc}") from None
    digest = hashlib.sha256(spec_json(spec).encode()).hexdigest()[:12]
    futures = []
    try:
        futures = [client.submit(compute_chunk, spec, model_arg, metrics, i, key=f"locomotor-sweep-{digest}-{i}",
                                 retries=retries, pure=False) for i in pending]
        index = {f.key: i for f, i in zip(futures, pending)}
        for fut in as_completed(futures):
            yield index[fut.key], fut.result()
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()


def _run_serial(spec, model_arg, metrics, pending) -> Iterator[tuple[int, dict]]:
    for i in pending:
        yield i, compute_chunk(spec, model_arg, metrics, i)


def sweep(model, grid: Mapping[str, Sequence[float]], *, job: str = "fixed-point",
          store: str | os.PathLike | None = None, executor: str = "local", workers: int | None = None,
          address: str | None = None, retries: int = 3, progress: bool | None = None,
          metrics: Mapping[str, Callable] | None = None, guess=None, section: str | None = None,
          params: Mapping[str, float] | None = None, fixed: Mapping[str, float] | None = None,
          chunks=None, **settings):
    """Sweep ``model`` over ``grid`` ({name: values}) and return the results
    as an ``xarray.Dataset``.

    ``job``: ``"fixed-point"`` (per point: the fixed point from ``guess``,
    Jacobian, eigenvalues, |lambda|max, |det|, verdict, period, residual,
    iterations, outcome), ``"simulate"`` (a run from the model's initial
    state, or ``x0=``, for ``t_end`` or ``crossings``; ``metrics`` maps
    names to functions of the :class:`~locomotor.Trajectory` returning a
    float; one that raises ValueError, ArithmeticError or IndexError, say on
    a run that fell at once, is stored as NaN) or ``"both"`` (the fixed
    point, then a run from it).

    ``store``: a zarr folder; results are saved chunk by chunk and a sweep
    started again with the same arguments resumes where it stopped (a
    different sweep on the same store is refused).  Without a store the
    results are kept in memory.

    ``executor``: ``"local"`` (a process per core, or ``workers``),
    ``"dask"`` (``address`` of a scheduler, or None/"local" for a
    LocalCluster of ``workers`` processes) or ``"serial"`` (this process);
    chunks whose worker is lost are run again, up to ``retries`` times.  Whichever
    runs it, a point gets the same bits.  With process executors, call
    sweep under ``if __name__ == "__main__":`` in scripts, and give metrics
    as module-level functions (they are pickled).

    ``progress``: a tqdm bar on stderr (default: when stderr is a
    terminal).  Ctrl-C stops after saving what is done and raises
    :class:`SweepInterrupted`.  Other keywords: ``chunks`` (points per chunk
    along each dim), ``preset``, ``x0``, ``t_end``, ``crossings``, ``tol``,
    ``max_iter``, ``fd_step``, ``noise_floor``, ``stability_tol``,
    ``warm_start``, ``t_max`` and solver options (``rtol``, ``method``...).
    """
    from .. import __version__

    if executor not in EXECUTORS:
        raise ModelError(f"executor = {executor!r}; allowed: {', '.join(repr(e) for e in EXECUTORS)}")
    if workers is not None and not (isinstance(workers, (int, np.integer)) and workers >= 1):
        raise ModelError(f"workers = {workers!r} must be an integer >= 1")
    metrics = dict(metrics or {})
    spec, mobj = build_spec(model, grid, job=job, section=section, params=params, fixed=fixed, guess=guess,
                            metrics=metrics, chunks=chunks, **settings)
    model_arg = model if isinstance(model, str) else mobj
    total_chunks = n_chunks(spec)
    if store is not None:
        prepare(store, spec, mobj, __version__)
        done = done_chunks(store, spec)
    else:
        done = set()
    pending = [i for i in range(total_chunks) if i not in done]
    sizes = {i: int(np.prod([s.stop - s.start for s in chunk_slices(spec, i)])) for i in range(total_chunks)}
    total = sum(sizes.values())
    done_points = sum(sizes[i] for i in done)
    if progress is None:
        progress = sys.stderr.isatty()
    workers = workers or os.cpu_count() or 1
    if executor == "serial" or not pending:
        results = _run_serial(spec, model_arg, metrics, pending)
    elif executor == "local":
        results = _run_local(spec, model_arg, metrics, pending, min(workers, len(pending)), retries)
    else:
        results = _run_dask(spec, model_arg, metrics, pending, workers, address, retries)
    memory: dict[int, dict] = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=done_points, unit="pt", desc=f"sweep {mobj.name}", file=sys.stderr,
                   smoothing=0.1, dynamic_ncols=True)
    try:
        for index, arrays in results:
            if store is not None:
                with _sigint_deferred():
                    write_chunk(store, spec, index, arrays)
            else:
                memory[index] = arrays
            done_points += sizes[index]
            if bar is not None:
                bar.update(sizes[index])
    except KeyboardInterrupt:
        results.close()
        where = (f"saved in {os.fspath(store)}; run the same sweep again to resume" if store is not None
                 else "not saved (no store given)")
        raise SweepInterrupted(f"sweep interrupted: {done_points} of {total} points {where}",
                               done_points, total) from None
    finally:
        if bar is not None:
            bar.close()
    if store is not None:
        return open_sweep(store)
    return in_memory(spec, mobj, __version__, memory)
