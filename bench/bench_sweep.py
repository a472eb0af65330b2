"""Benchmark: a SLIP stability map (fixed point and eigenvalue per point
over leg stiffness k and touchdown angle alpha) by ``lm.sweep`` against a
plain Python loop over ``find_fixed_point`` + ``stability``, in one run.

Run with ``make bench-sweep`` (or ``.venv/bin/python bench/bench_sweep.py
[--points N] [--workers W]``).  Printed, all measured in this run:

1. the sweep of N points (square grid, k 15-35 kN/m, alpha 64-74 deg,
   Seyfarth's SLIP at its default energy, guess y = 0.97 m, returns longer
   than T_MAX = 5 s count as failed, in both paths) with the local
   executor (W worker processes) into a zarr store: points per second, wall
   time including the store and the workers' start;
2. the Python loop over a sub-grid of the same range (about 400 points,
   serpentine order), each point from the guess, and again started first
   from the last solved point, then from the guess: points per second of
   the faster of the two (the baseline); and the
   batched path on that same sub-grid in this one process (per-core
   comparison on identical points);
3. the ratios; the mix of outcomes (points with no gait cost up to 2 x 40
   Newton iterations, in both paths);
4. the per-point overhead of the Dask executor (a LocalCluster of W
   workers) against the local one on the same sweep, with the cluster's
   start-up time on its own;
5. what the sweep's wall time holds besides its points: the store (the
   template, and writing every chunk's results again into a fresh one) and
   the workers' start (a sweep of W one-point chunks: processes forked,
   locomotor imported, the engine loaded).

``--compare-with DIR`` runs the sweep part (1, 3, 5) of this benchmark and
of the one in DIR (another checkout, e.g. the previous main) in fresh
processes, alternating, ``--rounds`` times each, and prints their times and
outcome mixes side by side.

Issue 10 asks for 20x over the Python loop and 10^6 points in under 60 s on
the 2-core machine.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import locomotor as lm
from locomotor.sweep.compute import OUTCOMES, compute_chunk
from locomotor.sweep.spec import build_spec, chunk_slices, n_chunks, serpentine

K_RANGE = (15000.0, 35000.0)
ALPHA_RANGE = (64.0, 74.0)
GUESS = [0.97]
# a return longer than this fails (section not reached); a stride takes
# ~0.3 s.  At the default t_max = 1000 s the starts from which the body stays
# on its spring without lifting off (no apex again) integrate 1000 s per
# return: 70x the cost of a Newton iteration, in both paths alike.
T_MAX = 5.0


def grid(n_side: int) -> dict[str, np.ndarray]:
    return {"k": np.linspace(*K_RANGE, n_side), "alpha": np.linspace(*ALPHA_RANGE, n_side)}


def python_loop(g: dict[str, np.ndarray], warm: bool) -> tuple[float, int]:
    """Seconds for find_fixed_point + stability at every point (from the
    guess, or with ``warm`` first from the last converged point, then from
    the guess); and how many converged."""
    order = serpentine((g["k"].size, g["alpha"].size))
    last = None
    converged = 0
    t0 = time.perf_counter()
    for i, j in order:
        rm = lm.ReturnMap("slip", params={"k": g["k"][i], "alpha": g["alpha"][j]}, t_max=T_MAX)
        fp = None
        for start in ([last] if warm and last is not None else []) + [GUESS]:
            try:
                fp = lm.find_fixed_point(rm, start)
            except lm.ModelError:  # a start outside the section at these parameters
                fp = None
                continue
            if fp.converged:
                break
        if fp is not None and fp.converged:
            lm.stability(rm, fp)
            last = fp.z
            converged += 1
    return time.perf_counter() - t0, converged


def batched_in_process(g: dict[str, np.ndarray]) -> float:
    spec, _ = build_spec("slip", g, guess=GUESS, t_max=T_MAX)
    compute_chunk(spec, "slip", {}, 0)  # the engine loaded and dispatched once
    t0 = time.perf_counter()
    for i in range(n_chunks(spec)):
        compute_chunk(spec, "slip", {}, i)
    return time.perf_counter() - t0


def timed_sweep(g, store: Path, **kw) -> tuple[float, object]:
    shutil.rmtree(store, ignore_errors=True)
    t0 = time.perf_counter()
    ds = lm.sweep("slip", g, guess=GUESS, store=store, progress=False, t_max=T_MAX, **kw)
    return time.perf_counter() - t0, ds


def store_seconds(ds, store: Path) -> tuple[float, float]:
    """Seconds to make the sweep's store (the template) and to write every
    chunk of ``ds`` into it, as the sweep does."""
    from locomotor.sweep.store import ChunkWriter, prepare

    spec = json.loads(ds.attrs["sweep_spec"])
    names = [n for n in ds.data_vars if n != "done"]
    chunks = [{n: ds[n].values[chunk_slices(spec, i)] for n in names} for i in range(n_chunks(spec))]
    shutil.rmtree(store, ignore_errors=True)
    t0 = time.perf_counter()
    prepare(store, spec, lm.get_model("slip"), lm.__version__)
    t_prepare = time.perf_counter() - t0
    t0 = time.perf_counter()
    writer = ChunkWriter(store, spec)
    for i, arrays in enumerate(chunks):
        writer.write(i, arrays)
    return t_prepare, time.perf_counter() - t0


def workers_start_seconds(workers: int) -> float:
    """A sweep of one point per worker, each its own chunk: the pool's start."""
    g = {"k": np.linspace(*K_RANGE, workers), "alpha": [70.0]}
    t0 = time.perf_counter()
    lm.sweep("slip", g, guess=GUESS, progress=False, t_max=T_MAX, executor="local", workers=workers,
             chunks=1)
    return time.perf_counter() - t0


