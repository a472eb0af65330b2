"""The Steinkamp hopper's gait as the reproductions use it: the runs that
measure a hop, the identification's targets and its run, the labelled
eigenvalues, the identified and the held gait and the hand launch.  The
physics they read off a run is the model's
(:mod:`locomotor.models.steinkamp_hopper`: ``hop_metrics``, ``mode_shares``,
``mean_hand_force``, ``release``); the model-agnostic parts are
:mod:`locomotor.analysis` (``identify``, ``label_eigenvalues``).  The figures
and the comparisons with the paper are :mod:`locomotor.reproduce.steinkamp`."""
from __future__ import annotations

import numpy as np

from ..analysis import ReturnMap, find_fixed_point
from ..analysis.identify import Target, identify
from ..analysis.modes import label_eigenvalues
from ..model import LocomotorRuntimeError
from ..models import get_model
from ..models.steinkamp_hopper import (
    FIT, IDENTIFIED, GaitMetrics, clamped_leg_decay_times, com_height, hop_metrics, mean_hand_force, mode_shares,
    release,
)
from ..simulate import simulate

__all__ = [
    "SOLVER", "GaitMetrics", "gait_metrics", "GAIT_TARGETS", "GAIT_FREE", "refit_gait", "hopper_targets",
    "MODE_NAMES", "label_modes", "identified_gait", "IDENTIFY_FREE", "FIXED_AFTER_TRIAL", "identify_hopper",
    "free_speed", "held_gait", "mean_launch_force", "distance_after_release",
]

SOLVER = {"rtol": 1e-11, "atol": 1e-12}


def gait_metrics(model, params, z) -> GaitMetrics:
    """One cycle from the post-strike point ``z``: its period, stance time,
    step length (the foot's advance), leg swing and retraction
    (:func:`~locomotor.models.steinkamp_hopper.hop_metrics` of the hop)."""
    x = np.concatenate([np.asarray(z, float), [0.0]])
    traj = simulate(model, x, "stance", params, section="strike", crossings=1, **SOLVER)
    if not traj.outcome.ok:
        raise LocomotorRuntimeError(f"no full hop from z = {np.round(z, 6).tolist()}: {traj.outcome}")
    return hop_metrics(model, traj, z)


GAIT_TARGETS = ("period_s", "stance_s", "speed_m_s")
GAIT_FREE = ("r0x", "EI", "L")


def refit_gait(rmap, z, free=GAIT_FREE, targets=GAIT_TARGETS, spread: float = 0.5):
    """The gait refitted to the observed period, stance time and speed
    (sec. 2) at ``rmap``'s other parameters: the identification
    (:func:`locomotor.analysis.identify.identify`) of ``free`` (three
    parameters for three targets: well-posed) within +-``spread`` of
    their values (r0x within +-3 cm), from the gait near ``z``."""
    chosen = [t for t in hopper_targets() if t.name in targets]
    bounds = {}
    for n in free:
        v = rmap.params[n]
        bounds[n] = (v - 0.03, v + 0.03) if n == "r0x" else (v * (1 - spread), v * (1 + spread))
    return identify(rmap, z, chosen, bounds)


# --------------------------------------------------------------- the identification's targets
def _gait(point) -> GaitMetrics:
    return point.shared("gait", lambda: gait_metrics(point.model, point.params, point.z))


def _modes(point) -> list:
    return point.shared("modes", lambda: [m for m in label_modes(point.model, point.params, point.z,
                                                                  point.stability.jacobian)
                                          if m["label"] != "along-flow"])


def _mode(point, label) -> dict:
    found = [m for m in _modes(point) if m["label"] == label]
    if not found:
        raise LocomotorRuntimeError(f"no {label} mode among the eigenvalues "
                                    f"{[round(m['modulus'], 4) for m in _modes(point)]}")
    return found[0]


def _largest_other_modulus(point) -> float:
    return max(m["modulus"] for m in _modes(point) if m["label"] != "speed")


def _largest_swing_modulus(point) -> float:
    """The largest |lambda| but the speed and totter modes': the swing pair,
    or what it has become (two real eigenvalues, as in the paper's Fig. 10)."""
    return max(m["modulus"] for m in _modes(point) if m["label"] not in ("speed", "totter"))


