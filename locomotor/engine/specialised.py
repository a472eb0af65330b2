"""Source of each model's own DOP853 step and threshold pre-scan, generated
into the model's module (:mod:`locomotor.engine.codegen`).

The engine's steppers (unrolled.py) reach the flow through a C callback, so
LLVM must assume that every flow call may write anywhere: each stage reloads
all earlier stages from memory.  Here the mode's flow and thresholds are
compiled into the stages themselves with the state dimension fixed, and
every stage value is a local variable that LLVM keeps in a register: a SLIP
stance step went from ~350 ns to ~230 ns, and the SLIP stride with
integrated flight ran 1.4-1.6x faster than on the generic path in
back-to-back runs (10.2 -> 6.3 us, 13.9 -> 9.8 us as the VM's speed
drifted).  Loops over the state with the stages in stack arrays compile
faster but gained almost nothing (9.6 us against 9.8 us).

The price is compile time, 2-4 s per mode the first time a model is used
(numba's front end is slow on long straight-line code), so only modes up to
MAX_SPECIALISED_DIM states get their own stages, and ``LOCOMOTOR_SPECIALISE=0``
in the environment generates none (the test suite does that, except for the
tests that compare both paths).  The arithmetic is the engine's, term for term (same
coefficients, same order, no contraction), so both paths give the same bits;
``SolverOptions(specialise=False)`` takes the generic path.

Generated per mode (``i`` its index):

``_step_mode{i}(t, h, W, p, atol, rtol)``
    one DOP853 step from W[R_Y], W[R_F]: y_new, f_new and the 13 stage rows
    into W, returns the error norm (engine: ``_step_dop853``);
``_dense_mode{i}(t, h, W, p)``
    DOP853's 3 extra stages and dense-output rows into W (engine:
    ``_dense_prepare_dop853``), the ``dense`` callback; loops over the
    state, not unrolled as the step is: it runs on a few steps a stride,
    and unrolled it was nearly twice the machine code (SLIP stance: 9.3 kB
    against 5.1 kB), which the stride paid for in instruction-cache misses;
``_dthreshold_mode{i}(k, tq, t, h, t_entry, W, p)``, ``_dsample_mode{i}(t, h, t_entry, W, p, n_samples)``
    threshold k at time tq on that dense output, and every threshold at
    the step's inner samples into the rows R_GS + j (engine:
    ``_threshold_at``, the dense re-sample of ``_sample_thresholds``), the
    ``dense_threshold`` and ``dense_sample`` callbacks: what the search of
    an event's step evaluates, one call each instead of a dense-output
    evaluation and a threshold callback;
``_scan_mode{i}(t, h, t_entry, W, p, n_samples, zero_start)``
    the thresholds at the sample points of the step on the cubic Hermite
    interpolant and their rates, into the rows R_GS + j and R_DS + j
    (engine: ``_sample_thresholds``), then the crossing rule on every
    sub-interval (``crossing.rule``, the one rule for every path) in the
    engine's order and loop (``_step_suspect``).  A turn towards zero is
    decided at once at the turn on the dense output, built on first need
    (``_turn_mode{i}``, ``crossing.turn_is_clear``).  Returns 0 if no
    sub-interval may hold a crossing, else 1, or 2 where the dense output is
    built already.  The rule is written once, in a loop over the
    sub-intervals and thresholds, not after each sample: LLVM inlines it
    at every call site, and six inlined copies (two thresholds, three
    places) made the SLIP stance scan 9.7 kB of machine code against 4.1 kB
    now, which the instruction cache felt: the SLIP stride ran 5-11 %
    faster with one (same bits);
``_cfscan_mode{i}(t, t_new, t_entry, W, p, n_samples, zero_start)``
    for a mode with a closed-form flow, the same on the closed form, at the
    times and states of the engine's own scan (turns: ``_cfturn_mode{i}``).
"""
from __future__ import annotations

import os

from . import layout as L
from . import tableaus as tb
from .crossing import CLEAR, SUSPECT, TURN

# Larger modes take the engine's generic stepper: the generated code grows
# with the dimension and so does numba's compile time (~0.8 s per state).
MAX_SPECIALISED_DIM = 6


