"""The compiled engine: integrators, step-size controller, event locator,
hybrid executor and return-map loops.

Compiled once with ``cache=True`` and shared by every model.  This file is
not imported from the package: :func:`locomotor.engine.codegen.engine_module`
copies it into the cache folder under a name that hashes it together with
:mod:`~locomotor.engine.callbacks` and :mod:`~locomotor.engine.tableaus`,
because numba judges a cache stale by the caller's file alone and would keep
old code after an edit of a callee.  A model reaches
it as the tuple ``T`` (:func:`locomotor.engine.codegen.model_tables`):

====  ==========================================================
T[0]  int64[11]: addresses of the model's C callbacks (flow, threshold,
      when, reset, closed form, closed-form step, lift, reduce, and the
      model's own DOP853 step, threshold scan and closed-form scan)
T[1]  mode dimensions          T[2]  number of events per mode
T[3]  event directions         T[4]  event targets (mode, -1 observer,
T[5]  event has a condition          -2 terminal)
T[6]  mode has a closed form   T[7]  largest dimension  T[8]  most events
T[9]  mode has its own compiled step and scans (T[0][8..10])
====  ==========================================================

shared/DESIGN.md measured the ways of binding model functions to a numba
engine: functions passed as arguments or captured in closures recompile in
every process, and a generated module per model recompiles the whole engine
for each model (~30 s here).  Addresses of ``cfunc`` callbacks passed as plain
integers keep both this module and the per-model callbacks in numba's cache,
and a new model compiles in about a second.  Calls go through
:mod:`locomotor.engine.callbacks`.

Plain floats and arrays only; statuses are integers that the Python layer
turns into messages (:mod:`locomotor.engine.status`).
"""
import math

import numpy as np
from numba import njit

from locomotor.engine.callbacks import (
    call_closed_form, call_closed_form_step, call_flow, call_lift, call_reduce,
    call_cfscan, call_reset, call_scan, call_step, call_threshold, call_when,
)
from locomotor.engine.layout import (
    R_AUX, R_AUX2, R_CK, R_CT, R_D, R_E, R_F, R_FNEW, R_GA, R_GB, R_K, R_M, R_S, R_TMP,
    R_TMP2, R_XE, R_XOLD, R_XS, R_Y, R_YNEW, W_ROWS,
)
from locomotor.engine.tableaus import (
    DOP853_A, DOP853_B, DOP853_C, DOP853_D, DOP853_E3, DOP853_E5,
    DOPRI5_A, DOPRI5_B, DOPRI5_C, DOPRI5_E, DOPRI5_P,
    RK4_A, RK4_B, RK4_C,
)

METHOD_DOP853 = 0
METHOD_DOPRI5 = 1
METHOD_RK4 = 2

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0

# statuses (mirrored in locomotor/engine/status.py)
ST_TIME = 1
ST_SECTION = 2
ST_TERMINAL = 3
ST_ZENO = 4
ST_MAX_STEPS = 5
ST_MAX_EVENTS = 6
ST_STEP_TOO_SMALL = 7
ST_NONFINITE = 8

# rows of the workspace W: locomotor/engine/layout.py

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

# Functions that allocate nothing are compiled with _nrt=False: every array
# view made in a non-inlined function costs an atomic incref and decref, and
# those were half of the time of a SLIP stride.  For the same reason ``run``
# makes its row views once, outside its loop.


@njit(cache=True)
def workspace_shape(T, var):
    ntot = T[7] + T[7] * T[7] if var else T[7]
    return W_ROWS + 2 * T[7], max(ntot, T[8] + 1, 19)


@njit(cache=True, _nrt=False)
def _all_finite(v, n):
    for i in range(n):
        if not math.isfinite(v[i]):
            return False
    return True


# ---------------------------------------------------------------- right-hand side
@njit(cache=True, _nrt=False)
def _rhs(cbs, var, mode, t, y, p, n, n0, dy, W):
    """Flow of ``mode`` (with ``var``, the variational equations too)."""
    if var:
        _rhs_variational(cbs, mode, t, y, p, n, n0, dy, W)
    else:
        call_flow(cbs[0], mode, t, y, p, dy)


