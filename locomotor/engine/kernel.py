"""The compiled engine: integrators, step-size controller, event locator,
hybrid executor and return-map loops.

Compiled once with ``cache=True`` and shared by every model.  This file is
not imported from the package: :func:`locomotor.engine.codegen.engine_module`
copies it into the cache folder under a name that hashes it together with
the modules it imports, because numba judges a cache stale by the caller's
file alone and would keep old code after an edit of a callee.

What crosses the boundary is named in :mod:`locomotor.engine.layout`: a
model reaches the engine as its ``ModelTables`` (callback addresses and mode
tables), options arrive as ``Options``, a run returns a ``RunResult``, and
the executor's resumable loop state lives in the slots ``S_*`` of the
workspace row ``W[R_S]``.  The crossing rule is
:mod:`locomotor.engine.crossing`, statuses are
:mod:`locomotor.engine.status`; the Python layer reaches all of this only
through :class:`locomotor.engine.Engine`.

The layers, top to bottom:

* the right-hand side (a mode's flow, or with ``var`` the variational
  equations too) and the one finite-difference stencil for derivatives of
  model functions;
* steppers (RK4 here, DOP853 and Dormand-Prince 5(4) generated from their
  tableaus by unrolled.py and appended to this file) and the step-size
  controller;
* events: threshold samples on an interpolant, the crossing search within
  a sub-interval, Brent's method on the dense output;
* the executor: ``_run_start``, then ``_run_core``'s loop of
  ``_enter_mode`` / ``_advance`` / ``_scan_step`` / ``_take_event``;
* entry points called from Python: runs, return-map batches and iterates.

Model functions are reached through C callbacks by address (the binding
that keeps this module and every model in numba's cache and lets a new
model compile in about a second; docs/performance-log.md has the measurements).
"""
import math

import numpy as np
from numba import njit

from locomotor.engine.callbacks import (
    call_cfscan, call_closed_form, call_closed_form_step, call_dense, call_dense_sample, call_dense_threshold,
    call_flow, call_lift, call_reduce, call_reset, call_scan, call_step, call_threshold, call_when,
)
from locomotor.engine.crossing import (
    CLEAR, RATE_STEP, SUSPECT, critical_points, crosses, cubic, curvature, may_hide_crossings, rule, side,
    turn_is_clear, turn_toward_zero, zero_start_fires,
)
from locomotor.engine.layout import (
    CB_CFSCAN, CB_CLOSED_FORM, CB_CLOSED_FORM_STEP, CB_DENSE, CB_DENSE_SAMPLE, CB_DENSE_THRESHOLD, CB_FLOW,
    CB_LIFT, CB_REDUCE, CB_RESET, CB_SCAN, CB_STEP, CB_THRESHOLD, CB_WHEN, CORE_BUDGET, CORE_NEED_ROOM,
    CORE_STOPPED, FOPT_ATOL, FOPT_H, FOPT_RTOL, FOPT_T_MAX, FOPT_ZENO_DWELL, IOPT_EVENT_BUDGET,
    IOPT_EVENT_SAMPLES, IOPT_MAX_EVENTS, IOPT_MAX_STEPS, IOPT_METHOD, IOPT_RECORD_EVENTS,
    IOPT_RECORD_EVERY, IOPT_SPECIALISE, IOPT_STEP_BUDGET, IOPT_ZENO_COUNT, METHOD_DOP853, N_FOPTS,
    METHOD_DOPRI5, METHOD_ERROR_ORDER, METHOD_RK4, N_SLOTS, R_AUX, R_AUX2, R_CK, R_CT, R_D,
    R_DS, R_E, R_F, R_FNEW, R_GS, R_K, R_M, R_S, R_TMP, R_TMP2, R_XE, R_XOLD, R_XR, R_XS, R_Y,
    R_YNEW, S_CLOSED_FORM, S_ENTERED, S_EVENTS_FIRED, S_FIRST_STEP, S_H, S_HITS, S_MODE, S_N,
    S_CORE_CODE, S_N0, S_N_AUG, S_N_EV, S_N_EVENTS, S_N_REC, S_SECTION_STOP, S_SINCE_RECORD, S_STATUS,
    S_STEPS, S_T, S_TERM_EVENT, S_T_ENTRY, S_ZENO_RUN, TARGET_OBSERVER, TARGET_TERMINAL,
    W_ROWS, ModelTables, Options, Records, RunResult,
)
from locomotor.engine.status import (
    MAX_EVENTS, MAX_STEPS, NONFINITE, RUNNING, SECTION, STEP_TOO_SMALL, TERMINAL, TIME, ZENO,
)
# the DOP853 and Dormand-Prince tableaus reach this module as literals, in
# the steppers unrolled.py appends (_step_dop853, _dense_prepare_dop853,
# _step_dopri5); RK4 loops over its tableau
from locomotor.engine.tableaus import RK4_A, RK4_B, RK4_C

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0

# where threshold samples come from
SOURCE_HERMITE = 0    # the cubic Hermite interpolant of (y, f, y_new, f_new)
SOURCE_DENSE = 1      # the method's own dense output
SOURCE_CLOSED_FORM = 2

# Derivatives of compiled model functions (Df for the variational equations,
# threshold gradients and transition-map Jacobians for the saltation) use the
# fourth-order central stencil [8 (f(+d) - f(-d)) - (f(+2d) - f(-2d))] / 12d
# with d = 1e-5 relative: truncation (~d^4) is negligible and round-off
# (~eps/d) ~3e-11, where a second-order stencil cannot go below ~1e-10.  A
# wider stencil would be more accurate on smooth functions but straddles the
# kinks of piecewise laws (the RHex clock's regions) near an event.
FD_REL = 1e-5

STENCIL_OFFSET = np.array([1.0, -1.0, 2.0, -2.0])
STENCIL_WEIGHT = np.array([8.0, -8.0, -1.0, 1.0]) / 12.0

# what a stencil differentiates
FD_FLOW = 0
FD_RESET = 1
WRT_X = 0
WRT_X_ENTRY = 1
WRT_TAU = 2

# Functions that allocate nothing are compiled with _nrt=False: every array
# view made in a non-inlined function costs an atomic incref and decref, and
# those were half of the time of a SLIP stride.  For the same reason
# _run_core makes its row views once, outside its loop.


@njit(cache=True)
def named_tables(tables):
    """The ModelTables of the plain tuple Python passes: numba's dispatcher
    types a plain tuple on its fast path and a NamedTuple on its slow one
    (3 us a call), so the name is put on inside compiled code."""
    return ModelTables(tables[0], tables[1], tables[2], tables[3], tables[4], tables[5], tables[6],
                       tables[7], tables[8], tables[9])


@njit(cache=True)
def workspace_shape(T, var):
    T = named_tables(T)
    ntot = T.nmax + T.nmax * T.nmax if var else T.nmax
    return W_ROWS + 2 * T.nmax, max(ntot, 3 * T.maxev + 1, N_SLOTS)


@njit(cache=True)
def options(fopts, iopts):
    """The named options of the two arrays Python passes (layout.py)."""
    return Options(iopts[IOPT_METHOD], fopts[FOPT_RTOL], fopts[FOPT_ATOL], fopts[FOPT_H],
                   fopts[FOPT_ZENO_DWELL], fopts[FOPT_T_MAX], iopts[IOPT_MAX_STEPS],
                   iopts[IOPT_MAX_EVENTS], iopts[IOPT_EVENT_SAMPLES], iopts[IOPT_ZENO_COUNT],
                   iopts[IOPT_SPECIALISE] != 0, iopts[IOPT_STEP_BUDGET], iopts[IOPT_RECORD_EVERY],
                   iopts[IOPT_EVENT_BUDGET], iopts[IOPT_RECORD_EVENTS], fopts[N_FOPTS:])


