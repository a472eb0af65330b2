"""Time-reversal symmetries, pseudosymmetric orbits and factored return maps.

AKH-factored sec. 2.  A chart's vector field f has a linear involutive
time-reversing symmetry S (Mode.symmetry, +-1 signs) if -S f(S x) = f(x);
then S f^t S = f^{-t}.  A chart's orbit from an entry state x0 to the state
r(x0) at its exit threshold is *pseudosymmetric* if S r(x0) = x0; if moreover
the threshold is invariant in the sense of eq. 3,

    h(S x0, S r(x0), t) = 0   whenever   h(r(x0), x0, t) = 0,

then S r S r = id near x0 and det(D r(x0))^2 = 1 (eq. 4-5).  The return map
factors as R = T o r o ... o T o r (sec. 1.2); :func:`factorise` computes the
factors and their determinants at a point.

Coordinates of the factors.  A flow map r always lands on its exit threshold,
so in full state coordinates D r is singular whenever the threshold depends
on the state alone (det D r = 1 + grad tau . f(x0) = 0 then); the
determinants of AKH-factored are those of maps between the *chart
boundaries*, in coordinates on them.  :func:`factorise` uses, for every mode,
reduced boundary coordinates c_mode(x) with the section's dimension (by
default the section's own reduce, applied after the mode's transition into
the section's mode when the mode is another one: for SLIP the (z, zdot) of
both touchdown and liftoff, as in the paper).  With M the Jacobian of the
entry state with respect to the section coordinates and N that of the exit
state, the flow factor is F = (Dc N)(Dc M)^{-1} and the transition factor
G = (Dc' M')(Dc N)^{-1}; the product of all factors is DR exactly.  The
partial return map S o r of a chart is S~ F with S~ the action of S in the
reduced coordinates (S~ = Dc(S x_exit) S N (Dc N)^{-1}); its determinant and
eigenvalues are coordinate independent (eq. 5; for SLIP flight they are
-det(D r) and {-1, -det}, AKH-factored sec. 3.1.2).

Backends: ``"reference"`` (:mod:`locomotor.analysis.reference`, scipy,
slow, independent of the compiled engine) and ``"engine"`` (the compiled
engine, see :func:`engine_runner`; the default when it is importable).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

from ..engine import SolverOptions, engine_for
from ..model import Model, ModelError
from . import reference as ref
from .differences import central_jacobian

__all__ = [
    "symmetry_matrix", "SymmetryCheck", "check_time_reversal", "check_model_symmetries",
    "ChartSymmetry", "chart_pseudosymmetry", "FactorReport", "Factorisation", "factorise",
    "boundary_coordinates", "pseudosymmetric_orbit", "engine_runner",
]


# ============================================================ time reversal
def symmetry_matrix(mode) -> np.ndarray:
    """diag(S) of a mode's time-reversal involution (ModelError if it has none)."""
    if mode.symmetry is None:
        raise ModelError(f"mode {mode.name!r} declares no time-reversal symmetry")
    return np.diag(np.asarray(mode.symmetry, dtype=float))


@dataclass
class SymmetryCheck:
    """Result of :func:`check_time_reversal` for one mode."""

    mode: str
    passed: bool
    max_error: float
    n_samples: int
    tol: float
    worst_state: np.ndarray | None = None

    def __str__(self) -> str:
        verdict = "holds" if self.passed else "FAILS"
        return (f"-S f(S x) = f(x) {verdict} for mode {self.mode!r}: max relative error "
                f"{self.max_error:.2e} over {self.n_samples} states (tol {self.tol:g})")


