"""Parameter sweeps: a grid of fixed points with their stability, or of
simulations with user metrics, computed in chunks and saved as they finish.

:func:`sweep` runs a grid over any mix of model parameters, section
constants (the SLIP's energy ``E``), section coordinates (the Newton start)
or initial states (for simulations).  Results are an ``xarray.Dataset``
(dims: the swept names) kept in a zarr store, chunk by chunk, so a sweep
that dies is resumed by running it again; see :mod:`locomotor.sweep.store`.

Fixed points are found by the compiled batched Newton of
:mod:`locomotor.engine.batch`, one call per chunk; the points of a chunk
are visited in serpentine order, each warm-started from its nearest solved
neighbour (the previous point; where that failed, a solved one in the row
before; else the last solved point), then retried from the guess, so warm
starts never cross a chunk and a chunk's numbers do not depend on which
worker, executor or run computed it.
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterator, Mapping, Sequence

import numpy as np

from .._version import __version__
from ..model import LocomotorRuntimeError, ModelError
from ..progress import Progress
from .compute import FIRST_FAILURES, MAP_STATUSES, METRIC_ERRORS, OUTCOMES, SIM_OUTCOMES, VERDICTS, compute_chunk
from .spec import build_spec, chunk_slices, n_chunks, spec_json
from .store import ChunkWriter, done_chunks, in_memory, open_sweep, prepare

__all__ = ["sweep", "open_sweep", "messages", "SweepInterrupted", "SweepWarning", "OUTCOMES", "VERDICTS",
           "MAP_STATUSES", "SIM_OUTCOMES", "METRIC_ERRORS", "parse_range", "run_chunks"]

EXECUTORS = ("local", "serial", "dask")


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: what was done is stored; ``message`` says how
    to resume.

    Parameters
    ----------
    message : str
        How to resume.
    done, total : int
        The points done and the sweep's points.
    """

    def __init__(self, message: str, done: int, total: int):
        super().__init__(message)
        self.message, self.done, self.total = message, done, total


class SweepWarning(UserWarning):
    """A sweep ran, but not as asked (serially), or some of its points
    failed in a way the store records only as a code (a metric's message)."""


def _warn(message: str) -> None:
    # explicit, with no source line to quote: the warning prints as one line
    warnings.warn_explicit(message, SweepWarning, "locomotor", 0)


def parse_range(text: str) -> np.ndarray:
    """``START:STOP:N`` (N values, both ends included) or a comma list.

    Parameters
    ----------
    text : str
        ``START:STOP:N`` or ``V1,V2,...``.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ModelError
        ``text`` has neither form, or N < 1.

    Examples
    --------
    >>> from locomotor.sweep import parse_range
    >>> parse_range("0:1:3"), parse_range("1,2.5")
    (array([0. , 0.5, 1. ]), array([1. , 2.5]))
    """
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
    """The message of every point of a sweep ('' where not done): the
    fixed-point search's outcome, with the failing return's reason where one
    failed; for a simulation, its outcome and each metric that failed; as a
    DataArray on the sweep's grid.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep's dataset (:func:`~locomotor.sweep`, :func:`~locomotor.open_sweep`).

    Returns
    -------
    xarray.DataArray
        Of strings, on the sweep's grid.
    """
    done = np.asarray(ds["done"].values)
    out = np.empty(done.shape, dtype=object)
    has_fp = "outcome" in ds.data_vars
    outcome = np.asarray(ds["outcome"].values) if has_fp else None
    status = np.asarray(ds["map_status"].values) if has_fp else None
    sim = np.asarray(ds["sim_outcome"].values) if "sim_outcome" in ds.data_vars else None
    metric_errors = {name[:-len("_error")]: np.asarray(ds[name].values) for name in ds.data_vars
                     if name.endswith("_error") and ds[name].attrs.get("flag_meanings", "").startswith("not_run")}
    for idx in np.ndindex(done.shape):
        if not done[idx]:
            out[idx] = ""
            continue
        parts = []
        if has_fp:
            text = OUTCOMES[int(outcome[idx])][1]
            if int(status[idx]) != 0:
                text += f": {MAP_STATUSES[int(status[idx])][1]}"
            parts.append(text)
        if sim is not None and (not has_fp or int(sim[idx]) != -1):
            parts.append(f"simulation: {SIM_OUTCOMES[int(sim[idx])][1]}")
        for name, codes in metric_errors.items():
            if int(codes[idx]) > 0:
                parts.append(f"metric {name}: {METRIC_ERRORS[int(codes[idx])][1]}")
        out[idx] = "; ".join(parts)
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


def _worker_init(parent: int):
    """Worker initializer: Ctrl-C is the parent's to handle, and the worker
    dies with the sweep that started it, even after a ``kill -9`` of it
    (Linux: a parent-death signal; the forkserver it is forked from exits
    with the sweep; elsewhere, and as a second guard, a thread that polls
    the sweep's process between chunks)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            PR_SET_PDEATHSIG = 1
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _watch_parent(parent: int):
    while True:
        time.sleep(0.5)
        try:
            os.kill(parent, 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:  # alive, owned by another user (a reused pid would be too)
            pass


def _main_unimportable() -> str | None:
    """Why worker processes cannot import this program's ``__main__``
    (None: they can): a script read from standard input (``python - <<EOF``)
    or from a file that no longer exists."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if path is not None and not os.path.isfile(path):
        return f"its main script {path!r} is not a file (read from standard input?)"
    return None