@njit(cache=True, _nrt=False, inline="always")
def _all_finite(v, n):
    for i in range(n):
        if not math.isfinite(v[i]):
            return False
    return True


# ---------------------------------------------------------------- derivatives
@njit(cache=True, _nrt=False)
def _fd_step(v):
    return FD_REL * max(1.0, abs(v))


@njit(cache=True, _nrt=False)
def _fd_jacobian(cbs, what, mode, k, t, x, p, n, n_out, W, base, scratch):
    """d(out)/dx of the flow (``what`` = FD_FLOW) or of event k's transition
    map (FD_RESET) by the stencil: column j < n into rows base .. base +
    n_out of W; the function's output goes through row ``scratch``."""
    xp = W[R_AUX]
    out = W[scratch]
    for j in range(n):
        for i in range(n):
            xp[i] = x[i]
        for i in range(n_out):
            W[base + i, j] = 0.0
        d = _fd_step(x[j])
        for q in range(4):
            xp[j] = x[j] + STENCIL_OFFSET[q] * d
            if what == FD_FLOW:
                call_flow(cbs[CB_FLOW], mode, t, xp, p, out)
            else:
                call_reset(cbs[CB_RESET], mode, k, xp, p, out)
            for i in range(n_out):
                W[base + i, j] += STENCIL_WEIGHT[q] * out[i]
        for i in range(n_out):
            W[base + i, j] /= d


@njit(cache=True, _nrt=False)
def _fd_threshold(cbs, mode, k, x, xe, tau, p, wrt, j, xp):
    """dh/dx_j, dh/dxe_j or dh/dtau (``wrt``) of event k's threshold by the
    stencil; xp is scratch holding a copy of the vector differentiated."""
    if wrt == WRT_TAU:
        v = tau
    elif wrt == WRT_X:
        v = x[j]
    else:
        v = xe[j]
    d = _fd_step(v)
    acc = 0.0
    for q in range(4):
        vq = v + STENCIL_OFFSET[q] * d
        if wrt == WRT_TAU:
            g = call_threshold(cbs[CB_THRESHOLD], mode, k, x, xe, vq, p)
        elif wrt == WRT_X:
            xp[j] = vq
            g = call_threshold(cbs[CB_THRESHOLD], mode, k, xp, xe, tau, p)
        else:
            xp[j] = vq
            g = call_threshold(cbs[CB_THRESHOLD], mode, k, x, xp, tau, p)
        acc += STENCIL_WEIGHT[q] * g
    if wrt != WRT_TAU:
        xp[j] = v
    return acc / d


# ---------------------------------------------------------------- right-hand side
@njit(cache=True, _nrt=False)
def _rhs(cbs, var, mode, t, y, p, n, n0, dy, W):
    """Flow of ``mode`` (with ``var``, the variational equations too)."""
    if var:
        _rhs_variational(cbs, mode, t, y, p, n, n0, dy, W)
    else:
        call_flow(cbs[CB_FLOW], mode, t, y, p, dy)


@njit(cache=True, _nrt=False)
def _rhs_variational(cbs, mode, t, y, p, n, n0, dy, W):
    """Flow of ``mode`` and Phi' = Df(x) Phi (Phi is n x n0, row-major
    after the n states), Df by the stencil into the W rows after W_ROWS."""
    call_flow(cbs[CB_FLOW], mode, t, y, p, dy)
    jrow = W_ROWS
    _fd_jacobian(cbs, FD_FLOW, mode, 0, t, y, p, n, n, W, jrow, R_AUX2)
    for i in range(n):
        for c in range(n0):
            acc = 0.0
            for j in range(n):
                acc += W[jrow + i, j] * y[n + j * n0 + c]
            dy[n + i * n0 + c] = acc


# ---------------------------------------------------------------- steppers
# _step_dop853, _dense_prepare_dop853 and _step_dopri5 are generated with their
# tableaus unrolled (locomotor/engine/unrolled.py) and appended to this file.


@njit(cache=True, _nrt=False)
def _step_rk4(cbs, var, mode, t, y, f, h, p, n, n0, N, W):
    K = W[R_K:R_K + 4]
    ys = W[R_TMP2]
    for i in range(N):
        K[0, i] = f[i]
    for s in range(1, 4):
        for i in range(N):
            acc = 0.0
            for j in range(s):
                acc += RK4_A[s, j] * K[j, i]
            ys[i] = y[i] + h * acc
        _rhs(cbs, var, mode, t + RK4_C[s] * h, ys, p, n, n0, K[s], W)
    y_new = W[R_YNEW]
    for i in range(N):
        acc = 0.0
        for j in range(4):
            acc += RK4_B[j] * K[j, i]
        y_new[i] = y[i] + h * acc
    f_new = W[R_FNEW]
    _rhs(cbs, var, mode, t + h, y_new, p, n, n0, f_new, W)
    # cubic Hermite dense output: what SimSect refines its events on
    D = W[R_D:R_D + 7]
    for i in range(N):
        D[0, i] = h * f[i]
        D[1, i] = y_new[i]
        D[2, i] = h * f_new[i]


@njit(cache=True, _nrt=False)
def _dense_eval(method, theta, y_old, N, W, out):
    D = W[R_D:R_D + 7]
    if method == METHOD_DOP853:
        # scipy's Dop853DenseOutput: alternating factors theta, 1 - theta
        om = 1.0 - theta
        for i in range(N):
            acc = D[6, i] * theta
            acc = (acc + D[5, i]) * om
            acc = (acc + D[4, i]) * theta
            acc = (acc + D[3, i]) * om
            acc = (acc + D[2, i]) * theta
            acc = (acc + D[1, i]) * om
            acc = (acc + D[0, i]) * theta
            out[i] = y_old[i] + acc
    elif method == METHOD_DOPRI5:
        for i in range(N):
            acc = 0.0
            for k in range(3, -1, -1):
                acc = (acc + D[k, i]) * theta
            out[i] = y_old[i] + acc
    else:
        t2 = theta * theta
        t3 = t2 * theta
        h00 = 2.0 * t3 - 3.0 * t2 + 1.0
        h10 = t3 - 2.0 * t2 + theta
        h01 = -2.0 * t3 + 3.0 * t2
        h11 = t3 - t2
        for i in range(N):
            out[i] = h00 * y_old[i] + h10 * D[0, i] + h01 * D[1, i] + h11 * D[2, i]


@njit(cache=True, _nrt=False)
def _hermite_eval(theta, h, y, f, y_new, f_new, N, out):
    """The cubic Hermite interpolant of (y, f, y_new, f_new) at theta: no
    extra stages, what the cheap look at a step samples."""
    t2 = theta * theta
    t3 = t2 * theta
    h00 = 2.0 * t3 - 3.0 * t2 + 1.0
    h10 = (t3 - 2.0 * t2 + theta) * h
    h01 = -2.0 * t3 + 3.0 * t2
    h11 = (t3 - t2) * h
    for i in range(N):
        out[i] = h00 * y[i] + h10 * f[i] + h01 * y_new[i] + h11 * f_new[i]


# ---------------------------------------------------------------- step control
@njit(cache=True, _nrt=False)
def _root_order(x, order):
    """x ** (1 / (order + 1)); for DOP853 (order 7) as three square roots,
    which are exact to rounding each and cost a third of libm's pow (pow
    was 8% of a SLIP stride)."""
    if order == 7:
        return math.sqrt(math.sqrt(math.sqrt(x)))
    return x ** (1.0 / (order + 1.0))


