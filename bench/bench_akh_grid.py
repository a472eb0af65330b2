"""Benchmark: the AKH-clock grid (``locomotor reproduce akh-clock-grid``) on
this machine, and one of its hexapod runs against the same equations in
scipy's solve_ivp.

Run with ``.venv/bin/python bench/bench_akh_grid.py [--full] [--seconds S]``.

* The grid's wall time: a subset of the 1815 runs (3 x 3 points in phi_s,
  phi_o at the centre t_c and duty, serial executor, every run analysed as
  the grid does: criteria A1, and for runs that pass, the fit, eq. 18 and
  the fitted template's fixed point), timed and extrapolated to 1815 runs:
  an EXTRAPOLATION, printed as such (the share of runs that fall early, and
  so cost little, differs across the grid).  ``--full`` times the whole
  grid instead (several minutes).
* One run: S seconds (default 10, the grid's run length) of the centre
  gait in locomotor (as the grid records it: every step kept) and in
  solve_ivp with the model's own Python functions (the reference
  implementation of bench/bench_rhex.py), DOP853, the same tolerances,
  timed in this run; the result is their ratio.
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import locomotor as lm
from locomotor.models import rhex as R
from locomotor.reproduce import akh_clock as A

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_rhex  # noqa: E402  (the solve_ivp reference implementation)

CENTRE = {"t_c": 0.24, "duty": 0.56, "phi_s": 0.94, "phi_o": -0.06}
# a centre-t_c/duty point of the grid that completes 10 s steadily
STEADY = {"t_c": 0.24, "duty": 0.56, "phi_s": 0.84, "phi_o": -0.06}


def time_grid(grid_size) -> tuple[float, dict]:
    store = tempfile.mkdtemp(prefix="bench-akh-grid-")
    try:
        t0 = time.perf_counter()
        r = A.akh_clock_grid(None, grid_size=grid_size, store=str(Path(store) / "g.zarr"), executor="serial")
        return time.perf_counter() - t0, r
    finally:
        shutil.rmtree(store, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="time the whole 1815-run grid")
    ap.add_argument("--seconds", type=float, default=A.DURATION)
    args = ap.parse_args()

    model = A.rhex_akh_clock()
    lm.simulate(model, R.rhex_state(), "run", CENTRE, t_end=0.05)        # compile / load
    time_grid((1, 1, 1, 1))                                             # warm the template too
    if args.full:
        wall, r = time_grid(None)
        print(f"full grid: {r['runs']} runs in {wall:.0f} s ({wall / r['runs'] * 1e3:.0f} ms a run, serial); "
              f"{r['passed']} pass A1, {r['passed_without_flight']} all but its aerial phases")
    else:
        size = (1, 1, 3, 3)
        wall, r = time_grid(size)
        n = r["runs"]
        print(f"grid subset {size}: {n} runs in {wall:.2f} s ({wall / n * 1e3:.0f} ms a run, serial, "
              f"{r['passed_without_flight']} fitted)")
        print(f"EXTRAPOLATED to 1815 runs: {wall / n * 1815:.0f} s serial (not measured; --full measures it)")

    params = {k: v for k, v in STEADY.items() if k != "duty"}
    params["t_s"] = (1 - STEADY["duty"]) * STEADY["t_c"]
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        tr = lm.simulate(model, R.rhex_state(), "run", STEADY, t_end=args.seconds, rtol=bench_rhex.RTOL,
                         atol=bench_rhex.ATOL)
        best = min(best, time.perf_counter() - t0)
    print(f"locomotor: {args.seconds:g} s at {STEADY} in {best * 1e3:.1f} ms ({tr.outcome.status}, "
          f"{tr.n_steps} steps, {len(tr.events)} events, forward {tr.x_final[1]:.4f} m)")
    bench_rhex.GAIT = params               # the same equations: rhex with t_s = (1 - d_f) t_c
    base = R.rhex()
    t0 = time.perf_counter()
    x_ref, t_ref, n_ref = bench_rhex.reference_run(base, args.seconds)
    ref = time.perf_counter() - t0
    print(f"solve_ivp: {t_ref:g} s in {ref:.2f} s ({n_ref} transitions, forward {x_ref[1]:.4f} m)")
    print(f"final states differ by {np.max(np.abs(x_ref[:13] - tr.x_final[:13])):.2e} "
          "(position, orientation, velocities)")
    print(f"ratio solve_ivp / locomotor per run: {ref / best:.0f}x")


if __name__ == "__main__":
    main()
