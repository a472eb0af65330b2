"""Baselines of the SLIP stride benchmark: native C and scipy's solve_ivp.

The benchmark times ONE apex-to-apex stride of the spring-loaded inverted
pendulum (point mass on a massless spring leg) integrated with DOP853 at
rtol = atol = 1e-10, from the apex (x, y, vx, vy) = (0, 1.0, 5.0, 0):

* flight until touchdown, y - L0 sin(alpha0) crossing downwards; the foot
  lands at x + L0 cos(alpha0) on the ground;
* stance until liftoff, leg length - L0 crossing upwards;
* flight until the apex, vy crossing downwards;
* in every phase also the terminal "fell" threshold y (downwards), which
  never fires at these parameters but is evaluated like the others.

Two baselines live here; ``bench/bench_stride.py`` compares them with the
numba engine of locomotor:

* :func:`build_c` / :func:`time_c`: ``bench/c/slip_dop853.c``, a C (-O3)
  transcription of scipy's DOP853 (steps, error norm, step control, initial
  step and dense output) with the benchmark's event rule: 4 samples per
  step, first on the cubic Hermite interpolant, then, on a step the rule
  suspects, on the dense output, and Brent refinement.  Built with
  ``crossing_rule=True`` (``-DCROSSING_RULE=1``) the rule is locomotor's
  (``locomotor/engine/crossing.py``: the thresholds' rates, the cubic model
  of every sub-interval, a turn towards zero decided on the dense output),
  i.e. the same algorithm the numba engine runs, the "how fast can this
  algorithm go" reference; built without, it is the sign test alone, the
  algorithm of the engine before its event guarantee, which misses a
  crossing between two samples.
* :func:`time_solve_ivp`: the stride as a researcher writes it today, three
  ``scipy.integrate.solve_ivp(method='DOP853')`` calls with terminal events.
  Its steps are the same DOP853 steps; only the event detection differs
  (solve_ivp compares the thresholds at the step ends and refines with
  brentq at xtol = 4 eps), so the next apex agrees with the C one to ~1e-12.

Run ``python bench/baselines.py`` for a quick side-by-side.
"""
from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "C_SOURCE",
    "SLIP_PARAMS",
    "APEX_START",
    "build_c",
    "run_c",
    "time_c",
    "slip_stride_solve_ivp",
    "time_solve_ivp",
]

C_SOURCE = Path(__file__).resolve().parent / "c" / "slip_dop853.c"
C_FLAGS = ("-O3", "-march=native")

# The benchmark's SLIP; bench/c/slip_dop853.c hard-codes the same numbers.
SLIP_PARAMS = dict(
    mass=80.0,  # kg
    leg_rest_length=1.0,  # m
    leg_stiffness=20000.0,  # N/m
    gravity=9.81,  # m/s^2
    touchdown_angle_deg=68.0,  # leg angle from the horizontal ground, foot ahead
)
APEX_START = dict(y=1.0, vx=5.0)  # apex height (m) and forward speed (m/s)
RTOL = ATOL = 1e-10


# ---------------------------------------------------------------- C ------