@njit(cache=True, _nrt=False)
def control_step(err, h_abs, order, rejected):
    """Step-size controller (scipy's rules, factor SAFETY err^(-1/(order+1))):
    returns (accept, new |h|)."""
    if err < 1.0:
        if err == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY / _root_order(err, order))
        if rejected:
            factor = min(1.0, factor)
        return True, h_abs * factor
    if not math.isfinite(err):
        return False, h_abs * MIN_FACTOR
    return False, h_abs * max(MIN_FACTOR, SAFETY / _root_order(err, order))


@njit(cache=True, _nrt=False)
def initial_step(cbs, var, mode, t, y, f, p, n, n0, N, order, rtol, atol, interval, W):
    """Hairer, Norsett & Wanner II.4, as scipy's select_initial_step."""
    d0 = 0.0
    d1 = 0.0
    for i in range(N):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0 = math.sqrt(d0 / N)
    d1 = math.sqrt(d1 / N)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = W[R_TMP]
    for i in range(N):
        y1[i] = y[i] + h0 * f[i]
    # f(y1) lands in a row that _rhs does not use as scratch
    _rhs(cbs, var, mode, t + h0, y1, p, n, n0, W[R_XS], W)
    d2 = 0.0
    for i in range(N):
        sc = atol + abs(y[i]) * rtol
        d2 += ((W[R_XS, i] - f[i]) / sc) ** 2
    d2 = math.sqrt(d2 / N) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = _root_order(0.01 / max(d1, d2), order)
    return min(100.0 * h0, h1, interval)


# ---------------------------------------------------------------- events
@njit(cache=True, _nrt=False)
def _state_at(cbs, cf, method, mode, t, t0, h, t_entry, y_old, xe, p, N, W, out):
    if cf:
        call_closed_form(cbs[CB_CLOSED_FORM], mode, t - t_entry, xe, p, out)
    else:
        _dense_eval(method, (t - t0) / h, y_old, N, W, out)


@njit(cache=True, _nrt=False)
def _threshold_at(cbs, cf, own, method, mode, k, tq, t0, h, t_entry, y_old, xe, p, N, W):
    """Threshold k at time tq of the step, on its dense output or closed
    form (state in W[R_XS]).  ``own``: the step's dense output is the
    model's own, and its dense_threshold callback evaluates state and
    threshold in one call, the same arithmetic."""
    if own:
        return call_dense_threshold(cbs[CB_DENSE_THRESHOLD], mode, k, tq, t0, h, t_entry, W, W.shape[1], p)
    xs = W[R_XS]
    _state_at(cbs, cf, method, mode, tq, t0, h, t_entry, y_old, xe, p, N, W, xs)
    return call_threshold(cbs[CB_THRESHOLD], mode, k, xs, xe, tq - t_entry, p)


@njit(cache=True, _nrt=False, inline="always")
def _sample_thresholds(cbs, source, method, mode, ne, ns, t, h, t_new, t_entry, p, N, W, ends_known):
    """Every threshold at the step's samples j = 1 .. ns into rows R_GS + j
    (row R_GS holds them at the step start already), then their time
    derivatives (_step_rates).  The samples are where the engine's scan has
    always looked: j h / ns on the dense output or closed form, j (1 / ns)
    on the Hermite interpolant; the last one is the step end, y_new.
    ``ends_known``: the step's cheap look has put the values and rates at
    its end in place already (they are the same on every source: y_new and
    the flow there), so the dense re-sample of a suspect step skips them:
    2 ne threshold calls of each event's step."""
    y_old = W[R_XOLD]
    f_old = W[R_F]
    y_new = W[R_YNEW]
    f_new = W[R_FNEW]
    xe = W[R_XE]
    xs = W[R_XS]
    cb = cbs[CB_THRESHOLD]
    inv = 1.0 / ns
    for j in range(1, ns if ends_known else ns + 1):
        if j == ns:
            tb = t_new
            for i in range(N):
                xs[i] = y_new[i]
        elif source == SOURCE_HERMITE:
            theta = j * inv
            tb = t + h * theta
            _hermite_eval(theta, h, y_old, f_old, y_new, f_new, N, xs)
        else:
            tb = t + h * j / ns
            _state_at(cbs, source == SOURCE_CLOSED_FORM, method, mode, tb, t, h, t_entry, y_old, xe,
                      p, N, W, xs)
        for k in range(ne):
            W[R_GS + j, k] = call_threshold(cb, mode, k, xs, xe, tb - t_entry, p)
    if ends_known:
        _interior_rates(ne, ns, h, W)
    else:
        _step_rates(cbs, source == SOURCE_CLOSED_FORM, mode, ne, ns, t_new, h, t_entry, p, N, W)


@njit(cache=True, _nrt=False, inline="always")
def _rates_at(cbs, cf, mode, ne, row, t, x, f, h, t_entry, p, N, W):
    """d/dt of every threshold at (t, x), sample ``row``: a forward
    difference over RATE_STEP h along the flow f (or the closed form), into
    row R_DS + row."""
    xr = W[R_XR]
    xe = W[R_XE]
    rate_dt = RATE_STEP * h
    if cf:
        call_closed_form(cbs[CB_CLOSED_FORM], mode, t + rate_dt - t_entry, xe, p, xr)
    else:
        for i in range(N):
            xr[i] = x[i] + rate_dt * f[i]
    for k in range(ne):
        g = call_threshold(cbs[CB_THRESHOLD], mode, k, xr, xe, t + rate_dt - t_entry, p)
        W[R_DS + row, k] = (g - W[R_GS + row, k]) / rate_dt


@njit(cache=True, _nrt=False, inline="always")
def _interior_rates(ne, ns, h, W):
    span = 2.0 * h / ns
    for j in range(1, ns):
        for k in range(ne):
            W[R_DS + j, k] = (W[R_GS + j + 1, k] - W[R_GS + j - 1, k]) / span


@njit(cache=True, _nrt=False, inline="always")
def _step_rates(cbs, cf, mode, ne, ns, t_new, h, t_entry, p, N, W):
    """The thresholds' rates at the samples of a step whose values are in
    place: at its end from the flow there (the one extra threshold call a
    step costs), inside by central differences of the neighbouring samples
    (exact for a threshold quadratic in time); the start's are the previous
    step's end's (or the mode entry's)."""
    _rates_at(cbs, cf, mode, ne, ns, t_new, W[R_YNEW], W[R_FNEW], h, t_entry, p, N, W)
    _interior_rates(ne, ns, h, W)


@njit(cache=True, _nrt=False, inline="always")
def _prepare_dense(T, var, mode, t, h, p, n, n0, N, opts, W):
    """DOP853's dense output for the step [t, t + h]: the model's own (its
    stages left in W by its own step) or the engine's."""
    if opts.specialise and not var and T.own_code[mode] != 0:
        call_dense(T.callbacks[CB_DENSE], mode, t, h, W, W.shape[1], p)
    else:
        # generated by unrolled.dop853_source, appended to this file (codegen.engine_module)
        _dense_prepare_dop853(T.callbacks, var, mode, t, W[R_XOLD], W[R_F], h, p, n, n0, N, W)  # noqa: F821