# os.environ's own lookup runs four Python-level calls (encode, decode); the
# engine reads its two switches on every map and run it builds, so where
# CPython's POSIX environ keeps its bytes dict, read that (the same values:
# os.environ writes through to it).
_ENVIRON_BYTES = getattr(os.environ, "_data", None) if os.name == "posix" else None


def environ_value(name: str, default: str) -> str:
    """``os.environ.get(name, default)``, read without its per-call overhead."""
    if _ENVIRON_BYTES is None:
        return os.environ.get(name, default)
    raw = _ENVIRON_BYTES.get(name.encode())
    return default if raw is None else os.fsdecode(raw)


def enabled() -> bool:
    """False when ``LOCOMOTOR_SPECIALISE=0``: models then get no own stages."""
    return environ_value("LOCOMOTOR_SPECIALISE", "1").strip().lower() not in ("0", "false", "no", "off")


def _combo(coefs, rows, i) -> str:
    return tb.combination(coefs, rows, lambda j: f"_k{j}_{i}")


def _stages_views(signature: str, y_row: int) -> str:
    """The head of a function of DOP853 stages: its views of W (the step's
    start state from row ``y_row``)."""
    return ("@njit(cache=True, _nrt=False)\n"
            f"def {signature}:\n"
            f"    _y = _W[{y_row}]\n    _f = _W[{L.R_F}]\n    _ys = _W[{L.R_TMP2}]\n"
            f"    _y_new = _W[{L.R_YNEW}]\n    _f_new = _W[{L.R_FNEW}]\n")


def _stages_head(signature: str, y_row: int, n: int) -> list[str]:
    """The views, and the start state's components as locals (unrolled code)."""
    return [_stages_views(signature, y_row)] + [f"    _y{i} = _y[{i}]\n" for i in range(n)]


# Every local name of the generated code starts with "_": model functions,
# which the generated module calls by their own names, may not (codegen).
def step_source(index: int, flow: str, n: int) -> str:
    B = tb.DOP853_B
    out = _stages_head(f"_step_mode{index}(_t, _h, _W, _p, _atol, _rtol)", L.R_Y, n)
    out += [f"    _k0_{i} = _f[{i}]\n    _W[{L.R_K}, {i}] = _k0_{i}\n" for i in range(n)]
    for s, c, a in tb.dop853_stages(1, 12):
        out += [f"    _ys[{i}] = _y{i} + _h * ({_combo(a, range(s), i)})\n" for i in range(n)]
        out.append(f"    _k{s} = _W[{L.R_K + s}]\n    {flow}(_t + {c!r} * _h, _ys, _p, _k{s})\n")
        out += [f"    _k{s}_{i} = _k{s}[{i}]\n" for i in range(n)]
    out += [f"    _yn{i} = _y{i} + _h * ({_combo(B, range(12), i)})\n    _y_new[{i}] = _yn{i}\n"
            for i in range(n)]
    out.append(f"    {flow}(_t + _h, _y_new, _p, _f_new)\n")
    out += [f"    _k12_{i} = _f_new[{i}]\n    _W[{L.R_K + 12}, {i}] = _k12_{i}\n" for i in range(n)]
    out.append("    _e5 = 0.0\n    _e3 = 0.0\n")
    for i in range(n):
        out.append(
            f"    _sc = _atol + max(abs(_y{i}), abs(_yn{i})) * _rtol\n"
            f"    _a5 = ({_combo(tb.DOP853_E5, range(13), i)}) / _sc\n"
            f"    _a3 = ({_combo(tb.DOP853_E3, range(13), i)}) / _sc\n"
            "    _e5 += _a5 * _a5\n    _e3 += _a3 * _a3\n"
        )
    out.append(
        "    if _e5 == 0.0 and _e3 == 0.0:\n        return 0.0\n"
        f"    return abs(_h) * _e5 / math.sqrt((_e5 + 0.01 * _e3) * {n})\n\n\n"
    )
    return "".join(out)