def check_time_reversal(model: Model, mode: str, params: Mapping | np.ndarray | None = None, *,
                        n_samples: int = 32, low=None, high=None, states=None, seed: int = 0,
                        tol: float = 1e-9, flow: Callable | None = None, t: float = 0.0,
                        symmetry: Sequence[float] | None = None, compiled: bool = False) -> SymmetryCheck:
    """Check -S f(S x) = f(x) on random states of ``mode``.

    ``states`` (rows) or a box [``low``, ``high``] (default [-1, 1] in every
    coordinate, a number or one value per state) give the test states.
    ``flow`` defaults to the mode's plain Python flow (it runs uncompiled on
    numpy arrays); ``compiled=True`` takes the numba-compiled flow of the
    model's generated module instead (:func:`locomotor.engine.engine_for`), or
    pass any function with the same signature.
    ``symmetry`` overrides the mode's declared signs.  The error at x is
    |f(x) + S f(S x)|_inf / (1 + |f(x)|_inf); states where f is not finite
    are skipped.
    """
    m = model.mode(mode)
    S = np.asarray(symmetry if symmetry is not None else (m.symmetry or ()), dtype=float)
    if S.size != m.dim:
        raise ModelError(f"mode {mode!r} has no time-reversal symmetry to check"
                         if m.symmetry is None and symmetry is None else
                         f"symmetry needs {m.dim} signs, got {S.size}")
    if not np.all(np.abs(S) == 1.0):
        raise ModelError("a time-reversal involution given as signs needs entries +-1")
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    if flow is not None:
        fn = flow
    elif compiled:
        eng, mi = engine_for(model), model.mode_index(mode)

        def fn(tt, x, pp, dx):
            dx[:] = eng.flow(mi, tt, x, pp)
    else:
        def fn(tt, x, pp, dx):
            m.flow(tt, m.named(x), pp, m.named(dx))
    if states is None:
        rng = np.random.default_rng(seed)
        lo = np.broadcast_to(np.asarray(-1.0 if low is None else low, dtype=float), (m.dim,))
        hi = np.broadcast_to(np.asarray(1.0 if high is None else high, dtype=float), (m.dim,))
        X = lo + (hi - lo) * rng.random((n_samples, m.dim))
    else:
        X = np.atleast_2d(np.asarray(states, dtype=float))
    worst, worst_x, used = 0.0, None, 0
    fx = np.empty(m.dim)
    fs = np.empty(m.dim)
    for x in X:
        with np.errstate(all="ignore"):
            try:
                fn(float(t), x.copy(), p, fx)
                fn(float(-t), S * x, p, fs)
            except (ZeroDivisionError, ValueError, OverflowError):
                continue
        if not (np.all(np.isfinite(fx)) and np.all(np.isfinite(fs))):
            continue
        used += 1
        err = float(np.max(np.abs(fx + S * fs)) / (1.0 + np.max(np.abs(fx))))
        if err > worst or worst_x is None:
            worst, worst_x = err, x.copy()
    if used == 0:
        raise ModelError(f"mode {mode!r}: the flow was not finite at any test state; give states or a box")
    return SymmetryCheck(mode, worst <= tol, worst, used, tol, worst_x)


def check_model_symmetries(model: Model, params=None, **kw) -> dict[str, SymmetryCheck]:
    """:func:`check_time_reversal` for every mode that declares a symmetry."""
    return {m.name: check_time_reversal(model, m.name, params, **kw)
            for m in model.modes if m.symmetry is not None}


# ============================================================ backends
class _ReferenceRunner:
    name = "reference"

    def run_chart(self, model, mode, x, p, var):
        return ref.run_chart(model, mode, x, p, var=var)

    def transition(self, model, mode, k, x, p, var):
        return ref.apply_transition(model, mode, k, x, p, var=var)


def engine_runner():
    """A runner on the compiled engine: a chart's flow map by an engine run from
    its entry state that stops at the chart's first transition (the engine's
    section stop on that event, crossings = 1), the state before the
    transition read from the event record; its Jacobian by central
    differences of such runs (rtol = atol = 1e-13, step 1e-5: about 1e-8).
    (The engine's variational runs return D(T o r), the transition included,
    which cannot be split when T is singular, as SLIP's touchdown map is.)"""
    class _EngineRunner:
        name = "engine"
        opts = SolverOptions(rtol=1e-13, atol=1e-13)

        def _once(self, model, mode, x, p):
            eng = engine_for(model)
            mi = model.mode_index(mode)
            m = model.mode(mode)
            k = next((i for i, ev in enumerate(m.events) if ev.target is not None), -1)
            out, _ = eng.run(np.asarray(x, float), mi, np.asarray(p, float), t_end=1e6,
                                  section=(mi, k) if k >= 0 else (-1, -1), crossings=1 if k >= 0 else 0,
                                  opts=self.opts)
            return _first_transition(model, mode, out)

        def run_chart(self, model, mode, x, p, var):
            ev_name, k, tau, xb = self._once(model, mode, x, p)
            m = model.mode(mode)
            ev = m.events[k]
            x = np.asarray(x, float)[: m.dim]
            run = ref.ChartRun(mode, x.copy(), ev_name, k, ev.kind, ev.target, tau, xb)
            if var:
                run.D = central_jacobian(lambda xx: self._once(model, mode, xx, p)[3], x, 1e-5)
            return run

        def transition(self, model, mode, k, x, p, var):
            return ref.apply_transition(model, mode, k, x, p, var=var)

    return _EngineRunner()