@njit(cache=True, _nrt=False, inline="always")
def _step_suspect(T, var, cf, method, mode, ne, ns, t, h, t_entry, zero_start, p, n, n0, N, opts, W):
    """(whether some sub-interval of the step may hold a crossing, whether
    the dense output is built): crossing.rule on every sub-interval, and a
    turn of the cubic towards zero decided at once by the threshold at the
    turn on the dense output (built on first need) or closed form
    (crossing.turn_is_clear).  The models' own scans do the same
    (specialised.py)."""
    dt = h / ns
    dense = False
    for j in range(1, ns + 1):
        for k in range(ne):
            ga = W[R_GS + j - 1, k]
            da = W[R_DS + j - 1, k]
            gb = W[R_GS + j, k]
            db = W[R_DS + j, k]
            verdict = rule(ga, da, gb, db, dt, T.ev_direction[mode, k], zero_start and j == 1)
            if verdict == CLEAR:
                continue
            if verdict == SUSPECT:
                return True, dense
            s = turn_toward_zero(ga, da, gb, db, dt)
            if s < 0.0:
                return True, dense
            if not cf and not dense:
                _prepare_dense(T, var, mode, t, h, p, n, n0, N, opts, W)
                dense = True
            tq = t + h * (j - 1) / ns + s * dt
            g = _threshold_at(T.callbacks, cf, False, method, mode, k, tq, t, h, t_entry, W[R_XOLD], W[R_XE],
                              p, N, W)
            if not turn_is_clear(g, cubic(ga, da, gb, db, dt, s), side(ga, gb)):
                return True, dense
    return False, dense


@njit(cache=True, _nrt=False)
def _locate(cbs, cf, own, method, mode, k, ta, tb, ga, gb, t0, h, t_entry, y_old, xe, p, N, W):
    """Brent's method (scipy's brentq) for the threshold along the step
    (``own``: as _threshold_at)."""
    xtol = 1e-12 * (1.0 + abs(ta)) * 0.5
    rtol = 4.0 * 2.220446049250313e-16
    xpre = ta
    xcur = tb
    fpre = ga
    fcur = gb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    delta = 0.0
    if fcur == 0.0:
        return xcur
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            break
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        elif sbis > 0.0:
            xcur += delta
        else:
            xcur -= delta
        fcur = _threshold_at(cbs, cf, own, method, mode, k, xcur, t0, h, t_entry, y_old, xe, p, N, W)
    # of the two bracket ends within tolerance, take the one past the
    # crossing, so that the state handed to the transition map is past the
    # threshold
    if fcur != 0.0 and (fcur < 0.0) != (gb < 0.0) and abs(xblk - xcur) <= 4.0 * delta:
        return xblk
    return xcur


@njit(cache=True, _nrt=False)
def _refine_turn(cbs, cf, own, method, mode, k, a, b, sign, t0, h, t_entry, y_old, xe, p, N, W):
    """The threshold's extremum towards zero in (a, b) (sign: +1 where it is
    positive, -1 where negative), by golden-section search on the dense
    output; stops as soon as the threshold reaches zero or beyond.
    Returns (t, h(t))."""
    inv_phi = 0.6180339887498949
    c = b - inv_phi * (b - a)
    d = a + inv_phi * (b - a)
    fc = sign * _threshold_at(cbs, cf, own, method, mode, k, c, t0, h, t_entry, y_old, xe, p, N, W)
    fd = sign * _threshold_at(cbs, cf, own, method, mode, k, d, t0, h, t_entry, y_old, xe, p, N, W)
    for _ in range(200):
        if fc <= 0.0:
            return c, sign * fc
        if fd <= 0.0:
            return d, sign * fd
        if b - a <= 1e-13 * (1.0 + abs(a)):
            break
        if fc < fd:
            b = d
            d = c
            fd = fc
            c = b - inv_phi * (b - a)
            fc = sign * _threshold_at(cbs, cf, own, method, mode, k, c, t0, h, t_entry, y_old, xe, p, N, W)
        else:
            a = c
            c = d
            fc = fd
            d = a + inv_phi * (b - a)
            fd = sign * _threshold_at(cbs, cf, own, method, mode, k, d, t0, h, t_entry, y_old, xe, p, N, W)
    if fc < fd:
        return c, sign * fc
    return d, sign * fd


@njit(cache=True, _nrt=False)
def _add_candidate(T, cf, method, mode, k, tk, t0, h, t_entry, y_old, xe, p, N, W, nc):
    """Keep the crossing of event k at tk unless its condition rejects it;
    candidates stay sorted by time, ties in declaration order."""
    cbs = T.callbacks
    if T.ev_has_when[mode, k]:
        xs = W[R_XS]
        _state_at(cbs, cf, method, mode, tk, t0, h, t_entry, y_old, xe, p, N, W, xs)
        if not call_when(cbs[CB_WHEN], mode, k, xs, xe, tk - t_entry, p):
            return nc
    cand_t = W[R_CT]
    cand_k = W[R_CK]
    pos = nc
    while pos > 0 and cand_t[pos - 1] > tk:
        cand_t[pos] = cand_t[pos - 1]
        cand_k[pos] = cand_k[pos - 1]
        pos -= 1
    cand_t[pos] = tk
    cand_k[pos] = k
    return nc + 1


@njit(cache=True, _nrt=False)
def _crossings_in(T, cf, own, method, mode, ne, j, ta, tb, t0, h, t_entry, zero_start, p, N, W):
    """The crossings of every threshold in the sub-interval (ta, tb], the
    j-th of the step, into the candidate rows; returns their count.

    Where the cubic model of a threshold (crossing.py) turns inside the
    sub-interval, the turn is examined on the dense output, refined to the
    true extremum if it turns towards zero, and each monotone piece is
    searched on its own: a crossing between two samples is not missed, and
    of two crossings in one sub-interval both are found, in order."""
    cbs = T.callbacks
    y_old = W[R_XOLD]
    xe = W[R_XE]
    nc = 0
    dt = tb - ta
    for k in range(ne):
        direction = T.ev_direction[mode, k]
        ga = W[R_GS + j - 1, k]
        da = W[R_DS + j - 1, k]
        gb = W[R_GS + j, k]
        db = W[R_DS + j, k]
        if zero_start and j == 1 and zero_start_fires(ga, da, gb, dt, direction):
            nc = _add_candidate(T, cf, method, mode, k, ta, t0, h, t_entry, y_old, xe, p, N, W, nc)
            continue
        if not may_hide_crossings(ga, da, gb, db, dt):
            if crosses(ga, gb, direction):
                tk = _locate(cbs, cf, own, method, mode, k, ta, tb, ga, gb, t0, h, t_entry, y_old, xe, p, N, W)
                nc = _add_candidate(T, cf, method, mode, k, tk, t0, h, t_entry, y_old, xe, p, N, W, nc)
            continue
        # the pieces between the turns, each monotone in the cubic model
        n_turns, s1, s2 = critical_points(ga, da, gb, db, dt)
        tl = ta
        gl = ga
        for c in range(n_turns + 1):
            if c < n_turns:
                s = s1 if c == 0 else s2
                tr = ta + s * dt
                gr = _threshold_at(cbs, cf, own, method, mode, k, tr, t0, h, t_entry, y_old, xe, p, N, W)
                sign = 1.0 if gr > 0.0 else -1.0
                if (gr != 0.0 and sign * curvature(ga, da, gb, db, dt, s) > 0.0 and not crosses(gl, gr, 0)
                        and not turn_is_clear(gr, cubic(ga, da, gb, db, dt, s), sign)):
                    # a turn towards zero that the dense output does not
                    # show beyond it, by less than the cubic's own error
                    # there: the true extremum may be
                    t_next = ta + s2 * dt if c == 0 and n_turns == 2 else tb
                    tm, gm = _refine_turn(cbs, cf, own, method, mode, k, tl, t_next, sign, t0, h, t_entry,
                                          y_old, xe, p, N, W)
                    if sign * gm < sign * gr:
                        tr = tm
                        gr = gm
            else:
                tr = tb
                gr = gb
            if crosses(gl, gr, direction):
                tk = _locate(cbs, cf, own, method, mode, k, tl, tr, gl, gr, t0, h, t_entry, y_old, xe, p, N, W)
                nc = _add_candidate(T, cf, method, mode, k, tk, t0, h, t_entry, y_old, xe, p, N, W, nc)
            tl = tr
            gl = gr
    return nc