def _scan_head(name: str, args: str, thresholds: list[str], step: str = "") -> str:
    """The views, the sample spacing, and each threshold's window of the
    last two samples, for the central differences: the value two samples
    back (``_gl``) and one back (``_gm``), starting from the step start's,
    row R_GS (``step``: code that sets ``_h``, where it is not an
    argument)."""
    out = [
        "@njit(cache=True, _nrt=False)\n"
        f"def {name}({args}):\n"
        f"    _y_new = _W[{L.R_YNEW}]\n    _xe = _W[{L.R_XE}]\n    _xs = _W[{L.R_XS}]\n"
        f"    _xr = _W[{L.R_XR}]\n{step}"
        "    _dt = _h / _n_samples\n    _span = 2.0 * _h / _n_samples\n    _rate_dt = RATE_STEP * _h\n"
    ]
    out += [f"    _gl{k} = _W[{L.R_GS}, {k}]\n    _gm{k} = _gl{k}\n" for k in range(len(thresholds))]
    return "".join(out)


def _sample(thresholds: list[str], state: str, pad: str) -> str:
    """Sample j: every threshold's value into row R_GS + j and, from j = 2
    on, the rate at sample j - 1 by central differences (as the engine's
    _interior_rates) into row R_DS + j - 1."""
    return "".join(
        f"{pad}_gn = float({name}({state}, _xe, _tau, _p))\n"
        f"{pad}_W[{L.R_GS} + _j, {k}] = _gn\n"
        f"{pad}if _j >= 2:\n"
        f"{pad}    _W[{L.R_DS} + _j - 1, {k}] = (_gn - _gl{k}) / _span\n"
        f"{pad}_gl{k} = _gm{k}\n"
        f"{pad}_gm{k} = _gn\n"
        for k, name in enumerate(thresholds))


def _scan_tail(index: int, thresholds: list[str], directions: list[int], closed_form: bool) -> str:
    """The rates at the step end (the engine's _rates_at: a forward
    difference along the flow from the state in _xr), then crossing.rule
    on every sub-interval in the engine's order (_step_suspect's loop,
    written once, so LLVM inlines the rule once).  A turn towards zero is
    decided at once by the threshold at the turn on the dense output,
    built on first need (_turn_mode), or on the closed form.  Returns 0 if
    no sub-interval may hold a crossing, else 1, or 2 where the dense
    output is built already."""
    out = [f"    _W[{L.R_DS} + _n_samples, {k}] = (float({name}(_xr, _xe, _tau, _p)) - _gm{k}) / _rate_dt\n"
           for k, name in enumerate(thresholds)]
    # the sub-interval's start time, only for a turn (off the hot path)
    start = "_t + _h * _i / _n_samples"
    if closed_form:
        turn = (f"                _verdict = _cfturn_mode{index}(_k, _ga, _da, _gb, _db, _dt, {start}, "
                "_t_entry, _W, _p)\n")
    else:
        turn = ("                if _dense == 0:\n"
                f"                    _dense_mode{index}(_t, _h, _W, _p)\n"
                "                    _dense = 1\n"
                f"                _verdict = _turn_mode{index}(_k, _ga, _da, _gb, _db, _dt, {start}, _t, _h, "
                "_t_entry, _W, _p)\n")
    out.append(
        f"    _directions = ({', '.join(map(str, directions))}{',' if len(directions) == 1 else ''})\n"
        "    _dense = 0\n"
        "    for _i in range(_n_samples):\n"
        f"        for _k in range({len(thresholds)}):\n"
        f"            _ga = _W[{L.R_GS} + _i, _k]\n            _da = _W[{L.R_DS} + _i, _k]\n"
        f"            _gb = _W[{L.R_GS} + _i + 1, _k]\n            _db = _W[{L.R_DS} + _i + 1, _k]\n"
        "            _verdict = _crossing_rule(_ga, _da, _gb, _db, _dt, _directions[_k], "
        "_zero_start != 0 and _i == 0)\n"
        f"            if _verdict == {TURN}:\n" + turn +
        f"            if _verdict != {CLEAR}:\n"
        "                return 2 if _dense != 0 else 1\n"
        "    return 0\n\n\n")
    return "".join(out)