def _run_local(spec, model_arg, metrics, pending, workers, retries) -> Iterator[tuple[int, dict]]:
    """Chunks on a pool of processes; a pool broken by a lost worker is
    started again for the chunks not yet returned, ``retries`` times."""
    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    if method == "forkserver":
        # workers forked from a server that has imported locomotor start without
        # importing it each (measured: 1.5-4 s less of a 10-12 s start of two
        # workers on the loaded 2-core machine); no effect once the server runs
        mp.get_context(method).set_forkserver_preload(["__main__", "locomotor.sweep.compute"])
    todo = list(pending)
    for attempt in range(retries + 1):
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context(method),
                                   initializer=_worker_init, initargs=(os.getpid(),))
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
            if todo:
                # stopped (Ctrl-C, an error) or broken: the chunks still running
                # are not waited for; only the parent writes, so nothing is lost
                for process in list((pool._processes or {}).values()):
                    process.kill()
            pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(spec, model_arg, metrics, pending, workers, address, retries) -> Iterator[tuple[int, dict]]:
    try:
        from distributed import Client, LocalCluster, as_completed  # the optional 'sweep' extra (dask.distributed)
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

    ``progress``: progress on stderr (default: when stderr is a
    terminal), a tqdm bar on a terminal and a plain line now and then
    elsewhere (:class:`locomotor.progress.Progress`).  Ctrl-C stops after saving what is done and raises
    :class:`SweepInterrupted`.  Other keywords: ``chunks`` (points per chunk
    along each dim), ``preset``, ``x0``, ``t_end``, ``crossings``, ``tol``,
    ``max_iter``, ``fd_step``, ``noise_floor``, ``stability_tol``,
    ``warm_start``, ``t_max`` and solver options (``rtol``, ``method``...).

    Parameters
    ----------
    model : Model or str
        The model, or a registered model's name.
    grid : mapping of str to sequence of float
        Parameter (or section constant) name -> its values; the grid is their product.
    job : {"fixed-point", "simulate", "both"}, optional
        What is computed per point.
    store : str or os.PathLike, optional
        A zarr folder to save to and resume from.
    executor : {"local", "dask", "serial"}, optional
        Who runs the chunks.
    workers : int, optional
        Processes (>= 1; default: one per core).
    address : str, optional
        A Dask scheduler's address (``executor="dask"``).
    retries : int, optional
        Runs of a chunk whose worker was lost.
    progress : bool, optional
        Progress on stderr (default: when stderr is a terminal).
    metrics : mapping of str to callable, optional
        Name -> function of the Trajectory giving a float (``job="simulate"``, ``"both"``).
    guess : sequence of float, optional
        The fixed-point search's start (default: the section's default guess).
    section : str, optional
        The section's name (default: the model's first).
    params : mapping of str to float, optional
        Parameter values held fixed across the grid.
    fixed : mapping of str to float, optional
        Section constants held fixed across the grid.
    chunks : int or mapping, optional
        Points per chunk along each dim.
    **settings
        ``preset``, ``x0``, ``t_end``, ``crossings``, ``tol``, ``max_iter``,
        ``fd_step``, ``noise_floor``, ``stability_tol``, ``warm_start``,
        ``t_max`` and solver settings (``rtol``, ``method``, ...).

    Returns
    -------
    xarray.Dataset
        One variable per result, on the grid's dims.

    Raises
    ------
    ModelError
        An unknown name or executor, a value out of range, or a store made by
        another sweep.
    SweepInterrupted
        Ctrl-C; what was done is stored.

    Examples
    --------
    >>> import locomotor as lm
    >>> ds = lm.sweep("slip", {"k": [20000.0, 22000.0]}, executor="serial")
    >>> ds.max_modulus.values.round(6), ds.verdict.values
    (array([0.161308, 0.494203]), array([0, 0], dtype=int8))
    >>> lm.sweep_messages(ds).values
    array(['converged', 'converged'], dtype=object)
    """
    if executor not in EXECUTORS:
        raise ModelError(f"executor = {executor!r}; allowed: {', '.join(repr(e) for e in EXECUTORS)}")
    if workers is not None and not (isinstance(workers, (int, np.integer)) and workers >= 1):
        raise ModelError(f"workers = {workers!r} must be an integer >= 1")
    metrics = dict(metrics or {})
    spec, mobj = build_spec(model, grid, job=job, section=section, params=params, fixed=fixed, guess=guess,
                            metrics=metrics, chunks=chunks, **settings)
    model_arg = model if isinstance(model, str) else mobj
    ds, _ = run_chunks(spec, mobj, model_arg, store=store, executor=executor, workers=workers, address=address,
                       retries=retries, progress=progress, metrics=metrics, what="sweep")
    return ds


def run_chunks(spec: dict, mobj, model_arg, *, store=None, executor: str = "local", workers: int | None = None,
               address: str | None = None, retries: int = 3, progress: bool | None = None,
               metrics: Mapping[str, Callable] | None = None, what: str = "sweep"):
    """Compute the chunks of ``spec`` not yet in ``store`` (all of them
    without one) on ``executor`` and return the dataset and the number of
    points this call computed: the machinery every job of the store shares
    (sweeps, basins, viability kernels).  ``what`` (the Python function:
    "sweep", "basin", "viability") names the job in its progress and in the
    message of an interruption.

    Parameters
    ----------
    spec : dict
        The job's specification (:mod:`locomotor.sweep.spec`: grid, chunks, settings), checked by the caller.
    mobj : Model
        The model: its name labels the progress, and a new store's template is made from it.
    model_arg : Model or str
        The model as the workers get it: a registered model's name (each worker builds it) or the
        model itself (pickled).
    store : str or os.PathLike, optional
        A zarr folder: made from the spec, or checked to hold this very spec; only its missing chunks are
        computed, each written as it finishes (default: none, the chunks are kept in memory).
    executor : {"local", "dask", "serial"}, optional
        Who computes the chunks (checked by the caller): "local" processes (default; "serial" with a
        :class:`SweepWarning` when worker processes cannot import this program's ``__main__``), "dask"
        or "serial" (this process).
    workers : int, optional
        Processes, >= 1 (default: one per core; "local" starts no more than the chunks to compute).
    address : str, optional
        A Dask scheduler's address (``executor="dask"``); None or "local": a LocalCluster of ``workers``
        processes.
    retries : int, optional
        Times a chunk whose worker was lost is run again (default 3).
    progress : bool, optional
        Progress on stderr (default: when stderr is a terminal).
    metrics : mapping of str to callable, optional
        Name -> function of the Trajectory giving a float (simulation jobs); a metric that failed at some
        points gives one :class:`SweepWarning` with its first failure.
    what : {"sweep", "basin", "viability"}, optional
        The job's name in the progress and in an interruption's message.

    Returns
    -------
    xarray.Dataset
        The job's dataset: the store's, opened, or one built in memory.
    int
        The points this call computed (0 on a complete store).

    Raises
    ------
    ModelError
        A store that holds a different job, or the Dask executor without dask.distributed or with a
        scheduler that cannot be reached.
    LocomotorRuntimeError
        The local workers died ``retries`` + 1 times, or another run created the same store meanwhile.
    SweepInterrupted
        Ctrl-C: the chunks done are stored (with ``store``); its message says how to resume.
    """
    metrics = dict(metrics or {})
    total_chunks = n_chunks(spec)
    if store is not None:
        prepare(store, spec, mobj, __version__)
        done = done_chunks(store, spec)
    else:
        done = set()
    pending = [i for i in range(total_chunks) if i not in done]
    sizes = {i: int(np.prod([s.stop - s.start for s in chunk_slices(spec, i)])) for i in range(total_chunks)}
    total = sum(sizes.values())
    done_points = stored_points = sum(sizes[i] for i in done)
    if progress is None:
        progress = sys.stderr.isatty()
    workers = workers or os.cpu_count() or 1
    if executor == "local" and pending and _main_unimportable():
        _warn(f"lm.{what} runs in this process (executor='serial'): worker processes cannot import this "
              f"program, as {_main_unimportable()}; save the script to a file to use several processes")
        executor = "serial"
    if executor == "serial" or not pending:
        results = _run_serial(spec, model_arg, metrics, pending)
    elif executor == "local":
        results = _run_local(spec, model_arg, metrics, pending, min(workers, len(pending)), retries)
    else:
        results = _run_dask(spec, model_arg, metrics, pending, workers, address, retries)
    memory: dict[int, dict] = {}
    bar = None
    if progress:
        # its clock runs from before the first chunk, which includes any compile
        bar = Progress(f"{what} {mobj.name}", total, unit="pt", initial=done_points)
    first_failures: dict[str, str] = {}
    writer = ChunkWriter(store, spec) if store is not None else None
    try:
        for index, arrays in results:
            for name, text in arrays.pop(FIRST_FAILURES, {}).items():
                first_failures.setdefault(name, text)
            if store is not None:
                with _sigint_deferred():
                    writer.write(index, arrays)
            else:
                memory[index] = arrays
            done_points += sizes[index]
            if bar is not None:
                bar.update(sizes[index])
    except KeyboardInterrupt:
        results.close()
        where = (f"saved in {os.fspath(store)}; run the same {what} again to resume" if store is not None
                 else "not saved (no store given)")
        raise SweepInterrupted(f"{what} interrupted: {done_points} of {total} points {where}",
                               done_points, total) from None
    finally:
        if bar is not None:
            bar.close(stopped=done_points < total)
        for name, text in first_failures.items():
            _warn(f"metric {name!r} failed at some points (stored as NaN, {name}_error says why); "
                  f"first: {text}")
    computed = done_points - stored_points
    if store is not None:
        return open_sweep(store), computed
    return in_memory(spec, mobj, __version__, memory), computed