# ---------------------------------------------------------------- saltation
@njit(cache=True, _nrt=False)
def _saltation(cbs, mode, k, target, t_star, t_entry, n, n0, p, W, E, out_m):
    """Variational update at an event (AKH-factored's transition maps with
    the event-time shift).  On entry W[R_XS] holds the augmented state
    (x-, Phi) at t*, W[R_XE] the augmented entry state (x_e, Phi_e) and E the
    sensitivity of the entry time.  Writes M = Phi + f- dt, the perturbed
    state at its own event time (n x n0), into out_m, and the event-time
    sensitivity dt (n0) into W[R_TMP2]."""
    xs = W[R_XS]
    xe = W[R_XE]
    xp = W[R_AUX]
    tau = t_star - t_entry
    fm = W[R_TMP]
    call_flow(cbs[CB_FLOW], mode, t_star, xs, p, fm)
    # threshold gradients by the stencil
    hx = W[R_FNEW]
    he = W[R_F]
    for i in range(n):
        xp[i] = xs[i]
    for j in range(n):
        hx[j] = _fd_threshold(cbs, mode, k, xp, xe, tau, p, WRT_X, j, xp)
    for i in range(n):
        xp[i] = xe[i]
    for j in range(n):
        he[j] = _fd_threshold(cbs, mode, k, xs, xp, tau, p, WRT_X_ENTRY, j, xp)
    htau = _fd_threshold(cbs, mode, k, xs, xe, tau, p, WRT_TAU, 0, xp)
    denom = htau
    for j in range(n):
        denom += hx[j] * fm[j]
    dt = W[R_TMP2]
    for c in range(n0):
        acc = -htau * E[c]
        for j in range(n):
            acc += hx[j] * xs[n + j * n0 + c] + he[j] * xe[n + j * n0 + c]
        dt[c] = -acc / denom
    for i in range(n):
        for c in range(n0):
            out_m[i * n0 + c] = xs[n + i * n0 + c] + fm[i] * dt[c]


@njit(cache=True, _nrt=False)
def _reset_jacobian(cbs, mode, k, x, p, n, n_new, W):
    """DT (n_new x n) by the stencil, into the W rows after the Df rows."""
    base = W_ROWS + (W.shape[0] - W_ROWS) // 2
    _fd_jacobian(cbs, FD_RESET, mode, k, 0.0, x, p, n, n_new, W, base, R_F)


# ---------------------------------------------------------------- hybrid executor
@njit(cache=True, _nrt=False)
def _record_sample(rec, n_rec, t, mode, x, n):
    """Append a sample (padded with NaN past the mode's n states)."""
    rec.t[n_rec] = t
    rec.mode[n_rec] = mode
    for i in range(rec.x.shape[1]):
        rec.x[n_rec, i] = x[i] if i < n else np.nan
    return n_rec + 1


@njit(cache=True, _nrt=False)
def _run_start(T, var, x0, mode0, xe0, tau0, t0, record, W, rec):
    """Initial state (and Phi = I for the variational run), the first
    sample, and the loop state of _run_core in W[R_S]."""
    n = T.mode_dim[mode0]
    n0 = n
    y = W[R_Y]
    xe = W[R_XE]
    E = W[R_E]
    S = W[R_S]
    for i in range(n0):
        E[i] = 0.0
    for i in range(n):
        y[i] = x0[i]
        xe[i] = xe0[i]
    if var:
        for i in range(n):
            for c in range(n0):
                v = 1.0 if i == c else 0.0
                y[n + i * n0 + c] = v
                xe[n + i * n0 + c] = v
    for i in range(S.shape[0]):
        S[i] = 0.0
    S[S_T] = t0
    S[S_T_ENTRY] = t0 - tau0
    S[S_MODE] = mode0
    S[S_N] = n
    S[S_N_AUG] = n + n * n0 if var else n
    S[S_N0] = n0
    S[S_ENTERED] = 1.0
    S[S_TERM_EVENT] = -1.0
    if record:
        S[S_N_REC] = _record_sample(rec, 0, t0, mode0, y, n)


@njit(cache=True, _nrt=False, inline="always")
def _enter_mode(T, var, mode, t, t_entry, t_end, h_abs, p, n, n0, N, opts, W):
    """Set up a mode's first step: its thresholds at entry (row R_GS), and
    the flow with the initial step size, or the closed form's sampling step.
    Returns (closed form?, its step, number of events, |h|)."""
    cbs = T.callbacks
    y = W[R_Y]
    xe = W[R_XE]
    cf = T.has_closed_form[mode] != 0 and not var
    cf_dt = call_closed_form_step(cbs[CB_CLOSED_FORM_STEP], mode, xe, p) if cf else 0.0
    ne = T.n_events[mode]
    for k in range(ne):
        W[R_GS, k] = call_threshold(cbs[CB_THRESHOLD], mode, k, y, xe, t - t_entry, p)
    if not cf:
        _rhs(cbs, var, mode, t, y, p, n, n0, W[R_F], W)
        if opts.method == METHOD_RK4:
            h_abs = opts.h_fixed
        else:
            h_abs = initial_step(cbs, var, mode, t, y, W[R_F], p, n, n0, N,
                                 METHOD_ERROR_ORDER[opts.method], opts.rtol, opts.atol, t_end - t, W)
    if ne > 0:
        _rates_at(cbs, cf, mode, ne, 0, t, y, W[R_F], cf_dt if cf else h_abs, t_entry, p, N, W)
    return cf, cf_dt, ne, h_abs


@njit(cache=True, _nrt=False, inline="always")
def _advance(T, var, cf, cf_dt, mode, t, t_end, t_entry, h_abs, n_steps, p, n, n0, N, opts, W):
    """One step from t into W[R_YNEW] (and W[R_FNEW]): the closed form at its
    sampling step, or the integrator's next accepted step (rejected tries are
    retried smaller).  Returns (status, t_new, h, |h| for the next step,
    steps taken so far)."""
    cbs = T.callbacks
    y = W[R_Y]
    f = W[R_F]
    y_new = W[R_YNEW]
    method = opts.method
    if cf:
        t_new = min(t + min(cf_dt, opts.max_step[mode]), t_end)
        call_closed_form(cbs[CB_CLOSED_FORM], mode, t_new - t_entry, W[R_XE], p, y_new)
        n_steps += 1
        if not _all_finite(y_new, n):
            return NONFINITE, t_new, t_new - t, h_abs, n_steps
        return RUNNING, t_new, t_new - t, h_abs, n_steps
    order = METHOD_ERROR_ORDER[method]
    own_step = method == METHOD_DOP853 and opts.specialise and not var and T.own_code[mode] != 0
    ncols = W.shape[1]
    rejected = False
    while True:
        # scipy's 10 ulp(t) limit; ulp(t) <= eps |t| spares the nextafter
        # call on all but tiny steps
        if h_abs < 10.0 * 2.220446049250313e-16 * abs(t) + 1e-300 and \
                h_abs < 10.0 * abs(np.nextafter(t, np.inf) - t):
            return STEP_TOO_SMALL, t, 0.0, h_abs, n_steps
        h = min(h_abs, opts.max_step[mode], t_end - t)
        if var and T.has_closed_form[mode] != 0:
            # the variational run integrates closed-form modes: keep to the
            # closed form's sampling, skip no crossing
            h = min(h, call_closed_form_step(cbs[CB_CLOSED_FORM_STEP], mode, W[R_XE], p))
        n_steps += 1
        if own_step:
            err = call_step(cbs[CB_STEP], mode, t, h, W, ncols, p, opts.atol, opts.rtol)
        # the unrolled steppers: generated by unrolled.dop853_source and
        # unrolled.dopri5_source, appended to this file (codegen.engine_module)
        elif method == METHOD_DOP853:
            err = _step_dop853(cbs, var, mode, t, y, f, h, p, n, n0, N, opts.atol, opts.rtol, W)  # noqa: F821
        elif method == METHOD_DOPRI5:
            err = _step_dopri5(cbs, var, mode, t, y, f, h, p, n, n0, N, opts.atol, opts.rtol, W)  # noqa: F821
        else:
            _step_rk4(cbs, var, mode, t, y, f, h, p, n, n0, N, W)
            if _all_finite(y_new, N):
                return RUNNING, t + h, h, h_abs, n_steps
            return NONFINITE, t, h, h_abs, n_steps
        accept, h_next = control_step(err, h, order, rejected)
        h_abs = h_next
        if accept:
            return RUNNING, t + h, h, h_abs, n_steps
        if not math.isfinite(err) and not _all_finite(f, N):
            # the flow itself is not finite here: no smaller step will do
            return NONFINITE, t, h, h_abs, n_steps
        rejected = True
        if n_steps >= opts.max_steps:
            return MAX_STEPS, t, h, h_abs, n_steps


