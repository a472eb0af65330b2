"""How robust a gait is, beyond its eigenvalues.

Eigenvalues say whether a gait recovers from an infinitesimal push.  The
measures here say how large a push it survives and how to change the design
so that it survives more:

* :func:`basin`: the basin of attraction of a fixed point on its section
  (Schwab & Wisse 2001 for the simplest walker): every point of a grid
  iterated up to N returns and classified as converging to the gait, settling
  on another orbit, failing, or undecided;
* :func:`viability`: the viability kernel of a model with an action chosen
  once per return (Heim & Sproewitz 2019): the grid states from which some
  sequence of actions never fails, and each state's share of viable actions;
* :func:`gait_sensitivity`: the gait sensitivity norm (Hobbelen & Wisse
  2007), the 2-norm of the gait indicators' linearised response to a unit
  disturbance at one return, over all the returns that follow;
* :func:`eigenvalue_gradients`: the derivative of every eigenvalue of the
  fixed point with respect to the parameters (implicit differentiation of
  the fixed point, the directional derivative of the Jacobian along it, and
  the eigenvector formula d lambda = w^H dJ v / w^H v);
* :func:`optimise_eigenvalues`: max |lambda| minimised within parameter
  bounds by a gradient method (L-BFGS-B) on those gradients.

All of them work on any :class:`ReturnMap`: the model enters only through
its map.  Every return is computed by the compiled batch of the map (one
call into compiled code per iterate of the whole grid).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ..engine import status as st
from ..model import INT64_MAX, ModelError, check_integer, check_number
from ..simulate import Outcome, simulate
from ..suggest import did_you_mean
from .differences import central_points, central_steps, columns_from_rows
from .returnmap import ReturnMap, outcome_of_return
from .stability import FixedPointResult, find_fixed_point, jacobian_fd, jacobian_variational

__all__ = [
    "BASIN_LABELS", "BASIN_ALGORITHM", "VIABILITY_ALGORITHM", "BasinResult", "basin", "classify_basin_points",
    "check_basin_settings", "point_of", "viability_next_indices", "viability_kernel", "check_actions", "grid_axes", "ViabilityResult", "viability", "FAILS_AT_ONCE", "LEAVES_GRID",
    "GaitSensitivity", "gait_sensitivity", "gait_sensitivity_norm",
    "EigenvalueGradients", "eigenvalue_gradients", "EigenvalueOptimum", "optimise_eigenvalues",
]

# a basin point's label: what its iterates did
CONVERGES, OTHER_ORBIT, FAILS, UNDECIDED = 0, 1, 2, 3
BASIN_LABELS = {CONVERGES: "converges", OTHER_ORBIT: "other orbit", FAILS: "fails", UNDECIDED: "undecided"}

# The versions of the rules below, written into a store's spec: raise one when
# a change can move a point's stored numbers (a basin label, return count,
# period or status; a viability image's index), so that a store written under
# the old rule is refused instead of being completed under the new one.
BASIN_ALGORITHM = 1
VIABILITY_ALGORITHM = 1


def point_of(rmap: ReturnMap, z) -> np.ndarray:
    return rmap.point(z.z if isinstance(z, FixedPointResult) else z)


def grid_axes(rmap: ReturnMap, grid: Mapping[str, Sequence[float]]) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """The axes of a grid over the section's coordinates (every coordinate
    named, each axis increasing) and its points, one row each (C order)."""
    if not isinstance(grid, Mapping):
        raise ModelError(f"grid must map each coordinate ({', '.join(rmap.coords)}) to its values")
    unknown = [c for c in grid if c not in rmap.coords]
    if unknown:
        raise ModelError(f"grid: unknown coordinate {unknown[0]!r}; coordinates: {', '.join(rmap.coords)}")
    missing = [c for c in rmap.coords if c not in grid]
    if missing:
        raise ModelError(f"grid needs values for coordinate {missing[0]!r} (coordinates: {', '.join(rmap.coords)})")
    axes = []
    for c in rmap.coords:
        try:
            ax = np.asarray(grid[c], dtype=np.float64).ravel()
        except (TypeError, ValueError):
            raise ModelError(f"grid[{c!r}] must be numbers") from None
        if ax.size < 2 or not np.all(np.isfinite(ax)) or not np.all(np.diff(ax) > 0):
            raise ModelError(f"grid[{c!r}]: allowed: at least 2 finite values, increasing")
        axes.append(ax)
    return tuple(axes), _grid_points(axes)


def _grid_points(axes) -> np.ndarray:
    """The points of the grid of ``axes``, one row each, in C order (the
    order of a grid-shaped result's ravel)."""
    return np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)


# a grid point the section's own check refuses (an apex below touchdown
# height): no return starts from it
NOT_ON_SECTION = -1


def _on_section(rmap: ReturnMap, Z: np.ndarray, among: np.ndarray | None = None) -> np.ndarray:
    """Which rows of Z the section's check accepts (all where it has none),
    checking only the rows in ``among`` (a mask; the others are refused)."""
    check = rmap.section.check
    ok = np.all(np.isfinite(Z), axis=1)
    if among is not None:
        ok &= among
    if check is None:
        return ok
    for i in np.flatnonzero(ok):
        try:
            check(dict(zip(rmap.coords, Z[i].tolist())), rmap.params, rmap.fixed)
        except ModelError:
            ok[i] = False
    return ok


# ---------------------------------------------------------------------------
# basins of attraction