def _hermite(target: str, theta: str, n: int, pad: str) -> str:
    out = [f"{pad}_t2 = {theta} * {theta}\n{pad}_t3 = _t2 * {theta}\n"
           f"{pad}_h00 = 2.0 * _t3 - 3.0 * _t2 + 1.0\n{pad}_h10 = (_t3 - 2.0 * _t2 + {theta}) * _h\n"
           f"{pad}_h01 = -2.0 * _t3 + 3.0 * _t2\n{pad}_h11 = (_t3 - _t2) * _h\n"]
    out += [f"{pad}{target}[{i}] = _h00 * _y{i} + _h10 * _f{i} + _h01 * _yn{i} + _h11 * _fn{i}\n"
            for i in range(n)]
    return "".join(out)


def scan_source(index: int, n: int, thresholds: list[str], directions: list[int]) -> str:
    """The thresholds at the step's samples on the cubic Hermite
    interpolant, their rates, and the crossing rule on every sub-interval,
    as the engine's _sample_thresholds and _step_suspect do them."""
    out = [
        _scan_head(f"_scan_mode{index}", "_t, _h, _t_entry, _W, _p, _n_samples, _zero_start", thresholds),
        f"    _y = _W[{L.R_XOLD}]\n    _f = _W[{L.R_F}]\n    _f_new = _W[{L.R_FNEW}]\n",
    ]
    out += [f"    _y{i} = _y[{i}]\n    _f{i} = _f[{i}]\n    _yn{i} = _y_new[{i}]\n    _fn{i} = _f_new[{i}]\n"
            for i in range(n)]
    out.append(
        "    _inv = 1.0 / _n_samples\n"
        "    for _j in range(1, _n_samples):\n"
        "        _th = _j * _inv\n        _tau = _t + _h * _th - _t_entry\n"
    )
    out.append(_hermite("_xs", "_th", n, "        "))
    out.append(_sample(thresholds, "_xs", "        "))
    out.append("    _j = _n_samples\n    _tau = _t + _h - _t_entry\n")
    out.append(_sample(thresholds, "_y_new", "    "))
    out += [f"    _xr[{i}] = _yn{i} + _rate_dt * _fn{i}\n" for i in range(n)]
    out.append("    _tau = _t + _h + _rate_dt - _t_entry\n")
    out.append(_scan_tail(index, thresholds, directions, False))
    return "".join(out)


def closed_form_scan_source(index: int, closed_form: str, thresholds: list[str], directions: list[int]) -> str:
    """For a mode with a closed-form flow: the same on the closed form, at
    the times of the engine's own scan (so the same values, which the
    engine then uses)."""
    return "".join([
        _scan_head(f"_cfscan_mode{index}", "_t, _t_new, _t_entry, _W, _p, _n_samples, _zero_start",
                   thresholds, step="    _h = _t_new - _t\n"),
        "    for _j in range(1, _n_samples):\n"
        "        _tau = _t + _h * _j / _n_samples - _t_entry\n"
        f"        {closed_form}(_tau, _xe, _p, _xs)\n",
        _sample(thresholds, "_xs", "        "),
        "    _j = _n_samples\n    _tau = _t_new - _t_entry\n",
        _sample(thresholds, "_y_new", "    "),
        f"    {closed_form}(_t_new + _rate_dt - _t_entry, _xe, _p, _xr)\n"
        "    _tau = _t_new + _rate_dt - _t_entry\n",
        _scan_tail(index, thresholds, directions, True),
    ])


def dense_source(index: int, flow: str, n: int) -> str:
    """DOP853's 3 extra stages and the 7 rows of its dense output, into W
    (engine: ``_dense_prepare_dop853``, the same arithmetic term for term),
    from the stages the model's own step left there; loops over the state
    (the module's notes say why)."""
    out = [_stages_views(f"_dense_mode{index}(_t, _h, _W, _p)", L.R_XOLD)]
    out += [f"    _k{j} = _W[{L.R_K + j}]\n" for j in range(16)]
    term = "_k{}[_i]".format
    for s, c, a in tb.dop853_stages(13, 16):
        out.append(f"    for _i in range({n}):\n"
                   f"        _ys[_i] = _y[_i] + _h * ({tb.combination(a, range(s), term)})\n"
                   f"    {flow}(_t + {c!r} * _h, _ys, _p, _k{s})\n")
    out.append(
        f"    for _i in range({n}):\n"
        f"        _dy = _y_new[_i] - _y[_i]\n        _W[{L.R_D}, _i] = _dy\n"
        f"        _W[{L.R_D + 1}, _i] = _h * _f[_i] - _dy\n"
        f"        _W[{L.R_D + 2}, _i] = 2.0 * _dy - _h * (_f_new[_i] + _f[_i])\n"
    )
    out += [f"        _W[{L.R_D + 3 + r}, _i] = _h * ({tb.combination(tb.DOP853_D[r], range(16), term)})\n"
            for r in range(4)]
    out.append("\n\n")
    return "".join(out)