@njit(cache=True, _nrt=False, inline="always")
def _scan_step(T, var, cf, mode, ne, t, t_new, h, t_entry, zero_start, p, n, n0, N, opts, W, rec, record,
               sec_mode, sec_event, n_cross, hits, n_events_total, n_ev):
    """Look for crossings in the step [t, t_new] (the thresholds at t are in
    row R_GS) and log the observers among them.  A cheap look comes first:
    on the cubic Hermite interpolant of (y, f, y_new, f_new), which spares
    DOP853's dense output (3 more stages), or on a closed form at the scan's
    own times; only a step that may hold a crossing (crossing.rule, a turn
    towards zero decided by the dense output at the turn) is searched on
    the dense output.

    Events past the first ``opts.record_events`` are counted, not logged.
    Returns (index of the transition or terminal event that ends the step or
    -1, its time, status, section hits, events fired, events logged,
    whether this transition completes the requested section crossings,
    whether the event that ends the step was logged)."""
    fired = -1
    t_star = t_new
    status = RUNNING
    section_stop = False
    logged = False
    if ne == 0:
        return fired, t_star, status, hits, n_events_total, n_ev, section_stop, logged
    cbs = T.callbacks
    method = opts.method
    ns = opts.n_samples
    ncols = W.shape[1]
    own = opts.specialise and T.own_code[mode] != 0
    # the dense output is the model's own (_prepare_dense), and so are the
    # thresholds evaluated on it
    own_dense = own and not cf and not var and method == METHOD_DOP853
    y_old = W[R_XOLD]
    xe = W[R_XE]
    xs = W[R_XS]
    # the model's own scan applies the crossing rule itself, on its own samples
    own_zero_start = 1 if zero_start else 0
    if cf:
        if own:
            may_cross = call_cfscan(cbs[CB_CFSCAN], mode, t, t_new, t_entry, W, ncols, p, ns, own_zero_start) != 0
        else:
            _sample_thresholds(cbs, SOURCE_CLOSED_FORM, method, mode, ne, ns, t, h, t_new, t_entry, p, N, W, False)
            may_cross, _ = _step_suspect(T, var, cf, method, mode, ne, ns, t, h, t_entry, zero_start, p, n, n0,
                                         N, opts, W)
        if not may_cross:
            return fired, t_star, status, hits, n_events_total, n_ev, section_stop, logged
    else:
        if method == METHOD_DOP853:
            if own:
                # 2: suspect, with the dense output built (the model's own,
                # which a variational run does not use)
                verdict = call_scan(cbs[CB_SCAN], mode, t, h, t_entry, W, ncols, p, ns, own_zero_start)
                may_cross = verdict != 0
                dense = verdict == 2 and not var
            else:
                _sample_thresholds(cbs, SOURCE_HERMITE, method, mode, ne, ns, t, h, t_new, t_entry, p, N, W, False)
                may_cross, dense = _step_suspect(T, var, cf, method, mode, ne, ns, t, h, t_entry, zero_start,
                                                 p, n, n0, N, opts, W)
            if not may_cross:
                return fired, t_star, status, hits, n_events_total, n_ev, section_stop, logged
            if not dense:
                _prepare_dense(T, var, mode, t, h, p, n, n0, N, opts, W)
        # after DOP853's cheap look the step end's values and rates are in place
        if own_dense:
            call_dense_sample(cbs[CB_DENSE_SAMPLE], mode, t, h, t_entry, W, ncols, p, ns)
            _interior_rates(ne, ns, h, W)
        else:
            _sample_thresholds(cbs, SOURCE_DENSE, method, mode, ne, ns, t, h, t_new, t_entry, p, N, W,
                               method == METHOD_DOP853)
    maxev = T.maxev
    nmax = T.nmax
    cand_t = W[R_CT]
    cand_k = W[R_CK]
    ta = t
    for j in range(1, ns + 1):
        tb = t_new if j == ns else t + h * j / ns
        nc = _crossings_in(T, cf, own_dense, method, mode, ne, j, ta, tb, t, h, t_entry, zero_start, p, N, W)
        # in time order: observers are logged and the search goes on; the
        # first transition or terminal event ends it
        for c in range(nc):
            k = int(cand_k[c])
            tk = cand_t[c]
            _state_at(cbs, cf, method, mode, tk, t, h, t_entry, y_old, xe, p, N, W, xs)
            target = T.ev_target[mode, k]
            n_events_total += 1
            logged = record and n_ev < opts.record_events
            if logged:
                rec.ev_t[n_ev] = tk
                rec.ev_id[n_ev] = mode * maxev + k
                for i in range(nmax):
                    rec.ev_x_before[n_ev, i] = xs[i] if i < n else np.nan
                    rec.ev_x_after[n_ev, i] = np.nan
            is_section = mode == sec_mode and k == sec_event
            if is_section:
                hits += 1
            if target == TARGET_OBSERVER:
                if logged:
                    for i in range(n):
                        rec.ev_x_after[n_ev, i] = xs[i]
                    n_ev += 1
                if is_section and hits >= n_cross and n_cross > 0:
                    fired = k
                    t_star = tk
                    status = SECTION
                    break
                continue
            fired = k
            t_star = tk
            section_stop = is_section and n_cross > 0 and hits >= n_cross
            if logged:
                n_ev += 1
            break
        if fired >= 0 or status != RUNNING:
            break
        if n_events_total >= opts.max_events:
            status = MAX_EVENTS
            break
        ta = tb
    return fired, t_star, status, hits, n_events_total, n_ev, section_stop, logged


@njit(cache=True, _nrt=False, inline="always")
def _transition(T, var, mode, k, target, t, p, n, n0, W):
    """Apply event k's transition map to the state at the event (W[R_XS],
    with var its saltation-corrected Phi in W[R_M]) and make it the state
    and entry state of the target mode.  Returns the target's dimension."""
    cbs = T.callbacks
    xs = W[R_XS]
    xn = W[R_AUX2]
    y = W[R_Y]
    xe = W[R_XE]
    n_new = T.mode_dim[target]
    call_reset(cbs[CB_RESET], mode, k, xs, p, xn)
    if var:
        E = W[R_E]
        mbuf = W[R_M]
        dt_row = W[R_TMP2]
        fplus = W[R_TMP]
        _reset_jacobian(cbs, mode, k, xs, p, n, n_new, W)
        for c in range(n0):
            E[c] = dt_row[c]
        base = W_ROWS + T.nmax
        for i in range(n_new):
            for c in range(n0):
                acc = 0.0
                for j in range(n):
                    acc += W[base + i, j] * mbuf[j * n0 + c]
                xe[n_new + i * n0 + c] = acc
        for i in range(n_new):
            y[i] = xn[i]
        call_flow(cbs[CB_FLOW], target, t, y, p, fplus)
        for i in range(n_new):
            for c in range(n0):
                y[n_new + i * n0 + c] = xe[n_new + i * n0 + c] - fplus[i] * E[c]
    else:
        for i in range(n_new):
            y[i] = xn[i]
    for i in range(n_new):
        xe[i] = y[i]
    return n_new