@dataclass(frozen=True)
class BasinResult:
    """The basin of attraction of ``fixed_point`` on a grid of its section.

    ``label`` (grid-shaped): :data:`BASIN_LABELS` keys; ``returns``: the
    returns a point took to come within ``tol`` of the fixed point (to close
    its other orbit, or to fail), -1 if undecided; ``period``: the period of
    an other orbit (0 elsewhere); ``status``: the engine status of a failing
    point's last return (:meth:`outcome`).

    Attributes
    ----------
    rmap : ReturnMap
        The map iterated (:meth:`outcome` runs a failing point again on it).
    coords : tuple of str
        The section's coordinates, the grid's dimensions in order.
    axes : tuple of numpy.ndarray
        Each coordinate's grid values, increasing.
    fixed_point : numpy.ndarray
        The gait's point z* on the section.
    label : numpy.ndarray
        Grid-shaped int8: each point's :data:`BASIN_LABELS` key.
    returns : numpy.ndarray
        Grid-shaped int64: the returns that decided the point, -1 if undecided.
    period : numpy.ndarray
        Grid-shaped int64: an other orbit's period, 0 elsewhere.
    status : numpy.ndarray
        Grid-shaped int64: a failing point's last engine status (-1: refused by the section's check), 0 elsewhere.
    max_returns : int
        Returns iterated per point at most.
    tol : float
        The convergence tolerance (relative to max(1, |z*|)).
    max_period : int
        The longest other orbit recognised.
    store : str or None
        The zarr store it was computed in and read from (None: computed in memory).
    points_computed : int or None
        The points this call computed (0: all were stored before).
    """

    rmap: ReturnMap = field(repr=False)
    coords: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    fixed_point: np.ndarray
    label: np.ndarray
    returns: np.ndarray
    period: np.ndarray
    status: np.ndarray
    max_returns: int
    tol: float
    max_period: int = 8
    # the zarr store it was computed in and read from (None: computed in memory),
    # and how many of its points this call computed (0: all were stored before)
    store: str | None = None
    points_computed: int | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return self.label.shape

    def counts(self) -> dict[str, int]:
        return {name: int(np.count_nonzero(self.label == k)) for k, name in BASIN_LABELS.items()}

    @property
    def fraction(self) -> float:
        """The share of grid points that converge to the gait."""
        return float(np.mean(self.label == CONVERGES))

    @property
    def area(self) -> float:
        """The basin's measure on the grid (area for two coordinates): the
        converging points' cells, each cell the product of its axes' local
        spacings (half-cells at the grid's edges)."""
        widths = [np.gradient(ax) for ax in self.axes]
        cell = widths[0]
        for w in widths[1:]:
            cell = np.multiply.outer(cell, w)
        return float(np.sum(np.where(self.label == CONVERGES, cell, 0.0)))

    @property
    def boundary_distance(self) -> float:
        """The Euclidean distance (in the coordinates' units) from the fixed
        point to the nearest grid point that does not converge to it (inf if
        every point converges): the largest push, on this grid's resolution,
        that the gait surely survives."""
        out = _grid_points(self.axes)[self.label.ravel() != CONVERGES]
        if not len(out):
            return math.inf
        return float(np.min(np.linalg.norm(out - self.fixed_point, axis=1)))

    def outcome(self, index) -> str:
        """What happened to the point at grid ``index`` (a tuple), in words."""
        k = int(self.label[index])
        if k == FAILS and int(self.status[index]) == NOT_ON_SECTION:
            return "not a point of the section (its check refuses it): no return starts there"
        if k == FAILS:
            return f"fails at return {int(self.returns[index])}: {self._failure(index)}"
        if k == CONVERGES:
            return f"converges to the gait in {int(self.returns[index])} returns"
        if k == OTHER_ORBIT:
            return f"settles on another orbit of period {int(self.period[index])} after {int(self.returns[index])} returns"
        return f"undecided after {self.max_returns} returns"

    def _failure(self, index) -> Outcome:
        """How the point at ``index`` failed, its terminal event named: the
        batch keeps statuses only, so the point is run again by
        :func:`simulate` (the same lift, parameters and settings)."""
        rm = self.rmap
        z = np.array([ax[i] for ax, i in zip(self.axes, np.atleast_1d(index))])
        mode_index, x = rm.engine.lift(rm.section_index, z, rm.p, rm.s)
        mode = rm.model.modes[mode_index]
        traj = simulate(rm.model, x[: mode.dim], mode.name, rm.params, section=f"{rm.section.mode}.{rm.section.event}",
                        crossings=int(self.returns[index]), t_end=rm.t_max * int(self.returns[index]), opts=rm.opts,
                        record_every=0)
        return traj.outcome if not traj.outcome.ok else outcome_of_return(rm.model, int(self.status[index]))

    def to_xarray(self):
        import xarray as xr  # the optional 'sweep' extra

        dims = list(self.coords)
        coords = {c: ax for c, ax in zip(self.coords, self.axes)}
        return xr.Dataset(
            {"label": (dims, self.label), "returns": (dims, self.returns), "period": (dims, self.period),
             "status": (dims, self.status)},
            coords=coords,
            attrs={"model": self.rmap.model.name, "section": self.rmap.section.name, "max_returns": self.max_returns,
                   "tol": self.tol, "labels": "; ".join(f"{k}: {v}" for k, v in BASIN_LABELS.items()),
                   "fixed_point": self.fixed_point.tolist()},
        )

    def __repr__(self) -> str:
        counts = ", ".join(f"{v} {k}" for k, v in self.counts().items() if v)
        return (f"<BasinResult {self.rmap.model.name} on {self.rmap.section.name} ({' x '.join(map(str, self.shape))} "
                f"points): {counts}; {100 * self.fraction:.1f} % converge, nearest non-converging point "
                f"{self.boundary_distance:.4g} from the gait>")


