"""Source of the explicit Runge-Kutta steppers with their tableaus unrolled.

Loops over a Butcher tableau spend most of a step multiplying by its zeros
(DOP853 has 78 stage coefficients below the diagonal, many zero).  Writing
each stage's combination out with the nonzero coefficients as literals let
LLVM drop them: a DOP853 step of SLIP (step + dense output) went from 1.0 us
to 0.44 us here, and the stride from 12 to 11 us.  DOP853 also has versions
for small state dimensions with a constant loop bound (another 12% on the
stride).  The generated functions have the signatures the engine
(kernel.py) calls; codegen.engine_module appends this source to it.
"""
from __future__ import annotations

import numpy as np

from . import tableaus as tb


def _combo(coefs, rows) -> str:
    return tb.combination(coefs, rows, lambda j: f"k{j}[i]")


def _row_views(count: int) -> str:
    return "".join(f"    k{j} = W[R_K + {j}]\n" for j in range(count))


def _stages(first: int, last: int, nexpr: str = "N") -> str:
    out = []
    for s, c, a in tb.dop853_stages(first, last):
        out.append(
            f"    for i in range({nexpr}):\n        ys[i] = y[i] + h * ({_combo(a, range(s))})\n"
            f"    _rhs(cbs, var, mode, t + {c!r} * h, ys, p, n, n0, k{s}, W)\n"
        )
    return "".join(out)


# State dimensions with their own DOP853 step and dense output: a constant
# loop bound lets LLVM unroll and vectorise the stage sums (as a C compiler
# does for a fixed-size problem); other dimensions (and the variational
# runs) take the generic version.  Only 7 and 8: modes of up to
# specialised.MAX_SPECIALISED_DIM states run their own compiled stages on
# the default path, so the engine's copies for 2-6 served only the generic
# path (specialise=False, debug, the test suite), and each copy is a few
# seconds of every cold engine compile, in each entry point that links it
# (docs/design.md, "The first result": 10 of the 16 stepper functions, a
# quarter of the engine's cold compile).
SPECIALISED_DIMS = (7, 8)


def _dop853_functions(suffix: str, nexpr: str) -> str:
    B = tb.DOP853_B
    src = [
        "@njit(cache=True, _nrt=False)\n"
        f"def _step_dop853{suffix}(cbs, var, mode, t, y, f, h, p, n, n0, N, atol, rtol, W):\n",
        _row_views(13),
        "    ys = W[R_TMP2]\n    y_new = W[R_YNEW]\n    f_new = W[R_FNEW]\n",
        f"    for i in range({nexpr}):\n        k0[i] = f[i]\n",
        _stages(1, 12, nexpr),
        f"    for i in range({nexpr}):\n        y_new[i] = y[i] + h * ({_combo(B, range(12))})\n",
        "    _rhs(cbs, var, mode, t + h, y_new, p, n, n0, f_new, W)\n",
        f"    for i in range({nexpr}):\n        k12[i] = f_new[i]\n",
        f"    e5 = 0.0\n    e3 = 0.0\n    for i in range({nexpr}):\n"
        "        sc = atol + max(abs(y[i]), abs(y_new[i])) * rtol\n"
        f"        a5 = ({_combo(tb.DOP853_E5, range(13))}) / sc\n"
        f"        a3 = ({_combo(tb.DOP853_E3, range(13))}) / sc\n"
        "        e5 += a5 * a5\n        e3 += a3 * a3\n"
        "    if e5 == 0.0 and e3 == 0.0:\n        return 0.0\n"
        "    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * N)\n\n\n",
        "@njit(cache=True, _nrt=False)\n"
        f"def _dense_prepare_dop853{suffix}(cbs, var, mode, t, y, f, h, p, n, n0, N, W):\n",
        _row_views(16),
        "    ys = W[R_TMP2]\n    y_new = W[R_YNEW]\n    f_new = W[R_FNEW]\n",
        _stages(13, 16, nexpr),
        "".join(f"    d{r} = W[R_D + {r}]\n" for r in range(7)),
        f"    for i in range({nexpr}):\n        dy = y_new[i] - y[i]\n        d0[i] = dy\n"
        "        d1[i] = h * f[i] - dy\n        d2[i] = 2.0 * dy - h * (f_new[i] + f[i])\n",
        "".join(f"        d{3 + r}[i] = h * ({_combo(tb.DOP853_D[r], range(16))})\n" for r in range(4)),
        "\n\n",
    ]
    return "".join(src)


