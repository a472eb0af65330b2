"""Benchmark: the robustness measures on 10^5 points against a plain Python
loop over the same measure on a sub-grid, in one run, per point.

    .venv/bin/python bench/bench_robustness.py [--points N] [--loop-points M] [--json]

1. SLIP viability (Seyfarth's SLIP at its default energy): apex height
   0.8-1.6 m x touchdown angle 58-78 deg, N state-action pairs, each a
   return through ``lm.viability`` (one compiled batch per angle), against
   ``ReturnMap.step`` called once per pair in Python.
2. The simplest walker's basin at gamma = 0.009: N section points around
   Garcia's stable gait, up to 30 returns each through ``lm.basin`` (one
   compiled batch per return), against a loop of ``ReturnMap.step`` calls
   that iterates each point of a sub-grid the same way.

3. Both again through the sweep machinery (``store=``, local worker
   processes, ``--store-workers``), in the same run: the time of a stored
   grid against the in-memory one, and whether their numbers are the same
   bits (they must be).

The ratio is per point (per state-action pair; per basin point with the
same returns).  vibly (Heim & Sproewitz's package) is not on PyPI and is
not installed here, so it is not compared.
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import tempfile
import time

import numpy as np

import locomotor as lm


def viability_grid(n: int):
    side_y = max(2, int(round(math.sqrt(n * 5 / 3))))
    side_a = max(2, int(round(n / side_y)))
    return np.linspace(0.8, 1.6, side_y), np.linspace(58.0, 78.0, side_a)


def viability_loop(ys, alphas) -> float:
    t0 = time.perf_counter()
    for a in alphas:
        m = lm.ReturnMap("slip", "apex", params={"alpha": float(a)}, t_max=5.0)
        for y in ys:
            try:
                m.step([float(y)])
            except lm.ModelError:     # below the touchdown height of this angle
                pass
    return time.perf_counter() - t0


def basin_loop(rm, fp, thetas, rates, returns: int, tol: float) -> float:
    t0 = time.perf_counter()
    scale = tol * max(1.0, float(np.max(np.abs(fp.z))))
    for th in thetas:
        for rate in rates:
            z = np.array([th, rate])
            for _ in range(returns):
                if np.max(np.abs(z - fp.z)) <= scale:
                    break
                try:
                    r = rm.step(z)
                except lm.ModelError:
                    break
                if not r.outcome.ok:
                    break
                z = r.z
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000, help="points of each measure's grid")
    ap.add_argument("--loop-points", type=int, default=2_000, help="points of the plain loop's sub-grid")
    ap.add_argument("--returns", type=int, default=30, help="returns per basin point at most")
    ap.add_argument("--store-workers", type=int, default=2,
                    help="worker processes of the stored runs (0: leave them out)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    out = {}

    # viability
    rm = lm.ReturnMap("slip", "apex", t_max=5.0)
    ys, alphas = viability_grid(args.points)
    lm.viability(rm, {"y": ys[:4]}, "alpha", alphas[:2])           # warm-up
    t0 = time.perf_counter()
    v = lm.viability(rm, {"y": ys}, "alpha", alphas)
    t_v = time.perf_counter() - t0
    sub_y, sub_a = viability_grid(args.loop_points)
    t_vl = viability_loop(sub_y, sub_a)
    n_v, n_vl = len(ys) * len(alphas), len(sub_y) * len(sub_a)
    out["viability_points"] = n_v
    out["viability_s"] = t_v
    out["viability_us_per_pair"] = t_v / n_v * 1e6
    out["viability_loop_us_per_pair"] = t_vl / n_vl * 1e6
    out["viability_speedup"] = out["viability_loop_us_per_pair"] / out["viability_us_per_pair"]
    out["viability_kernel_fraction"] = v.fraction

    # basin
    wm = lm.ReturnMap("simplest-walker", "heelstrike", params={"gamma": 0.009})
    fp = lm.find_fixed_point(wm, [0.2, -0.2])
    side = max(2, int(round(math.sqrt(args.points))))
    thetas = fp.z[0] + np.linspace(-0.03, 0.03, side)
    rates = fp.z[1] + np.linspace(-0.03, 0.03, side)
    lm.basin(wm, fp, {"theta": thetas[:3], "theta_dot": rates[:3]}, max_returns=2)   # warm-up
    t0 = time.perf_counter()
    b = lm.basin(wm, fp, {"theta": thetas, "theta_dot": rates}, max_returns=args.returns)
    t_b = time.perf_counter() - t0
    sub = max(2, int(round(math.sqrt(args.loop_points))))
    sub_t = fp.z[0] + np.linspace(-0.03, 0.03, sub)
    sub_r = fp.z[1] + np.linspace(-0.03, 0.03, sub)
    t_bl = basin_loop(wm, fp, sub_t, sub_r, args.returns, b.tol)
    out["basin_points"] = side * side
    out["basin_s"] = t_b
    out["basin_us_per_point"] = t_b / (side * side) * 1e6
    out["basin_loop_us_per_point"] = t_bl / (sub * sub) * 1e6
    out["basin_speedup"] = out["basin_loop_us_per_point"] / out["basin_us_per_point"]
    out["basin_fraction"] = b.fraction
    if args.store_workers:
        folder = tempfile.mkdtemp(prefix="bench-robustness-")
        try:
            t0 = time.perf_counter()
            vs = lm.viability(rm, {"y": ys}, "alpha", alphas, store=f"{folder}/v.zarr", executor="local",
                              workers=args.store_workers, progress=False)
            out["viability_store_s"] = time.perf_counter() - t0
            out["viability_store_same_bits"] = bool(np.array_equal(vs.next_index, v.next_index))
            t0 = time.perf_counter()
            bs = lm.basin(wm, fp, {"theta": thetas, "theta_dot": rates}, max_returns=args.returns,
                          store=f"{folder}/b.zarr", executor="local", workers=args.store_workers, progress=False)
            out["basin_store_s"] = time.perf_counter() - t0
            out["basin_store_same_bits"] = all(np.array_equal(getattr(bs, k), getattr(b, k))
                                               for k in ("label", "returns", "period", "status"))
            t0 = time.perf_counter()
            lm.basin(wm, fp, {"theta": thetas, "theta_dot": rates}, max_returns=args.returns,
                     store=f"{folder}/b.zarr", executor="local", workers=args.store_workers, progress=False)
            out["basin_store_rerun_s"] = time.perf_counter() - t0
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    if args.json:
        print(json.dumps(out))
        return
    print(f"SLIP viability, {n_v} state-action pairs (apex height x touchdown angle): {t_v:.2f} s, "
          f"{out['viability_us_per_pair']:.2f} us a pair; a loop of ReturnMap.step on {n_vl} pairs: "
          f"{out['viability_loop_us_per_pair']:.1f} us a pair = {out['viability_speedup']:.0f}x slower "
          f"(kernel {100 * v.fraction:.1f} % of the states)")
    print(f"simplest-walker basin, {side * side} points, up to {args.returns} returns: {t_b:.2f} s, "
          f"{out['basin_us_per_point']:.2f} us a point; a loop of ReturnMap.step on {sub * sub} points: "
          f"{out['basin_loop_us_per_point']:.1f} us a point = {out['basin_speedup']:.0f}x slower "
          f"({100 * b.fraction:.1f} % converge)")
    if args.store_workers:
        print(f"stored, {args.store_workers} worker processes: viability {out['viability_store_s']:.2f} s "
              f"({out['viability_store_s'] / t_v:.2f}x the in-memory run; same bits: "
              f"{out['viability_store_same_bits']}), basin {out['basin_store_s']:.2f} s "
              f"({out['basin_store_s'] / t_b:.2f}x; same bits: {out['basin_store_same_bits']}); "
              f"the basin again on its complete store: {out['basin_store_rerun_s']:.2f} s")


if __name__ == "__main__":
    main()