@njit(cache=True, _nrt=False)
def _run_core(T, var, p, t_end, sec_mode, sec_event, n_cross, opts, budget, record, W, rec):
    """The executor's loop, resumable: its state lives in W[R_S] (S_* slots)
    and is saved there whenever it returns: CORE_STOPPED when the run has
    ended (its status in S_STATUS), CORE_NEED_ROOM when the record buffers
    are full, CORE_BUDGET after ``budget`` steps or ``opts.event_budget``
    events (budget 0: no limit); the code is kept in S_CORE_CODE.  Compiled
    without NRT, so that none of its array views is reference-counted
    (atomic increments and decrements were half of a SLIP stride's time)."""
    y = W[R_Y]
    y_new = W[R_YNEW]
    xs = W[R_XS]
    mbuf = W[R_M]
    xold = W[R_XOLD]
    S = W[R_S]
    t = S[S_T]
    t_entry = S[S_T_ENTRY]
    h_abs = S[S_H]
    mode = int(S[S_MODE])
    n = int(S[S_N])
    N = int(S[S_N_AUG])
    n0 = int(S[S_N0])
    cf = bool(S[S_CLOSED_FORM])
    ne = int(S[S_N_EVENTS])
    entered = bool(S[S_ENTERED])
    first_step = bool(S[S_FIRST_STEP])
    n_steps = int(S[S_STEPS])
    n_events_total = int(S[S_EVENTS_FIRED])
    hits = int(S[S_HITS])
    zeno_run = int(S[S_ZENO_RUN])
    n_rec = int(S[S_N_REC])
    n_ev = int(S[S_N_EV])
    status = int(S[S_STATUS])
    term_event = int(S[S_TERM_EVENT])
    section_stop = bool(S[S_SECTION_STOP])
    since_record = int(S[S_SINCE_RECORD])
    maxev = T.maxev
    code = CORE_STOPPED
    steps_at_call = n_steps
    events_at_call = n_events_total
    # the closed form's sampling step depends on the entry state only
    cf_dt = call_closed_form_step(T.callbacks[CB_CLOSED_FORM_STEP], mode, W[R_XE], p) if cf else 0.0
    while status == RUNNING:
        # the caller grows the record buffers (allocation needs NRT)
        if record and (n_rec + 5 > rec.t.shape[0] or
                       n_ev + 3 * opts.n_samples * maxev + 2 > rec.ev_t.shape[0]):
            code = CORE_NEED_ROOM
            break
        if budget > 0 and (n_steps - steps_at_call >= budget
                           or n_events_total - events_at_call >= opts.event_budget):
            code = CORE_BUDGET
            break
        if t >= t_end:
            # before a mode is entered: a transition exactly at t_end leaves
            # no interval to size a first step in
            status = TIME
            break
        if entered:
            entered = False
            first_step = True
            cf, cf_dt, ne, h_abs = _enter_mode(T, var, mode, t, t_entry, t_end, h_abs, p, n, n0, N, opts, W)
        if n_steps >= opts.max_steps:
            status = MAX_STEPS
            break
        status, t_new, h, h_abs, n_steps = _advance(T, var, cf, cf_dt, mode, t, t_end, t_entry, h_abs,
                                                    n_steps, p, n, n0, N, opts, W)
        if status == STEP_TOO_SMALL and zeno_run > 0 and t - t_entry < opts.zeno_dwell * (1.0 + abs(t)):
            # transitions were accumulating and the next dwell is below the
            # resolution of t: Zeno, seen at the floating-point limit
            status = ZENO
        if status != RUNNING:
            break
        for i in range(N):
            xold[i] = y[i]
        fired, t_star, status, hits, n_events_total, n_ev, section_stop, logged = _scan_step(
            T, var, cf, mode, ne, t, t_new, h, t_entry, first_step, p, n, n0, N, opts, W, rec, record,
            sec_mode, sec_event, n_cross, hits, n_events_total, n_ev)
        if status == MAX_EVENTS:
            break
        if fired < 0:
            # no event: accept the whole step; the thresholds at its end
            # (the last sample, taken at y_new) start the next one
            for k in range(ne):
                W[R_GS, k] = W[R_GS + opts.n_samples, k]
                W[R_DS, k] = W[R_DS + opts.n_samples, k]
            first_step = False
            t = t_new
            for i in range(N):
                y[i] = y_new[i]
                W[R_F, i] = W[R_FNEW, i]
            if record:
                since_record += 1
                if opts.record_every > 0 and since_record >= opts.record_every:
                    n_rec = _record_sample(rec, n_rec, t, mode, y, n)
                    since_record = 0
            if not cf and opts.method != METHOD_RK4 and not _all_finite(y, n):
                status = NONFINITE
            continue
        # ---- an event at t_star; W[R_XS] holds the state there
        target = T.ev_target[mode, fired]
        if logged:
            n_rec = _record_sample(rec, n_rec, t_star, mode, xs, n)
            since_record = 0
        elif record:
            # not logged (past record_events): the end sample is still owed
            since_record += 1
        if var:
            _saltation(T.callbacks, mode, fired, target, t_star, t_entry, n, n0, p, W, W[R_E], mbuf)
        t = t_star
        if status == SECTION and target == TARGET_OBSERVER:
            for i in range(n):
                y[i] = xs[i]
            if var:
                for i in range(n * n0):
                    y[n + i] = mbuf[i]
            break
        if target == TARGET_TERMINAL:
            for i in range(N):
                y[i] = xs[i]
            status = TERMINAL
            term_event = mode * maxev + fired
            break
        # ---- transition: apply the map, enter the target mode
        n_new = _transition(T, var, mode, fired, target, t, p, n, n0, W)
        if logged:
            for i in range(n_new):
                rec.ev_x_after[n_ev - 1, i] = y[i]
        if not _all_finite(y, n_new):
            status = NONFINITE
            mode = target
            break
        if t - t_entry < opts.zeno_dwell * (1.0 + abs(t)):
            zeno_run += 1
        else:
            zeno_run = 0
        mode = target
        n = n_new
        N = n + n * n0 if var else n
        t_entry = t
        entered = True
        if logged:
            n_rec = _record_sample(rec, n_rec, t, mode, y, n)
        if section_stop:
            status = SECTION
            if var:
                # the section's output is the perturbed state at its own event
                # time, DT M, not referred back to the nominal time
                for i in range(n * n0):
                    y[n + i] = W[R_XE, n + i]
            break
        if zeno_run >= opts.zeno_count:
            status = ZENO
            break
        if n_events_total >= opts.max_events:
            status = MAX_EVENTS
            break
    if record and status != RUNNING and since_record > 0:
        # steps left out by record_every: the run still ends on its last state
        n_rec = _record_sample(rec, n_rec, t, mode, y, n)
        since_record = 0
    S[S_T] = t
    S[S_T_ENTRY] = t_entry
    S[S_H] = h_abs
    S[S_MODE] = mode
    S[S_N] = n
    S[S_N_AUG] = N
    S[S_N0] = n0
    S[S_CLOSED_FORM] = cf
    S[S_N_EVENTS] = ne
    S[S_ENTERED] = entered
    S[S_FIRST_STEP] = first_step
    S[S_STEPS] = n_steps
    S[S_EVENTS_FIRED] = n_events_total
    S[S_HITS] = hits
    S[S_ZENO_RUN] = zeno_run
    S[S_N_REC] = n_rec
    S[S_N_EV] = n_ev
    S[S_STATUS] = status
    S[S_TERM_EVENT] = term_event
    S[S_SECTION_STOP] = section_stop
    S[S_SINCE_RECORD] = since_record
    S[S_CORE_CODE] = code
    return code


