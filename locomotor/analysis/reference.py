"""A slow reference executor in Python (scipy), for cross-checks.

It runs a :class:`~locomotor.model.Model`'s plain Python functions (not the
compiled module) chart by chart: scipy's DOP853 stepper with its dense output,
thresholds sampled ``samples`` times per step, crossings located by
``brentq`` to machine precision, the same half-open crossing rule as the
engine, ``when`` conditions honoured, observers skipped.  Each chart's flow
map r (entry state -> state at the first transition or terminal event) comes
with its Jacobian

    D r = Phi + f(x*) grad tau,   grad tau = -(h_x Phi + h_xe) / (h_x f(x*) + h_tau),

Phi the variational solution (flow Jacobian by central differences) or, for
a closed-form chart, the matrix exponential of the (constant) flow Jacobian.
Nothing here is fast (a SLIP stride takes ~50 ms); it exists so that the
symmetry-factored analysis can be checked independently of the compiled
engine, and so that it works before a model is compiled.

Section semantics: the lifted state is taken to be a state of the *target*
mode of the section's event (the state just after the event), which is the
state ``reduce`` reads; for an observer event that is the section's mode.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853
from scipy.linalg import expm
from scipy.optimize import brentq

from ..model import Model, ModelError
from .differences import central_jacobian

__all__ = ["ChartRun", "run_chart", "apply_transition", "lift_state", "section_mode",
           "reference_return_map", "ReferenceOrbit"]


@dataclass
class ChartRun:
    """One chart visit: entry state, the event that ended it and the state there."""

    mode: str
    entry: np.ndarray
    event: str
    event_index: int
    kind: str
    target: str | None
    tau: float
    exit: np.ndarray
    D: np.ndarray | None = None      # Jacobian of the flow map r (exit w.r.t. entry)
    Phi: np.ndarray | None = None    # flow Jacobian at fixed tau
    dtau: np.ndarray | None = None   # gradient of the dwell time


def _flow_fn(mode, p):
    n = mode.dim

    def f(t, x):
        dx = np.empty(n)
        mode.flow(t, mode.named(np.asarray(x, dtype=float)), p, mode.named(dx))
        return dx

    return f


def flow_jacobian(mode, x, p, h: float = 1e-6) -> np.ndarray:
    """Df(x) by central differences."""
    f = _flow_fn(mode, p)
    return central_jacobian(lambda xx: f(0.0, xx), x, h)


def _crosses(ga, gb, direction):
    return (direction >= 0 and ga < 0.0 <= gb) or (direction <= 0 and ga > 0.0 >= gb)


def run_chart(model: Model, mode_name: str, x_entry, p, *, var: bool = False, t_max: float = 100.0,
              samples: int = 8, rtol: float = 1e-12, atol: float = 1e-12,
              observers: bool = False) -> ChartRun:
    """Flow chart ``mode_name`` from ``x_entry`` (tau = 0) to its first
    transition or terminal event (or observer, with ``observers``)."""
    mode = model.mode(mode_name)
    n = mode.dim
    xe = np.asarray(x_entry, dtype=float)[:n].copy()
    p = model.as_param_vector(p)
    f = _flow_fn(mode, p)
    evs = mode.events

    def H(k, x, tau):
        return float(evs[k].threshold(mode.named(x), mode.named(xe), tau, p, *evs[k].args))

    def accept(k, x, tk):
        ev = evs[k]
        if ev.kind == "observer" and not observers:
            return False
        return ev.when is None or bool(ev.when(mode.named(x), mode.named(xe), tk, p, *ev.args))

    found = None
    Phi = None
    if mode.closed_form is not None:
        def state(tau):
            x = np.empty(n)
            mode.closed_form(tau, mode.named(xe), p, mode.named(x))
            return x

        dt = float(mode.closed_form_step(mode.named(xe), p)) / samples
        ta = 0.0
        ga = [H(k, xe, 0.0) for k in range(len(evs))]
        while found is None:
            if ta > t_max:
                raise ModelError(f"no event in mode {mode_name!r} before tau = {t_max}")
            tb = ta + dt
            xb = state(tb)
            gb = [H(k, xb, tb) for k in range(len(evs))]
            cands = []
            for k, ev in enumerate(evs):
                if _crosses(ga[k], gb[k], ev.direction):
                    tk = brentq(lambda t: H(k, state(t), t), ta, tb, xtol=1e-15, rtol=8.9e-16, maxiter=200)
                    if accept(k, state(tk), tk):
                        cands.append((tk, k))
            if cands:
                found = min(cands)
            ta, ga = tb, gb
        tk, k = found
        xk = state(tk)
        if var:
            Phi = expm(flow_jacobian(mode, xk, p) * tk)
    else:
        def rhs(t, y):
            x = y[:n]
            dx = f(t, x)
            if not var:
                return dx
            P = y[n:].reshape(n, n)
            return np.concatenate([dx, (flow_jacobian(mode, x, p) @ P).ravel()])

        y0 = np.concatenate([xe, np.eye(n).ravel()]) if var else xe.copy()
        sol = DOP853(rhs, 0.0, y0, t_max, rtol=rtol, atol=atol)
        ga = [H(k, xe, 0.0) for k in range(len(evs))]
        yk = None
        while found is None:
            if sol.status != "running":
                raise ModelError(f"no event in mode {mode_name!r} before tau = {t_max} ({sol.status})")
            ta = sol.t
            msg = sol.step()
            if sol.status == "failed":
                raise ModelError(f"integration failed in mode {mode_name!r}: {msg}")
            tb = sol.t
            do = sol.dense_output()
            a, gA = ta, ga
            for t2 in np.linspace(ta, tb, samples + 1)[1:]:
                y2 = do(t2)
                gB = [H(k, y2[:n], t2) for k in range(len(evs))]
                cands = []
                for k, ev in enumerate(evs):
                    if _crosses(gA[k], gB[k], ev.direction):
                        tk = brentq(lambda t: H(k, do(t)[:n], t), a, t2, xtol=1e-15, rtol=8.9e-16, maxiter=200)
                        if accept(k, do(tk)[:n], tk):
                            cands.append((tk, k))
                if cands:
                    found = min(cands)
                    yk = do(found[0])
                    break
                a, gA = t2, gB
            ga = gB
        tk, k = found
        xk = yk[:n].copy()
        if var:
            Phi = yk[n:].reshape(n, n).copy()
    ev = evs[k]
    run = ChartRun(mode_name, xe, ev.name, k, ev.kind, ev.target, float(tk), xk)
    if var:
        fx = f(0.0, xk)
        eps = 1e-7
        hx = central_jacobian(lambda xx: H(k, xx, tk), xk, eps, relative=False)[0]
        he = central_jacobian(lambda ee: float(ev.threshold(mode.named(xk), mode.named(ee), tk, p, *ev.args)), xe,
                              eps, relative=False)[0]
        ht = float(central_jacobian(lambda tt: H(k, xk, float(tt[0])), [tk], eps, relative=False)[0, 0])
        dtau = -(hx @ Phi + he) / (hx @ fx + ht)
        run.Phi, run.dtau = Phi, dtau
        run.D = Phi + np.outer(fx, dtau)
    return run


def apply_transition(model: Model, mode_name: str, k: int, x, p, *, var: bool = False):
    """The transition map of event k of a mode, and its Jacobian (central differences)."""
    ev = model.mode(mode_name).events[k]
    tgt = model.mode(ev.target)
    x = np.asarray(x, dtype=float)
    p = model.as_param_vector(p)

    def T(xx):
        out = np.empty(tgt.dim)
        if ev.reset is None:
            out[:] = xx[: tgt.dim]
        else:
            ev.reset(model.mode(mode_name).named(xx), p, tgt.named(out), *ev.args)
        return out

    xn = T(x)
    if not var:
        return xn, None
    return xn, central_jacobian(T, x, 1e-6)


def section_mode(model: Model, section) -> str:
    """The mode of the lifted state (:meth:`Model.section_start_mode`)."""
    return model.section_start_mode(section).name


def lift_state(model: Model, section, z, p, s) -> np.ndarray:
    mode = model.mode(section_mode(model, section))
    x = np.empty(mode.dim)
    section.lift(np.asarray(z, dtype=float), model.as_param_vector(p), np.asarray(s, dtype=float), mode.named(x))
    return x


@dataclass
class ReferenceOrbit:
    """One return of a section: z -> z', the chart visits and (with var) DR."""

    z: np.ndarray
    z_next: np.ndarray
    charts: list = field(default_factory=list)
    transitions: list = field(default_factory=list)   # (x_after, DT) per chart
    lift_jacobian: np.ndarray | None = None
    reduce_jacobian: np.ndarray | None = None
    jacobian: np.ndarray | None = None