def _first_transition(model, mode, out):
    """(event name, index, tau, state before) of the first transition or
    terminal event in an engine RunResult (event ids mode * maxev + k)."""
    m = model.mode(mode)
    n_ev, ev_t, ev_id, ev_xb = out.n_ev, out.records.ev_t, out.records.ev_id, out.records.ev_x_before
    maxev = model.max_events
    mi = model.mode_index(mode)
    for i in range(int(n_ev)):
        mo, k = divmod(int(ev_id[i]), maxev)
        if mo != mi:
            break
        if m.events[k].kind != "observer":
            return m.events[k].name, k, float(ev_t[i]), np.asarray(ev_xb[i][: m.dim], float).copy()
    raise ModelError(f"no transition out of mode {mode!r} was recorded (engine status {out.status})")


def _runner(backend: str):
    if backend == "reference":
        return _ReferenceRunner()
    if backend == "engine":
        return engine_runner()
    if backend == "auto":
        try:
            return engine_runner()
        except ImportError:
            return _ReferenceRunner()
    raise ModelError(f"backend {backend!r}; choose 'auto', 'engine' or 'reference'")


# ============================================================ boundary coordinates
def boundary_coordinates(model: Model, section: str | None = None) -> dict[str, Callable]:
    """Default reduced boundary coordinates c_mode(x, p, s) -> array, per mode.

    The section's reduce for the lifted state's mode; for another mode, the
    reduce of the state after that mode's (first) transition into the lifted
    state's mode, applied without flowing (a change of coordinates for SLIP:
    stance polar -> flight Cartesian).  Modes with no such transition are
    left out (pass ``coords`` to :func:`factorise` for them).
    """
    sec = model.section(section)
    smode = ref.section_mode(model, sec)
    dz = sec.dim
    out: dict[str, Callable] = {}

    def red(x, p, s):
        z = np.empty(dz)
        sec.reduce(model.mode(smode).named(np.asarray(x, float)), p, s, z)
        return z

    out[smode] = red
    for m in model.modes:
        if m.name == smode:
            continue
        for k, ev in enumerate(m.events):
            if ev.target == smode:
                def c(x, p, s, _m=m.name, _k=k):
                    xn, _ = ref.apply_transition(model, _m, _k, x, p)
                    return red(xn, p, s)

                out[m.name] = c
                break
    return out


def _dc(c, x, p, s, h=1e-6):
    return central_jacobian(lambda xx: c(xx, p, s), x, h)


# ============================================================ pseudosymmetry
@dataclass
class ChartSymmetry:
    """Pseudosymmetry of one chart visit (AKH-factored sec. 2)."""

    mode: str
    tau: float
    residual: float             # |c(S r(x0)) - c(x0)| in boundary coordinates (or full, if no c)
    pseudosymmetric: bool
    # eq. 3 near the orbit: max |h(S x0', S r(x0'), tau(x0'))| / delta over entry states x0'
    # perturbed by delta along the section coordinates (O(delta) when the threshold is
    # invariant, O(1) when not); nan when not computed
    threshold_defect: float = float("nan")

    @property
    def threshold_invariant(self) -> bool:
        return bool(self.threshold_defect < 1e-2)


def chart_pseudosymmetry(model: Model, mode: str, x_entry, params=None, *, coords: Callable | None = None,
                         s=None, ignore: Sequence[str] = (), tol: float = 1e-7,
                         backend: str = "auto", run=None) -> ChartSymmetry:
    """Is the orbit of chart ``mode`` from ``x_entry`` pseudosymmetric, S r(x) = x?

    Compared in boundary coordinates ``coords(x, p, s)`` if given, else in the
    full state without the coordinates named in ``ignore`` (cyclic ones, e.g.
    the flight's y, whose transformation AKH-factored leaves open).
    """
    m = model.mode(mode)
    S = np.asarray(m.symmetry if m.symmetry is not None else np.ones(m.dim), dtype=float)
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    s = np.asarray(s if s is not None else [], float)
    if run is None:
        run = _runner(backend).run_chart(model, mode, x_entry, p, False)
    x0 = np.asarray(x_entry, float)[: m.dim]
    xs = S * run.exit
    if coords is not None:
        res = float(np.max(np.abs(coords(xs, p, s) - coords(x0, p, s))))
    else:
        keep = [i for i, nm in enumerate(m.states) if nm not in ignore]
        res = float(np.max(np.abs(xs[keep] - x0[keep])))
    return ChartSymmetry(mode, run.tau, res, res <= tol and m.symmetry is not None)