@njit(cache=True, _nrt=False)
def _rhs_variational(cbs, mode, t, y, p, n, n0, dy, W):
    """Flow of ``mode`` and Phi' = Df(x) Phi (Phi is n x n0, row-major
    after the n states), Df by the fourth-order central stencil."""
    call_flow(cbs[0], mode, t, y, p, dy)
    xp = W[R_AUX]
    fp = W[R_AUX2]
    jrow = W_ROWS
    for j in range(n):
        for i in range(n):
            xp[i] = y[i]
            W[jrow + i, j] = 0.0
        d = FD_REL * max(1.0, abs(y[j]))
        for q in range(4):
            xp[j] = y[j] + STENCIL_OFFSET[q] * d
            call_flow(cbs[0], mode, t, xp, p, fp)
            for i in range(n):
                W[jrow + i, j] += STENCIL_WEIGHT[q] * fp[i]
        for i in range(n):
            W[jrow + i, j] /= d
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
def _crosses(ga, gb, direction):
    # half-open (t_a, t_b]: a threshold exactly zero at t_a does not fire
    if direction >= 0 and ga < 0.0 and gb >= 0.0:
        return True
    if direction <= 0 and ga > 0.0 and gb <= 0.0:
        return True
    return False


@njit(cache=True, _nrt=False)
def _state_at(cbs, cf, method, mode, t, t0, h, t_entry, y_old, xe, p, N, W, out):
    if cf:
        call_closed_form(cbs[4], mode, t - t_entry, xe, p, out)
    else:
        _dense_eval(method, (t - t0) / h, y_old, N, W, out)


@njit(cache=True, _nrt=False)
def _locate(cbs, cf, method, mode, k, ta, tb, ga, gb, t0, h, t_entry, y_old, xe, p, N, W):
    """Brent's method (scipy's brentq) for the threshold along the step."""
    xs = W[R_XS]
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
        _state_at(cbs, cf, method, mode, xcur, t0, h, t_entry, y_old, xe, p, N, W, xs)
        fcur = call_threshold(cbs[1], mode, k, xs, xe, xcur - t_entry, p)
    # of the two bracket ends within tolerance, take the one past the
    # crossing, so that the state handed to the transition map is past the
    # threshold
    if fcur != 0.0 and (fcur < 0.0) != (gb < 0.0) and abs(xblk - xcur) <= 4.0 * delta:
        return xblk
    return xcur


@njit(cache=True, _nrt=False)
def _hermite_prescan(cbs, mode, ne, t, h, t_entry, y, f, y_new, xe, p, N, W, n_samples, ev_direction):
    """True if some threshold changes sign between the samples of the step on
    the cubic Hermite interpolant (which needs no extra stages).  Leaves the
    thresholds at the step end (exact: from y_new) in W[R_GB]."""
    ga = W[R_GA]
    gh = W[R_CT]
    gb = W[R_GB]
    xs = W[R_XS]
    f_new = W[R_FNEW]
    for k in range(ne):
        gh[k] = ga[k]
    crossed = False
    inv = 1.0 / n_samples
    for j in range(1, n_samples + 1):
        if j == n_samples:
            tb = t + h
            for i in range(N):
                xs[i] = y_new[i]
        else:
            th = j * inv
            tb = t + h * th
            t2 = th * th
            t3 = t2 * th
            h00 = 2.0 * t3 - 3.0 * t2 + 1.0
            h10 = (t3 - 2.0 * t2 + th) * h
            h01 = -2.0 * t3 + 3.0 * t2
            h11 = (t3 - t2) * h
            for i in range(N):
                xs[i] = h00 * y[i] + h10 * f[i] + h01 * y_new[i] + h11 * f_new[i]
        for k in range(ne):
            gb[k] = call_threshold(cbs[1], mode, k, xs, xe, tb - t_entry, p)
            if _crosses(gh[k], gb[k], ev_direction[mode, k]):
                crossed = True
            gh[k] = gb[k]
    return crossed


@njit(cache=True)
def _grow_rows(a, count):
    b = np.empty((2 * a.shape[0] + 64 + count, a.shape[1]))
    b[:count] = a[:count]
    return b


