"""Benchmark: the SLIP apex-to-apex stride and the fixed-point searches.

Run with ``make bench`` (or ``.venv/bin/python bench/bench_stride.py``).
Everything is measured in this run, against baselines in this run, and
printed as ratios; the machines are shared and noisy, so each figure is the
best of several repeats, and the stride's three implementations are timed
in alternating rounds (``BENCH_ROUNDS``, default 5), locomotor's each in a
new process.

1. One stride (DOP853, rtol = atol = 1e-10, touchdown / liftoff / apex
   events located on the dense output) in locomotor's compiled engine,
   against the same stride in ``scipy.integrate.solve_ivp`` (three calls with
   terminal events) and in C -O3 (``bench/c/slip_dop853.c``, built by this
   script twice: with locomotor's crossing rule, the same algorithm, and
   with the sign test alone, the algorithm of the engine before its event
   guarantee, which can miss a crossing between samples; their ratio is
   what the guarantee costs in C).  Flight is integrated in all of them.
2. The SLIP fixed point with its eigenvalue, the simplest walker's fixed
   point with its eigenvalues.
3. ``locomotor fixed-point slip`` wall time from a warm cache (new process).

Targets (issue 2): >= 300x faster than solve_ivp; <= 1.5x the C time
(the same algorithm's);
SLIP fixed point + eigenvalues < 1 ms; walker < 5 ms; CLI < 3 s.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
# on a cold cache the models' own stages compile here, not in the background
# (codegen's tiers), so that the strides timed are the own stages' (inherited
# by the processes this starts)
os.environ.setdefault("LOCOMOTOR_BACKGROUND_COMPILE", "0")

import baselines  # noqa: E402

import locomotor as lm  # noqa: E402
from locomotor.models.slip import slip  # noqa: E402


def best_of(fn, repeats=7):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def stride_benchmark(reps: int) -> dict:
    start = np.array([baselines.APEX_START["y"], baselines.APEX_START["vx"]])
    integrated = lm.ReturnMap(slip("integrated"), "apex-state")
    closed = lm.ReturnMap("slip", "apex-state")
    integrated.iterate(start, 2)
    closed.iterate(start, 2)
    # iterate() runs `reps` strides in compiled code: the first one starts at
    # the benchmark apex, the rest follow the orbit (it converges to the
    # fixed point, so every stride has the same structure)
    t_int = best_of(lambda: integrated.iterate(start, reps)) / reps * 1e6
    t_closed = best_of(lambda: closed.iterate(start, reps)) / reps * 1e6
    t_call = best_of(lambda: [integrated.step(start) for _ in range(200)]) / 200 * 1e6
    nxt = integrated(start)
    return {"us_per_stride": t_int, "us_per_stride_closed_form_flight": t_closed,
            "us_per_call_from_python": t_call, "next_apex": nxt.tolist()}


def stride_in_fresh_process(reps: int) -> dict:
    """:func:`stride_benchmark` in a new Python process.  Where a process's
    compiled code and data land in memory sets its speed, by up to 10 % on
    these machines, for its whole life, and no number of repeats inside one
    process averages that out; the C baselines are new processes each run
    too."""
    out = subprocess.run([sys.executable, __file__, "--stride-only", str(reps)], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def fixed_point_benchmark() -> dict:
    rm = lm.ReturnMap("slip", "apex")
    rw = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})

    def slip_fp():
        lm.stability(rm, lm.find_fixed_point(rm, [1.0]))

    def walker_fp():
        lm.stability(rw, lm.find_fixed_point(rw, [0.2, -0.2]))

    slip_fp()
    walker_fp()
    return {"slip_fixed_point_ms": best_of(slip_fp, 20) * 1e3,
            "walker_fixed_point_ms": best_of(walker_fp, 20) * 1e3}


def cli_benchmark() -> float:
    exe = Path(sys.executable).with_name("locomotor")
    cmd = [str(exe), "fixed-point", "slip", "--json"]
    subprocess.run(cmd, check=True, capture_output=True)  # warm the cache
    return best_of(lambda: subprocess.run(cmd, check=True, capture_output=True), 3)


def main():
    reps = int(os.environ.get("BENCH_REPS", "20000"))
    rounds = int(os.environ.get("BENCH_ROUNDS", "5"))
    # The VM's speed drifts over minutes, and not equally for every kind of
    # code, so the three implementations are timed in alternating rounds
    # and each keeps its best round: a slow phase then hits all of them.
    ours = None
    c = c_sign = scipy_ = None

    def faster(best, new):
        return new if best is None or new["us_per_stride"] < best["us_per_stride"] else best

    with tempfile.TemporaryDirectory() as tmp:
        exe = baselines.build_c(tmp)
        exe_sign = baselines.build_c(tmp, crossing_rule=False)
        for _ in range(rounds):
            c = faster(c, baselines.run_c(exe, reps))
            c_sign = faster(c_sign, baselines.run_c(exe_sign, reps))
            ours_round = stride_in_fresh_process(reps)
            scipy_ = faster(scipy_, baselines.time_solve_ivp(reps=100, repeats=3))
            if ours is None:
                ours = ours_round
            else:
                for key in ("us_per_stride", "us_per_stride_closed_form_flight", "us_per_call_from_python"):
                    ours[key] = min(ours[key], ours_round[key])
    fps = fixed_point_benchmark()
    cli = cli_benchmark()
    apex_diff = float(np.max(np.abs(np.array(ours["next_apex"]) - np.array(c["apex_state"])[[1, 2]])))
    rows = {
        "locomotor_us_per_stride": ours["us_per_stride"],
        "locomotor_closed_form_flight_us_per_stride": ours["us_per_stride_closed_form_flight"],
        "locomotor_us_per_call_from_python": ours["us_per_call_from_python"],
        "c_us_per_stride": c["us_per_stride"],
        "c_sign_test_us_per_stride": c_sign["us_per_stride"],
        "solve_ivp_us_per_stride": scipy_["us_per_stride"],
        "speedup_vs_solve_ivp": scipy_["us_per_stride"] / ours["us_per_stride"],
        "speedup_vs_solve_ivp_closed_form_flight": scipy_["us_per_stride"] / ours["us_per_stride_closed_form_flight"],
        "ratio_to_c": ours["us_per_stride"] / c["us_per_stride"],
        "ratio_to_c_sign_test": ours["us_per_stride"] / c_sign["us_per_stride"],
        "c_crossing_rule_cost": c["us_per_stride"] / c_sign["us_per_stride"],
        "next_apex_difference_vs_c": apex_diff,
        **fps,
        "cli_fixed_point_slip_s": cli,
    }
    print(f"SLIP stride, DOP853 rtol=atol=1e-10, {reps} strides, best of {rounds} alternating rounds"
          " (each in a new process):")
    print(f"  locomotor (compiled loop)     {rows['locomotor_us_per_stride']:9.2f} us")
    print(f"  locomotor, closed-form flight {rows['locomotor_closed_form_flight_us_per_stride']:9.2f} us")
    print(f"  locomotor, one call from Python {rows['locomotor_us_per_call_from_python']:7.2f} us")
    print(f"  C -O3 (same algorithm)        {rows['c_us_per_stride']:9.2f} us")
    print(f"  C -O3, sign test only         {rows['c_sign_test_us_per_stride']:9.2f} us"
          f"  (the crossing rule costs C {rows['c_crossing_rule_cost']:.2f}x)")
    print(f"  scipy solve_ivp               {rows['solve_ivp_us_per_stride']:9.2f} us")
    print(f"  speed-up vs solve_ivp: {rows['speedup_vs_solve_ivp']:.0f}x (target >= 300x); "
          f"with closed-form flight {rows['speedup_vs_solve_ivp_closed_form_flight']:.0f}x")
    print(f"  time ratio to C:       {rows['ratio_to_c']:.2f} (target <= 1.5); "
          f"to the sign-test C {rows['ratio_to_c_sign_test']:.2f}")
    print(f"  next apex vs C: max difference {apex_diff:.1e}")
    print(f"SLIP fixed point + eigenvalue:     {fps['slip_fixed_point_ms']:.3f} ms (target < 1 ms)")
    print(f"walker fixed point + eigenvalues:  {fps['walker_fixed_point_ms']:.3f} ms (target < 5 ms)")
    print(f"`locomotor fixed-point slip`, warm: {cli:.2f} s (target < 3 s)")
    print(json.dumps(rows))


if __name__ == "__main__":
    if sys.argv[1:2] == ["--stride-only"]:
        print(json.dumps(stride_benchmark(int(sys.argv[2]))))
    else:
        main()