def hopper_targets() -> tuple:
    """Every quantity Steinkamp-hopper states about the device's gait, as
    identification targets (:class:`locomotor.analysis.identify.Target`),
    each with a tolerance that reads the paper's "about"; the speed and
    totter eigenvalues are the paper's own simulation's (sec. 5.1; the
    modulation they predict is observed, Fig. 6a)."""
    return (
        Target("period_s", 1.0 / 11.0, 0.002, lambda pt: pt.fixed_point.period,
               source="sec. 2: about 11 hops/s, period ~90 ms", unit="s"),
        Target("stance_s", 0.025, 0.001, lambda pt: _gait(pt).stance_s, source="sec. 2: stance about 25 ms",
               unit="s"),
        Target("speed_m_s", 0.5, 0.01, lambda pt: _gait(pt).speed_m_s, source="sec. 2: about 0.5 m/s",
               unit="m/s"),
        Target("com_height_m", 0.18, 0.005, lambda pt: com_height(pt.params),
               source="sec. 2: overall COM at a height of ~18 cm", unit="m"),
        Target("swing_rad", 0.4, 0.03, lambda pt: _gait(pt).swing_rad,
               source="sec. 2: the leg rotates forward about 0.4 rad in flight", unit="rad"),
        Target("swing_decay_s", 6.5, 0.2, lambda pt: clamped_leg_decay_times(pt.params)[0],
               source="sec. 3.2: clamped-body swing decay ~6.5 s", unit="s"),
        Target("speed_eigenvalue", 1.03, 0.005, lambda pt: _mode(pt, "speed")["eigenvalue"].real,
               source="sec. 5.1, Fig. 9: speed mode ~1.03, real"),
        Target("totter_modulus", 0.985, 0.005, lambda pt: _mode(pt, "totter")["modulus"],
               source="sec. 5.1: |lambda_totter| = 0.985"),
        Target("totter_argument", 0.558, 0.01, lambda pt: _mode(pt, "totter")["argument"],
               source="sec. 5.1: arg 0.558 (~11 hops, Fig. 6)", unit="rad"),
        Target("other_modes_modulus", 0.99, 0.005, _largest_other_modulus, kind="at_most",
               source="Fig. 9: only the speed mode outside the unit circle"),
        Target("swing_modulus", 0.9, 0.02, _largest_swing_modulus, kind="at_most",
               source="Fig. 9: the swing pair 'quite stable (far inside the unit circle)'; 0.9 is our reading"),
    )


# --------------------------------------------------------------- eigenvector labels
MODE_NAMES = ("speed", "totter", "swing", "bounce")


def _physical_shares(model, params, z, vectors) -> np.ndarray:
    """:func:`~locomotor.models.steinkamp_hopper.mode_shares` of the
    eigenvectors, each motion scaled by its range over the gait's own hop."""
    traj = simulate(model, np.concatenate([np.asarray(z, float), [0.0]]), "stance", params, section="strike",
                    crossings=1, **SOLVER)

    def span(name):
        v = traj.state(name)
        return float(np.nanmax(v) - np.nanmin(v))

    spans = {name: span(name) for name in ("phi", "phidot", "theta", "thetadot", "d", "ddot")}
    return mode_shares(vectors, z, model.param_vector(params), spans)


def label_modes(model, params, z, jacobian):
    """Eigenvalues of ``jacobian`` with labels from their eigenvectors
    (Steinkamp-hopper sec. 5.1, :func:`locomotor.analysis.modes.label_eigenvalues`):
    "along-flow" for the section's zero eigenvalue, "speed" for the real
    eigenvalue whose eigenvector is most forward speed, "totter" and "swing"
    for the complex pairs most body pitch and most leg swing.  Returns a
    list of dicts, largest |lambda| first."""
    lam, V = np.linalg.eig(jacobian)
    shares = _physical_shares(model, params, z, V)
    return label_eigenvalues(lam, shares, MODE_NAMES, "speed", ("totter", "swing"))


