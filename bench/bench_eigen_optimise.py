"""Benchmark: the gradient optimiser of max |lambda| (``lm.optimise_eigenvalues``,
L-BFGS-B on implicit-differentiation eigenvalue gradients) against
Steinkamp's random descent (``eigenvalue_descent``, Steinkamp-hopper
sec. 5.2) on the same problem, measured, not asserted:

    .venv/bin/python bench/bench_eigen_optimise.py [--trials N] [--seed S] [--json]

The problem is the hopper's Fig. 10 reproduction: the identified gait, the
parameters c2, c3 and r0x within the reproduction's bounds, objective max
|lambda| of the fixed point.  The random descent runs with the
reproduction's settings; the gradient optimiser then runs from the same
start with the descent's best value as its target.  Each method is counted
in the same currencies: fixed points solved (Newton from the previous one),
Jacobians computed, its own evaluations, CPU seconds; and for the descent,
the evaluations after which it first reached each value the gradient
method reached.  The two objectives are each method's own Jacobian's
eigenvalues (finite differences for the descent, variational for the
gradients); the gradient method's end point is also re-evaluated with the
descent's Jacobian.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from locomotor.analysis import descent as descent_module
from locomotor.analysis import robustness as robustness_module
from locomotor import find_fixed_point, stability
from locomotor.analysis.descent import eigenvalue_descent
from locomotor.analysis.robustness import optimise_eigenvalues
from locomotor.reproduce.steinkamp import fig10_bounds, identified_gait

SCALES = {"c2": 0.5, "c3": 0.3, "r0x": 0.02}


class Counted:
    """A function that counts its calls (each a fixed point solved, or a
    Jacobian computed)."""

    def __init__(self, fn):
        self.fn, self.calls = fn, 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        return self.fn(*args, **kwargs)


def counting(module, names):
    """Replace ``names`` in ``module`` by counted wrappers; returns them (and restores on exit)."""
    class Patch:
        def __enter__(self):
            self.saved = {n: getattr(module, n) for n in names}
            self.counters = {n: Counted(self.saved[n]) for n in names}
            if "DescentTrial" in self.counters and "find_fixed_point" in self.counters:
                trial, solves = self.counters["DescentTrial"], self.counters["find_fixed_point"]
                trial.fixed_points_at = []
                make = trial.fn

                def recorded(*args, **kwargs):
                    trial.fixed_points_at.append(solves.calls)
                    return make(*args, **kwargs)
                trial.fn = recorded
            for n, c in self.counters.items():
                setattr(module, n, c)
            return self.counters

        def __exit__(self, *exc):
            for n, f in self.saved.items():
                setattr(module, n, f)
    return Patch()


def run(trials: int, seed: int) -> dict:
    rm, fp = identified_gait()
    bounds = fig10_bounds(rm.params)
    start = float(np.max(np.abs(stability(rm, fp).eigenvalues)))

    with counting(descent_module, ["find_fixed_point", "stability", "DescentTrial"]) as c:
        t0 = time.process_time()
        d = eigenvalue_descent(rm, fp.z, tuple(bounds), bounds=bounds, delta_f=-3e-3, refresh=10, max_step=0.05,
                               max_trials=trials, max_rejections=15, seed=seed, scales=SCALES)
        descent_cpu = time.process_time() - t0
        descent_counts = {"fixed_points": c["find_fixed_point"].calls, "jacobians": c["stability"].calls}
        # each trial is recorded as it ends: the fixed points solved by then (gradients included)
        spent_at = c["DescentTrial"].fixed_points_at
    best, history = d.start_objective, []
    for tr, spent in zip(d.trials, spent_at):
        if tr.accepted:
            best = min(best, tr.objective)
        history.append((spent, best))

    with counting(robustness_module, ["find_fixed_point", "_jacobian"]) as c:
        t0 = time.process_time()
        g = optimise_eigenvalues(rm, fp, bounds, target=d.objective, max_evaluations=60)
        gradient_cpu = time.process_time() - t0
        gradient_counts = {"fixed_points": c["find_fixed_point"].calls, "jacobians": c["_jacobian"].calls}
    at_end = rm.with_params(**g.params)
    end_fp = find_fixed_point(at_end, g.z)
    end_fd = float(np.max(np.abs(stability(at_end, end_fp).eigenvalues)))
    reach = next((spent for spent, b in history if b <= g.max_modulus), None)
    return {"start_max_modulus": start, "bounds": bounds,
            "descent": {"end_max_modulus": d.objective, "trials": len(d.trials), "accepted": len(d.accepted),
                        "stop": d.stop_reason, "cpu_s": descent_cpu, **descent_counts,
                        "params": {n: d.params[n] for n in bounds}},
            "gradient": {"end_max_modulus": g.max_modulus, "end_max_modulus_fd_jacobian": end_fd,
                         "evaluations": g.evaluations, "message": g.message, "cpu_s": gradient_cpu,
                         **gradient_counts, "params": g.params, "history": list(g.history)},
            "descent_fixed_points_to_reach_the_gradient_value": reach}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=40, help="random-descent trials (the reproduction's 40)")
    ap.add_argument("--seed", type=int, default=1, help="the descent's seed (the reproduction's 1)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    r = run(args.trials, args.seed)
    if args.json:
        print(json.dumps(r))
        return
    d, g = r["descent"], r["gradient"]
    print(f"steinkamp-hopper, identified gait: max |lambda| {r['start_max_modulus']:.6f} at the start; "
          f"parameters {', '.join(r['bounds'])} within the Fig. 10 bounds")
    print(f"random descent ({d['trials']} trials, {d['accepted']} accepted; stop: {d['stop']}): "
          f"max |lambda| -> {d['end_max_modulus']:.6f}; {d['fixed_points']} fixed points, {d['jacobians']} "
          f"Jacobians, {d['cpu_s']:.1f} s CPU")
    print(f"gradient (L-BFGS-B, target {d['end_max_modulus']:.6f}): max |lambda| -> {g['end_max_modulus']:.6f} "
          f"({g['end_max_modulus_fd_jacobian']:.6f} with the descent's Jacobian) in {g['evaluations']} evaluations "
          f"({g['message']}); {g['fixed_points']} fixed points, {g['jacobians']} Jacobians, {g['cpu_s']:.1f} s CPU")
    reach = r["descent_fixed_points_to_reach_the_gradient_value"]
    print("the descent reached the gradient method's value after "
          + (f"{reach} fixed points" if reach is not None else "none of its trials (it never got as low)"))


if __name__ == "__main__":
    main()
