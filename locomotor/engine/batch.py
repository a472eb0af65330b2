"""Source of the batched fixed-point solver, appended to the engine module.

A sweep solves one fixed point per grid point, each with its own parameter
vector and section constants.  :func:`locomotor.analysis.find_fixed_point`
crosses from Python into compiled code once per Newton iteration; for a
million-point stability map that crossing, not the integration, is the
cost.  The functions here run the same Newton iteration (the same
acceptance test, step halving, noise-floor rule and messages, see
``find_fixed_point``) for a whole batch of points in one compiled call, and
return each point's central-difference Jacobian at the fixed point (the
stencil of its last Newton iterate) for the eigenvalues, which numpy takes
on the stack of Jacobians.

Points are solved in the order given.  With ``warm`` set, a point starts
from the nearest solved point: the first of its grid neighbours solved
earlier in the batch (``N``: rows of earlier row indices, nearest first,
-1 padding; the caller orders the batch so that the previous row is a grid
neighbour, and lists it first), then, where that fails or none is solved,
the last converged point of the batch, by quasi-Newton iterations that start with
that point's Jacobian and improve it by Broyden's update: one return per
iteration instead of 1 + 2d, accepted when the residual halves at every
iteration and reaches find_fixed_point's tolerance within ``MAX_CHORD``
iterations (the Jacobian is then taken at the new point).  Otherwise, and for the first point, Newton runs from the
point's own guess, as find_fixed_point would.  These iterations only
converge to a fixed point close to the neighbour's, so the warm start does
not jump to another branch where the neighbour's branch ends (Newton from
the neighbour did: the SLIP's high-apex gaits).  It does follow the branch
of the chunk's first point where several coexist.

The text is appended to the engine (kernel.py) by
:func:`locomotor.engine.codegen.engine_module`, so it is compiled and cached
with it.  It reaches the engine through ``_batch_buffers``,
``_batch_return`` and ``BATCH_SECTION`` only (the engine's ``_return_once``,
``options``, ``workspace_shape``, ``_new_records`` and ``SECTION``).
"""
from __future__ import annotations

# Outcome codes of one point (the Python layer keeps their messages:
# locomotor.sweep.OUTCOMES); 0 and 1 are converged.
FP_CONVERGED = 0
FP_MAP_ACCURACY = 1
FP_MAP_UNDEFINED = 2
FP_STENCIL_UNDEFINED = 3
FP_NO_DECREASE = 4
FP_SINGULAR = 5
FP_MAX_ITER = 6

# Newton iterations in a row that do not halve the least residual so far
# before a residual below the noise floor counts as the map's accuracy (the
# best iterate is the point): on a smooth map each iteration cuts it by far
# more until tol; on the hexapod's apex map (54 states, hundreds of events a
# return) it wanders between 4e-11 and 1e-9 after the third iteration, at
# rtol 1e-10.  find_fixed_point reads it from here.
STALLED_ITERATIONS = 4

_CODES = ("FP_CONVERGED", "FP_MAP_ACCURACY", "FP_MAP_UNDEFINED", "FP_STENCIL_UNDEFINED", "FP_NO_DECREASE",
          "FP_SINGULAR", "FP_MAX_ITER", "STALLED_ITERATIONS")