def check_basin_settings(max_returns, tol, max_period) -> tuple[int, float, int]:
    return (check_integer("max_returns", max_returns, 1, INT64_MAX), check_number("tol", tol, 0.0, 1.0),
            check_integer("max_period", max_period, 1, 1000))


def basin(rmap: ReturnMap, fixed_point, grid: Mapping[str, Sequence[float]], *, max_returns: int = 50,
          tol: float = 1e-6, max_period: int = 8) -> BasinResult:
    """Iterate every point of ``grid`` (coordinate name -> increasing
    values) up to ``max_returns`` times and classify it.

    A point *converges* once an iterate is within ``tol`` (max norm,
    relative to max(1, |z*|)) of ``fixed_point``; it settles on an *other
    orbit* of period p <= ``max_period`` once an iterate repeats the one p
    returns before to within tol / 100 while staying farther than tol from
    the fixed point (the stricter closing tolerance keeps a slowly
    converging point, |lambda| < 0.99, from being taken for an orbit of its
    own); it *fails* when a return is undefined (the model fell, or the
    section was not reached: :meth:`BasinResult.outcome` says which); else
    it is *undecided*.  A grid point the section's check refuses (an apex
    below touchdown height) fails at return 0.

    This computes the whole grid in memory, one compiled batch per iterate;
    ``locomotor.basin`` (:func:`locomotor.sweep.robustness.basin`) takes the
    same arguments and can store, resume and spread the grid over processes.
    """
    max_returns, tol, max_period = check_basin_settings(max_returns, tol, max_period)
    zstar = point_of(rmap, fixed_point)
    axes, Z = grid_axes(rmap, grid)
    label, returns, period, status = classify_basin_points(rmap, zstar, Z, max_returns, tol, max_period)
    shape = tuple(len(ax) for ax in axes)
    return BasinResult(rmap, rmap.coords, axes, zstar, label.reshape(shape), returns.reshape(shape),
                       period.reshape(shape), status.reshape(shape), max_returns, tol, max_period,
                       points_computed=len(Z))