# --------------------------------------------------------------- the identified gait
def identified_gait(model=None, preset: str | None = None):
    """(ReturnMap, FixedPointResult) of the hopper's default (identified)
    gait, or of a named preset's ("gait-fit": the earlier fit at l = 0.14
    m), Newton from the stored fixed point (a few iterations at most)."""
    model = get_model(model or "steinkamp-hopper")
    rm = ReturnMap(model, "strike", preset=preset, **SOLVER)
    z = FIT["z"] if preset == "gait-fit" else IDENTIFIED["z"]
    fp = find_fixed_point(rm, z)
    if not fp.converged:
        raise LocomotorRuntimeError(f"the {preset or 'identified'} gait was not found again: {fp.message}")
    return rm, fp


# the identification's free parameters and their bounds (the physical reasons: the model's
# PROVENANCE); everything else is measured or assumed.  l (0.18-0.22 m) and c3 were free too:
# the weighted Jacobian then has two small singular values (0.45 and 0.26 against 2200), l
# against I0 and c1 against c3, and l's and c3's intervals were wider than their bounds, so
# they are fixed (l at the text's 0.20 m, c3 by sec. 3.2's modal condition)
IDENTIFY_FREE = {"r0y": (-0.05, 0.08), "r0x": (-0.06, 0.06), "I0": (0.0015, 0.012), "EI": (0.005, 0.5),
                 "L": (0.01, 0.08), "c1": (0.005, 0.2), "c2": (0.0, 3.0)}
# the bounds l and c3 had while free
FIXED_AFTER_TRIAL = {"l": (0.18, 0.22), "c3": (-2.5, -0.5)}


def identify_hopper(preset: str | None = None, z0=None, free=None, max_nfev: int = 60, log=None):
    """The identification of the hopper's unknown parameters from every
    target of :func:`hopper_targets`, from ``preset``'s parameters (default:
    the model's) and its gait near ``z0`` (default: the stored one)."""
    rm = ReturnMap("steinkamp-hopper", "strike", preset=preset, **SOLVER)
    if z0 is None:
        z0 = FIT["z"] if preset == "gait-fit" else IDENTIFIED["z"]
    return identify(rm, z0, hopper_targets(), dict(IDENTIFY_FREE if free is None else free),
                    max_nfev=max_nfev, log=log)


# --------------------------------------------------------------- the held hopper and the hand launch (sec. 6.1)
def free_speed() -> float:
    """The identified free gait's mean speed (m/s), the hand speed of Fig. 11."""
    rm, fp = identified_gait()
    return gait_metrics(rm.model, rm.params, fp.z).speed_m_s


def held_gait(params: dict | None = None, guess=None):
    """(ReturnMap, FixedPointResult) of the held hopper (``steinkamp-hopper-held``)
    at ``params`` (k_l, c_l, v_l...), Newton from ``guess`` (default: the
    free gait with the hand where it pulls with no spring force)."""
    rm = ReturnMap("steinkamp-hopper-held", "strike", params or {}, **SOLVER)
    fp = find_fixed_point(rm, rm.default_guess() if guess is None else guess)
    return rm, fp


def mean_launch_force(rm, z) -> float:
    """The hand's mean force on the hopper along the ramp (N) over one hop
    from ``z`` (:func:`~locomotor.models.steinkamp_hopper.mean_hand_force`)."""
    mode, x0 = rm.lift(z)
    traj = simulate(rm.model, x0, mode, rm.params, section="strike", crossings=1, **SOLVER)
    strike = traj.events_named("strike")
    if not traj.outcome.ok or not strike:
        raise LocomotorRuntimeError(f"the held hop from z = {np.round(z, 6).tolist()} did not complete: "
                                    f"{traj.outcome}")
    return mean_hand_force(rm.model, strike[-1])


def distance_after_release(z_held, max_hops: int = 1000) -> dict:
    """Let go at a strike of the held hopper (``release``: the free hopper's
    state is the held one, the hand forgotten) and hop until a fall: hops,
    distance (m, the contact point at the last strike), how it ended."""
    model = get_model("steinkamp-hopper")
    traj = simulate(model, np.concatenate([release(z_held), [0.0]]), "stance", section="strike",
                    crossings=max_hops, record_every=0, **SOLVER)
    strikes = traj.events_named("strike")
    return {"hops": len(strikes), "distance_m": float(strikes[-1].x_after[6]) if strikes else 0.0,
            "outcome": traj.outcome.status}