def reference_return_map(model: Model, z, params=None, section: str | None = None, fixed=None, *,
                         var: bool = False, max_charts: int = 50) -> ReferenceOrbit:
    """One return of ``section`` computed by the reference executor."""
    sec = model.section(section)
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    s = model.fixed_vector(sec, fixed) if not isinstance(fixed, np.ndarray) else fixed
    z = np.asarray(z, dtype=float)
    dz = len(z)
    mode = section_mode(model, sec)
    x = lift_state(model, sec, z, p, s)
    orbit = ReferenceOrbit(z=z, z_next=np.full(dz, np.nan))
    if var:
        orbit.lift_jacobian = central_jacobian(lambda q: lift_state(model, sec, q, p, s), z)
        M = orbit.lift_jacobian
    for _ in range(max_charts):
        run = run_chart(model, mode, x, p, var=var)
        orbit.charts.append(run)
        if run.kind == "terminal":
            raise ModelError(f"terminal event {run.event!r} in mode {mode!r}")
        xn, DT = apply_transition(model, mode, run.event_index, run.exit, p, var=var)
        orbit.transitions.append((xn, DT))
        if var:
            M = DT @ run.D @ M
        done = mode == sec.mode and run.event == sec.event
        mode, x = run.target, xn
        if done:
            break
    else:
        raise ModelError(f"section {sec.name!r} not reached after {max_charts} charts")

    def red(xx):
        out = np.empty(dz)
        sec.reduce(model.section_start_mode(sec).named(xx), p, s, out)
        return out

    orbit.z_next = red(x)
    if var:
        orbit.reduce_jacobian = central_jacobian(red, x)
        orbit.jacobian = orbit.reduce_jacobian @ M
    return orbit