def threshold_defect(model: Model, mode: str, entries, delta: float, params=None, *,
                     backend: str = "auto") -> float:
    """AKH-factored eq. 3 tested near an orbit: max |h(S x0, S r(x0), tau(x0))| / delta
    over the entry states ``entries`` (perturbations of size ~delta of a
    pseudosymmetric entry state, on the entry manifold)."""
    m = model.mode(mode)
    S = np.asarray(m.symmetry, dtype=float)
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    runner = _runner(backend)
    worst = 0.0
    for x0 in entries:
        run = runner.run_chart(model, mode, x0, p, False)
        ev = m.events[run.event_index]
        worst = max(worst, abs(float(ev.threshold(m.named(S * np.asarray(x0, float)[: m.dim]), m.named(S * run.exit),
                                                   run.tau, p, *ev.args))))
    return worst / delta


# ============================================================ factorisation
@dataclass
class FactorReport:
    """One factor of R in boundary coordinates."""

    kind: str                    # "flow" or "transition"
    mode: str                    # the chart (flow) or "a -> b" (transition)
    jacobian: np.ndarray
    det: float
    tau: float = float("nan")
    partial: np.ndarray | None = None       # S~ F: the partial return map S o r (flows)
    partial_det: float = float("nan")
    partial_eigenvalues: np.ndarray | None = None
    symmetry: ChartSymmetry | None = None
    full_jacobian: np.ndarray | None = None  # D r or D T in the modes' own states


@dataclass
class Factorisation:
    """R = G_K F_K ... G_1 F_1 at a point z (factors in time order)."""

    z: np.ndarray
    z_next: np.ndarray
    factors: list
    jacobian: np.ndarray          # product of the factors (= DR)
    det: float
    backend: str

    @property
    def flows(self):
        return [f for f in self.factors if f.kind == "flow"]

    @property
    def transitions(self):
        return [f for f in self.factors if f.kind == "transition"]

    @property
    def pseudosymmetric(self) -> bool:
        return all(f.symmetry is not None and f.symmetry.pseudosymmetric for f in self.flows)

    def summary(self) -> str:
        lines = [f"det DR = {self.det:.12g} (product of {len(self.factors)} factors)"]
        for f in self.factors:
            extra = ""
            if f.kind == "flow":
                sym = f.symmetry
                extra = (f" tau={f.tau:.6g} det(S r)={f.partial_det:.12g}"
                         + (f" pseudosymmetric (residual {sym.residual:.1e})" if sym and sym.pseudosymmetric
                            else f" not pseudosymmetric (residual {sym.residual:.1e})" if sym else ""))
            lines.append(f"  {f.kind:10s} {f.mode:20s} det={f.det:.12g}{extra}")
        return "\n".join(lines)