@njit(cache=True)
def _grow_vec_f(a, count):
    b = np.empty(2 * a.shape[0] + 64)
    b[:count] = a[:count]
    return b


@njit(cache=True)
def _grow_vec_i(a, count):
    b = np.empty(2 * a.shape[0] + 64, dtype=np.int64)
    b[:count] = a[:count]
    return b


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
    call_flow(cbs[0], mode, t_star, xs, p, fm)
    # threshold gradients by central differences
    hx = W[R_FNEW]
    he = W[R_F]
    for j in range(n):
        for i in range(n):
            xp[i] = xs[i]
        d = FD_REL * max(1.0, abs(xs[j]))
        acc = 0.0
        for q in range(4):
            xp[j] = xs[j] + STENCIL_OFFSET[q] * d
            acc += STENCIL_WEIGHT[q] * call_threshold(cbs[1], mode, k, xp, xe, tau, p)
        hx[j] = acc / d
    for j in range(n):
        for i in range(n):
            xp[i] = xe[i]
        d = FD_REL * max(1.0, abs(xe[j]))
        acc = 0.0
        for q in range(4):
            xp[j] = xe[j] + STENCIL_OFFSET[q] * d
            acc += STENCIL_WEIGHT[q] * call_threshold(cbs[1], mode, k, xs, xp, tau, p)
        he[j] = acc / d
    d = FD_REL * max(1.0, abs(tau))
    acc = 0.0
    for q in range(4):
        acc += STENCIL_WEIGHT[q] * call_threshold(cbs[1], mode, k, xs, xe, tau + STENCIL_OFFSET[q] * d, p)
    htau = acc / d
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
def _reset_jacobian(cbs, mode, k, target, x, p, n, n_new, W):
    """DT (n_new x n) by central differences, into the W rows after the Df rows."""
    xp = W[R_AUX]
    xa = W[R_F]
    base = W_ROWS + (W.shape[0] - W_ROWS) // 2
    for j in range(n):
        for i in range(n):
            xp[i] = x[i]
        for i in range(n_new):
            W[base + i, j] = 0.0
        d = FD_REL * max(1.0, abs(x[j]))
        for q in range(4):
            xp[j] = x[j] + STENCIL_OFFSET[q] * d
            call_reset(cbs[3], mode, k, xp, p, xa)
            for i in range(n_new):
                W[base + i, j] += STENCIL_WEIGHT[q] * xa[i]
        for i in range(n_new):
            W[base + i, j] /= d


# ---------------------------------------------------------------- hybrid executor
@njit(cache=True, _nrt=False)
def _record_sample(rec_t, rec_mode, rec_x, n_rec, t, mode, x, n):
    """Append a sample (padded with NaN past the mode's n states)."""
    rec_t[n_rec] = t
    rec_mode[n_rec] = mode
    for i in range(rec_x.shape[1]):
        rec_x[n_rec, i] = x[i] if i < n else np.nan
    return n_rec + 1


@njit(cache=True, _nrt=False)
def _run_start(T, var, x0, mode0, xe0, tau0, t0, record, W, rec_t, rec_mode, rec_x):
    """Initial state (and Phi = I for the variational run), the first
    sample, and the loop state of _run_core in W[R_S]."""
    n = T[1][mode0]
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
    n_rec = 0
    if record:
        n_rec = _record_sample(rec_t, rec_mode, rec_x, 0, t0, mode0, y, n)
    # t, t_entry, h_abs, mode, n, N, n0, cf, ne, entered, n_steps,
    # n_events_total, hits, zeno_run, n_rec, n_ev, status, term_event, section_stop
    S[0] = t0
    S[1] = t0 - tau0
    S[2] = 0.0
    S[3] = mode0
    S[4] = n
    S[5] = n + n * n0 if var else n
    S[6] = n0
    S[7] = 0.0
    S[8] = 0.0
    S[9] = 1.0
    for i in range(10, 19):
        S[i] = 0.0
    S[14] = n_rec
    S[17] = -1.0


