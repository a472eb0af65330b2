"""Benchmark: the Python loop a user writes first, per point, against its
parts and against the sweep on the same points, in one run.

    for k in ks:
        for a in alphas:
            rm = lm.ReturnMap("slip", "apex", params={"k": k, "alpha": a})
            fp = lm.find_fixed_point(rm, GUESS); st = lm.stability(rm, fp.z)

Run with ``.venv/bin/python bench/bench_loop.py [--points N]``.  Printed,
all measured in this run on the same grid (k 15-35 kN/m x alpha 64-74 deg,
Seyfarth's SLIP at its default energy, guess y = 0.97 m, returns longer
than 5 s fail, as in bench_sweep.py):

1. ``ReturnMap(...)`` with a new parameter set, per point (issue 30's
   target: under 50 us);
2. ``find_fixed_point`` + ``stability`` alone, on maps built beforehand;
3. the whole loop, per point, and its ratio to 2 (target: within 3x);
4. ``lm.sweep(..., executor="serial")`` on the same points, per point, in
   this process (the batched path, one core).

Points at which the guess is no apex at those parameters (below touchdown
height) raise ModelError in the loop, as they would in a user's; they are
counted and skipped in 2 and 3 alike.
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

import locomotor as lm

K_RANGE = (15000.0, 35000.0)
ALPHA_RANGE = (64.0, 74.0)
GUESS = [0.97]
T_MAX = 5.0


def points(n: int) -> list[tuple[float, float]]:
    side = max(2, int(round(math.sqrt(n))))
    return [(float(k), float(a)) for k in np.linspace(*K_RANGE, side) for a in np.linspace(*ALPHA_RANGE, side)]


def build(pts) -> tuple[float, list]:
    t0 = time.perf_counter()
    maps = [lm.ReturnMap("slip", "apex", params={"k": k, "alpha": a}, t_max=T_MAX) for k, a in pts]
    return time.perf_counter() - t0, maps


def solve(rm) -> bool:
    try:
        fp = lm.find_fixed_point(rm, GUESS)
    except lm.ModelError:  # the guess is no apex at these parameters
        return False
    if fp.converged:
        lm.stability(rm, fp.z)
    return fp.converged


def analyse(maps) -> tuple[float, int]:
    t0 = time.perf_counter()
    converged = sum(solve(rm) for rm in maps)
    return time.perf_counter() - t0, converged


def loop(pts) -> float:
    t0 = time.perf_counter()
    for k, a in pts:
        solve(lm.ReturnMap("slip", "apex", params={"k": k, "alpha": a}, t_max=T_MAX))
    return time.perf_counter() - t0


def best_of(rounds: int, fn, *args):
    return min(fn(*args) for _ in range(rounds))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1000, help="points of the grid (a square)")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of each measurement; the best is kept")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    pts = points(args.points)
    n = len(pts)
    g = {"k": np.unique([k for k, _ in pts]), "alpha": np.unique([a for _, a in pts])}

    # warm-up: the engine and the model's module loaded, the sweep's batch path dispatched
    solve(lm.ReturnMap("slip", "apex", t_max=T_MAX))
    lm.sweep("slip", {"k": g["k"][:2], "alpha": g["alpha"][:2]}, guess=GUESS, executor="serial",
             progress=False, t_max=T_MAX)

    t_build = min(build(pts)[0] for _ in range(args.rounds))
    _, maps = build(pts)
    runs = [analyse(maps) for _ in range(args.rounds)]
    t_alone, converged = min(runs)
    t_loop = best_of(args.rounds, loop, pts)
    t_sweep = math.inf
    for _ in range(args.rounds):
        t0 = time.perf_counter()
        ds = lm.sweep("slip", g, guess=GUESS, executor="serial", progress=False, t_max=T_MAX)
        t_sweep = min(t_sweep, time.perf_counter() - t0)
    out = {
        "points": n,
        "converged_in_loop": converged,
        "converged_in_sweep": int((ds.outcome.values == 0).sum()),
        "returnmap_us": t_build / n * 1e6,
        "fixed_point_and_stability_us": t_alone / n * 1e6,
        "loop_us": t_loop / n * 1e6,
        "sweep_serial_us": t_sweep / n * 1e6,
    }
    out["loop_over_alone"] = out["loop_us"] / out["fixed_point_and_stability_us"]
    out["loop_over_sweep"] = out["loop_us"] / out["sweep_serial_us"]
    if args.json:
        print(json.dumps(out))
        return
    print(f"SLIP, {n} parameter sets (k {K_RANGE[0]:g}-{K_RANGE[1]:g} N/m x alpha {ALPHA_RANGE[0]:g}-"
          f"{ALPHA_RANGE[1]:g} deg), best of {args.rounds} rounds, per point:")
    print(f"  ReturnMap(...) with new parameters:   {out['returnmap_us']:9.1f} us  (target < 50 us)")
    print(f"  find_fixed_point + stability alone:   {out['fixed_point_and_stability_us']:9.1f} us  "
          f"({converged} of {n} converge)")
    print(f"  the whole loop:                       {out['loop_us']:9.1f} us  = "
          f"{out['loop_over_alone']:.2f}x the two calls alone (target <= 3x)")
    print(f"  lm.sweep, serial, same points:        {out['sweep_serial_us']:9.1f} us  "
          f"(loop / sweep = {out['loop_over_sweep']:.2f}x; {out['converged_in_sweep']} converge)")


if __name__ == "__main__":
    main()