def _dispatcher(name: str, args: str, doc: str) -> str:
    lines = [f"@njit(cache=True, _nrt=False)\ndef {name}({args}):\n    \"\"\"{doc}\"\"\"\n"]
    for d in SPECIALISED_DIMS:
        lines.append(f"    if N == {d}:\n        return {name}_{d}({args})\n")
    lines.append(f"    return {name}_any({args})\n\n\n")
    return "".join(lines)


def dop853_source() -> str:
    parts = [_dop853_functions("_any", "N")]
    parts += [_dop853_functions(f"_{d}", str(d)) for d in SPECIALISED_DIMS]
    parts.append(_dispatcher(
        "_step_dop853", "cbs, var, mode, t, y, f, h, p, n, n0, N, atol, rtol, W",
        "One DOP853 step (as scipy's DOP853): writes y_new, f_new; returns\n"
        "    the error norm (scipy's combination of the 5th- and 3rd-order estimates)."))
    parts.append(_dispatcher(
        "_dense_prepare_dop853", "cbs, var, mode, t, y, f, h, p, n, n0, N, W",
        "The 3 extra stages and the 7 interpolant rows of scipy's DOP853."))
    return "".join(parts)


def dopri5_source() -> str:
    A, C, B, E, P = tb.DOPRI5_A, tb.DOPRI5_C, tb.DOPRI5_B, tb.DOPRI5_E, tb.DOPRI5_P
    A = np.vstack([A, np.zeros((1, A.shape[1]))])
    src = [
        "@njit(cache=True, _nrt=False)\n"
        "def _step_dopri5(cbs, var, mode, t, y, f, h, p, n, n0, N, atol, rtol, W):\n"
        '    """One Dormand-Prince 5(4) step (scipy\'s RK45) with its quartic dense\n'
        '    output rows h (K^T P)[:, k]; returns the RMS error norm."""\n',
        _row_views(7),
        "    ys = W[R_TMP2]\n    y_new = W[R_YNEW]\n    f_new = W[R_FNEW]\n",
        "    for i in range(N):\n        k0[i] = f[i]\n",
    ]
    for s in range(1, 6):
        combo = _combo(A[s, :s], range(s))
        src.append(
            f"    for i in range(N):\n        ys[i] = y[i] + h * ({combo})\n"
            f"    _rhs(cbs, var, mode, t + {float(C[s])!r} * h, ys, p, n, n0, k{s}, W)\n"
        )
    src += [
        f"    for i in range(N):\n        y_new[i] = y[i] + h * ({_combo(B, range(6))})\n",
        "    _rhs(cbs, var, mode, t + h, y_new, p, n, n0, f_new, W)\n",
        "    for i in range(N):\n        k6[i] = f_new[i]\n",
        "".join(f"    d{r} = W[R_D + {r}]\n" for r in range(4)),
        "    e = 0.0\n    for i in range(N):\n"
        "        sc = atol + max(abs(y[i]), abs(y_new[i])) * rtol\n"
        f"        r = h * ({_combo(E, range(7))}) / sc\n        e += r * r\n",
        "".join(f"        d{c}[i] = h * ({_combo(P[:, c], range(7))})\n" for c in range(4)),
        "    return math.sqrt(e / N)\n\n\n",
    ]
    return "".join(src)


def steppers_source() -> str:
    return (
        "# " + "-" * 70 + " generated by locomotor/engine/unrolled.py\n"
        + dop853_source() + dopri5_source()
    )