# the compiled code gets the codes above, written once, as its own constants
_SOURCE = "\n" + "".join(f"{name} = {globals()[name]}\n" for name in _CODES) + '''MAX_CHORD = 10

# The engine's calling convention is known here only: these three names.
BATCH_SECTION = SECTION


@njit(cache=True)
def _batch_buffers(T):
    """Workspace, lift buffer and (empty) records for one return at a time."""
    return np.empty(workspace_shape(T, False)), np.zeros(T.nmax), _new_records(T.nmax, 1, 1)


@njit(cache=True)
def _batch_return(T, z, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, z_out, recs):
    """One return of the section: (status, period); z_out is the image."""
    return _return_once(T, z, p, s, sec, sec_mode, sec_event, options(fopts, iopts), W, x0, z_out, recs)


@njit(cache=True, _nrt=False)
def _solve_shifted(J, rhs, d, A, dz):
    """dz = (J - I)^-1 rhs by Gaussian elimination with partial pivoting
    (A is scratch); False when a pivot is exactly zero (singular)."""
    for i in range(d):
        for j in range(d):
            A[i, j] = J[i, j] - (1.0 if i == j else 0.0)
        dz[i] = rhs[i]
    for c in range(d):
        piv = c
        for r in range(c + 1, d):
            if abs(A[r, c]) > abs(A[piv, c]):
                piv = r
        if A[piv, c] == 0.0:
            return False
        if piv != c:
            for j in range(d):
                tmp = A[c, j]
                A[c, j] = A[piv, j]
                A[piv, j] = tmp
            tmp = dz[c]
            dz[c] = dz[piv]
            dz[piv] = tmp
        for r in range(c + 1, d):
            f = A[r, c] / A[c, c]
            if f != 0.0:
                for j in range(c, d):
                    A[r, j] -= f * A[c, j]
                dz[r] -= f * dz[c]
    for c in range(d - 1, -1, -1):
        acc = dz[c]
        for j in range(c + 1, d):
            acc -= A[c, j] * dz[j]
        dz[c] = acc / A[c, c]
    return True


@njit(cache=True)
def _stencil_jacobian(T, z, h, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, zi, recs, J):
    """Central differences of the map at z with steps h into J; 0 or the
    status of the first failed return."""
    d = z.shape[0]
    for i in range(d):
        for sgn in range(2):
            for q in range(d):
                zi[q] = z[q]
            zi[i] += h[i] if sgn == 0 else -h[i]
            st, _ = _batch_return(T, zi, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, recs)
            if st != BATCH_SECTION:
                return st
            for q in range(d):
                if sgn == 0:
                    J[q, i] = zc[q]
                else:
                    J[q, i] = (J[q, i] - zc[q]) / (2.0 * h[i])
    return 0


@njit(cache=True)
def _newton_point(T, guess, p, s, sec, sec_mode, sec_event, fopts, iopts, tol, max_iter,
                  fd_step, noise_floor, W, x0, recs, z_out, J_out):
    """find_fixed_point's Newton iteration from ``guess``; writes the point
    and the Jacobian at it; returns (outcome, residual, iterations, period,
    status of the failed return or 0)."""
    d = guess.shape[0]
    z = guess.copy()
    h = np.empty(d)
    for i in range(d):
        h[i] = fd_step * max(1.0, abs(z[i]))
    zc = np.empty(d)
    zi = np.empty(d)
    f0 = np.empty(d)
    rhs = np.empty(d)
    dz = np.zeros(d)
    z_prev = np.empty(d)
    J = np.empty((d, d))
    J_prev = np.empty((d, d))
    A = np.empty((d, d))
    res_prev = np.inf
    have_prev = False
    halvings = 0
    period = np.nan
    stalled = 0
    for it in range(1, max_iter + 1):
        st, per = _batch_return(T, z, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, recs)
        ok = st == BATCH_SECTION
        res = np.inf
        if ok:
            res = 0.0
            for i in range(d):
                f0[i] = zc[i]
                res = max(res, abs(zc[i] - z[i]))
        # a residual wandering at the map's noise: stop at the best iterate,
        # this one or the last accepted (accepted residuals only fall)
        if res <= 0.5 * res_prev:
            stalled = 0
        else:
            stalled += 1
        if stalled >= STALLED_ITERATIONS:
            current = res < res_prev
            best = z if current else z_prev
            best_res = res if current else res_prev
            zscale = 1.0
            for i in range(d):
                zscale = max(zscale, abs(best[i]))
            if best_res <= noise_floor * zscale:
                for i in range(d):
                    z_out[i] = best[i]
                if not current:
                    for i in range(d):
                        for j in range(d):
                            J_out[i, j] = J_prev[i, j]
                    return FP_MAP_ACCURACY, res_prev, it, period, 0
                fail = _stencil_jacobian(T, z, h, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, zi,
                                         recs, J_out)
                if fail != 0:
                    J_out[:, :] = np.nan
                return FP_MAP_ACCURACY, res, it, per, fail
        if have_prev and not res < res_prev * (1 + 1e-9) + 1e-300:
            # the last step made things worse: halve it and try again
            halvings += 1
            if halvings > 12:
                zscale = 1.0
                for i in range(d):
                    zscale = max(zscale, abs(z_prev[i]))
                for i in range(d):
                    z_out[i] = z_prev[i]
                if res_prev <= noise_floor * zscale:
                    for i in range(d):
                        for j in range(d):
                            J_out[i, j] = J_prev[i, j]
                    return FP_MAP_ACCURACY, res_prev, it, period, 0
                return FP_NO_DECREASE, res_prev, it, np.nan, 0
            for i in range(d):
                dz[i] = 0.5 * dz[i]
                z[i] = z_prev[i] + dz[i]
            continue
        if not ok:
            for i in range(d):
                z_out[i] = z[i]
            return FP_MAP_UNDEFINED, np.nan, it, np.nan, st
        halvings = 0
        period = per
        zscale = 1.0
        for i in range(d):
            zscale = max(zscale, abs(z[i]))
        fail = _stencil_jacobian(T, z, h, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, zi, recs, J)
        for i in range(d):
            z_out[i] = z[i]
        if res <= tol * zscale:
            for i in range(d):
                for j in range(d):
                    J_out[i, j] = J[i, j] if fail == 0 else np.nan
            return FP_CONVERGED, res, it, period, fail
        if fail != 0:
            return FP_STENCIL_UNDEFINED, res, it, period, fail
        for i in range(d):
            rhs[i] = z[i] - f0[i]
        if not _solve_shifted(J, rhs, d, A, dz):
            return FP_SINGULAR, res, it, period, 0
        res_prev = res
        have_prev = True
        for i in range(d):
            z_prev[i] = z[i]
            z[i] = z[i] + dz[i]
            for j in range(d):
                J_prev[i, j] = J[i, j]
    st, per = _batch_return(T, z, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, recs)
    res = np.nan
    if st == BATCH_SECTION:
        res = 0.0
        for i in range(d):
            res = max(res, abs(zc[i] - z[i]))
    for i in range(d):
        z_out[i] = z[i]
    return FP_MAX_ITER, res, max_iter, per, 0 if st == BATCH_SECTION else st


@njit(cache=True)
def _chord_point(T, start, J0, p, s, sec, sec_mode, sec_event, fopts, iopts, tol, max_chord, fd_step,
                 W, x0, recs, z_out, J_out):
    """Quasi-Newton iterations from a neighbour's fixed point, starting with
    the neighbour's Jacobian and improving it by Broyden's update (one
    return per iteration instead of 1 + 2d); True with the point, its own
    stencil Jacobian, residual, iterations and period when they reach
    find_fixed_point's tolerance while the residual at least halves at every
    iteration."""
    d = start.shape[0]
    z = start.copy()
    Jb = J0.copy()
    zc = np.empty(d)
    zi = np.empty(d)
    rhs = np.empty(d)
    dz = np.empty(d)
    r_old = np.empty(d)
    A = np.empty((d, d))
    h = np.empty(d)
    res_prev = np.inf
    for it in range(1, max_chord + 1):
        st, per = _batch_return(T, z, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, recs)
        if st != BATCH_SECTION:
            return False, np.nan, it, np.nan
        res = 0.0
        zscale = 1.0
        for i in range(d):
            res = max(res, abs(zc[i] - z[i]))
            zscale = max(zscale, abs(z[i]))
        if res <= tol * zscale:
            # find_fixed_point's stencil step: fd_step relative to the start
            for i in range(d):
                h[i] = fd_step * max(1.0, abs(start[i]))
            if _stencil_jacobian(T, z, h, p, s, sec, sec_mode, sec_event, fopts, iopts, W, x0, zc, zi, recs,
                                 J_out) != 0:
                return False, np.nan, it, np.nan
            for i in range(d):
                z_out[i] = z[i]
            return True, res, it, per
        if not res < 0.5 * res_prev:
            return False, np.nan, it, np.nan
        if it > 1:
            # Broyden: Jb += (dR - Jb dz) dz^T / |dz|^2 with the step just taken
            nrm = 0.0
            for i in range(d):
                nrm += dz[i] * dz[i]
            if nrm > 0.0:
                for i in range(d):
                    acc = zc[i] - r_old[i]
                    for j in range(d):
                        acc -= Jb[i, j] * dz[j]
                    for j in range(d):
                        Jb[i, j] += acc * dz[j] / nrm
        res_prev = res
        for i in range(d):
            rhs[i] = z[i] - zc[i]
            r_old[i] = zc[i]
        if not _solve_shifted(Jb, rhs, d, A, dz):
            return False, np.nan, it, np.nan
        for i in range(d):
            z[i] += dz[i]
    return False, np.nan, max_chord, np.nan


@njit(cache=True)
def fixed_point_batch(tables, G, P, S, N, warm, sec, sec_mode, sec_event, fopts, iopts, tol, max_iter,
                      fd_step, noise_floor):
    """Fixed points of the return map for every row of G (guesses), P
    (parameter vectors) and S (section constants), in row order; N: each
    row's grid neighbours among the earlier rows, nearest first (-1: none),
    the warm starts' candidates.

    Returns the points (NaN rows where no iterate was defined), the
    Jacobians at them, residuals, iterations, periods, outcome codes, the
    status of the return that failed (0: none) and whether the point was
    warm-started from an earlier row."""
    T = named_tables(tables)
    m, d = G.shape
    W, x0, recs = _batch_buffers(T)
    Z = np.full((m, d), np.nan)
    Jac = np.full((m, d, d), np.nan)
    residual = np.full(m, np.nan)
    iterations = np.zeros(m, dtype=np.int64)
    period = np.full(m, np.nan)
    outcome = np.zeros(m, dtype=np.int64)
    status = np.zeros(m, dtype=np.int64)
    warm_started = np.zeros(m, dtype=np.bool_)
    p = np.empty(P.shape[1])
    s = np.empty(S.shape[1])
    start = np.empty(d)
    last = np.empty(d)
    Jlast = np.empty((d, d))
    solved = np.zeros(m, dtype=np.bool_)
    last_row = -1
    z = np.empty(d)
    J = np.empty((d, d))
    for r in range(m):
        for i in range(P.shape[1]):
            p[i] = P[r, i]
        for i in range(S.shape[1]):
            s[i] = S[r, i]
        done = False
        from_last = False
        near = -1
        for c in range(N.shape[1]):
            q = N[r, c]
            if q >= 0 and solved[q]:
                near = q
                break
        # the nearest solved neighbour, then the last solved point however far
        # back (the one start before neighbours were known: what it solved
        # stays solved)
        for attempt in range(2):
            src = near if attempt == 0 else last_row
            if not warm or done or src < 0 or (attempt == 1 and near == last_row):
                continue
            for i in range(d):
                last[i] = Z[src, i]
                for j in range(d):
                    Jlast[i, j] = Jac[src, i, j]
            ok, res, its, per = _chord_point(T, last, Jlast, p, s, sec, sec_mode, sec_event, fopts, iopts, tol,
                                             MAX_CHORD, fd_step, W, x0, recs, z, J)
            if ok:
                oc, fst, from_last, done = FP_CONVERGED, 0, True, True
        if not done:
            for i in range(d):
                start[i] = G[r, i]
            oc, res, its, per, fst = _newton_point(T, start, p, s, sec, sec_mode, sec_event, fopts, iopts,
                                                   tol, max_iter, fd_step, noise_floor, W, x0, recs, z, J)
        outcome[r] = oc
        residual[r] = res
        iterations[r] = its
        period[r] = per
        status[r] = fst
        warm_started[r] = from_last
        for i in range(d):
            Z[r, i] = z[i]
            for j in range(d):
                Jac[r, i, j] = J[i, j] if oc <= FP_MAP_ACCURACY else np.nan
        if oc <= FP_MAP_ACCURACY and np.isfinite(J[0, 0]):
            solved[r] = True
            last_row = r
    return Z, Jac, residual, iterations, period, outcome, status, warm_started
'''


def batch_source() -> str:
    return "# " + "-" * 70 + " generated by locomotor/engine/batch.py\n" + _SOURCE