@njit(cache=True, _nrt=False)
def _run_core(T, var, p, t_end, sec_mode, sec_event, n_cross, method, rtol, atol, h_fixed,
              max_steps, max_events, n_samples, zeno_dwell, zeno_count, specialise, record, W,
              rec_t, rec_mode, rec_x, ev_t, ev_id, ev_xb, ev_xa):
    """The executor's loop, resumable: its state lives in W[R_S].  Returns
    True when it stopped because the record buffers are full.  Compiled
    without NRT, so that none of its array views is reference-counted
    (atomic increments and decrements were half of a SLIP stride's time)."""
    cbs = T[0]
    cb_flow = cbs[0]
    cb_threshold = cbs[1]
    cb_when = cbs[2]
    cb_reset = cbs[3]
    cb_closed_form = cbs[4]
    cb_closed_form_step = cbs[5]
    cb_step = cbs[8]
    cb_scan = cbs[9]
    cb_cfscan = cbs[10]
    ncols = W.shape[1]
    mode_dim = T[1]
    n_events = T[2]
    ev_direction = T[3]
    ev_target = T[4]
    ev_has_when = T[5]
    has_closed_form = T[6]
    # the model's own compiled DOP853 stages and threshold scan (specialised.py)
    own_code = T[9]
    nmax = T[7]
    maxev = T[8]
    order = 7 if method == METHOD_DOP853 else 4
    y = W[R_Y]
    f = W[R_F]
    xe = W[R_XE]
    xold = W[R_XOLD]
    y_new = W[R_YNEW]
    xs = W[R_XS]
    xn = W[R_AUX2]
    dt_row = W[R_TMP2]
    fplus = W[R_TMP]
    E = W[R_E]
    mbuf = W[R_M]
    ga = W[R_GA]
    gb = W[R_GB]
    cand_t = W[R_CT]
    cand_k = W[R_CK]
    S = W[R_S]
    t = S[0]
    t_entry = S[1]
    h_abs = S[2]
    mode = int(S[3])
    n = int(S[4])
    N = int(S[5])
    n0 = int(S[6])
    cf = bool(S[7])
    ne = int(S[8])
    entered = bool(S[9])
    n_steps = int(S[10])
    n_events_total = int(S[11])
    hits = int(S[12])
    zeno_run = int(S[13])
    n_rec = int(S[14])
    n_ev = int(S[15])
    status = int(S[16])
    term_event = int(S[17])
    section_stop = bool(S[18])
    need_room = False
    # the closed form's sampling step depends on the entry state only
    cf_dt = call_closed_form_step(cb_closed_form_step, mode, xe, p) if cf else 0.0
    while status == 0:
        # the caller grows the record buffers (allocation needs NRT)
        if record and (n_rec + 4 > rec_t.shape[0] or n_ev + n_samples * maxev + 2 > ev_t.shape[0]):
            need_room = True
            break
        if entered:
            entered = False
            cf = has_closed_form[mode] != 0 and not var
            if cf:
                cf_dt = call_closed_form_step(cb_closed_form_step, mode, xe, p)
            ne = n_events[mode]
            for k in range(ne):
                ga[k] = call_threshold(cb_threshold, mode, k, y, xe, t - t_entry, p)
            if not cf:
                _rhs(cbs, var, mode, t, y, p, n, n0, f, W)
                if method == METHOD_RK4:
                    h_abs = h_fixed
                else:
                    h_abs = initial_step(cbs, var, mode, t, y, f, p, n, n0, N, order,
                                         rtol, atol, t_end - t, W)
        if t >= t_end:
            status = ST_TIME
            break
        if n_steps >= max_steps:
            status = ST_MAX_STEPS
            break
        # ---- advance one step: [t, t_new]
        if cf:
            t_new = min(t + cf_dt, t_end)
            h = t_new - t
            call_closed_form(cb_closed_form, mode, t_new - t_entry, xe, p, y_new)
            n_steps += 1
            if not _all_finite(y_new, n):
                status = ST_NONFINITE
                break
        else:
            rejected = False
            while True:
                # scipy's 10 ulp(t) limit; ulp(t) <= eps |t| spares the
                # nextafter call on all but tiny steps
                if h_abs < 10.0 * 2.220446049250313e-16 * abs(t) + 1e-300 and \
                        h_abs < 10.0 * abs(np.nextafter(t, np.inf) - t):
                    status = ST_STEP_TOO_SMALL
                    break
                h = min(h_abs, t_end - t)
                if var and has_closed_form[mode] != 0:
                    # the variational run integrates closed-form modes:
                    # keep to the closed form's sampling, skip no crossing
                    h = min(h, call_closed_form_step(cb_closed_form_step, mode, xe, p))
                n_steps += 1
                if method == METHOD_DOP853:
                    if specialise and not var and own_code[mode] != 0:
                        err = call_step(cb_step, mode, t, h, W, ncols, p, atol, rtol)
                    else:
                        err = _step_dop853(cbs, var, mode, t, y, f, h, p, n, n0, N, atol, rtol, W)
                elif method == METHOD_DOPRI5:
                    err = _step_dopri5(cbs, var, mode, t, y, f, h, p, n, n0, N, atol, rtol, W)
                else:
                    _step_rk4(cbs, var, mode, t, y, f, h, p, n, n0, N, W)
                    err = 0.0 if _all_finite(W[R_YNEW], N) else np.inf
                if method == METHOD_RK4:
                    if err == 0.0:
                        break
                    status = ST_NONFINITE
                    break
                accept, h_next = control_step(err, h, order, rejected)
                if accept:
                    h_abs = h_next
                    break
                rejected = True
                h_abs = h_next
                if n_steps >= max_steps:
                    status = ST_MAX_STEPS
                    break
            if status != 0:
                break
            t_new = t + h
        # ---- scan the step for threshold crossings, sub-interval by sub-interval
        for i in range(N):
            xold[i] = y[i]
        fired = -1
        t_star = t_new
        scan = ne > 0
        own = specialise and own_code[mode] != 0
        if scan and ((cf and own) or (not cf and method == METHOD_DOP853)):
            # a cheap look first: only a step with a sign change at the
            # sample points is scanned again below.  Integrated, the look is
            # on the cubic Hermite interpolant of (y, f, y_new, f_new), which
            # spares DOP853's dense output (3 more stages); on a closed form
            # it takes the scan's own times and states (the model's code)
            if cf:
                crossed = call_cfscan(cb_cfscan, mode, t, t_new, t_entry, W, ncols, p, n_samples) != 0
            elif own:
                crossed = call_scan(cb_scan, mode, t, h, t_entry, W, ncols, p, n_samples) != 0
            else:
                crossed = _hermite_prescan(cbs, mode, ne, t, h, t_entry, xold, f, y_new, xe, p, N, W,
                                           n_samples, ev_direction)
            if not crossed:
                scan = False
                for k in range(ne):
                    ga[k] = gb[k]
            elif not cf:
                _dense_prepare_dop853(cbs, var, mode, t, y, f, h, p, n, n0, N, W)
        if scan:
            ta = t
            for j in range(1, n_samples + 1):
                if j == n_samples:
                    tb = t_new
                    for i in range(N):
                        xs[i] = y_new[i]
                else:
                    tb = t + h * j / n_samples
                    _state_at(cbs, cf, method, mode, tb, t, h, t_entry, xold, xe, p, N, W, xs)
                for k in range(ne):
                    gb[k] = call_threshold(cb_threshold, mode, k, xs, xe, tb - t_entry, p)
                nc = 0
                for k in range(ne):
                    if _crosses(ga[k], gb[k], ev_direction[mode, k]):
                        tk = _locate(cbs, cf, method, mode, k, ta, tb, ga[k], gb[k], t, h,
                                     t_entry, xold, xe, p, N, W)
                        if ev_has_when[mode, k]:
                            _state_at(cbs, cf, method, mode, tk, t, h, t_entry, xold, xe, p, N, W, xs)
                            if not call_when(cb_when, mode, k, xs, xe, tk - t_entry, p):
                                continue
                        # insertion by time; ties keep declaration order
                        pos = nc
                        while pos > 0 and cand_t[pos - 1] > tk:
                            cand_t[pos] = cand_t[pos - 1]
                            cand_k[pos] = cand_k[pos - 1]
                            pos -= 1
                        cand_t[pos] = tk
                        cand_k[pos] = k
                        nc += 1
                # process crossings in time order: observers are logged and the
                # scan goes on; the first transition or terminal event ends it
                for c in range(nc):
                    k = int(cand_k[c])
                    tk = cand_t[c]
                    _state_at(cbs, cf, method, mode, tk, t, h, t_entry, xold, xe, p, N, W, xs)
                    target = ev_target[mode, k]
                    n_events_total += 1
                    if record:
                        ev_t[n_ev] = tk
                        ev_id[n_ev] = mode * maxev + k
                        for i in range(nmax):
                            ev_xb[n_ev, i] = xs[i] if i < n else np.nan
                            ev_xa[n_ev, i] = np.nan
                    is_section = mode == sec_mode and k == sec_event
                    if is_section:
                        hits += 1
                    if target == -1:
                        if record:
                            for i in range(n):
                                ev_xa[n_ev, i] = xs[i]
                            n_ev += 1
                        if is_section and hits >= n_cross and n_cross > 0:
                            fired = k
                            t_star = tk
                            status = ST_SECTION
                            break
                        continue
                    fired = k
                    t_star = tk
                    section_stop = is_section and n_cross > 0 and hits >= n_cross
                    if record:
                        n_ev += 1
                    break
                if fired >= 0 or status != 0:
                    break
                if n_events_total >= max_events:
                    status = ST_MAX_EVENTS
                    break
                for k in range(ne):
                    ga[k] = gb[k]
                ta = tb
        if status == ST_MAX_EVENTS:
            break
        if fired < 0:
            # no event: accept the whole step
            t = t_new
            for i in range(N):
                y[i] = y_new[i]
                f[i] = W[R_FNEW, i]
            if record:
                n_rec = _record_sample(rec_t, rec_mode, rec_x, n_rec, t, mode, y, n)
            if not cf and method != METHOD_RK4 and not _all_finite(y, n):
                status = ST_NONFINITE
            continue
        # ---- an event at t_star; W[R_XS] holds the state there
        target = ev_target[mode, fired]
        if record:
            n_rec = _record_sample(rec_t, rec_mode, rec_x, n_rec, t_star, mode, xs, n)
        if var:
            _saltation(cbs, mode, fired, target, t_star, t_entry, n, n0, p, W, E, mbuf)
        t = t_star
        if status == ST_SECTION and target == -1:
            for i in range(n):
                y[i] = xs[i]
            if var:
                for i in range(n * n0):
                    y[n + i] = mbuf[i]
            break
        if target == -2:
            for i in range(N):
                y[i] = xs[i]
            status = ST_TERMINAL
            term_event = mode * maxev + fired
            break
        # ---- transition: apply the map, enter the target mode
        n_new = mode_dim[target]
        call_reset(cb_reset, mode, fired, xs, p, xn)
        if var:
            _reset_jacobian(cbs, mode, fired, target, xs, p, n, n_new, W)
            for c in range(n0):
                E[c] = dt_row[c]
            base = W_ROWS + nmax
            for i in range(n_new):
                for c in range(n0):
                    acc = 0.0
                    for j in range(n):
                        acc += W[base + i, j] * mbuf[j * n0 + c]
                    xe[n_new + i * n0 + c] = acc
            for i in range(n_new):
                y[i] = xn[i]
            call_flow(cb_flow, target, t, y, p, fplus)
            for i in range(n_new):
                for c in range(n0):
                    y[n_new + i * n0 + c] = xe[n_new + i * n0 + c] - fplus[i] * E[c]
        else:
            for i in range(n_new):
                y[i] = xn[i]
        for i in range(n_new):
            xe[i] = y[i]
        if record:
            for i in range(n_new):
                ev_xa[n_ev - 1, i] = y[i]
        if not _all_finite(y, n_new):
            status = ST_NONFINITE
            mode = target
            break
        dwell = t - t_entry
        if dwell < zeno_dwell * (1.0 + abs(t)):
            zeno_run += 1
        else:
            zeno_run = 0
        mode = target
        n = n_new
        N = n + n * n0 if var else n
        t_entry = t
        entered = True
        if record:
            n_rec = _record_sample(rec_t, rec_mode, rec_x, n_rec, t, mode, y, n)
        if section_stop:
            status = ST_SECTION
            if var:
                # the section's output is the perturbed state at its own event
                # time, DT M, not referred back to the nominal time
                for i in range(n * n0):
                    y[n + i] = xe[n + i]
            break
        if zeno_run >= zeno_count:
            status = ST_ZENO
            break
        if n_events_total >= max_events:
            status = ST_MAX_EVENTS
            break
    S[0] = t
    S[1] = t_entry
    S[2] = h_abs
    S[3] = mode
    S[4] = n
    S[5] = N
    S[6] = n0
    S[7] = cf
    S[8] = ne
    S[9] = entered
    S[10] = n_steps
    S[11] = n_events_total
    S[12] = hits
    S[13] = zeno_run
    S[14] = n_rec
    S[15] = n_ev
    S[16] = status
    S[17] = term_event
    S[18] = section_stop
    return need_room