def _by_threshold(thresholds: list[str], statement: str, pad: str = "    ") -> str:
    """``statement`` (with ``{g}``: threshold _k at (_x, _xe, _tau)) for the
    _k-th threshold, as an if/elif chain."""
    return "".join(f"{pad}{'if' if k == 0 else 'elif'} _k == {k}:\n"
                   f"{pad}    {statement.format(g=f'float({name}(_x, _xe, _tau, _p))')}\n"
                   for k, name in enumerate(thresholds))


def _turn_source(name: str, args: str, state: str, thresholds: list[str]) -> str:
    """The threshold at the turn of the cubic towards zero, on the state
    that ``state`` puts in _x, against crossing.turn_is_clear: CLEAR or
    SUSPECT (kernel: the same in _step_suspect)."""
    out = [
        "@njit(cache=True, _nrt=False)\n"
        f"def {name}({args}):\n"
        "    _s = _turn_toward_zero(_ga, _da, _gb, _db, _dt)\n"
        f"    if _s < 0.0:\n        return {SUSPECT}\n"
        f"    _tq = _ta + _s * _dt\n    _tau = _tq - _t_entry\n    _x = _W[{L.R_TMP}]\n    _xe = _W[{L.R_XE}]\n",
        state,
    ]
    out.append(_by_threshold(thresholds, "_g = {g}"))
    out.append(
        f"    else:\n        return {SUSPECT}\n"
        "    if _turn_is_clear(_g, _cubic(_ga, _da, _gb, _db, _dt, _s), _side(_ga, _gb)):\n"
        f"        return {CLEAR}\n    return {SUSPECT}\n\n\n"
    )
    return "".join(out)


def _dense_state(n: int, time: str, target: str, pad: str) -> str:
    """The state at ``time`` of the step [_t, _t + _h] on its DOP853 dense
    output into ``target``: the engine's _state_at and _dense_eval, term
    for term."""
    out = [f"{pad}_th = ({time} - _t) / _h\n{pad}_om = 1.0 - _th\n"]
    for i in range(n):
        out.append(f"{pad}_acc = _W[{L.R_D + 6}, {i}] * _th\n")
        for r, factor in zip((5, 4, 3, 2, 1, 0), ("_om", "_th", "_om", "_th", "_om", "_th")):
            out.append(f"{pad}_acc = (_acc + _W[{L.R_D + r}, {i}]) * {factor}\n")
        out.append(f"{pad}{target}[{i}] = _W[{L.R_XOLD}, {i}] + _acc\n")
    return "".join(out)


def turn_source(index: int, n: int, thresholds: list[str]) -> str:
    """A turn towards zero on the step's DOP853 dense output (built by
    _dense_mode; engine: _dense_eval)."""
    return _turn_source(f"_turn_mode{index}", "_k, _ga, _da, _gb, _db, _dt, _ta, _t, _h, _t_entry, _W, _p",
                        _dense_state(n, "_tq", "_x", "    "), thresholds)


