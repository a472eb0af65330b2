"""Parameter identification from the stated properties of a periodic gait.

The unknowns are some of a model's parameters, each within bounds; the
data are *targets*: named functions of (model, parameters, fixed point,
stability) with a stated value and a tolerance, an equality or a bound
(``at_most`` / ``at_least``: the residual counts only where it is
violated).  For every trial parameter set the gait is the fixed point of
the return map, found by Newton from the last one (warm start predicted
to first order by the implicit function theorem, dz = (I - DR)^-1 dR, DR
the engine's Jacobian of the map, where the targets needed it), and its
stability the eigenvalues of DR (the variational equations by default),
computed only when a target asks.  The weighted residuals
(value - target) / tolerance are minimised by
``scipy.optimize.least_squares`` (trust region reflective, bounds), the
parameters scaled to [0, 1] over their bounds.  Derivatives with respect
to the parameters are central differences of the whole chain (fixed point
and eigenvalues tracked at each perturbed set): the engine has no
parameter sensitivities.

What the result says (:class:`Identification`):

* each target's value, residual and weighted residual, and whether it is
  met (|weighted residual| <= 1: within its tolerance);
* the singular values of the weighted Jacobian (scaled parameters), its
  numerical rank, and for each small singular value the parameter
  combination it leaves undetermined;
* each parameter's standard error and 95 % interval from
  cov = s^2 (J^T J)^-1, s^2 the residual variance RSS / (m - n) where
  there are more targets than parameters (the tolerances then only weight
  them; a bound target that holds is not counted), 1 otherwise (the
  tolerances as the data's standard deviations);
  a parameter is *identifiable* when J has full rank and its interval
  lies inside its bounds' width;
* conflicts: for every target not met, the targets (and active bounds)
  whose pull on the parameters opposes its own at the optimum (the
  stationarity condition J^T r = 0 balances them): those cannot be met
  together in this model within these bounds, to first order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ..model import INT64_MAX, LocomotorRuntimeError, ModelError, check_integer, check_number
from .returnmap import ReturnMap
from .stability import FixedPointResult, Stability, find_fixed_point, stability

__all__ = ["Target", "GaitPoint", "Identification", "TargetFit", "ParameterFit", "identify",
           "evaluate_targets"]

KINDS = ("equal", "at_most", "at_least")


@dataclass(frozen=True)
class Target:
    """A stated property of the gait: ``function(point)`` should equal
    ``value`` (``kind="equal"``) or not exceed / not fall below it, within
    ``tolerance`` (the weight is 1 / tolerance); ``source`` says where the
    value is stated.

    Parameters
    ----------
    name : str
        The target's name (unique among the targets of a fit).
    value : float
        The stated value.
    tolerance : float
        Its tolerance (> 0); the residual's weight is 1 / tolerance.
    function : callable
        ``function(point)`` of a :class:`GaitPoint`, the computed value.
    kind : {"equal", "at_most", "at_least"}, optional
        Whether the computed value should equal the stated one or bound it.
    source : str, optional
        Where the value is stated (a paper's table).
    unit : str, optional
        The value's unit.

    Raises
    ------
    ModelError
        The tolerance is not positive, the value not a number, or the kind unknown.
    """

    name: str
    value: float
    tolerance: float
    function: Callable[["GaitPoint"], float]
    kind: str = "equal"
    source: str = ""
    unit: str = ""

    def __post_init__(self):
        check_number(f"target {self.name!r} tolerance", self.tolerance, 0.0, math.inf)
        check_number(f"target {self.name!r} value", self.value)
        if self.kind not in KINDS:
            raise ModelError(f"target {self.name!r} kind = {self.kind!r}; allowed: {', '.join(KINDS)}")

    def residual(self, computed: float, value: float | None = None) -> float:
        """computed - value (``value`` default: the stated one), zero where a bound holds."""
        r = computed - (self.value if value is None else value)
        if self.kind == "at_most":
            r = max(r, 0.0)
        elif self.kind == "at_least":
            r = min(r, 0.0)
        return r


class GaitPoint:
    """What a target function sees: the map at the trial parameters, its
    fixed point, its ``stability`` (computed when a target or the next
    prediction first asks for it: targets of the gait alone cost no
    Jacobian), and a ``cache`` that targets share (a gait simulation, mode
    labels) within one parameter set.

    Parameters
    ----------
    rmap : ReturnMap
        The map at the trial parameters.
    fixed_point : FixedPointResult
        Its fixed point.
    stability_result : Stability, optional
        Its stability, if already computed.
    method : {"variational", "fd"}, optional
        How the stability is computed when first asked for.
    """

    def __init__(self, rmap: ReturnMap, fixed_point: FixedPointResult, stability_result: Stability | None = None,
                 method: str = "variational"):
        self.rmap, self.fixed_point, self.method = rmap, fixed_point, method
        self._stability = stability_result
        self.cache: dict = {}

    @property
    def stability(self) -> Stability:
        if self._stability is None:
            self._stability = stability(self.rmap, self.fixed_point, method=self.method)
        return self._stability

    @property
    def has_stability(self) -> bool:
        return self._stability is not None

    @property
    def model(self):
        return self.rmap.model

    @property
    def params(self) -> dict:
        return self.rmap.params

    @property
    def z(self) -> np.ndarray:
        return self.fixed_point.z

    def shared(self, key: str, compute: Callable[[], object]):
        if key not in self.cache:
            self.cache[key] = compute()
        return self.cache[key]


@dataclass(frozen=True)
class TargetFit:
    """How one target is met by an :class:`Identification`.

    Attributes
    ----------
    name : str
        The target's name.
    value : float
        The stated value.
    computed : float
        The value at the identified parameters.
    residual : float
        computed - value (0 for a bound that holds).
    weighted : float
        residual / tolerance.
    tolerance : float
        The target's tolerance.
    kind : str
        "equal", "at_most" or "at_least".
    source : str
        Where the value is stated.
    unit : str
        The value's unit.
    """
    name: str
    value: float
    computed: float
    residual: float
    weighted: float
    tolerance: float
    kind: str
    source: str
    unit: str

    @property
    def met(self) -> bool:
        return abs(self.weighted) <= 1.0

    def as_dict(self) -> dict:
        return {**self.__dict__, "met": self.met}


@dataclass(frozen=True)
class ParameterFit:
    """One identified parameter of an :class:`Identification`.

    Attributes
    ----------
    name : str
        The parameter.
    value : float
        Its identified value.
    start : float
        Its value at the start.
    low, high : float
        The bounds searched.
    std_error : float
        Its standard error (from the weighted Jacobian).
    interval95 : tuple of float
        Its 95 % confidence interval.
    at_bound : {"", "low", "high"}
        The bound it ended on, if any.
    identifiable : bool
        Whether the targets determine it.
    """
    name: str
    value: float
    start: float
    low: float
    high: float
    std_error: float
    interval95: tuple
    at_bound: str          # "", "low" or "high"
    identifiable: bool

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        d["interval95"] = list(self.interval95)
        return d


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes
    ----------
    params : dict
        Every parameter of the model at the identified values.
    z : numpy.ndarray
        The fixed point there.
    parameters : tuple of ParameterFit
        The identified parameters.
    targets : tuple of TargetFit
        How each target is met.
    singular_values : numpy.ndarray
        Of the weighted Jacobian of the targets by the parameters.
    rank : int
        Its numerical rank.
    undetermined : tuple
        (singular value, {parameter: component}) per rank deficiency.
    conflicts : tuple
        (unmet target, the targets or bounds opposing it).
    residual_variance : float
        The weighted residuals' variance.
    cost : float
        Half the sum of the squared weighted residuals.
    evaluations, jacobian_evaluations : int
        The residual and Jacobian evaluations taken.
    message : str
        The least-squares solver's message.
    success : bool
        Whether the solver converged.
    jacobian : numpy.ndarray
        The weighted Jacobian.
    """
    params: dict                   # the full parameter set at the optimum
    z: np.ndarray                  # its fixed point
    parameters: tuple              # ParameterFit per free parameter
    targets: tuple                 # TargetFit per target
    singular_values: np.ndarray    # of the weighted Jacobian in scaled parameters
    rank: int
    undetermined: tuple            # (singular value, {param: component}) per rank deficiency
    conflicts: tuple               # (unmet target, (opposing targets or bounds...))
    residual_variance: float
    cost: float                    # 0.5 * sum of squared weighted residuals
    evaluations: int
    jacobian_evaluations: int
    message: str
    success: bool
    jacobian: np.ndarray = field(default=None, repr=False)

    @property
    def well_posed(self) -> bool:
        return self.rank == len(self.parameters) and all(p.identifiable for p in self.parameters)

    def parameter(self, name: str) -> ParameterFit:
        for p in self.parameters:
            if p.name == name:
                return p
        raise ModelError(f"name = {name!r} is not a free parameter; free: "
                         f"{', '.join(p.name for p in self.parameters)}")

    def target(self, name: str) -> TargetFit:
        for t in self.targets:
            if t.name == name:
                return t
        raise ModelError(f"name = {name!r} is not a target; targets: {', '.join(t.name for t in self.targets)}")

    def as_dict(self) -> dict:
        return {
            "params": dict(self.params), "z": [float(v) for v in self.z],
            "parameters": [p.as_dict() for p in self.parameters],
            "targets": [t.as_dict() for t in self.targets],
            "singular_values": [float(s) for s in self.singular_values], "rank": self.rank,
            "undetermined": [{"singular_value": float(s), "combination": dict(c)} for s, c in self.undetermined],
            "conflicts": [{"target": t, "opposed_by": list(o)} for t, o in self.conflicts],
            "residual_variance": self.residual_variance, "cost": self.cost,
            "evaluations": self.evaluations, "jacobian_evaluations": self.jacobian_evaluations,
            "message": self.message, "success": self.success, "well_posed": self.well_posed,
        }

    def report(self) -> str:
        """A plain-text summary: targets, parameters, rank, conflicts."""
        lines = [f"{'target':<22}{'stated':>12}{'computed':>14}{'residual':>12}{'/tol':>8}  met  source"]
        for t in self.targets:
            op = {"equal": "", "at_most": "<=", "at_least": ">="}[t.kind]
            lines.append(f"{t.name:<22}{op + format(t.value, '.5g'):>12}{t.computed:>14.6g}{t.residual:>12.3g}"
                         f"{t.weighted:>8.2f}  {'yes' if t.met else 'NO ':<4} {t.source}")
        lines.append(f"{'parameter':<10}{'start':>12}{'identified':>14}{'95 % interval':>28}  bounds")
        for p in self.parameters:
            lo, hi = p.interval95
            flag = f"  at its {p.at_bound} bound" if p.at_bound else ""
            flag += "" if p.identifiable else "  NOT identifiable"
            lines.append(f"{p.name:<10}{p.start:>12.6g}{p.value:>14.6g}   [{lo:>11.5g}, {hi:>11.5g}]  "
                         f"[{p.low:g}, {p.high:g}]{flag}")
        lines.append("singular values of the weighted Jacobian (parameters scaled to their bounds): "
                     + ", ".join(f"{s:.3g}" for s in self.singular_values)
                     + f"; rank {self.rank} of {len(self.parameters)}")
        for s, comb in self.undetermined:
            lines.append(f"  undetermined (singular value {s:.2g}): "
                         + " ".join(f"{v:+.2f} {k}" for k, v in comb.items() if abs(v) > 0.1))
        for t, opp in self.conflicts:
            lines.append(f"  {t} cannot be met together with: {', '.join(opp) if opp else '(nothing found)'}")
        lines.append(f"cost {self.cost:.4g}, residual variance {self.residual_variance:.4g}; {self.evaluations} "
                     f"evaluations, {self.jacobian_evaluations} Jacobians; {self.message}")
        return "\n".join(lines)


def evaluate_targets(point: GaitPoint, targets: Sequence[Target]) -> np.ndarray:
    """The computed value of every target at ``point``.

    Parameters
    ----------
    point : GaitPoint
        The gait at trial parameters.
    targets : sequence of Target
        The targets.

    Returns
    -------
    numpy.ndarray
        One value per target.
    """
    return np.array([float(t.function(point)) for t in targets])


class _Chain:
    """Parameters -> fixed point -> stability -> target values, warm-started
    from the last set that had a fixed point."""

    def __init__(self, rmap, names, lows, highs, targets, method, fixed_point_tol):
        self.rmap, self.names, self.targets = rmap, tuple(names), tuple(targets)
        self.lows, self.highs = np.asarray(lows, float), np.asarray(highs, float)
        self.method, self.tol = method, fixed_point_tol
        self.last = None            # (u, GaitPoint) of the last set with a fixed point
        self.evaluations = 0

    def params_of(self, u) -> dict:
        p = self.lows + np.asarray(u, float) * (self.highs - self.lows)
        return {**self.rmap.params, **dict(zip(self.names, map(float, p)))}

    def point(self, u, guess=None, base=None) -> GaitPoint:
        """The gait at scaled parameters ``u``, Newton from ``guess`` or
        from the first-order prediction off ``base`` (default: the last
        gait found), then from ``base``'s own fixed point."""
        self.evaluations += 1
        rm = self.rmap.with_params(**self.params_of(u))
        base = self.last[1] if base is None and self.last is not None else base
        guesses = [guess] if guess is not None else [self._predict(rm, base), base.z]
        for g in guesses:
            fp = find_fixed_point(rm, g, tol=self.tol)
            if fp.converged:
                break
        else:
            raise LocomotorRuntimeError(f"no fixed point at {self._describe(u)}: {fp.message}")
        point = GaitPoint(rm, fp, method=self.method)
        self.last = (np.array(u, float), point)
        return point

    def _predict(self, rm, base) -> np.ndarray:
        """One Newton step from ``base``'s fixed point with its Jacobian: the
        first-order change of the fixed point with the parameters."""
        if base is None:
            raise LocomotorRuntimeError("identify: no fixed point to start from")
        if not base.has_stability:
            # no Jacobian at hand (the targets need none): Newton starts from the last fixed point
            return base.z
        z, J = base.z, base.stability.jacobian
        res = rm.step(z)
        if not res.outcome.ok:
            return z
        try:
            dz = np.linalg.solve(np.eye(z.size) - J, res.z - z)
        except np.linalg.LinAlgError:
            return z
        return z + dz if np.all(np.isfinite(dz)) else z

    def values(self, u, base=None) -> np.ndarray:
        return evaluate_targets(self.point(u, base=base), self.targets)

    def _describe(self, u) -> str:
        p = self.params_of(u)
        return ", ".join(f"{n} = {p[n]:.6g}" for n in self.names)


def identify(rmap: ReturnMap, z0, targets: Sequence[Target], free: Mapping[str, tuple[float, float]], *,
             method: str = "variational", fixed_point_tol: float = 1e-11, diff_step: float = 1e-4,
             max_nfev: int = 60, ftol: float = 1e-10, xtol: float = 1e-10, gtol: float = 1e-10,
             rank_tol: float = 1e-6, stages: int = 1,
             log: Callable[[str], None] | None = None) -> Identification:
    """Identify the parameters ``free`` (name -> (low, high)) of ``rmap``'s
    model from ``targets``, starting at ``rmap``'s parameters and the gait
    near ``z0`` (module docstring).

    ``diff_step``: the central-difference step in units of each
    parameter's bound width; ``max_nfev``: least_squares' limit on
    residual evaluations; ``rank_tol``: singular values below it times the
    largest count as rank deficiency.  ``stages`` > 1: continuation in
    the targets, each moved from its value at the start to the stated one
    in that many equal steps, each step's fit started from the last (where
    the stated values lie far from the start, a single fit leaves the
    region where the gait exists).

    Parameters
    ----------
    rmap : ReturnMap
        The map at the starting parameters.
    z0 : array_like
        A point near the gait's fixed point.
    targets : sequence of Target
        The stated properties to meet.
    free : mapping of str to (float, float)
        The parameters identified and their bounds.
    method : {"variational", "fd"}, optional
        How the Jacobians are computed.
    fixed_point_tol : float, optional
        The fixed-point search's tolerance.
    diff_step : float, optional
        The central-difference step, in units of each parameter's bound width.
    max_nfev : int, optional
        The least-squares limit on residual evaluations.
    ftol, xtol, gtol : float, optional
        The least-squares tolerances (:func:`scipy.optimize.least_squares`).
    rank_tol : float, optional
        Singular values below it times the largest count as rank deficiency.
    stages : int, optional
        Steps of continuation in the targets (>= 1).
    log : callable, optional
        Called with a line of progress.

    Returns
    -------
    Identification

    Raises
    ------
    ModelError
        No targets or parameters, a repeated target name, an unknown parameter
        or method, bounds that do not contain the start, or a setting out of range.
    LocomotorRuntimeError
        No fixed point to start from.
    """
    targets = tuple(targets)
    if not targets:
        raise ModelError("targets: give at least one target")
    names = tuple(free)
    if not names:
        raise ModelError("free: give at least one parameter to identify")
    seen = set()
    for t in targets:
        if t.name in seen:
            raise ModelError(f"targets: the name {t.name!r} appears twice")
        seen.add(t.name)
    lows, highs = [], []
    for n in names:
        if n not in rmap.params:
            raise ModelError(f"free: {n!r} is not a parameter of {rmap.model.name!r}; "
                             f"parameters: {', '.join(rmap.params)}")
        try:
            lo, hi = (float(v) for v in free[n])
        except (TypeError, ValueError):
            raise ModelError(f"free[{n!r}] = {free[n]!r}; allowed: (low, high) with low < high") from None
        if not lo < hi:
            raise ModelError(f"free[{n!r}] = ({lo}, {hi}); allowed: (low, high) with low < high")
        if not lo <= rmap.params[n] <= hi:
            raise ModelError(f"free[{n!r}] = ({lo:g}, {hi:g}) does not contain the start value "
                             f"{rmap.params[n]:g}")
        lows.append(lo)
        highs.append(hi)
    if method not in ("fd", "variational"):
        raise ModelError(f"method = {method!r}; allowed: 'fd', 'variational'")
    diff_step = check_number("diff_step", diff_step, 0.0, 0.1)
    max_nfev = check_integer("max_nfev", max_nfev, 1, INT64_MAX)
    rank_tol = check_number("rank_tol", rank_tol, 0.0, 1.0)
    fixed_point_tol = check_number("fixed_point_tol", fixed_point_tol, 0.0, 1.0)
    stages = check_integer("stages", stages, 1, 1000)

    # scipy.optimize/integrate cost ~0.7 s at import; only this computation needs them
    from scipy.optimize import least_squares

    chain = _Chain(rmap, names, lows, highs, targets, method, fixed_point_tol)
    width = chain.highs - chain.lows
    u0 = (np.array([rmap.params[n] for n in names]) - chain.lows) / width
    tol_vec = np.array([t.tolerance for t in targets])
    start_point = chain.point(u0, guess=z0)
    jac_count = [0]
    memo = {tuple(np.round(u0, 15)): (evaluate_targets(start_point, targets), start_point)}

    stated = np.array([t.value for t in targets])
    at_start = memo[tuple(np.round(u0, 15))][0]
    goal = stated.copy()

    def weighted(values):
        return np.array([t.residual(v, g) for t, v, g in zip(targets, values, goal)]) / tol_vec

    def key(u):
        return tuple(np.round(np.asarray(u, float), 15))

    def fun(u):
        k = key(u)
        if k not in memo:
            try:
                values = chain.values(u)
                memo[k] = (values, chain.last[1])
            except LocomotorRuntimeError as err:
                if log:
                    log(f"  {err}")
                memo[k] = (None, None)
        values = memo[k][0]
        if values is None:
            # outside the region with a gait: a large residual turns the trust region back
            return np.full(len(targets), 1e3)
        r = weighted(values)
        if log:
            log("  " + ", ".join(f"{n} {v:.6g}" for n, v in zip(names, chain.lows + u * width))
                + f"  |r| = {float(np.linalg.norm(r)):.4g}")
        return r

    def jac(u):
        jac_count[0] += 1
        base = memo.get(key(u), (None, None))[1]
        if base is None:
            base = chain.point(u)
        J = np.empty((len(targets), len(names)))
        r0 = weighted(evaluate_targets(base, targets))
        for j in range(len(names)):
            h = diff_step
            up, um = np.array(u, float), np.array(u, float)
            # a step that stays inside the bounds: one-sided at a bound
            up[j] = min(u[j] + h, 1.0)
            um[j] = max(u[j] - h, 0.0)
            sides = []
            for v in (up, um):
                try:
                    sides.append(weighted(chain.values(v, base=base)))
                except LocomotorRuntimeError:
                    sides.append(None)
            if sides[0] is not None and sides[1] is not None:
                J[:, j] = (sides[0] - sides[1]) / (up[j] - um[j])
            elif sides[0] is not None or sides[1] is not None:
                # the gait ends on one side of u: a one-sided difference
                v, rv = (up, sides[0]) if sides[0] is not None else (um, sides[1])
                J[:, j] = (rv - r0) / (v[j] - u[j])
            else:
                raise LocomotorRuntimeError(f"identify: no gait on either side of {chain._describe(u)} "
                                            f"along {names[j]}")
        chain.last = (np.array(u, float), base)
        return J

    u = u0
    for k in range(1, stages + 1):
        goal[:] = at_start + (stated - at_start) * (k / stages)
        if log and stages > 1:
            log(f"stage {k} of {stages}")
        sol = least_squares(fun, u, jac=jac, bounds=(np.zeros(len(names)), np.ones(len(names))), method="trf",
                            x_scale="jac", ftol=ftol, xtol=xtol, gtol=gtol, max_nfev=max_nfev)
        u = np.clip(sol.x, 0.0, 1.0)
    point = memo.get(key(u), (None, None))[1] or chain.point(u)
    values = evaluate_targets(point, targets)
    r = weighted(values)
    J = jac(u)
    return _summarise(point, names, chain, u, u0, values, r, J, targets, width, rank_tol, sol, jac_count[0])


def _summarise(point, names, chain, u, u0, values, r, J, targets, width, rank_tol, sol, n_jac):
    m, n = J.shape
    _, s, Vt = np.linalg.svd(J, full_matrices=True)
    rank = int(np.sum(s > rank_tol * (s[0] if s.size else 0.0)))
    undetermined = []
    # the directions the targets do not see: small singular values, and with fewer targets than
    # parameters the null space beyond them (singular value 0)
    for k in range(rank, n):
        undetermined.append((float(s[k]) if k < s.size else 0.0, dict(zip(names, map(float, Vt[k])))))
    s = np.concatenate([s, np.zeros(max(0, n - s.size))])
    rss = float(r @ r)
    # a bound that holds (zero residual, no pull) is no datum: only the other targets count
    active = sum(1 for t, ri, row in zip(targets, r, J) if t.kind == "equal" or ri != 0.0 or np.any(row != 0.0))
    dof = active - n
    s2 = rss / dof if dof > 0 else 1.0
    cov_u = np.full((n, n), np.inf)
    if rank == n:
        cov_u = s2 * np.linalg.inv(J.T @ J)
    params = point.params
    fits = []
    for j, name in enumerate(names):
        se = float(math.sqrt(cov_u[j, j]) * width[j]) if math.isfinite(cov_u[j, j]) else math.inf
        v = float(params[name])
        at = "low" if u[j] <= 1e-9 else ("high" if u[j] >= 1 - 1e-9 else "")
        fits.append(ParameterFit(name, v, float(chain.lows[j] + u0[j] * width[j]), float(chain.lows[j]),
                                 float(chain.highs[j]), se, (v - 1.96 * se, v + 1.96 * se), at,
                                 bool(rank == n and 2 * 1.96 * se < width[j])))
    tfits = tuple(TargetFit(t.name, float(t.value), float(v), float(t.residual(v)), float(w), float(t.tolerance),
                            t.kind, t.source, t.unit) for t, v, w in zip(targets, values, r))
    conflicts = []
    # the pull of each target on the (scaled) parameters: -J_i r_i (the direction that lowers its
    # squared residual); at the optimum the pulls of all targets and of the active bounds balance
    pulls = -(J * r[:, None])
    active = [j for j, f in enumerate(fits) if f.at_bound]
    for i, tf in enumerate(tfits):
        if tf.met:
            continue
        gi = pulls[i]
        norm = float(gi @ gi)
        if norm == 0.0:
            conflicts.append((tf.name, ("no free parameter moves it",)))
            continue
        opp = []
        for k, tk in enumerate(tfits):
            if k != i and float(pulls[k] @ gi) / norm < -0.1:
                opp.append((float(pulls[k] @ gi) / norm, tk.name))
        for j in active:
            # a bound holds the parameter back where the target pulls it outwards
            outward = gi[j] < 0 if fits[j].at_bound == "low" else gi[j] > 0
            if outward and gi[j] ** 2 / norm > 0.1:
                opp.append((-gi[j] ** 2 / norm, f"the {fits[j].at_bound} bound of {fits[j].name}"))
        conflicts.append((tf.name, tuple(name for _, name in sorted(opp))))
    return Identification(
        params=dict(params), z=point.z.copy(), parameters=tuple(fits), targets=tfits, singular_values=s,
        rank=rank, undetermined=tuple(undetermined), conflicts=tuple(conflicts), residual_variance=s2,
        cost=0.5 * rss, evaluations=chain.evaluations, jacobian_evaluations=n_jac, message=str(sol.message),
        success=bool(sol.success), jacobian=J)