@njit(cache=True)
def run(T, var, x0, mode0, xe0, tau0, t0, p, t_end, sec_mode, sec_event, n_cross,
        method, rtol, atol, h_fixed, max_steps, max_events, n_samples,
        zeno_dwell, zeno_count, specialise, record, W, rec_t, rec_mode, rec_x, ev_t, ev_id,
        ev_xb, ev_xa):
    """Run the hybrid system from (t0, x0) in mode0.

    Stops at t_end, at the n_cross-th occurrence of event ``sec_event`` of
    mode ``sec_mode`` (n_cross <= 0: never), at a terminal event, or on a
    failure status.  With ``var`` the variational equations run alongside
    (x0 then holds only the states; Phi starts as the identity).  The final
    (augmented) state is left in W[R_Y].  With ``record`` the samples and
    the event log go to the rec_* and ev_* buffers, which grow as needed
    (the grown ones are returned).
    """
    _run_start(T, var, x0, mode0, xe0, tau0, t0, record, W, rec_t, rec_mode, rec_x)
    while _run_core(T, var, p, t_end, sec_mode, sec_event, n_cross, method, rtol, atol, h_fixed,
                    max_steps, max_events, n_samples, zeno_dwell, zeno_count, specialise, record,
                    W, rec_t, rec_mode, rec_x, ev_t, ev_id, ev_xb, ev_xa):
        n_rec = int(W[R_S, 14])
        n_ev = int(W[R_S, 15])
        rec_t = _grow_vec_f(rec_t, n_rec)
        rec_mode = _grow_vec_i(rec_mode, n_rec)
        rec_x = _grow_rows(rec_x, n_rec)
        ev_t = _grow_vec_f(ev_t, n_ev)
        ev_id = _grow_vec_i(ev_id, n_ev)
        ev_xb = _grow_rows(ev_xb, n_ev)
        ev_xa = _grow_rows(ev_xa, n_ev)
    S = W[R_S]
    return (int(S[16]), S[0], int(S[3]), S[1], int(S[10]), int(S[11]), int(S[12]), int(S[17]),
            int(S[14]), rec_t, rec_mode, rec_x, int(S[15]), ev_t, ev_id, ev_xb, ev_xa)


