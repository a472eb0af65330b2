"""Benchmark: Steinkamp's hopper (``steinkamp-hopper``, the identified gait) in
locomotor vs the same equations in scipy's solve_ivp.

Run with ``.venv/bin/python bench/bench_steinkamp.py``.  Two jobs, each
timed for both in this run and reported as a ratio:

* one hop: the strike-to-strike map from the identified gait's post-strike
  state (stance, lift-off on the normal force, flight, strike);
* one fixed point with eigenvalues: Newton (locomotor) or scipy's ``root``
  (hybr, the reference) from the identified gait perturbed by 1e-4, then the
  Jacobian by central differences and its eigenvalues.

The reference integrates the model's own Python functions (flows,
thresholds, the strike's acceptance condition, transition maps) with
solve_ivp's DOP853 at the same tolerances as locomotor (rtol 1e-11, atol
1e-12): the same equations, called from Python.
"""
from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

import locomotor as lm
from locomotor.models import steinkamp_hopper as S
from locomotor.reproduce.steinkamp import SOLVER

RTOL, ATOL = SOLVER["rtol"], SOLVER["atol"]
FD_STEP = 1e-6


def reference_hop(model, p, z):
    """The strike-to-strike map in solve_ivp: (z after the next strike, period)."""
    x = np.concatenate([np.asarray(z, float), [0.0]])

    def stance(t, y):
        dy = np.empty(7)
        S.sk_stance_flow(t, S.stance_view(y), p, S.stance_view(dy))
        return dy

    def flight(t, y):
        dy = np.empty(10)
        S.sk_flight_flow(t, S.flight_view(y), p, S.flight_view(dy))
        return dy

    def liftoff(t, y):
        return S.sk_normal_force(S.stance_view(y), S.stance_view(x), t, p)
    liftoff.terminal, liftoff.direction = True, -1

    def touchdown(t, y):
        return S.sk_touchdown(S.flight_view(y), S.flight_view(y), t, p)
    touchdown.terminal, touchdown.direction = True, -1

    sol = solve_ivp(stance, (0.0, 1.0), x, method="DOP853", rtol=RTOL, atol=ATOL, events=liftoff)
    t_lift, y_lift = sol.t_events[0][0], sol.y_events[0][0]
    xf = np.empty(10)
    S.sk_liftoff(S.stance_view(y_lift), p, S.flight_view(xf))
    t0 = t_lift
    while True:
        sol = solve_ivp(flight, (t0, t0 + 1.0), xf, method="DOP853", rtol=RTOL, atol=ATOL, events=touchdown)
        t_hit, y_hit = sol.t_events[0][0], sol.y_events[0][0]
        # the engine's rule: a strike counts only with the foot approaching the ramp
        if S.sk_strike_when(S.flight_view(y_hit), S.flight_view(y_hit), t_hit, p) and t_hit > t_lift:
            break
        t0, xf = t_hit + 1e-9, y_hit
    xn = np.empty(7)
    S.sk_strike(S.flight_view(y_hit), p, S.stance_view(xn))
    return xn[:6], t_hit


def reference_fixed_point(model, p, guess):
    res = root(lambda z: reference_hop(model, p, z)[0] - z, guess, method="hybr", options={"xtol": 1e-12})
    z = res.x
    J = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = FD_STEP * max(1.0, abs(z[j]))
        J[:, j] = (reference_hop(model, p, z + e)[0] - reference_hop(model, p, z - e)[0]) / (2 * e[j])
    return z, np.linalg.eigvals(J), res.nfev


def best_of(fn, repeats):
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    model = lm.models.get_model("steinkamp-hopper")
    rm = lm.ReturnMap(model, "strike", **SOLVER)
    p = rm.p
    z_star = np.array(S.IDENTIFIED["z"])
    rm.step(z_star)                         # compile / load the cache outside the timing

    t_lm, res = best_of(lambda: rm.step(z_star), 20)
    t_ref, (z_ref, period_ref) = best_of(lambda: reference_hop(model, p, z_star), 3)
    print(f"one hop: locomotor {t_lm * 1e3:.3f} ms, solve_ivp {t_ref * 1e3:.1f} ms; "
          f"ratio solve_ivp / locomotor {t_ref / t_lm:.0f}x")
    print(f"  they agree: |z difference| {np.max(np.abs(res.z - z_ref)):.1e}, "
          f"period {res.period:.12f} vs {period_ref:.12f} s")

    guess = z_star + 1e-4
    def ours():
        fp = lm.find_fixed_point(rm, guess)
        return fp, lm.stability(rm, fp)

    t_lm, (fp, st) = best_of(ours, 3)
    t_ref, (z_r, lam_r, nfev) = best_of(lambda: reference_fixed_point(model, p, guess), 1)
    print(f"fixed point + eigenvalues: locomotor {t_lm * 1e3:.1f} ms ({fp.iterations} Newton iterations), "
          f"solve_ivp + scipy root {t_ref:.2f} s ({nfev} map evaluations + 12 for the Jacobian); "
          f"ratio {t_ref / t_lm:.0f}x")
    print("  (locomotor's Jacobian: central differences on a ladder of 5 steps, 60 map evaluations, the best "
          "agreeing pair kept; the reference's: one step, 12)")
    lam = np.sort_complex(st.eigenvalues)
    print(f"  they agree: |z difference| {np.max(np.abs(fp.z - z_r)):.1e}, eigenvalues "
          f"{np.max(np.abs(lam - np.sort_complex(lam_r))):.1e}, max |lambda| {st.max_modulus:.6f} vs "
          f"{np.max(np.abs(lam_r)):.6f}")


if __name__ == "__main__":
    main()