def dense_threshold_source(index: int, n: int, thresholds: list[str]) -> str:
    """Threshold _k at time _tq of the step on its DOP853 dense output, the
    state there into W[R_XS] (engine: _threshold_at, what Brent's search
    and the turns of _crossings_in evaluate); and the thresholds at the
    step's inner samples j h / ns, j = 1 .. ns - 1, into the rows R_GS + j
    (engine: the dense re-sample of _sample_thresholds, whose step end is
    known)."""
    head = f"    _x = _W[{L.R_XS}]\n    _xe = _W[{L.R_XE}]\n"
    out = [
        "@njit(cache=True, _nrt=False)\n"
        f"def _dthreshold_mode{index}(_k, _tq, _t, _h, _t_entry, _W, _p):\n" + head,
        _dense_state(n, "_tq", "_x", "    "),
        "    _tau = _tq - _t_entry\n",
    ]
    out.append(_by_threshold(thresholds, "return {g}"))
    out.append("    return np.nan\n\n\n")
    out += [
        "@njit(cache=True, _nrt=False)\n"
        f"def _dsample_mode{index}(_t, _h, _t_entry, _W, _p, _n_samples):\n" + head,
        "    for _j in range(1, _n_samples):\n"
        "        _tb = _t + _h * _j / _n_samples\n",
        _dense_state(n, "_tb", "_x", "        "),
        "        _tau = _tb - _t_entry\n",
    ]
    out += [f"        _W[{L.R_GS} + _j, {k}] = float({name}(_x, _xe, _tau, _p))\n"
            for k, name in enumerate(thresholds)]
    out.append("\n\n")
    return "".join(out)


def closed_form_turn_source(index: int, closed_form: str, thresholds: list[str]) -> str:
    """A turn towards zero on the mode's closed form."""
    return _turn_source(f"_cfturn_mode{index}", "_k, _ga, _da, _gb, _db, _dt, _ta, _t_entry, _W, _p",
                        f"    {closed_form}(_tau, _xe, _p, _x)\n", thresholds)


def dispatch_chain(var: str, branches) -> list[str]:
    """The lines of an ``if var == v:`` / ``elif`` chain over ``branches``,
    (value, body lines) pairs, each body one level in; nested chains are
    bodies too.  Every dispatch of a generated module (over modes, events,
    sections) is written by this one function."""
    lines = []
    for j, (value, body) in enumerate(branches):
        lines.append(f"{'if' if j == 0 else 'elif'} {var} == {value}:")
        lines += ["    " + line for line in body]
    return lines


def callback_source(role: str, args: str, views: str, chain: list[str], fallback: list[str], fill: str = "") -> str:
    """One C callback (``model_<role>``) of a generated module: the carray
    ``views`` of its pointers, ``fill`` (the debug build's NaN fill), the
    dispatch ``chain``, then the ``fallback`` lines, reached when no branch
    returned."""
    body = "".join(f"    {line}\n" for line in chain + fallback)
    return f"@cfunc(SIG[{role!r}], cache=True)\ndef model_{role}({args}):\n" + views + fill + body + "\n\n"


def dispatch_source(specialised: list[int], closed_form: list[int]) -> str:
    """The callbacks over the specialised modes (the others: -1.0 / -1 /
    NaN / nothing; the engine only calls them for modes flagged in
    ``own_code``)."""
    views = f"    W = carray(Wp, ({L.W_ROWS}, ncols))\n    p = carray(pp, NP)\n"

    def callback(role, args, modes, call, fallback):
        chain = dispatch_chain("mode", [(i, [call.format(i=i)]) for i in modes])
        return callback_source(role, args, views, chain, [fallback])

    return "".join([
        callback("step", "mode, t, h, Wp, ncols, pp, atol, rtol", specialised,
                 "return _step_mode{i}(t, h, W, p, atol, rtol)", "return -1.0"),
        callback("scan", "mode, t, h, t_entry, Wp, ncols, pp, n_samples, zero_start", specialised,
                 "return _scan_mode{i}(t, h, t_entry, W, p, n_samples, zero_start)", "return -1"),
        callback("cfscan", "mode, t, t_new, t_entry, Wp, ncols, pp, n_samples, zero_start", closed_form,
                 "return _cfscan_mode{i}(t, t_new, t_entry, W, p, n_samples, zero_start)", "return -1"),
        callback("dense", "mode, t, h, Wp, ncols, pp", specialised, "_dense_mode{i}(t, h, W, p)", "return"),
        callback("dense_threshold", "mode, k, tq, t, h, t_entry, Wp, ncols, pp", specialised,
                 "return _dthreshold_mode{i}(k, tq, t, h, t_entry, W, p)", "return np.nan"),
        callback("dense_sample", "mode, t, h, t_entry, Wp, ncols, pp, n_samples", specialised,
                 "_dsample_mode{i}(t, h, t_entry, W, p, n_samples)", "return"),
    ])