def build_c(tmpdir, compiler: str = "cc", extra_flags: tuple[str, ...] = (),
            crossing_rule: bool = True) -> Path:
    """Compile ``bench/c/slip_dop853.c`` into ``tmpdir``; return the executable.

    The command is ``cc -O3 -march=native -DCROSSING_RULE=1|0 [extra_flags]
    -o <tmpdir>/slip_dop853[_sign_test] slip_dop853.c -lm``: with
    ``crossing_rule`` locomotor's crossing rule, else the sign test alone
    (module docstring).  ``extra_flags`` is for experiments, e.g.
    ``("-ffp-contract=off",)``: GCC fuses multiply-adds under -march=native,
    which changes the last bits of the result (not the step count); without
    fusing, the C stride is bit-for-bit the spec's arithmetic.

    Raises RuntimeError if the compiler is missing or the build fails.
    """
    compiler_path = shutil.which(compiler)
    if compiler_path is None:
        raise RuntimeError(
            f"no C compiler {compiler!r} on PATH: the C baseline needs one "
            "(install gcc or clang, or pass compiler=...)"
        )
    executable = Path(tmpdir) / ("slip_dop853" if crossing_rule else "slip_dop853_sign_test")
    command = [compiler_path, *C_FLAGS, f"-DCROSSING_RULE={int(crossing_rule)}", *extra_flags,
               "-o", str(executable), str(C_SOURCE), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(
            f"building the C baseline failed ({' '.join(command)}):\n{done.stderr}"
        )
    return executable


def run_c(executable, reps: int, y0: float | None = None, vx0: float | None = None) -> dict:
    """Run a built C baseline: ``reps`` strides per timing repeat (best of 7).

    Returns the dict described in :func:`time_c`.  ``y0``/``vx0`` override
    the start apex (both or neither).
    """
    command = [str(executable), str(int(reps))]
    if (y0 is None) != (vx0 is None):
        raise ValueError("give both y0 and vx0, or neither")
    if y0 is not None:
        command += [repr(float(y0)), repr(float(vx0))]
    done = subprocess.run(command, capture_output=True, text=True)
    fields = {}
    for line in done.stdout.splitlines():
        key, *values = line.split()
        fields[key] = values
    if done.returncode != 0 or "us_per_stride" not in fields:
        raise RuntimeError(
            f"the C stride failed (exit {done.returncode}): the body fell or the "
            f"step size collapsed\n{done.stdout}{done.stderr}"
        )
    return dict(
        us_per_stride=float(fields["us_per_stride"][0]),
        apex_state=tuple(float(v) for v in fields["apex_state"]),
        steps=int(fields["steps"][0]),
        rejected_steps=int(fields["rejected_steps"][0]),
        rhs_evaluations=int(fields["rhs_evaluations"][0]),
        stride_time=float(fields["stride_time"][0]),
        repetitions=int(fields["repetitions"][0]),
    )


def time_c(reps: int = 20000, executable=None, extra_flags: tuple[str, ...] = (),
           crossing_rule: bool = True) -> dict:
    """Time the C stride (built into a temporary directory unless given).

    ``reps`` strides are run back to back per timing repeat; the best of 7
    repeats (clock_gettime, CLOCK_MONOTONIC) divided by ``reps`` is reported.

    Returns a dict:

    * ``us_per_stride``: microseconds per stride;
    * ``apex_state``: the next apex (x, y, vx, vy);
    * ``steps``: accepted DOP853 steps of the stride (all three phases);
    * ``rejected_steps``, ``rhs_evaluations`` (f calls, including the 3
      dense-output stages of every step the event rule examines);
    * ``stride_time``: apex-to-apex duration in s; ``repetitions``.
    """
    if executable is not None:
        return run_c(executable, reps)
    with tempfile.TemporaryDirectory(prefix="slip_c_") as tmpdir:
        return run_c(build_c(tmpdir, extra_flags=extra_flags, crossing_rule=crossing_rule), reps)


# ------------------------------------------------------------ solve_ivp ---

_M = SLIP_PARAMS["mass"]
_L0 = SLIP_PARAMS["leg_rest_length"]
_K = SLIP_PARAMS["leg_stiffness"]
_G = SLIP_PARAMS["gravity"]
_ALPHA0 = math.radians(SLIP_PARAMS["touchdown_angle_deg"])
# Each phase gets this much time; any phase of a stride ends well before.
_PHASE_HORIZON = 10.0


def _flight(t, s):
    x, y, vx, vy = s
    return [vx, vy, 0.0, -_G]


def _stance(t, s, foot_x):
    x, y, vx, vy = s
    leg_length = math.sqrt((x - foot_x) ** 2 + y**2)
    force = _K * (_L0 - leg_length)
    return [vx, vy, force / _M * (x - foot_x) / leg_length,
            force / _M * y / leg_length - _G]


def _touchdown(t, s):
    return s[1] - _L0 * math.sin(_ALPHA0)


def _liftoff(t, s, foot_x):
    return math.sqrt((s[0] - foot_x) ** 2 + s[1] ** 2) - _L0


def _apex(t, s):
    return s[3]


def _fell(t, s, *foot_x):
    return s[1]


for _event, _direction in ((_touchdown, -1), (_liftoff, +1), (_apex, -1), (_fell, -1)):
    _event.terminal = True
    _event.direction = _direction


def slip_stride_solve_ivp(y0: float = APEX_START["y"], vx0: float = APEX_START["vx"]) -> dict:
    """One stride from the apex (0, y0, vx0, 0) with three solve_ivp calls.

    Returns ``apex_state`` (x, y, vx, vy), ``stride_time``, ``steps``
    (accepted steps of the three calls; solve_ivp keeps the event point in
    place of the end of the last step, so a call's steps are len(sol.t) - 1)
    and ``rhs_evaluations`` (the calls' nfev).  Raises RuntimeError if the
    body falls or a phase does not end in its event.
    """
    options = dict(method="DOP853", rtol=RTOL, atol=ATOL)
    state = np.array([0.0, y0, vx0, 0.0])
    t = 0.0
    steps = rhs_evaluations = 0

    def run_phase(flow, events, args=None):
        nonlocal state, t, steps, rhs_evaluations
        sol = solve_ivp(flow, (t, t + _PHASE_HORIZON), state, events=events,
                        args=args, **options)
        steps += len(sol.t) - 1
        rhs_evaluations += sol.nfev
        if sol.status != 1 or len(sol.t_events[0]) == 0:
            raise RuntimeError(f"stride failed in {flow.__name__}: {sol.message}, "
                               f"events {sol.t_events}")
        t = sol.t_events[0][0]
        state = sol.y_events[0][0]

    run_phase(_flight, [_touchdown, _fell])
    foot_x = state[0] + _L0 * math.cos(_ALPHA0)
    run_phase(_stance, [_liftoff, _fell], args=(foot_x,))
    run_phase(_flight, [_apex, _fell])
    return dict(apex_state=tuple(float(v) for v in state), stride_time=float(t),
                steps=steps, rhs_evaluations=rhs_evaluations)


def time_solve_ivp(reps: int = 200, repeats: int = 5) -> dict:
    """Time :func:`slip_stride_solve_ivp`: best of ``repeats`` runs of ``reps``
    strides (time.perf_counter), per stride.

    Returns a dict with ``us_per_stride``, ``apex_state`` (x, y, vx, vy),
    ``steps``, ``rhs_evaluations``, ``stride_time`` and ``repetitions``, the
    same keys as :func:`time_c` except ``rejected_steps`` (solve_ivp does not
    report it).
    """
    result = slip_stride_solve_ivp()  # also warms up imports and caches
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(reps):
            slip_stride_solve_ivp()
        best = min(best, time.perf_counter() - start)
    return dict(us_per_stride=best / reps * 1e6, repetitions=reps, **result)


if __name__ == "__main__":
    c = time_c()
    c_sign = time_c(crossing_rule=False)
    ivp = time_solve_ivp()
    for name, r in (("C DOP853", c), ("C, sign test", c_sign), ("solve_ivp DOP853", ivp)):
        print(f"{name:>17}: {r['us_per_stride']:10.2f} us/stride, {r['steps']} steps, "
              f"{r['rhs_evaluations']} f evals, apex y = {r['apex_state'][1]:.15f}, "
              f"vx = {r['apex_state'][2]:.15f}")
    dy = abs(c["apex_state"][1] - ivp["apex_state"][1])
    dvx = abs(c["apex_state"][2] - ivp["apex_state"][2])
    print(f"apex difference C - solve_ivp: |dy| = {dy:.2e}, |dvx| = {dvx:.2e}")
    print(f"solve_ivp / C: {ivp['us_per_stride'] / c['us_per_stride']:.0f}x")