def compare(args) -> None:
    """This benchmark's sweep and that of ``args.compare_with``, alternating."""
    here = Path(__file__).resolve().parents[1]
    other = Path(args.compare_with).resolve()
    runs: dict[str, list] = {"this": [], "other": []}
    for _ in range(args.rounds):
        for label, root in (("this", here), ("other", other)):
            cmd = [sys.executable, str(root / "bench" / "bench_sweep.py"), "--points", str(args.points),
                   "--workers", str(args.workers), "--loop-points", "4", "--dask-points", "0", "--json"]
            env = {**os.environ, "PYTHONPATH": str(root)}
            out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
            runs[label].append(json.loads(out.strip().splitlines()[-1]))
    print(f"SLIP stability map, {runs['this'][0]['points']} points, {args.workers} local workers, "
          f"{args.rounds} alternating rounds: this tree ({here}) and {other}")
    for label in ("this", "other"):
        secs = [r["sweep_seconds"] for r in runs[label]]
        print(f"  {label:5s}: {', '.join(f'{t:.1f}' for t in secs)} s  (best {min(secs):.1f} s, "
              f"{runs[label][0]['points'] / min(secs):.0f} points/s)")
        print(f"         outcomes: {', '.join(f'{k} {v}' for k, v in runs[label][0]['outcomes'].items())}; "
              f"stable {runs[label][0]['stable']}")
        extra = [r for r in runs[label] if "store_prepare_seconds" in r]
        if extra:
            print(f"         store: template {min(r['store_prepare_seconds'] for r in extra):.2f} s, "
                  f"writes {min(r['store_write_seconds'] for r in extra):.2f} s; workers' start "
                  f"{min(r['workers_start_seconds'] for r in extra):.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=40_000, help="points of the sweep (a square grid)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes of the sweep")
    ap.add_argument("--loop-points", type=int, default=400, help="points of the Python loop")
    ap.add_argument("--dask-points", type=int, default=10_000, help="points of the Dask comparison (0: skip)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--compare-with", metavar="DIR", help="another checkout whose sweep runs alternately with this one's")
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds of --compare-with")
    args = ap.parse_args()
    if args.compare_with:
        compare(args)
        return
    side = max(2, int(round(math.sqrt(args.points))))
    n = side * side
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    out: dict = {"points": n, "workers": args.workers}
    try:
        # warm-up: the engine (numba cache), a pool of workers that load it
        lm.sweep("slip", grid(4), guess=GUESS, executor="serial", progress=False)

        t_sweep, ds = timed_sweep(grid(side), tmp / "map.zarr", executor="local", workers=args.workers)
        codes, counts = np.unique(ds.outcome.values, return_counts=True)
        out["sweep_seconds"] = t_sweep
        out["sweep_points_per_s"] = n / t_sweep
        out["outcomes"] = {OUTCOMES[int(c)][0]: int(m) for c, m in zip(codes, counts)}
        out["stable"] = int((ds.verdict.values == 0).sum())
        out["store_prepare_seconds"], out["store_write_seconds"] = store_seconds(ds, tmp / "again.zarr")
        out["workers_start_seconds"] = workers_start_seconds(args.workers)

        loop_side = max(2, int(round(math.sqrt(args.loop_points))))
        g_loop = grid(loop_side)
        t_cold, conv_cold = python_loop(g_loop, warm=False)
        t_warm, conv_warm = python_loop(g_loop, warm=True)
        t_batch = batched_in_process(g_loop)
        t_loop = min(t_cold, t_warm)  # the faster loop is the baseline
        out["loop_points"] = loop_side ** 2
        out["loop_cold_points_per_s"] = loop_side ** 2 / t_cold
        out["loop_warm_points_per_s"] = loop_side ** 2 / t_warm
        out["loop_points_per_s"] = loop_side ** 2 / t_loop
        out["loop_converged"] = {"cold": conv_cold, "warm": conv_warm}
        out["batched_same_points_per_s"] = loop_side ** 2 / t_batch
        out["ratio_sweep_vs_loop"] = out["sweep_points_per_s"] / out["loop_points_per_s"]
        out["ratio_per_core_same_points"] = t_loop / t_batch
        out["seconds_for_1e6_points_at_this_rate"] = 1e6 / out["sweep_points_per_s"]

        if args.dask_points:
            dside = max(2, int(round(math.sqrt(args.dask_points))))
            gd = grid(dside)
            t_local, _ = timed_sweep(gd, tmp / "local.zarr", executor="local", workers=args.workers)
            from distributed import Client, LocalCluster

            t0 = time.perf_counter()
            with LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address=None,
                              silence_logs=40) as cluster, Client(cluster):
                pass
            t_start = time.perf_counter() - t0
            t_dask, _ = timed_sweep(gd, tmp / "dask.zarr", executor="dask", workers=args.workers)
            out["dask_points"] = dside ** 2
            out["local_seconds"] = t_local
            out["dask_seconds"] = t_dask
            out["dask_cluster_start_seconds"] = t_start
            out["dask_overhead_us_per_point"] = (t_dask - t_local) / dside ** 2 * 1e6
            out["dask_overhead_us_per_point_without_start"] = (t_dask - t_start - t_local) / dside ** 2 * 1e6
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        print(json.dumps(out))
        return
    print(f"SLIP stability map, {n} points (k {K_RANGE[0]:g}-{K_RANGE[1]:g} N/m x alpha "
          f"{ALPHA_RANGE[0]:g}-{ALPHA_RANGE[1]:g} deg, t_max {T_MAX:g} s), {args.workers} local workers, zarr store")
    print(f"  outcomes: {', '.join(f'{k} {v}' for k, v in out['outcomes'].items())}; stable {out['stable']}")
    print(f"  sweep:            {out['sweep_points_per_s']:10.0f} points/s  ({out['sweep_seconds']:.1f} s; "
          f"1e6 points would take {out['seconds_for_1e6_points_at_this_rate']:.0f} s)")
    print(f"    besides the points (measured apart): the store's template {out['store_prepare_seconds']:.2f} s, its writes "
          f"{out['store_write_seconds']:.2f} s; the workers' start {out['workers_start_seconds']:.2f} s")
    print(f"  Python loop:      {out['loop_points_per_s']:10.0f} points/s  ({out['loop_points']} points, "
          f"find_fixed_point + stability; from the guess {out['loop_cold_points_per_s']:.0f}/s, "
          f"warm-started {out['loop_warm_points_per_s']:.0f}/s)")
    print(f"  batched, 1 proc:  {out['batched_same_points_per_s']:10.0f} points/s  (the loop's points)")
    print(f"  ratio sweep / loop: {out['ratio_sweep_vs_loop']:.1f}x   per core, same points: "
          f"{out['ratio_per_core_same_points']:.1f}x")
    if "dask_seconds" in out:
        print(f"Dask LocalCluster vs local processes, {out['dask_points']} points: {out['dask_seconds']:.2f} s vs "
              f"{out['local_seconds']:.2f} s -> {out['dask_overhead_us_per_point']:.0f} us/point "
              f"({out['dask_overhead_us_per_point_without_start']:.0f} us/point without the cluster's "
              f"{out['dask_cluster_start_seconds']:.1f} s start)")


if __name__ == "__main__":
    main()