# ---------------------------------------------------------------- entry points
# Python calls these.  Each fixes ``var`` and ``record`` to literals, which
# numba specialises on: a run with both as runtime flags measured 5x slower
# per step.  Scalar options travel in two small arrays because the dispatcher
# types every argument on every call from Python.
#   fopts = [rtol, atol, h_fixed, zeno_dwell, t_max]
#   iopts = [method, max_steps, max_events, event_samples, zeno_count, specialise]

@njit(cache=True)
def simulate(T, x0, mode0, xe0, tau0, t0, p, t_end, sec_mode, sec_event, n_cross,
             fopts, iopts, W):
    nmax = T[7]
    return run(T, False, x0, mode0, xe0, tau0, t0, p, t_end, sec_mode, sec_event, n_cross,
               iopts[0], fopts[0], fopts[1], fopts[2], iopts[1], iopts[2], iopts[3],
               fopts[3], iopts[4], iopts[5] != 0, True, W, np.empty(64), np.empty(64, dtype=np.int64),
               np.empty((64, nmax)), np.empty(16), np.empty(16, dtype=np.int64),
               np.empty((16, nmax)), np.empty((16, nmax)))


@njit(cache=True)
def _no_records(nmax):
    return (np.empty(1), np.empty(1, dtype=np.int64), np.empty((1, nmax)), np.empty(1),
            np.empty(1, dtype=np.int64), np.empty((1, nmax)), np.empty((1, nmax)))