def factorise(model: Model, z, params=None, section: str | None = None, fixed=None, *,
              coords: Mapping[str, Callable] | None = None, backend: str = "auto",
              tol: float = 1e-7, max_charts: int = 50, invariance: bool = True,
              delta: float = 1e-4) -> Factorisation:
    """Factor the return map of ``section`` at ``z`` into chart flow maps and
    transition maps with their Jacobians and determinants (module docstring).

    At a fixed point made of pseudosymmetric charts the flow factors of
    symmetric thresholds have |det| = 1 and the determinant of DR is that of
    the remaining factors (for SLIP with a leg policy: the flight factor, eq.
    13-17).  ``coords`` overrides or adds boundary coordinates per mode.
    With ``invariance``, eq. 3 is tested on every pseudosymmetric chart from
    the entry states of the orbits through z +- delta e_j
    (:func:`threshold_defect`).
    """
    runner = _runner(backend)
    sec = model.section(section)
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    s = model.fixed_vector(sec, fixed) if not isinstance(fixed, np.ndarray) else fixed
    z = np.asarray(z, float)
    dz = len(z)
    cmap = boundary_coordinates(model, sec.name)
    cmap.update(coords or {})
    mode = ref.section_mode(model, sec)
    x = ref.lift_state(model, sec, z, p, s)
    M = central_jacobian(lambda q: ref.lift_state(model, sec, q, p, s), z)
    factors: list[FactorReport] = []
    for _ in range(max_charts):
        if mode not in cmap:
            raise ModelError(f"no boundary coordinates for mode {mode!r}; pass coords={{{mode!r}: c}}")
        c = cmap[mode]
        m = model.mode(mode)
        run = runner.run_chart(model, mode, x, p, True)
        if run.kind == "terminal":
            raise ModelError(f"terminal event {run.event!r} in mode {mode!r} at z = {z}")
        N = run.D @ M
        A_in = _dc(c, x, p, s) @ M
        A_out = _dc(c, run.exit, p, s) @ N
        F = A_out @ np.linalg.inv(A_in)
        sym = None
        P = None
        pdet = float("nan")
        pev = None
        if m.symmetry is not None:
            S = np.asarray(m.symmetry, float)
            St = (_dc(c, S * run.exit, p, s) @ (S[:, None] * N)) @ np.linalg.inv(A_out)
            P = St @ F
            pdet = float(np.linalg.det(P))
            pev = np.linalg.eigvals(P)
            sym = chart_pseudosymmetry(model, mode, x, p, coords=c, s=s, tol=tol, run=run)
        factors.append(FactorReport("flow", mode, F, float(np.linalg.det(F)), run.tau, P, pdet, pev, sym,
                                    run.D))
        xn, DT = runner.transition(model, mode, run.event_index, run.exit, p, True)
        tgt = run.target
        if tgt not in cmap:
            raise ModelError(f"no boundary coordinates for mode {tgt!r}; pass coords={{{tgt!r}: c}}")
        M = DT @ N
        G = (_dc(cmap[tgt], xn, p, s) @ M) @ np.linalg.inv(A_out)
        factors.append(FactorReport("transition", f"{mode} -> {tgt}", G, float(np.linalg.det(G)),
                                    full_jacobian=DT))
        done = mode == sec.mode and run.event == sec.event
        mode, x = tgt, xn
        if done:
            break
    else:
        raise ModelError(f"section {sec.name!r} not reached after {max_charts} charts")
    if invariance:
        perturbed = []
        for j in range(dz):
            for sg in (1.0, -1.0):
                zz = z.copy()
                zz[j] += sg * delta
                try:
                    perturbed.append(_chart_entries(model, sec, runner, zz, p, s, len(factors) // 2))
                except ModelError:
                    pass
        for i, f in enumerate(factors[::2]):
            if f.symmetry is not None and f.symmetry.pseudosymmetric and perturbed:
                ents = [pe[i] for pe in perturbed if len(pe) > i and pe[i][0] == f.mode]
                f.symmetry.threshold_defect = threshold_defect(
                    model, f.mode, [e[1] for e in ents], delta, p, backend=runner.name)
    zn = np.empty(dz)
    sec.reduce(model.section_start_mode(sec).named(x), p, s, zn)
    J = np.eye(dz)
    for f in factors:
        J = f.jacobian @ J
    return Factorisation(z, zn, factors, J, float(np.linalg.det(J)), runner.name)


def _chart_entries(model, sec, runner, z, p, s, n):
    """(mode, entry state) of the first n charts of the orbit from lift(z)."""
    mode = ref.section_mode(model, sec)
    x = ref.lift_state(model, sec, z, p, s)
    out = []
    for _ in range(n):
        out.append((mode, x.copy()))
        run = runner.run_chart(model, mode, x, p, False)
        if run.kind == "terminal":
            break
        x, _ = runner.transition(model, mode, run.event_index, run.exit, p, False)
        mode = run.target
    return out


def pseudosymmetric_orbit(model: Model, z, params=None, section: str | None = None, fixed=None, *,
                          backend: str = "auto", tol: float = 1e-7) -> list[ChartSymmetry]:
    """Pseudosymmetry of every chart of the orbit through z (one return)."""
    sec = model.section(section)
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    s = model.fixed_vector(sec, fixed) if not isinstance(fixed, np.ndarray) else fixed
    runner = _runner(backend)
    cmap = boundary_coordinates(model, sec.name)
    mode = ref.section_mode(model, sec)
    x = ref.lift_state(model, sec, z, p, s)
    out = []
    for _ in range(50):
        run = runner.run_chart(model, mode, x, p, False)
        out.append(chart_pseudosymmetry(model, mode, x, p, coords=cmap.get(mode), s=s, tol=tol, run=run))
        xn, _ = runner.transition(model, mode, run.event_index, run.exit, p, False)
        done = mode == sec.mode and run.event == sec.event
        mode, x = run.target, xn
        if done:
            return out
    raise ModelError(f"section {sec.name!r} not reached")
