"""Symmetric fixed points of the AKH SLIP models by shooting from mid-stance.

A period-one orbit made of pseudosymmetric stance and flight phases
(AKH-factored sec. 3.1; AKH-clock's "symmetric fixed points") crosses the
fixed set of S1 at mid-stance (psi = theta = zetadot = 0) and that of S2 at
apex (theta = 0, zdot = 0).  Conversely an orbit started on Fix(S1) is
symmetric in stance, and it is a symmetric fixed point of the return map iff
its flight is symmetric: the pitch vanishes at apex (theta0 + thetadot0 zdot0
= 0) and touchdown happens at T = 2 zdot0 (the time reversal of the liftoff
state).  At fixed energy E this leaves

* ``slip-akh`` (no pitch): one unknown, the mid-stance leg length zeta_b,
  one equation h(x(2 zdot0), x_LO, 2 zdot0) = 0;
* ``slip-pitch`` / ``rhex-slip``: two unknowns (zeta_b, thetadot_b), the
  inner equation theta(apex) = 0 solved by secant steps in thetadot_b for
  each zeta_b, then the touchdown equation in zeta_b.

The model declares its modes, events, flight states, stance parameters and
mid-stance state (:class:`~locomotor.model.SymmetricOrbitSpec`,
``Model.symmetric_orbit``); a model without that declaration is refused.

Every root is checked: the touchdown found by running the flight chart must
be the first one (tau = 2 zdot0) and satisfy the event's ``when``; only
then it is returned.  The chart runs use :mod:`locomotor.analysis.reference`
(or another runner with the same ``run_chart``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..model import Model, ModelError, SymmetricOrbitSpec
from . import reference as ref

__all__ = ["SymmetricFixedPoint", "symmetric_fixed_points", "mid_stance_state", "orbit_spec"]


@dataclass
class SymmetricFixedPoint:
    z: np.ndarray            # liftoff section coordinates: (z, zdot) or (z, theta, zdot, thetadot)
    zeta_b: float            # mid-stance leg length
    thetadot_b: float        # mid-stance pitch rate (0 without pitch)
    liftoff: np.ndarray      # flight state just after liftoff
    flight_time: float
    stance_time: float


def orbit_spec(model: Model) -> SymmetricOrbitSpec:
    """The model's declaration of what this analysis needs (``Model.symmetric_orbit``)."""
    spec = model.symmetric_orbit
    if spec is None:
        raise ModelError(f"model {model.name!r} declares no symmetric_orbit (a SymmetricOrbitSpec); "
                         "shooting for symmetric fixed points needs it")
    return spec


def mid_stance_state(model: Model, p, E: float, zeta_b: float, thetadot_b: float = 0.0):
    """The stance state on Fix(S1) with energy E, or None if E is too low."""
    return orbit_spec(model).mid_stance(model.as_param_vector(p), E, zeta_b, thetadot_b)


def _liftoff(model, spec, p, E, zeta_b, thetadot_b, runner):
    x = spec.mid_stance(p, E, zeta_b, thetadot_b)
    if x is None:
        return None
    run = runner(model, spec.stance, x, p)
    if run.event != spec.liftoff:
        return None
    xf, _ = ref.apply_transition(model, spec.stance, run.event_index, run.exit, p)
    return xf, run.tau


def _flight_slots(model, spec):
    """Positions of (z, zdot, theta, thetadot) in the flight state (None: no pitch)."""
    states = model.mode(spec.flight).states
    names = (spec.height, spec.vertical_speed, spec.pitch, spec.pitch_rate)
    for name in names:
        if name is not None and name not in states:
            raise ModelError(f"model {model.name!r}: symmetric_orbit names flight state {name!r}; "
                             f"flight states: {', '.join(states)}")
    return tuple(None if name is None else states.index(name) for name in names)


def _td_event(model, spec):
    fl = model.mode(spec.flight)
    for k, ev in enumerate(fl.events):
        if ev.name == spec.touchdown:
            return k, ev
    raise ModelError(f"model {model.name!r} has no flight event {spec.touchdown!r}")


