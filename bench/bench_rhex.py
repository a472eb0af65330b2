"""Benchmark: RHex running (the ``rhex`` model at a Fig. 6 gait, GAIT) in
locomotor vs the same equations in scipy's solve_ivp, and rhex's cold
compile time.

Run with ``.venv/bin/python bench/bench_rhex.py [seconds]`` (default 10 s of
simulated running).  Both runs integrate the same flow, thresholds and
transition maps (the model's own Python functions, called from Python by
solve_ivp: the reference implementation), DOP853 at rtol = atol = 1e-10,
and are timed in this run; the result is their ratio.  The cold compile is
a fresh process with an empty cache (LOCOMOTOR_CACHE_DIR).
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

import locomotor as lm
from locomotor.models import rhex as R

RTOL = ATOL = 1e-10
# a Fig. 6 point (t_s = t_c/2, phi_o = 0) that runs steadily at about 0.57 m/s
# (mean over 10 s from a drop, with the paper's dimensions)
GAIT = {"t_c": 0.5, "t_s": 0.25, "phi_s": 0.8, "phi_o": 0.0}
WINDOW = 1e-7


def reference_run(model, t_end):
    """solve_ivp with every event of the mode; transitions restart it after
    applying the transition map; a terminal event ends it."""
    p = model.param_vector(GAIT)
    mode = model.modes[0]
    x = model.state_vector("run", R.rhex_state())
    t = 0.0
    n_events = 0

    def flow(tt, y):
        dy = np.zeros_like(y)
        R.rhex_flow(tt, mode.named(y), p, mode.named(dy))
        return dy

    def make(ev, t0, x0):
        # the engine's rule that a threshold at zero when a mode starts does
        # not fire then: a threshold within 1e-9 of zero at the restart keeps,
        # for WINDOW seconds, the sign it takes WINDOW later (Euler predictor)
        # an exact zero counts as already on the firing side (half-open rule)
        resting = float(ev.direction) if ev.direction != 0 else 1.0
        near = abs(ev.threshold(mode.named(x0), mode.named(x0), 0.0, p, *ev.args)) < 1e-9
        if near:
            ahead = x0 + WINDOW * flow(t0, x0)
            ahead_value = ev.threshold(mode.named(ahead), mode.named(x0), WINDOW, p, *ev.args)
            sign = math.copysign(1.0, ahead_value) if ahead_value != 0.0 else resting

        def h(tt, y):
            if near and tt < t0 + WINDOW:
                return sign
            v = ev.threshold(mode.named(y), mode.named(x0), tt - t0, p, *ev.args)
            return v if v != 0.0 else resting * 1e-300
        h.direction = ev.direction
        h.terminal = ev.target is not None or ev.terminal is not None
        return h

    while t < t_end:
        funcs = [make(ev, t, x) for ev in mode.events]
        sol = solve_ivp(flow, (t, t_end), x, method="DOP853", rtol=RTOL, atol=ATOL, events=funcs)
        if sol.status != 1:
            return sol.y[:, -1], sol.t[-1], n_events
        # the first terminal crossing, ignoring crossings at the restart time itself
        hits = [(tk, k, j) for k, te in enumerate(sol.t_events) for j, tk in enumerate(te)
                if tk > t and (mode.events[k].target or mode.events[k].terminal)]
        if not hits:
            raise RuntimeError(f"solve_ivp stopped at t = {sol.t[-1]} without a crossing after the restart")
        t_hit, k, j = min(hits)
        y_hit = sol.y_events[k][j]
        n_events += 1
        ev = mode.events[k]
        if ev.terminal is not None:
            print(f"  reference ended at t = {t_hit:.6g} s by event {ev.name!r}")
            return y_hit, t_hit, n_events
        xn = np.zeros_like(y_hit)
        ev.reset(mode.named(y_hit), p, mode.named(xn), *ev.args)
        x, t = xn, t_hit
    return x, t, n_events


def main(seconds: float = 10.0) -> None:
    env = dict(os.environ, LOCOMOTOR_CACHE_DIR=tempfile.mkdtemp())
    code = ("import time; t=time.perf_counter(); import locomotor as lm; from locomotor.models.rhex import rhex, "
            "rhex_state; lm.simulate(rhex(), rhex_state(), 'run', t_end=0.01); print(time.perf_counter()-t)")
    cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                check=True).stdout.split()[-1])
    print(f"rhex cold compile + first run (empty cache, new process): {cold:.1f} s")

    model = R.rhex()
    lm.simulate(model, R.rhex_state(), "run", GAIT, t_end=0.1)  # warm
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        tr = lm.simulate(model, R.rhex_state(), "run", GAIT, t_end=seconds, record_every=0, rtol=RTOL,
                         atol=ATOL)
        best = min(best, time.perf_counter() - t0)
    print(f"locomotor: {seconds:g} s of running in {best * 1e3:.1f} ms ({tr.outcome.status}, "
          f"{tr.n_steps} steps, {len(tr.events)} events, forward {tr.x_final[1]:.4f} m)")
    t0 = time.perf_counter()
    x_ref, t_ref, n_ref = reference_run(model, seconds)
    ref = time.perf_counter() - t0
    print(f"solve_ivp: {t_ref:g} s of running in {ref:.2f} s ({n_ref} transitions, forward {x_ref[1]:.4f} m)")
    print(f"final states agree to {np.max(np.abs(x_ref[:13] - tr.x_final[:13])):.2e} (position, orientation, velocities)")
    print(f"ratio solve_ivp / locomotor: {ref / best:.0f}x")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 10.0)