@njit(cache=True)
def _result(W, rec):
    S = W[R_S]
    return RunResult(int(S[S_STATUS]), S[S_T], int(S[S_MODE]), S[S_T_ENTRY], int(S[S_STEPS]),
                     int(S[S_EVENTS_FIRED]), int(S[S_HITS]), int(S[S_TERM_EVENT]), int(S[S_N_REC]),
                     int(S[S_N_EV]), rec)


@njit(cache=True)
def _resume(T, var, p, t_end, sec_mode, sec_event, n_cross, opts, record, W, rec):
    """Go on with the run whose loop state is in W[R_S] until it stops, its
    budget is spent or its record buffers are full (then its status is
    RUNNING and S_CORE_CODE says which).  Python grows the buffers, so that
    running out of memory is an outcome there, with what was kept."""
    _run_core(T, var, p, t_end, sec_mode, sec_event, n_cross, opts, opts.step_budget, record, W, rec)
    return _result(W, rec)


@njit(cache=True)
def _new_records(nmax, samples, events):
    return Records(np.empty(samples), np.empty(samples, dtype=np.int64), np.empty((samples, nmax)),
                   np.empty(events), np.empty(events, dtype=np.int64), np.empty((events, nmax)),
                   np.empty((events, nmax)))


# ---------------------------------------------------------------- entry points
# Python calls these.  Each fixes ``var`` and ``record`` to literals, which
# numba specialises on: a run with both as runtime flags measured 5x slower
# per step.  Scalar options travel in two small arrays (fopts, iopts: the
# FOPT_* and IOPT_* slots of layout.py) because the dispatcher types every
# argument on every call from Python.  A run returns to Python after the
# options' step budget; the *_resume entry points go on with it, so Python
# can act on Ctrl-C in between.

@njit(cache=True)
def simulate(tables, x0, mode0, xe0, tau0, t0, p, t_end, sec_mode, sec_event, n_cross, fopts, iopts, W):
    """Start a recorded run from (t0, x0) in mode0 (entered at t0 - tau0 in
    xe0); stops at t_end, at the n_cross-th occurrence of event sec_event of
    mode sec_mode (n_cross <= 0: never), at a terminal event, on a failure
    status or when its step budget is spent."""
    T = named_tables(tables)
    rec = _new_records(T.nmax, 64, 16)
    _run_start(T, False, x0, mode0, xe0, tau0, t0, True, W, rec)
    return _resume(T, False, p, t_end, sec_mode, sec_event, n_cross, options(fopts, iopts), True, W, rec)


@njit(cache=True)
def simulate_resume(tables, p, t_end, sec_mode, sec_event, n_cross, fopts, iopts, W, rec):
    T = named_tables(tables)
    return _resume(T, False, p, t_end, sec_mode, sec_event, n_cross, options(fopts, iopts), True, W, rec)


@njit(cache=True)
def simulate_variational(tables, x0, mode0, p, t_end, sec_mode, sec_event, n_cross, fopts, iopts, W):
    """Start a run with the variational equations from x_entry = x0, tau = 0;
    the (augmented) state (x, Phi) is left in W[R_Y]."""
    T = named_tables(tables)
    rec = _new_records(T.nmax, 1, 1)
    _run_start(T, True, x0, mode0, x0, 0.0, 0.0, False, W, rec)
    return _resume(T, True, p, t_end, sec_mode, sec_event, n_cross, options(fopts, iopts), False, W, rec)


@njit(cache=True)
def simulate_variational_resume(tables, p, t_end, sec_mode, sec_event, n_cross, fopts, iopts, W):
    T = named_tables(tables)
    rec = _new_records(T.nmax, 1, 1)
    return _resume(T, True, p, t_end, sec_mode, sec_event, n_cross, options(fopts, iopts), False, W, rec)


@njit(cache=True, _nrt=False)
def _return_once(T, z, p, s, sec, sec_mode, sec_event, opts, W, x0, z_out, rec):
    """One return of the section; (status, period).  Calls the executor's
    start and loop directly: without records nothing needs to grow, and
    no step budget applies (Python slices batches instead)."""
    mode0 = call_lift(T.callbacks[CB_LIFT], sec, z, p, s, x0)
    _run_start(T, False, x0, mode0, x0, 0.0, 0.0, False, W, rec)
    _run_core(T, False, p, opts.t_max, sec_mode, sec_event, 1, opts, 0, False, W, rec)
    status = int(W[R_S, S_STATUS])
    if status == SECTION:
        call_reduce(T.callbacks[CB_REDUCE], sec, W[R_Y], p, s, z_out)
    return status, W[R_S, S_T]


@njit(cache=True)
def return_map_batch(tables, Z, p, s, sec, sec_mode, sec_event, fopts, iopts):
    """The return map at every row of Z: images, periods and statuses."""
    T = named_tables(tables)
    opts = options(fopts, iopts)
    W = np.empty(workspace_shape(T, False))
    x0 = np.zeros(T.nmax)
    rec = _new_records(T.nmax, 1, 1)
    m, dz = Z.shape
    out = np.full((m, dz), np.nan)
    periods = np.full(m, np.nan)
    statuses = np.zeros(m, dtype=np.int64)
    zc = np.empty(dz)
    zi = np.empty(dz)
    for r in range(m):
        for i in range(dz):
            zi[i] = Z[r, i]
        st, period = _return_once(T, zi, p, s, sec, sec_mode, sec_event, opts, W, x0, zc, rec)
        statuses[r] = st
        if st == SECTION:
            for i in range(dz):
                out[r, i] = zc[i]
            periods[r] = period
    return out, periods, statuses


@njit(cache=True)
def return_map_iterate(tables, z0, n_iter, p, s, sec, sec_mode, sec_event, fopts, iopts):
    """n_iter returns in compiled code: the iterates (row 0 is z0), periods,
    and the status of the first failed return with its index (0, n_iter when
    all succeeded)."""
    T = named_tables(tables)
    opts = options(fopts, iopts)
    W = np.empty(workspace_shape(T, False))
    x0 = np.zeros(T.nmax)
    rec = _new_records(T.nmax, 1, 1)
    dz = z0.shape[0]
    zs = np.full((n_iter + 1, dz), np.nan)
    periods = np.full(n_iter, np.nan)
    for i in range(dz):
        zs[0, i] = z0[i]
    zc = np.empty(dz)
    zi = np.empty(dz)
    for it in range(n_iter):
        for i in range(dz):
            zi[i] = zs[it, i]
        st, period = _return_once(T, zi, p, s, sec, sec_mode, sec_event, opts, W, x0, zc, rec)
        if st != SECTION:
            return zs, periods, st, it
        for i in range(dz):
            zs[it + 1, i] = zc[i]
        periods[it] = period
    return zs, periods, 0, n_iter


@njit(cache=True)
def lift_state(tables, sec, z, p, s):
    """(mode, state) of a reduced point; the state padded to the largest dim."""
    T = named_tables(tables)
    x = np.zeros(T.nmax)
    mode = call_lift(T.callbacks[CB_LIFT], sec, z, p, s, x)
    return mode, x


@njit(cache=True)
def reduce_state(tables, sec, x, p, s, dz):
    T = named_tables(tables)
    z = np.zeros(dz)
    xx = np.zeros(T.nmax + T.nmax * T.nmax)
    for i in range(x.shape[0]):
        xx[i] = x[i]
    call_reduce(T.callbacks[CB_REDUCE], sec, xx, p, s, z)
    return z