def _touchdown_residual(model, spec, slots, p, xf):
    """h(x(2 zdot0), x_LO, 2 zdot0) of the flight's touchdown threshold."""
    fl = model.mode(spec.flight)
    k, ev = _td_event(model, spec)
    T = 2.0 * xf[slots[1]]
    x = np.empty(fl.dim)
    fl.closed_form(T, fl.named(xf), p, fl.named(x))
    return float(ev.threshold(fl.named(x), fl.named(xf), T, p, *ev.args)), T, x


def _pitch_apex(slots, xf):
    _, izd, ith, ithd = slots
    return xf[ith] + xf[ithd] * xf[izd]


def symmetric_fixed_points(model: Model, params=None, E: float = 2.1, zeta_grid=None, *,
                           runner=None, tol: float = 1e-9, cache: dict | None = None) -> list[SymmetricFixedPoint]:
    """All symmetric fixed points found along ``zeta_grid`` (module docstring).

    ``cache`` (a dict kept by the caller) stores the stance branch, which
    depends only on the stance parameters (the model's
    ``symmetric_orbit.stance_params``), so scans over leg-policy or clock
    parameters reuse it.
    """
    spec = orbit_spec(model)
    p = model.param_vector(params) if not isinstance(params, np.ndarray) else model.as_param_vector(params)
    run_chart = runner or (lambda m, mode, x, pp: ref.run_chart(m, mode, x, pp))
    grid = np.linspace(0.6, 0.995, 80) if zeta_grid is None else np.asarray(zeta_grid, float)
    pitch = spec.has_pitch
    slots = _flight_slots(model, spec)
    iz, izd, ith, ithd = slots
    cache = {} if cache is None else cache
    skey = ((model.mode(spec.stance).flow.__name__, float(E))
            + tuple(float(getattr(p, name)) for name in spec.stance_params))

    def branch(zb):
        """(liftoff flight state, stance time) on the curve theta(apex) = 0."""
        key = (float(zb),) + skey
        if key in cache:
            return cache[key]
        out = None
        if not pitch:
            out = _liftoff(model, spec, p, E, zb, 0.0, run_chart)
        else:
            a, b = 0.0, 1e-3
            ra, rb = _liftoff(model, spec, p, E, zb, a, run_chart), _liftoff(model, spec, p, E, zb, b, run_chart)
            if ra is not None and rb is not None:
                fa, fb = _pitch_apex(slots, ra[0]), _pitch_apex(slots, rb[0])
                for _ in range(40):
                    if fb == fa:
                        break
                    c = b - fb * (b - a) / (fb - fa)
                    rc = _liftoff(model, spec, p, E, zb, c, run_chart)
                    if rc is None:
                        break
                    a, fa, b, fb, rb = b, fb, c, _pitch_apex(slots, rc[0]), rc
                    if abs(fb) < 1e-15:
                        break
                out = rb + (b,) if abs(fb) < 1e-11 else None
        cache[key] = out
        return out

    def F(zb):
        br = branch(zb)
        if br is None or br[0][izd] <= 0.0:
            return float("nan")
        return _touchdown_residual(model, spec, slots, p, br[0])[0]

    vals = np.array([F(zb) for zb in grid])
    found = []
    _, ev = _td_event(model, spec)
    for i in range(len(grid) - 1):
        fa, fb = vals[i], vals[i + 1]
        if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0.0:
            continue
        try:
            zb = brentq(F, grid[i], grid[i + 1], xtol=1e-15, rtol=8.9e-16, maxiter=200)
        except ValueError:
            continue
        br = branch(zb)
        if br is None:
            continue
        xf, ts = br[0], br[1]
        h, T, xT = _touchdown_residual(model, spec, slots, p, xf)
        if abs(h) > 1e-10 or (ev.when is not None and not ev.when(model.mode(spec.flight).named(xT), model.mode(spec.flight).named(xf), T, p,
                                                                  *ev.args)):
            continue
        try:
            fl = run_chart(model, spec.flight, xf, p)
        except ModelError:
            continue
        if fl.event != spec.touchdown or abs(fl.tau - T) > tol * max(1.0, T) * 1e3:
            continue
        z = np.array([xf[iz], xf[izd]]) if not pitch else np.array([xf[iz], xf[ith], xf[izd], xf[ithd]])
        found.append(SymmetricFixedPoint(z, float(zb), float(br[2]) if pitch else 0.0, xf, float(T),
                                         2.0 * float(ts)))
    return found