@njit(cache=True)
def simulate_variational(T, x0, mode0, p, t_end, sec_mode, sec_event, n_cross, fopts, iopts, W):
    """Run with the variational equations from x_entry = x0, tau = 0; the
    final augmented state (x, Phi) is left in W[R_Y]."""
    recs = _no_records(T[7])
    return run(T, True, x0, mode0, x0, 0.0, 0.0, p, t_end, sec_mode, sec_event, n_cross,
               iopts[0], fopts[0], fopts[1], fopts[2], iopts[1], iopts[2], iopts[3],
               fopts[3], iopts[4], iopts[5] != 0, False, W, recs[0], recs[1], recs[2], recs[3], recs[4],
               recs[5], recs[6])


@njit(cache=True, _nrt=False)
def _return_once(T, z, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, z_out, recs):
    """One return of the section; (status, period).  Calls the executor's
    start and loop directly: without records nothing needs to grow, and
    ``run``'s tuple of buffers would cost reference counting per return."""
    mode0 = call_lift(T[0][6], sec, z, p, s, x0)
    _run_start(T, False, x0, mode0, x0, 0.0, 0.0, False, W, recs[0], recs[1], recs[2])
    _run_core(T, False, p, fopts[4], sec_mode, sec_event, 1, iopts[0], fopts[0], fopts[1],
              fopts[2], iopts[1], iopts[2], iopts[3], fopts[3], iopts[4], iopts[5] != 0, False, W,
              recs[0], recs[1], recs[2], recs[3], recs[4], recs[5], recs[6])
    status = int(W[R_S, 16])
    if status == ST_SECTION:
        call_reduce(T[0][7], sec, W[R_Y], p, s, z_out)
    return status, W[R_S, 0]