def classify_basin_points(rmap: ReturnMap, zstar: np.ndarray, Z: np.ndarray, max_returns: int, tol: float,
                          max_period: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`basin`'s rule on the rows of Z (settings checked): the label,
    returns, period and status of each row.  A row's numbers depend on that
    row alone, so any split of a grid into parts gives the same bits."""
    n, d = Z.shape
    scale = tol * max(1.0, float(np.max(np.abs(zstar))))
    label = np.full(n, UNDECIDED, dtype=np.int8)
    returns = np.full(n, -1, dtype=np.int64)
    period = np.zeros(n, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    # the last max_period + 1 iterates of each point, a ring: iterate k in slot k % slots
    slots = max_period + 1
    history = np.full((slots, n, d), np.nan)
    near = np.max(np.abs(Z - zstar), axis=1) <= scale
    label[near], returns[near] = CONVERGES, 0
    outside = ~_on_section(rmap, Z)
    label[outside], returns[outside], status[outside] = FAILS, 0, NOT_ON_SECTION
    active = np.flatnonzero(~near & ~outside)
    z = Z[active]
    history[0, active] = z
    for k in range(1, max_returns + 1):
        if not len(active):
            break
        out, _, statuses = rmap.batch(z)
        failed = statuses != st.SECTION
        label[active[failed]], returns[active[failed]], status[active[failed]] = FAILS, k, statuses[failed]
        history[k % slots, active] = out
        dist = np.max(np.abs(out - zstar), axis=1)
        done = failed | (dist <= scale)
        conv = ~failed & (dist <= scale)
        label[active[conv]], returns[active[conv]] = CONVERGES, k
        for p in range(1, min(max_period, k) + 1):
            closes = ~done & (np.max(np.abs(out - history[(k - p) % slots, active]), axis=1) <= scale / 100)
            if closes.any():
                # an orbit that closes after p returns may be one of period q | p that closed
                # less tightly: its period is the least such q within tol
                least = np.full(int(closes.sum()), p)
                for q in range(p - 1, 0, -1):
                    if p % q == 0:
                        gap = np.max(np.abs(out[closes] - history[(k - q) % slots, active[closes]]), axis=1)
                        least = np.where(gap <= scale, q, least)
                label[active[closes]], returns[active[closes]], period[active[closes]] = OTHER_ORBIT, k, least
            done |= closes
        active, z = active[~done], out[~done]
    return label, returns, period, status


# ---------------------------------------------------------------------------
# viability

@dataclass(frozen=True)
class ViabilityResult:
    """The viability kernel of a grid of section states under an action
    (a parameter set anew at every return).

    ``next_index`` (states x actions): the grid state nearest to each
    state's image under each action; :data:`FAILS_AT_ONCE` (-1) where the
    return fails (or the state is no point of the section under that
    action), :data:`LEAVES_GRID` (-2) where its image lies outside the grid; ``viable`` (states x actions): the action keeps the state in
    the kernel; ``kernel`` (grid-shaped): some action sequence from the
    state never fails; ``measure`` (grid-shaped): the share of actions that
    are viable there (0 outside the kernel).

    Attributes
    ----------
    coords : tuple of str
        The section's coordinates, the grid's dimensions in order.
    axes : tuple of numpy.ndarray
        Each coordinate's grid values, increasing.
    action : str
        The parameter chosen anew at each return.
    actions : numpy.ndarray
        Its values.
    action_unit : str
        The parameter's unit.
    next_index : numpy.ndarray
        States x actions, int64: the flat grid index of each image, or a failure code (above).
    viable : numpy.ndarray
        States x actions, bool: the action keeps the state in the kernel.
    kernel : numpy.ndarray
        Grid-shaped, bool: the viability kernel.
    measure : numpy.ndarray
        Grid-shaped: the share of viable actions.
    sweeps : int
        The backward iterations over the grid until the kernel stopped shrinking.
    rmap : ReturnMap or None
        The map the images came from (the action at its stored value).
    store : str or None
        The zarr store it was computed in and read from (None: computed in memory).
    points_computed : int or None
        The (state, action) points this call computed.
    """

    coords: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    action: str
    actions: np.ndarray
    action_unit: str
    next_index: np.ndarray
    viable: np.ndarray
    kernel: np.ndarray
    measure: np.ndarray
    sweeps: int
    # the map the images came from (the action at its stored value), the store
    # the result was computed in and read from, and the points (state, action)
    # this call computed
    rmap: ReturnMap | None = field(default=None, repr=False)
    store: str | None = None
    points_computed: int | None = None

    @property
    def fraction(self) -> float:
        """The share of grid states in the kernel."""
        return float(np.mean(self.kernel))

    def __repr__(self) -> str:
        return (f"<ViabilityResult: {int(self.kernel.sum())} of {self.kernel.size} states viable "
                f"({100 * self.fraction:.1f} %), action {self.action!r} over {len(self.actions)} values "
                f"[{self.actions[0]:g}, {self.actions[-1]:g}], kernel after {self.sweeps} sweeps>")


FAILS_AT_ONCE, LEAVES_GRID = -1, -2


def _nearest_index(axes: tuple[np.ndarray, ...], Z: np.ndarray) -> np.ndarray:
    """The flat index of the grid point nearest each row of Z along every
    axis; LEAVES_GRID for a row outside the grid (beyond half a cell of its
    ends) or not finite."""
    idx = np.zeros(len(Z), dtype=np.int64)
    ok = np.all(np.isfinite(Z), axis=1)
    for j, ax in enumerate(axes):
        col = np.where(ok, Z[:, j], ax[0])
        i = np.clip(np.searchsorted(ax, col), 1, len(ax) - 1)
        i = np.where(np.abs(col - ax[i - 1]) <= np.abs(ax[i] - col), i - 1, i)
        half_lo, half_hi = 0.5 * (ax[1] - ax[0]), 0.5 * (ax[-1] - ax[-2])
        ok &= (col >= ax[0] - half_lo) & (col <= ax[-1] + half_hi)
        idx = idx * len(ax) + i
    return np.where(ok, idx, LEAVES_GRID)


def check_actions(rmap: ReturnMap, action: str, actions: Sequence[float]) -> np.ndarray:
    """The action's values as an array; a parameter of the model, finite."""
    if action not in rmap.model.param_names:
        raise ModelError(f"action {action!r} is not a parameter of {rmap.model.name!r}; "
                         f"parameters: {', '.join(rmap.model.param_names)}"
                         + did_you_mean(action, rmap.model.param_names))
    try:
        acts = np.asarray(actions, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ModelError("actions must be numbers") from None
    if acts.size < 1 or not np.all(np.isfinite(acts)):
        raise ModelError("actions: allowed: at least one finite value")
    return acts


def viability(rmap: ReturnMap, grid: Mapping[str, Sequence[float]], action: str,
              actions: Sequence[float]) -> ViabilityResult:
    """The viability kernel on ``grid`` (section coordinate -> values) when
    the parameter ``action`` takes any of ``actions`` afresh at each return.

    Each state's image under each action is snapped to the nearest grid
    state (vibly's brute-force discretisation); images that fail or leave
    the grid, and states the section's check refuses under that action (an
    apex below the touchdown height of that angle), are failures.  The kernel is the largest set of grid states
    from which some action leads back into the set (backward iteration
    from the whole grid until it no longer shrinks).

    This computes the whole grid in memory; ``locomotor.viability``
    (:func:`locomotor.sweep.robustness.viability`) takes the same arguments
    and can store, resume and spread the grid over processes.
    """
    acts = check_actions(rmap, action, actions)
    axes, Z = grid_axes(rmap, grid)
    nxt = viability_next_indices(rmap, axes, Z, action, acts)
    return viability_kernel(rmap, axes, action, acts, nxt, points_computed=nxt.size)


def viability_next_indices(rmap: ReturnMap, axes: tuple[np.ndarray, ...], Z: np.ndarray, action: str,
                           acts: np.ndarray) -> np.ndarray:
    """The grid index (flat, over ``axes``) nearest each row of Z's image
    under each action (rows x actions), :data:`FAILS_AT_ONCE` or
    :data:`LEAVES_GRID`.  Each entry depends on its row and action alone."""
    nxt = np.empty((len(Z), len(acts)), dtype=np.int64)
    for j, a in enumerate(acts):
        m = rmap.with_params(**{action: float(a)})
        out, _, statuses = m.batch(Z)
        idx = _nearest_index(axes, out)
        nxt[:, j] = np.where(_on_section(m, Z, among=statuses == st.SECTION), idx, FAILS_AT_ONCE)
    return nxt


def viability_kernel(rmap: ReturnMap, axes: tuple[np.ndarray, ...], action: str, acts: np.ndarray,
                     nxt: np.ndarray, **where) -> ViabilityResult:
    """The kernel of the images ``nxt`` (grid states x actions, from
    :func:`viability_next_indices` over the whole grid) and its measure."""
    kernel = np.ones(len(nxt), dtype=bool)
    sweeps = 0
    while True:
        sweeps += 1
        viable = (nxt >= 0) & kernel[np.maximum(nxt, 0)]
        new = kernel & viable.any(axis=1)
        if np.array_equal(new, kernel):
            break
        kernel = new
    viable &= kernel[:, None]
    shape = tuple(len(ax) for ax in axes)
    unit = next(q.unit for q in rmap.model.params if q.name == action)
    return ViabilityResult(rmap.coords, axes, action, acts, unit, nxt, viable, kernel.reshape(shape),
                           viable.mean(axis=1).reshape(shape), sweeps, rmap=rmap, **where)


# ---------------------------------------------------------------------------
# gait sensitivity norm

def gait_sensitivity_norm(A, B, C, D) -> tuple[float, np.ndarray]:
    """The gait sensitivity norm of the linear step-to-step system
    dz_{k+1} = A dz_k + B d_k, e_k = C dz_k + D d_k for a unit impulse
    d_0 = 1: sqrt(sum_k |e_k|^2) = sqrt(|D|^2 + B^T W B) with W the
    observability Gramian (A^T W A - W + C^T C = 0; A must be stable).
    Returns the norm and each indicator's share (its own 2-norm).

    Parameters
    ----------
    A : array_like
        n x n: the step-to-step Jacobian.
    B : array_like
        n numbers: the state's response to the disturbance.
    C : array_like
        m x n: the indicators' response to the state.
    D : array_like
        m numbers: the indicators' direct response to the disturbance.

    Returns
    -------
    norm : float
        The gait sensitivity norm.
    per : numpy.ndarray
        Each of the m indicators' own norm.

    Raises
    ------
    ModelError
        ``A`` not stable (max |lambda| >= 1).
    """
    from scipy.linalg import solve_discrete_lyapunov  # scipy.linalg only when asked (start-up time)

    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(len(A))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    D = np.asarray(D, dtype=float).reshape(len(C))
    rho = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    if not rho < 1.0:
        raise ModelError(f"the gait sensitivity norm needs a stable map: max |lambda| = {rho:.6g}; allowed: < 1")
    per = []
    for i in range(len(C)):
        W = solve_discrete_lyapunov(A.T, np.outer(C[i], C[i]))
        per.append(math.sqrt(max(0.0, D[i] ** 2 + float(B @ W @ B))))
    per = np.array(per)
    return float(np.sqrt(np.sum(per ** 2))), per


@dataclass(frozen=True)
class GaitSensitivity:
    """The gait sensitivity norm of a fixed point for one disturbance; the
    linearisation it came from (``A`` = DzP, ``B`` = dP/dd, indicators
    e = C dz + D d) and each indicator's own norm.

    Attributes
    ----------
    norm : float
        The gait sensitivity norm.
    indicators : tuple of str
        The indicators' names (a callable's ``__name__``, else "indicator").
    per_indicator : numpy.ndarray
        Each indicator's own norm.
    disturbance : str
        The disturbance in words ("parameter ..." or "push (...)").
    A : numpy.ndarray
        Coordinates x coordinates: the return map's Jacobian at the fixed point.
    B : numpy.ndarray
        Per coordinate: the next state's response to a unit disturbance.
    C : numpy.ndarray
        Indicators x coordinates: the indicators' response to the state.
    D : numpy.ndarray
        Per indicator: its direct response to a unit disturbance.
    """

    norm: float
    indicators: tuple[str, ...]
    per_indicator: np.ndarray
    disturbance: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def response(self, returns: int = 20) -> np.ndarray:
        """e_k for k = 0 .. returns-1 after a unit disturbance at return 0 (rows)."""
        out, dz = [], np.zeros(len(self.A))
        for k in range(returns):
            d = 1.0 if k == 0 else 0.0
            out.append(self.C @ dz + self.D * d)
            dz = self.A @ dz + self.B * d
        return np.array(out)

    def __repr__(self) -> str:
        parts = ", ".join(f"{n} {v:.4g}" for n, v in zip(self.indicators, self.per_indicator))
        return f"<GaitSensitivity to {self.disturbance}: norm {self.norm:.6g} ({parts})>"


def _indicator_values(rmap: ReturnMap, z_in: np.ndarray, out: np.ndarray, periods: np.ndarray,
                      indicators: Sequence) -> np.ndarray:
    cols = []
    for ind in indicators:
        if ind == "period":
            cols.append(periods)
        elif isinstance(ind, str):
            cols.append(out[:, rmap.coords.index(ind)])
        else:
            cols.append(np.array([float(ind(zi, zo, T)) for zi, zo, T in zip(z_in, out, periods)]))
    return np.stack(cols, axis=1)


def gait_sensitivity(rmap: ReturnMap, fixed_point, disturbance: str | Sequence[float],
                     indicators: Sequence[str | Callable] = ("period",), *, step: float = 1e-6) -> GaitSensitivity:
    """The gait sensitivity norm (Hobbelen & Wisse 2007) of ``fixed_point``.

    ``disturbance``: a parameter name (its value changed for one return,
    e.g. the floor height of the next step) or a direction in the section's
    coordinates (a push at the section).  ``indicators`` of each return: the
    return's time ``"period"`` (the step time), a section coordinate of the
    return's end point (e.g. apex height), or a callable ``f(z, z_next,
    period)``.  Derivatives by central differences of step ``step``
    (relative) through the compiled batch.

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    fixed_point : FixedPointResult, mapping of str to float, or sequence of float
        The gait's fixed point on the section.
    disturbance : str or sequence of float
        A parameter's name, or a direction (one number per section coordinate, finite).
    indicators : sequence of str or callable, optional
        The gait indicators (default: the period alone).
    step : float, optional
        The relative step of the central differences (default 1e-6).

    Returns
    -------
    GaitSensitivity
        The norm, each indicator's own norm and the linearisation A, B, C, D.

    Raises
    ------
    ModelError
        ``fixed_point`` no point of the section, a string indicator neither "period" nor a coordinate,
        ``disturbance`` neither a parameter nor a finite direction, the return map undefined at a difference
        point or at the disturbed parameter, or the map not stable at the fixed point
        (:func:`gait_sensitivity_norm`).
    """
    z = point_of(rmap, fixed_point)
    d = rmap.dim
    for ind in indicators:
        if isinstance(ind, str) and ind != "period" and ind not in rmap.coords:
            raise ModelError(f"indicator {ind!r}: allowed: 'period', a coordinate ({', '.join(rmap.coords)}) "
                             "or a callable f(z, z_next, period)")
    names = tuple(ind if isinstance(ind, str) else getattr(ind, "__name__", "indicator") for ind in indicators)
    h = central_steps(z, step)
    pts = central_points(z, h)
    out, periods, statuses = rmap.batch(pts)
    if np.any(statuses != st.SECTION):
        raise ModelError("gait_sensitivity: the return map is undefined next to the fixed point "
                         f"(step {step:g}); allowed: a smaller step")
    A = columns_from_rows(out, h)
    C = columns_from_rows(_indicator_values(rmap, pts, out, periods, indicators), h)
    if isinstance(disturbance, str):
        if disturbance not in rmap.model.param_names:
            raise ModelError(f"disturbance {disturbance!r}: allowed: a parameter of {rmap.model.name!r} "
                             f"({', '.join(rmap.model.param_names)}) or a direction in ({', '.join(rmap.coords)})")
        p0 = rmap.params[disturbance]
        hp = step * max(1.0, abs(p0))
        res = []
        for sgn in (1.0, -1.0):
            m = rmap.with_params(**{disturbance: p0 + sgn * hp})
            o, T, s_ = m.batch(z[None, :])
            if s_[0] != st.SECTION:
                raise ModelError(f"gait_sensitivity: the return map is undefined at {disturbance} = "
                                 f"{p0 + sgn * hp:.10g}")
            res.append((o, T))
        B = (res[0][0][0] - res[1][0][0]) / (2 * hp)
        Ep = _indicator_values(rmap, z[None, :], res[0][0], res[0][1], indicators)[0]
        Em = _indicator_values(rmap, z[None, :], res[1][0], res[1][1], indicators)[0]
        D = (Ep - Em) / (2 * hp)
        label = f"parameter {disturbance}"
    else:
        u = np.asarray(disturbance, dtype=float).ravel()
        if u.shape != (d,) or not np.all(np.isfinite(u)):
            raise ModelError(f"disturbance: allowed: a parameter name or {d} numbers (a direction in "
                             f"{', '.join(rmap.coords)})")
        # a push at the section enters the return it starts: B = A u, D = C u
        B, D = A @ u, C @ u
        label = "push (" + ", ".join(f"{c} {v:g}" for c, v in zip(rmap.coords, u)) + ")"
    # with the push inside return 0, dz_1 = B and e_0 = D; then e_k = C A^(k-1) B
    norm, per = gait_sensitivity_norm(A, B, C, D)
    return GaitSensitivity(norm, names, per, label, A, B, C, D)


# ---------------------------------------------------------------------------
# eigenvalue gradients and their optimisation

@dataclass(frozen=True)
class EigenvalueGradients:
    """d lambda_i / d p_j at a fixed point (``gradients``: eigenvalues x
    parameters, complex), with the fixed point's own derivative
    ``dz_dp`` (coordinates x parameters) and ``max_modulus_gradient``, the
    gradient of max |lambda|.

    Attributes
    ----------
    params : tuple of str
        The parameters differentiated by.
    z : numpy.ndarray
        The fixed point.
    eigenvalues : numpy.ndarray
        The eigenvalues of DR at ``z`` (complex).
    gradients : numpy.ndarray
        Eigenvalues x parameters (complex): d lambda_i / d p_j.
    dz_dp : numpy.ndarray
        Coordinates x parameters: dz*/dp.
    method : str
        The Jacobian used, "variational" or "fd".
    """

    params: tuple[str, ...]
    z: np.ndarray
    eigenvalues: np.ndarray
    gradients: np.ndarray
    dz_dp: np.ndarray
    method: str

    @property
    def max_modulus_gradient(self) -> np.ndarray:
        i = int(np.argmax(np.abs(self.eigenvalues)))
        lam = self.eigenvalues[i]
        return np.real(np.conj(lam) * self.gradients[i]) / abs(lam)

    def __repr__(self) -> str:
        g = ", ".join(f"{p} {v:.4g}" for p, v in zip(self.params, self.max_modulus_gradient))
        return (f"<EigenvalueGradients: max |lambda| {np.max(np.abs(self.eigenvalues)):.6g}, "
                f"its gradient: {g} ({self.method} Jacobians)>")


def _jacobian(rmap: ReturnMap, z: np.ndarray, method: str) -> np.ndarray:
    if method == "variational":
        return jacobian_variational(rmap, z)
    return jacobian_fd(rmap, z)[0]


def eigenvalue_gradients(rmap: ReturnMap, fixed_point, params: Sequence[str] | None = None, *,
                         method: str = "variational", step: float = 1e-4) -> EigenvalueGradients:
    """The derivative of every eigenvalue of DR at ``fixed_point`` with
    respect to each of ``params`` (default: all of the model's).

    The fixed point moves with p as dz*/dp = (I - J)^-1 dR/dp (implicit
    differentiation); the Jacobian's total derivative is its directional
    derivative along (dz*/dp, 1), by central differences of step ``step``
    (relative) of the ``method`` Jacobian ("variational": saltation matrices,
    smooth in the step; "fd"); then d lambda = w^H (dJ/dp) v / (w^H v) with
    the right and left eigenvectors v, w of a simple eigenvalue.

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    fixed_point : FixedPointResult, mapping of str to float, or sequence of float
        The fixed point.
    params : sequence of str, optional
        Parameters of the model (default: all of them).
    method : {"variational", "fd"}, optional
        The Jacobian: :func:`jacobian_variational` (the default) or :func:`jacobian_fd`.
    step : float, optional
        The relative parameter step, 0 < step < 1 (default 1e-4).

    Returns
    -------
    EigenvalueGradients
        The eigenvalues, their gradients and dz*/dp.

    Raises
    ------
    ModelError
        ``method`` not one of the two, ``step`` out of range, ``fixed_point`` no point of the section,
        a name of ``params`` not a parameter of the model, or the return map undefined at a parameter
        step.
    ReturnMapError
        A Jacobian's run not reaching the section.
    """
    if method not in ("variational", "fd"):
        raise ModelError(f"method = {method!r}; allowed: 'variational', 'fd'")
    step = check_number("step", step, 0.0, 1.0)
    z = point_of(rmap, fixed_point)
    names = tuple(rmap.model.param_names if params is None else params)
    for name in names:
        if name not in rmap.model.param_names:
            raise ModelError(f"unknown parameter {name!r} for model {rmap.model.name!r}; "
                             f"valid: {', '.join(rmap.model.param_names)}")
    d = rmap.dim
    J = _jacobian(rmap, z, method)
    lam, V = np.linalg.eig(J)
    lamw, W = np.linalg.eig(J.conj().T)
    # pair the left eigenvectors with the right ones: w_i belongs to conj(lambda_w) = lambda_i
    order = [int(np.argmin(np.abs(np.conj(lamw) - li))) for li in lam]
    W = W[:, order]
    grads = np.zeros((d, len(names)), dtype=complex)
    dz = np.zeros((d, len(names)))
    for j, name in enumerate(names):
        p0 = rmap.params[name]
        hp = step * max(1.0, abs(p0))
        plus, minus = rmap.with_params(**{name: p0 + hp}), rmap.with_params(**{name: p0 - hp})
        rp, rm_ = plus.step(z), minus.step(z)
        if not (rp.outcome.ok and rm_.outcome.ok):
            raise ModelError(f"eigenvalue_gradients: the return map is undefined at {name} = {p0:.10g} +- {hp:.3g}")
        dR_dp = (rp.z - rm_.z) / (2 * hp)
        dzj = np.linalg.solve(np.eye(d) - J, dR_dp)
        dJ = (_jacobian(plus, z + hp * dzj, method) - _jacobian(minus, z - hp * dzj, method)) / (2 * hp)
        dz[:, j] = dzj
        for i in range(d):
            v, w = V[:, i], W[:, i]
            grads[i, j] = (w.conj() @ dJ @ v) / (w.conj() @ v)
    return EigenvalueGradients(names, z, lam, grads, dz, method)


@dataclass(frozen=True)
class EigenvalueOptimum:
    """The result of :func:`optimise_eigenvalues`: the parameters reached,
    max |lambda| there, the fixed point, and the map evaluations it took
    (``evaluations``: gradient evaluations, each a fixed point and its
    gradients).

    Attributes
    ----------
    params : dict of str to float
        The parameters of the best point reached (the least max |lambda|).
    max_modulus : float
        max |lambda| there.
    z : numpy.ndarray
        Its fixed point.
    start_max_modulus : float
        max |lambda| at the first evaluation.
    evaluations : int
        The evaluations, trial points without a fixed point included.
    converged : bool
        Whether L-BFGS-B converged or the target was reached.
    message : str
        How the search ended, in words.
    history : tuple of float
        max |lambda| of every evaluation that found a fixed point, in order.
    """

    params: dict[str, float]
    max_modulus: float
    z: np.ndarray
    start_max_modulus: float
    evaluations: int
    converged: bool
    message: str
    history: tuple[float, ...]

    def __repr__(self) -> str:
        ps = ", ".join(f"{k} = {v:.6g}" for k, v in self.params.items())
        return (f"<EigenvalueOptimum max |lambda| {self.start_max_modulus:.6g} -> {self.max_modulus:.6g} in "
                f"{self.evaluations} evaluations ({self.message}): {ps}>")


def optimise_eigenvalues(rmap: ReturnMap, guess, bounds: Mapping[str, tuple[float, float]], *,
                         method: str = "variational", max_evaluations: int = 50,
                         target: float = 0.0) -> EigenvalueOptimum:
    """Minimise max |lambda| of the fixed point over the parameters of
    ``bounds`` (name -> (low, high)) with L-BFGS-B on
    :func:`eigenvalue_gradients`; each evaluation re-finds the fixed point
    from the last one (``guess`` for the first).  Stops at ``target`` (a
    max |lambda| good enough: near a deadbeat gait |lambda| has a kink at 0
    that a gradient method refines for many evaluations), after
    ``max_evaluations``, or where L-BFGS-B converges.  A trial point where
    no fixed point is found counts as an evaluation worse than the last
    one, so the search backs off from it (the message counts them); only a
    start without a fixed point is an error.

    Parameters
    ----------
    rmap : ReturnMap
        The map; the search starts from its parameters, clipped to ``bounds``.
    guess : FixedPointResult, mapping of str to float, or sequence of float
        A guess of the first fixed point.
    bounds : mapping of str to (float, float)
        Each parameter varied -> its (low, high), low < high.
    method : {"variational", "fd"}, optional
        The Jacobian of :func:`eigenvalue_gradients` (default "variational").
    max_evaluations : int, optional
        L-BFGS-B's limit on evaluations, 1 to 100000 (default 50).
    target : float, optional
        The max |lambda| to stop at, >= 0 (default 0).

    Returns
    -------
    EigenvalueOptimum
        The best point reached, with the search's record.

    Raises
    ------
    ModelError
        ``max_evaluations`` or ``target`` out of range, ``guess`` no point of the section, a name of
        ``bounds`` not a parameter of the model, low >= high, or no fixed point at the start; at an
        evaluation, as for :func:`eigenvalue_gradients`.
    ReturnMapError
        At an evaluation, as for :func:`eigenvalue_gradients`.
    """
    from scipy.optimize import minimize  # scipy.optimize only when asked (start-up time)

    max_evaluations = check_integer("max_evaluations", max_evaluations, 1, 100000)
    target = check_number("target", target, 0.0, math.inf, "low")
    names = tuple(bounds)
    for name in names:
        if name not in rmap.model.param_names:
            raise ModelError(f"bounds: unknown parameter {name!r} for model {rmap.model.name!r}")
        lo, hi = bounds[name]
        if not lo < hi:
            raise ModelError(f"bounds[{name!r}] = ({lo!r}, {hi!r}): allowed: low < high")
    x0 = np.array([rmap.params[n] for n in names])
    x0 = np.clip(x0, [bounds[n][0] for n in names], [bounds[n][1] for n in names])
    start_z = point_of(rmap, guess)
    state = {"z": start_z, "count": 0, "history": [], "best": None, "last": None, "no_gait": 0}

    def fun(x):
        state["count"] += 1
        m = rmap.with_params(**dict(zip(names, map(float, x))))
        fp = None
        for guess_z in (state["z"], start_z):   # the last fixed point, else the first guess
            try:
                fp = find_fixed_point(m, guess_z)
            except ModelError as exc:          # the guess is no point of the section there
                message = str(exc)
                continue
            if fp.converged:
                break
            message = fp.message
        if fp is None or not fp.converged:
            if state["last"] is None:
                raise _NoGait(message)
            # a trial point with no gait reads as a much worse one with the last
            # slope: the line search then backs off towards the last gait, as
            # from any rise (on the hopper L-BFGS-B's first step, a whole
            # gradient long, left every gait and so ended the search)
            state["no_gait"] += 1
            value, slope = state["last"]
            return value + 1.0, slope
        state["z"] = fp.z
        g = eigenvalue_gradients(m, fp, names, method=method)
        value = float(np.max(np.abs(g.eigenvalues)))
        state["history"].append(value)
        if state["best"] is None or value < state["best"][0]:
            state["best"] = (value, x.copy(), fp.z.copy())
        state["last"] = (value, g.max_modulus_gradient)
        if value <= target:
            raise _Reached
        return value, g.max_modulus_gradient

    try:
        res = minimize(fun, x0, jac=True, method="L-BFGS-B", bounds=[bounds[n] for n in names],
                       options={"maxfun": max_evaluations})
        converged, message = bool(res.success), str(res.message)
    except _Reached:
        converged, message = True, f"reached the target max |lambda| <= {target:g}"
    except _NoGait as exc:
        converged, message = False, f"no fixed point at a trial point: {exc}"
    if state["no_gait"]:
        message += f"; {state['no_gait']} trial points had no fixed point"
    start = state["history"][0] if state["history"] else math.nan
    if state["best"] is None:
        raise ModelError(f"optimise_eigenvalues: no fixed point at the start ({message})")
    value, x, z = state["best"]
    return EigenvalueOptimum(dict(zip(names, map(float, x))), value, z, start, state["count"], converged,
                             message, tuple(state["history"]))


class _NoGait(Exception):
    pass


class _Reached(Exception):
    pass