@njit(cache=True)
def return_map_batch(T, Z, p, s, sec, sec_mode, sec_event, fopts, iopts):
    """The return map at every row of Z: images, periods and statuses."""
    W = np.empty(workspace_shape(T, False))
    x0 = np.zeros(T[7])
    recs = _no_records(T[7])
    m, dz = Z.shape
    out = np.full((m, dz), np.nan)
    periods = np.full(m, np.nan)
    statuses = np.zeros(m, dtype=np.int64)
    zc = np.empty(dz)
    zi = np.empty(dz)
    for r in range(m):
        for i in range(dz):
            zi[i] = Z[r, i]
        st, period = _return_once(T, zi, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, recs)
        statuses[r] = st
        if st == ST_SECTION:
            for i in range(dz):
                out[r, i] = zc[i]
            periods[r] = period
    return out, periods, statuses


@njit(cache=True)
def return_map_iterate(T, z0, n_iter, p, s, sec, sec_mode, sec_event, fopts, iopts):
    """n_iter returns in compiled code: the iterates (row 0 is z0), periods,
    and the status of the first failed return with its index (0, n_iter when
    all succeeded)."""
    W = np.empty(workspace_shape(T, False))
    x0 = np.zeros(T[7])
    recs = _no_records(T[7])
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
        st, period = _return_once(T, zi, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, recs)
        if st != ST_SECTION:
            return zs, periods, st, it
        for i in range(dz):
            zs[it + 1, i] = zc[i]
        periods[it] = period
    return zs, periods, 0, n_iter


@njit(cache=True)
def lift_state(T, sec, z, p, s):
    """(mode, state) of a reduced point; the state padded to the largest dim."""
    x = np.zeros(T[7])
    mode = call_lift(T[0][6], sec, z, p, s, x)
    return mode, x


@njit(cache=True)
def reduce_state(T, sec, x, p, s, dz):
    z = np.zeros(dz)
    xx = np.zeros(T[7] + T[7] * T[7])
    for i in range(x.shape[0]):
        xx[i] = x[i]
    call_reduce(T[0][7], sec, xx, p, s, z)
    return z
