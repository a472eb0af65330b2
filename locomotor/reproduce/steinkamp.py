"""Steinkamp-hopper (Stiesberg, van Oijen & Ruina, "Steinkamp's toy can hop
100 times but can't stand up", ASME J. Mechanisms Robotics 9(1), 2017):
the gait of the ``steinkamp-hopper`` model, its fit to the observed motion
(sec. 2, 3.2), its eigenvalues (sec. 5.1, Fig. 9), the period ~11 modulation
(Fig. 6b), the fall from a tiny perturbation (sec. 5.2), an eigenvalue
optimisation run (Fig. 10), the foot path and the short-period gait search
(Fig. 5, sec. 4.1), the slot-in-leg model against the slot-in-body one
(Fig. 8), the hand launch (sec. 6.1, Fig. 11-13) and what the swing damping
does to the eigenvalues (sec. 5.1).

Every number printed beside a paper's number is computed here; none is
tuned to the paper's eigenvalues (only the observed gait is fitted).

This module holds the reproductions: each runs, compares with the paper
and prints.  The gait they start from, its identification, the mode labels
and the launch runs are :mod:`locomotor.reproduce.steinkamp_gait` (and are
importable from here as before); the physics read off a run (a hop's
metrics, the foot's path, the eigenvectors' motions, the hand's force) is
the model's (:mod:`locomotor.models.steinkamp_hopper`); the model-agnostic
parts are :mod:`locomotor.analysis` (``identify``, ``modes``, ``paths``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis import ReturnMap, eigenvalue_descent, find_fixed_point, stability
from ..analysis.paths import self_intersections
from ..model import LocomotorRuntimeError
from ..models import get_model
from ..models.steinkamp_hopper import (
    IDENTIFIED, clamped_leg_decay_times, flight_state_scale, foot_path, foot_point, stance_view,
)
from ..plots import pyplot, save
from ..simulate import simulate
from ..sweep import sweep
# the hopper's gait, its identification and the launch runs live in steinkamp_gait; their
# names are offered here too, where they were first published
from .steinkamp_gait import (
    GAIT_FREE, IDENTIFY_FREE, SOLVER, GaitMetrics, distance_after_release, free_speed, gait_metrics, held_gait,
    hopper_targets, identified_gait, identify_hopper, label_modes, mean_launch_force, refit_gait,
)

__all__ = [
    "OBSERVED", "PAPER_EIGENVALUES", "GaitMetrics", "gait_metrics", "refit_gait", "identified_gait",
    "hopper_targets", "identify_hopper", "IDENTIFY_FREE",
    "label_modes", "steinkamp_fig9", "format_fig9", "SOLVER", "steinkamp_fall", "format_fall",
    "steinkamp_fig6b", "format_fig6b", "steinkamp_fig10", "format_fig10",
    "free_speed", "held_gait", "mean_launch_force", "distance_after_release", "self_intersections", "foot_path",
]

# sec. 2: about 11 hops per second (period about 90 ms), stance about 25 ms,
# about 0.5 m/s (20-25 hops per metre)
OBSERVED = {"period_s": 1.0 / 11.0, "stance_s": 0.025, "speed_m_s": 0.5}
# sec. 5.1 and Fig. 9: speed eigenvalue about 1.03 (real), totter pair
# |lambda| = 0.985 at arg 0.558, swing pair well inside the unit circle
PAPER_EIGENVALUES = {"speed": 1.03, "totter_modulus": 0.985, "totter_arg": 0.558}


def _paper_points():
    a, r = PAPER_EIGENVALUES["totter_arg"], PAPER_EIGENVALUES["totter_modulus"]
    return {"speed": [complex(PAPER_EIGENVALUES["speed"], 0.0)],
            "totter": [r * complex(math.cos(a), math.sin(a)), r * complex(math.cos(a), -math.sin(a))]}


PAPER_MODES = {"speed": {"modulus": 1.03, "argument": 0.0, "text": "1.03 (real), sec. 5.1"},
               "totter": {"modulus": 0.985, "argument": 0.558, "text": "|l| 0.985, arg 0.558, sec. 5.1"},
               "swing": {"modulus": None, "argument": None, "text": "'quite stable (far inside the unit circle)'"},
               "along-flow": {"modulus": 0.0, "argument": 0.0, "text": "0 (the GS model's along-the-flow)"}}


def _paper_text(label: str) -> str:
    """The paper's value for a labelled mode; an unlabelled real pair is what
    the swing pair has become (Fig. 10: 'the eigenvalues for the swing
    eigenmodes become real')."""
    if label in PAPER_MODES:
        return PAPER_MODES[label]["text"]
    return "swing: " + PAPER_MODES["swing"]["text"] + ", a complex pair there; here real"


def _compare_preset(preset):
    """The eigenvalues of another preset's gait, for the comparison."""
    rm, fp = identified_gait(preset=preset)
    modes = label_modes(rm.model, rm.params, fp.z, stability(rm, fp, method="fd").jacobian)
    return [{"label": m["label"], "modulus": m["modulus"], "argument": m["argument"]} for m in modes]


def steinkamp_fig9(out_dir: Path | None = None, plot: str | None = None) -> dict:
    """Fig. 9: the eigenvalues of the identified gait's strike-to-strike
    map, by central differences and by the variational equations, labelled
    from their eigenvectors, each with the paper's value beside it; the
    identification's targets and intervals (stored with the parameters),
    and the earlier ``gait-fit`` preset's eigenvalues for comparison."""
    rm, fp = identified_gait()
    s_fd = stability(rm, fp, method="fd")
    s_var = stability(rm, fp, method="variational")
    modes = label_modes(rm.model, rm.params, fp.z, s_fd.jacobian)
    g = gait_metrics(rm.model, rm.params, fp.z)
    result = {
        "params": rm.params, "identification": {k: IDENTIFIED[k] for k in IDENTIFIED if k not in ("params", "z")},
        "fixed_point": dict(zip(rm.coords, map(float, fp.z))), "newton_residual": fp.residual,
        "gait": g.as_dict(), "observed": OBSERVED,
        "modes": [{**m, "eigenvalue": [m["eigenvalue"].real, m["eigenvalue"].imag],
                   "paper": _paper_text(m["label"])} for m in modes],
        "eigenvalues_fd": [[e.real, e.imag] for e in s_fd.eigenvalues],
        "eigenvalues_variational": [[e.real, e.imag] for e in s_var.eigenvalues],
        "jacobian_difference": float(np.max(np.abs(s_fd.jacobian - s_var.jacobian))),
        "jacobian_fd_error": s_fd.jacobian_error,
        "max_modulus": s_fd.max_modulus, "verdict": s_fd.verdict,
        "characteristic_time_s": s_fd.characteristic_time, "paper": PAPER_EIGENVALUES,
        "gait_fit_preset_modes": _compare_preset("gait-fit"),
    }
    path = plot or (str(Path(out_dir) / "steinkamp_fig9.png") if out_dir else None)
    if path:
        plt = pyplot()

        fig, ax = plt.subplots(figsize=(5, 5))
        t = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(t), np.sin(t), "k-", lw=0.8, label="unit circle")
        for m in modes:
            e = m["eigenvalue"]
            ax.plot(e.real, e.imag, "bx", ms=9)
            ax.annotate(m["label"], (e.real, e.imag), textcoords="offset points", xytext=(5, 5), fontsize=8)
        for name, pts in _paper_points().items():
            for e in pts:
                ax.plot(e.real, e.imag, "ro", mfc="none", ms=9)
        ax.plot([], [], "bx", label="computed (central differences)")
        ax.plot([], [], "ro", mfc="none", label="paper, sec. 5.1")
        ax.set_aspect("equal")
        ax.set_xlabel("Re lambda")
        ax.set_ylabel("Im lambda")
        ax.set_title("Steinkamp hopper, strike-to-strike map (Fig. 9)")
        ax.legend(fontsize=7, loc="lower left")
        result["figure"] = save(fig, path, dpi=120)
    return result


def format_fig9(r: dict) -> str:
    g, obs = r["gait"], r["observed"]
    ident = r["identification"]
    lines = [
        "Steinkamp-hopper Fig. 9: eigenvalues of the identified gait (strike-to-strike map, slot in body)",
        f"gait: period {g['period_s'] * 1e3:.2f} ms (observed ~{obs['period_s'] * 1e3:.1f}), "
        f"stance {g['stance_s'] * 1e3:.2f} ms (~{obs['stance_s'] * 1e3:.0f}), "
        f"speed {g['speed_m_s']:.4f} m/s (~{obs['speed_m_s']:.1f}), {1.0 / g['step_m']:.1f} hops/m (20-25)",
        f"      leg swing forward in flight {g['swing_rad']:.3f} rad (~0.4), leg rate at strike "
        f"{g['retraction_rad_s']:.3f} rad/s ({'retraction' if g['retraction_rad_s'] < 0 else 'no retraction'})",
        f"fixed point residual {r['newton_residual']:.1e}",
        "identification targets (stated, identified set, weighted residual):",
    ]
    for name, t in ident["targets"].items():
        lines.append(f"  {name:<20}{t['stated']:>10.5g}{t['computed']:>12.6g}{t['weighted']:>8.2f}  "
                     f"{'met' if t['met'] else 'NOT met'}")
    lines.append(f"  Jacobian rank {ident['rank']} of {len(ident['parameters'])}; conflicts: "
                 + ("; ".join(f"{c['target']} vs {', '.join(c['opposed_by'])}" for c in ident["conflicts"])
                    or "none"))
    lines.append(f"{'mode':<11}{'lambda':>26}{'|lambda|':>10}{'arg':>8}   paper")
    for m in r["modes"]:
        re, im = m["eigenvalue"]
        lines.append(f"{m['label']:<11}{re:>13.6f}{im:+12.6f}j{m['modulus']:>10.5f}{m['argument']:>8.4f}   "
                     f"{m['paper']}")
    lines.append(f"central differences vs variational equations: Jacobians differ by {r['jacobian_difference']:.1e} "
                 f"(fd error estimate {r['jacobian_fd_error']:.1e})")
    lines.append(f"max |lambda| = {r['max_modulus']:.5f} (paper ~1.03): {r['verdict']}; characteristic time "
                 f"{r['characteristic_time_s']:.3f} s (paper ~3 s)")
    tot = [m for m in r["modes"] if m["label"] == "totter"]
    if tot and tot[0]["argument"] > 0:
        lines.append(f"totter period 2 pi / arg = {2 * math.pi / tot[0]['argument']:.1f} hops (paper ~11)")
    old = r["gait_fit_preset_modes"]
    lines.append("the earlier gait-fit preset (l = 0.14 m, fitted to period, stance and speed only): "
                 + ", ".join(f"{m['label']} {m['modulus']:.3f} at {m['argument']:.3f}" for k, m in enumerate(old)
                             if m["label"] != "along-flow" and (k == 0 or old[k - 1]["modulus"] != m["modulus"])))
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- the fall (sec. 5.2)
def steinkamp_fall(out_dir: Path | None = None, plot: str | None = None, *, perturbation: float = 1e-10,
                   max_hops: int = 3000, fall_size: float = 0.1) -> dict:
    """Hops until a fall from the identified gait perturbed by ``perturbation``
    (along the most unstable eigenvector, and with no perturbation at all:
    the integration error alone), against the linear estimate
    n = ln(fall_size / perturbation) / ln |lambda_max| (sec. 5.2: "falls after
    about 700 steps ... 1.03^700 x 1e-13 ~ 0.1")."""
    rm, fp = identified_gait()
    s = stability(rm, fp, method="fd")
    lam, V = np.linalg.eig(s.jacobian)
    k = int(np.argmax(np.abs(lam)))
    v = np.real(V[:, k]) if abs(lam[k].imag) < 1e-12 else np.real(V[:, k]) + np.imag(V[:, k])
    v = v / np.max(np.abs(v))
    runs = {}
    for name, dz in (("eigenvector", perturbation * v), ("none", 0.0 * v)):
        it = rm.iterate(fp.z + dz, max_hops)
        dist = np.abs(it.z - fp.z).max(axis=1)
        runs[name] = {"hops": int(it.completed), "outcome": str(it.outcome),
                      "deviation": dist.tolist()}
    mod = float(abs(lam[k]))
    result = {"max_modulus": mod, "perturbation": perturbation, "fall_size": fall_size,
              "linear_estimate_hops": math.log(fall_size / perturbation) / math.log(mod) if mod > 1 else math.inf,
              "hops_perturbed": runs["eigenvector"]["hops"], "outcome_perturbed": runs["eigenvector"]["outcome"],
              "hops_unperturbed": runs["none"]["hops"], "outcome_unperturbed": runs["none"]["outcome"],
              "paper": {"hops": 700, "max_modulus": 1.03, "perturbation_stated": 1e-13,
                        "perturbation_by_its_arithmetic": 0.1 / 1.03 ** 700,
                        "linear_estimate_at_1e-10": math.log(0.1 / 1e-10) / math.log(1.03)}}
    path = plot or (str(Path(out_dir) / "steinkamp_fall.png") if out_dir else None)
    if path:
        plt = pyplot()

        fig, ax = plt.subplots(figsize=(6, 4))
        for name, r in runs.items():
            d = np.maximum(np.array(r["deviation"]), 1e-17)
            ax.semilogy(np.arange(d.size), d, label=f"start: {name} ({r['hops']} hops)")
        n = np.arange(max(r["hops"] for r in runs.values()) + 1)
        ax.semilogy(n, perturbation * mod ** n, "k--", lw=0.8, label=f"{perturbation:g} |lambda_max|^n")
        ax.axhline(fall_size, color="grey", lw=0.5)
        ax.set_xlabel("hop")
        ax.set_ylabel("max |z_n - z*|")
        ax.legend(fontsize=7)
        result["figure"] = save(fig, path, dpi=120)
    return result


def format_fall(r: dict) -> str:
    lines = [
        "Steinkamp-hopper sec. 5.2: hops until a fall from the identified gait",
        f"max |lambda| = {r['max_modulus']:.5f} (paper ~{r['paper']['max_modulus']})",
        f"perturbed by {r['perturbation']:g} along the leading eigenvector: {r['hops_perturbed']} hops "
        f"({r['outcome_perturbed']})",
        f"  linear estimate ln({r['fall_size']:g}/{r['perturbation']:g}) / ln|lambda_max| = "
        f"{r['linear_estimate_hops']:.0f} hops (paper: falls after ~{r['paper']['hops']} hops at 1.03)",
        f"unperturbed (integration error only): {r['hops_unperturbed']} hops ({r['outcome_unperturbed']})",
        f"the paper's estimate '1.03^700 x 10^-13 ~ 0.1' is a typo: 1.03^700 = {1.03 ** 700:.2e}, so 0.1 needs "
        f"{r['paper']['perturbation_by_its_arithmetic']:.1e}, the '10^-10 accuracy' of its own sentence "
        f"(ln(0.1/1e-10) / ln 1.03 = {r['paper']['linear_estimate_at_1e-10']:.0f} hops)",
    ]
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- Fig. 6b
def _foot_apexes(model, p, traj):
    """(distance of the foot at each strike, highest foot height in the flight before)."""
    fl = model.mode_index("flight")
    heights, dists = [], []
    current = None
    for i in range(len(traj.t)):
        if int(traj.mode[i]) == fl:
            h = foot_point(traj.x[i], p, True)[1] - p.r_f
            current = h if current is None else max(current, h)
        elif current is not None:
            heights.append(current)
            current = None
            dists.append(float(stance_view(traj.x[i]).xc))
    return np.array(dists), np.array(heights)


def steinkamp_fig6b(out_dir: Path | None = None, plot: str | None = None, *, perturbation: float = 3e-5,
                    hops: int = 84) -> dict:
    """Fig. 6b: foot height against distance from a start slightly off the
    cycle (along the totter eigenvector), its modulation period in hops from
    the zero crossings of the apex height less its value on the cycle, and
    2 pi / arg(lambda_totter) beside it (the paper: about 11 hops)."""
    rm, fp = identified_gait()
    s = stability(rm, fp, method="fd")
    modes = label_modes(rm.model, rm.params, fp.z, s.jacobian)
    totter = next(m for m in modes if m["label"] == "totter")
    lam, V = np.linalg.eig(s.jacobian)
    k = int(np.argmin(np.abs(lam - totter["eigenvalue"])))
    v = np.real(V[:, k])
    v = v / np.max(np.abs(v))
    x0 = np.concatenate([fp.z + perturbation * v, [0.0]])
    traj = simulate(rm.model, x0, "stance", rm.params, section="strike", crossings=hops, **SOLVER)
    ref = simulate(rm.model, np.concatenate([fp.z, [0.0]]), "stance", rm.params, section="strike",
                   crossings=1, **SOLVER)
    dists, heights = _foot_apexes(rm.model, rm.p, traj)
    _, h_star = _foot_apexes(rm.model, rm.p, ref)
    dev = heights - h_star[0]
    sign = np.sign(dev)
    crossings = np.flatnonzero(sign[1:] * sign[:-1] < 0)
    period = 2.0 * float(np.mean(np.diff(crossings))) if crossings.size >= 3 else math.nan
    result = {"hops": int(len(heights)), "outcome": str(traj.outcome), "perturbation": perturbation,
              "totter": {"modulus": totter["modulus"], "argument": totter["argument"]},
              "totter_period_hops": 2 * math.pi / totter["argument"] if totter["argument"] > 0 else math.inf,
              "modulation_period_hops": period, "foot_apex_on_cycle_m": float(h_star[0]),
              "distance_m": dists.tolist(), "foot_apex_m": heights.tolist(),
              "paper": {"modulation_period_hops": 11, "totter_period_hops": 2 * math.pi / 0.558}}
    path = plot or (str(Path(out_dir) / "steinkamp_fig6b.png") if out_dir else None)
    if path:
        plt = pyplot()

        foot = foot_path(rm.model, rm.p, traj)
        xs, ys = foot[:, 0], foot[:, 1] - rm.p.r_f
        fig, ax = plt.subplots(figsize=(8, 3))
        ax.plot(xs, np.array(ys) * 1e3, lw=0.5)
        ax.plot(dists, heights * 1e3, "r.", ms=3, label="highest foot point of each flight")
        ax.legend(fontsize=7, loc="lower right")
        ax.set_xlabel("distance along the ramp (m)")
        ax.set_ylabel("foot height (mm)")
        ax.set_title(f"Fig. 6b: modulation every {period:.1f} hops; 2 pi/arg(lambda_totter) = "
                     f"{result['totter_period_hops']:.1f} (paper ~11)", fontsize=9)
        result["figure"] = save(fig, path, dpi=120, tight=True)
    return result


def format_fig6b(r: dict) -> str:
    lines = [
        "Steinkamp-hopper Fig. 6b: foot height vs distance, started off the cycle along the totter mode",
        f"{r['hops']} hops ({r['outcome']}); perturbation {r['perturbation']:g}",
        f"modulation of the foot apex height: every {r['modulation_period_hops']:.1f} hops (paper ~11)",
        f"2 pi / arg(lambda_totter) = {r['totter_period_hops']:.1f} hops (paper 2 pi / 0.558 = "
        f"{r['paper']['totter_period_hops']:.1f}); |lambda_totter| = {r['totter']['modulus']:.4f} (paper 0.985)",
    ]
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- Fig. 10
# the box searched, about the identified values: "a bounded neighborhood representing the maximum
# uncertainty in the device properties" (sec. 5.2)
FIG10_SPREAD = {"c2": 0.25, "c3": 0.35, "r0x": 0.01}


def fig10_bounds(params) -> dict:
    return {n: (max(params[n] - w, 0.0) if n == "c2" else params[n] - w, params[n] + w)
            for n, w in FIG10_SPREAD.items()}


def steinkamp_fig10(out_dir: Path | None = None, plot: str | None = None, *, trials: int = 40,
                    seed: int = 1) -> dict:
    """Fig. 10: a random-descent optimisation of max |lambda| (sec. 5.2) over
    the least-constrained parameters (c2, c3, r0x, as the paper's authors
    chose), from the identified gait; every trial's eigenvalues are kept."""
    rm, fp = identified_gait()
    bounds = fig10_bounds(rm.params)
    res = eigenvalue_descent(rm, fp.z, tuple(bounds), bounds=bounds, delta_f=-3e-3, refresh=10,
                             max_step=0.05, max_trials=trials, max_rejections=15, seed=seed,
                             scales={"c2": 0.5, "c3": 0.3, "r0x": 0.02})
    result = {"start_max_modulus": res.start_objective, "end_max_modulus": res.objective,
              "start_params": {n: rm.params[n] for n in bounds}, "bounds": bounds,
              "end_params": {n: res.params[n] for n in bounds}, "stop_reason": res.stop_reason,
              "trials": len(res.trials), "accepted": len(res.accepted),
              "no_fixed_point": sum(1 for t in res.trials if t.reason == "no fixed point found"),
              "end_eigenvalues": [[e.real, e.imag] for e in res.eigenvalues], "seed": seed,
              "paper": "the speed eigenvalue stays near 1 (> 1) for the entire run; no stable gait near the device"}
    path = plot or (str(Path(out_dir) / "steinkamp_fig10.png") if out_dir else None)
    if path:
        plt = pyplot()

        fig, ax = plt.subplots(figsize=(5, 5))
        t = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(t), np.sin(t), "k-", lw=0.8)
        for tr in res.trials:
            if tr.eigenvalues.size:
                ax.plot(tr.eigenvalues.real, tr.eigenvalues.imag, "g." if tr.accepted else "r.", ms=3)
        ax.plot([], [], "g.", label="accepted trials")
        ax.plot([], [], "r.", label="rejected trials")
        st = stability(rm, fp).eigenvalues
        ax.plot(st.real, st.imag, "ks", mfc="none", label="start")
        ax.plot(res.eigenvalues.real, res.eigenvalues.imag, "bx", ms=9, label="end")
        ax.set_aspect("equal")
        ax.legend(fontsize=7, loc="lower left")
        ax.set_title(f"Fig. 10: max |lambda| {res.start_objective:.4f} -> {res.objective:.4f}", fontsize=9)
        result["figure"] = save(fig, path, dpi=120)
    return result


def format_fig10(r: dict) -> str:
    lines = [
        "Steinkamp-hopper Fig. 10: random-descent optimisation of max |lambda| over c2, c3, r0x",
        f"max |lambda|: {r['start_max_modulus']:.5f} -> {r['end_max_modulus']:.5f} after {r['trials']} trials "
        f"({r['accepted']} accepted, {r['no_fixed_point']} without a fixed point; stop: {r['stop_reason']})",
        "parameters: " + ", ".join(f"{k} {r['start_params'][k]:.5g} -> {r['end_params'][k]:.5g}" for k in r["end_params"]),
        f"paper: {r['paper']}",
    ]
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- Fig. 8


def steinkamp_fig8(out_dir: Path | None = None, plot: str | None = None, *, deltas=None,
                   t_end: float = 10.0) -> dict:
    """Fig. 8: the slot-in-body (GS) and slot-in-leg (TvO) models in zero-g
    flight, started from the spring-relaxed state q* perturbed by delta (the
    same nondimensional state in both, along (d/l, theta, d', theta') =
    (1, 1, 1, 1)/2), integrated ``t_end`` seconds; Delta = |q_f^leg -
    q_f^body| (nondimensional) divided by delta falls linearly with delta
    (the models agree to first order) until rounding error dominates.  With
    g = 0 the damping of eq. 3, whose unit is m0 sqrt(g l), vanishes too: the
    comparison is of the conservative models."""
    deltas = np.logspace(-1, -7, 13) if deltas is None else np.asarray(deltas, float)
    models = {slot: get_model("steinkamp-hopper" if slot == "body" else "steinkamp-hopper-slot-leg")
              for slot in ("body", "leg")}
    params = {"g": 0.0}
    p = models["body"].param_vector(params)
    scale = flight_state_scale(p)
    direction = np.zeros(10)
    direction[[3, 4, 8, 9]] = 0.5
    rows = []
    for delta in deltas:
        x0 = np.zeros(10)
        x0[1] = 1.0                        # a metre above the ramp: no strike
        x0 += delta * direction * scale
        finals = {}
        for slot, m in models.items():
            traj = simulate(m, x0, "flight", params, t_end=t_end, record_every=0, rtol=1e-13, atol=1e-15)
            if not traj.outcome.ok:
                raise LocomotorRuntimeError(f"fig8: the slot-in-{slot} flight at delta = {delta:g} "
                                            f"ended {traj.outcome}")
            finals[slot] = traj.x[-1, :10] / scale
        diff = float(np.linalg.norm(finals["leg"] - finals["body"]))
        rows.append({"delta": float(delta), "Delta": diff, "ratio": diff / float(delta)})
    d = np.array([r["delta"] for r in rows])
    ratio = np.array([r["ratio"] for r in rows])
    # the slope of log(Delta/delta) against log(delta) over the smallest perturbations (up to
    # five): there the second-order kinematic difference dominates; at larger delta the two
    # models' amplitude-dependent frequencies, different at second order, add a phase
    # difference growing with time, and Delta/delta falls faster (then saturates)
    small = np.argsort(d)[:min(5, d.size)]
    slope = float(np.polyfit(np.log10(d[small]), np.log10(ratio[small]), 1)[0])
    k_min = int(np.argmin(ratio))
    result = {"t_end_s": t_end, "rows": rows, "slope_small_delta": slope,
              "min_ratio": float(ratio[k_min]), "delta_at_min": float(d[k_min]),
              "paper": {"slope": 1.0, "min_ratio": 1e-5, "delta_at_min": 10 ** -5.5}}
    path = plot or (str(Path(out_dir) / "steinkamp_fig8.png") if out_dir else None)
    if path:
        plt = pyplot()

        fig, ax = plt.subplots(figsize=(5, 4))
        ax.loglog(d, ratio, "o-", ms=4, label=f"{t_end:g} s of zero-g flight")
        ax.loglog(d, d * ratio[small[0]] / d[small[0]], "k--", lw=0.8, label="slope 1 (linear convergence)")
        ax.set_xlabel("delta = |q_i - q*|")
        ax.set_ylabel("Delta / delta = |q_f^leg - q_f^body| / delta")
        ax.set_title("Steinkamp hopper Fig. 8c: slot in leg vs slot in body", fontsize=9)
        ax.legend(fontsize=7)
        result["figure"] = save(fig, path, dpi=120, tight=True)
    return result


def format_fig8(r: dict) -> str:
    lines = ["Steinkamp-hopper Fig. 8: slot in the leg (TvO) vs slot in the body (GS), "
             f"{r['t_end_s']:g} s of zero-g flight from the relaxed state perturbed by delta",
             f"{'delta':>10}{'Delta':>12}{'Delta/delta':>13}"]
    lines += [f"{row['delta']:>10.1e}{row['Delta']:>12.2e}{row['ratio']:>13.2e}" for row in r["rows"]]
    lines.append(f"slope of log(Delta/delta) vs log(delta) at the smallest delta: {r['slope_small_delta']:.3f} "
                 f"(paper: linear convergence, slope 1); steeper at larger delta, where the models' "
                 f"amplitude-dependent frequencies (different at second order) dephase over the run")
    lines.append(f"smallest Delta/delta {r['min_ratio']:.1e} at delta = {r['delta_at_min']:.1e} "
                 f"(paper: ~1e-5 at delta ~ 10^-5.5, where round-off takes over)")
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- the hand launch (sec. 6.1)
# Fig. 12's spring and damper ("k_f = 0.5 and c_f = 0.5", nondimensional) and the paper's launch
# speeds as fractions of its free gait's speed v* ~ 0.551: more than 4 m for 0.544 < v_l < 0.609
PAPER_LAUNCH = {"k_l": 0.5, "c_l": 0.5, "v_star": 0.551, "far_low": 0.544, "far_high": 0.609,
                "far_m": 4.0, "force_N": 0.03}


FIG11_GRID = {"k_l": np.round(np.logspace(-2, 1, 13), 6).tolist(),
              "c_l": np.round(np.logspace(-1.5, 1, 11), 6).tolist()}


def steinkamp_fig11(out_dir: Path | None = None, plot: str | None = None, *, grid=None) -> dict:
    """Fig. 11: max |lambda| of the held hopper's strike-to-strike map over
    (k_l, c_l) at v_l = the free gait's speed, x_m, y_m = -0.8, 1.0 leg
    lengths (a :func:`locomotor.sweep` of fixed points, warm-started along
    the grid).  The along-flow eigenvalue 0 of the section is among them."""
    grid = FIG11_GRID if grid is None else grid
    v_star = free_speed()
    rm, fp = held_gait({"v_l": v_star})
    if not fp.converged:
        raise LocomotorRuntimeError(f"no held gait at k_l, c_l = 0.5, 0.5: {fp.message}")
    held_st = stability(rm, fp)
    free_rm, free_fp = identified_gait()
    free_max = stability(free_rm, free_fp).max_modulus
    ds = sweep("steinkamp-hopper-held", grid, guess=list(fp.z), section="strike", executor="serial",
               params={"v_l": v_star}, progress=False, **SOLVER)
    lam = np.asarray(ds["max_modulus"].values, float)
    converged = np.asarray(ds["outcome"].values) == 0
    lam = np.where(converged, lam, np.nan)
    k, c = np.asarray(grid["k_l"], float), np.asarray(grid["c_l"], float)
    # the eigenvalue that tends to 1 as k_l -> 0 (the hand's offset, neutral without the spring)
    result = {"v_l": v_star, "k_l": k.tolist(), "c_l": c.tolist(), "max_modulus": lam.tolist(),
              "held_gait": {"k_l": rm.params["k_l"], "c_l": rm.params["c_l"],
                            "fixed_point": dict(zip(rm.coords, map(float, fp.z))), "period_s": fp.period,
                            "eigenvalues": [[e.real, e.imag] for e in held_st.eigenvalues],
                            "max_modulus": held_st.max_modulus},
              "free_max_modulus": free_max,
              "converged_share": float(converged.mean()), "stable_share": float(np.mean(lam[converged] < 1.0)),
              "min_max_modulus": float(np.nanmin(lam)), "smallest_k_row": lam[int(np.argmin(k))].tolist(),
              "paper": {"v_l": 0.551, "min_max_modulus": 0.8,
                        "stable": "over the majority of the plane; max |lambda| -> 1 as k_l -> 0 for c_l > ~0.03"}}
    path = plot or (str(Path(out_dir) / "steinkamp_fig11.png") if out_dir else None)
    if path:
        plt = pyplot()

        fig, ax = plt.subplots(figsize=(6, 4.5))
        mesh = ax.pcolormesh(k, c, lam.T, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="max |lambda| (held hopper)")
        ax.contour(k, c, lam.T, levels=[1.0], colors="r")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("k_l (units m0 g / l)")
        ax.set_ylabel("c_l (units m0 sqrt(g / l))")
        ax.set_title(f"Fig. 11: held hopper at v_l = {v_star:.3f} m/s (red: |lambda| = 1)", fontsize=9)
        result["figure"] = save(fig, path, dpi=120, tight=True)
    return result


def _ranges(xs, values) -> str:
    """The x values (as 'a..b' runs) where values < 1."""
    runs, cur = [], []
    for x, v in zip(xs, values):
        if v is not None and v < 1.0:
            cur.append(x)
        elif cur:
            runs.append(cur)
            cur = []
    if cur:
        runs.append(cur)
    return ", ".join(f"{c[0]:g}..{c[-1]:g}" if len(c) > 1 else f"{c[0]:g}" for c in runs) or "none"


def format_fig11(r: dict) -> str:
    lam = np.array(r["max_modulus"], float)
    held = r["held_gait"]
    held_moduli = sorted((abs(complex(*e)) for e in held["eigenvalues"]), reverse=True)
    lines = [f"Steinkamp-hopper Fig. 11: max |lambda| of the held hopper at v_l = {r['v_l']:.4f} m/s "
             f"(the free gait's speed; paper 0.551), (x_m, y_m) = (-0.8, 1.0) l",
             f"{len(r['k_l'])} x {len(r['c_l'])} grid, k_l {min(r['k_l']):g}..{max(r['k_l']):g}, "
             f"c_l {min(r['c_l']):g}..{max(r['c_l']):g}: fixed point found at {100 * r['converged_share']:.0f} %, "
             f"stable at {100 * r['stable_share']:.0f} % of those (paper: the majority of its plane)",
             f"lowest max |lambda| {r['min_max_modulus']:.3f} (paper: as low as {r['paper']['min_max_modulus']})",
             f"held gait at k_l = {held['k_l']:g}, c_l = {held['c_l']:g}: period {held['period_s'] * 1e3:.2f} ms, "
             f"hand {held['fixed_point']['hand_ahead'] * 1e3:+.1f} mm from the contact point at strike, |lambda| = "
             + ", ".join(f"{m:.4f}" for m in held_moduli) + f" (the free gait's max: {r['free_max_modulus']:.4f})",
             "max |lambda| at the smallest k_l, by c_l: " + ", ".join(
                 f"{c:g}: {m:.4f}" for c, m in zip(r["c_l"], r["smallest_k_row"])),
             "  (paper: tends to 1 as k_l -> 0 for c_l > ~0.03; here the real eigenvalue of the hand's offset "
             "tends to 1; below 1 at the smallest k_l for c_l = " + _ranges(r["c_l"], r["smallest_k_row"]) + ")",
             "c_l \\ k_l " + "".join(f"{k:>7.3g}" for k in r["k_l"])]
    for j, c in enumerate(r["c_l"]):
        lines.append(f"{c:>9.3g} " + "".join(f"{lam[i, j]:>7.3f}" for i in range(len(r["k_l"]))))
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


def steinkamp_fig12(out_dir: Path | None = None, plot: str | None = None, *, fractions=None,
                    max_hops: int = 1000) -> dict:
    """Fig. 12 with Fig. 13: for each hand speed v_l (as a fraction of the
    free gait's speed v*), the held hopper's periodic gait (k_l = c_l = 0.5,
    as Fig. 12), the hand's mean force on it, and the distance hopped after
    release from that gait until a fall."""
    fractions = np.round(np.arange(0.90, 1.121, 0.01), 4) if fractions is None else np.asarray(fractions, float)
    v_star = free_speed()
    rows = []
    _, free_fp = identified_gait()
    order = np.argsort(np.abs(fractions - 1.0))       # continue outwards from v*
    found = {}
    for i in order:
        v = float(fractions[i] * v_star)
        near = min(found, key=lambda j: abs(fractions[j] - fractions[i])) if found else None
        rm, fp = held_gait({"v_l": v, "k_l": PAPER_LAUNCH["k_l"], "c_l": PAPER_LAUNCH["c_l"]},
                           guess=found[near] if near is not None else None)
        if not fp.converged:
            rows.append((i, {"fraction": float(fractions[i]), "v_l": v, "converged": False}))
            continue
        found[i] = fp.z
        rel = distance_after_release(fp.z, max_hops)
        rows.append((i, {"fraction": float(fractions[i]), "v_l": v, "converged": True,
                         "mean_force_N": mean_launch_force(rm, fp.z), **rel,
                         "release_offset": float(np.max(np.abs(fp.z[:6] - free_fp.z)))}))
    rows = [r for _, r in sorted(rows, key=lambda t: t[0])]
    ok = [r for r in rows if r["converged"]]
    f = np.array([r["fraction"] for r in ok])
    force = np.array([r["mean_force_N"] for r in ok])
    dist = np.array([r["distance_m"] for r in ok])
    sign = np.flatnonzero(np.sign(force[1:]) != np.sign(force[:-1]))
    zero = (float(f[sign[0]] - force[sign[0]] * (f[sign[0] + 1] - f[sign[0]]) / (force[sign[0] + 1] - force[sign[0]]))
            if sign.size else math.nan)
    far = f[dist > PAPER_LAUNCH["far_m"]]
    best = int(np.argmax(dist))
    lam = stability(identified_gait()[0], free_fp).eigenvalues
    real = [e.real for e in lam if abs(e.imag) < 1e-9 and abs(e) > 1e-4]
    result = {"v_star": v_star, "k_l": PAPER_LAUNCH["k_l"], "c_l": PAPER_LAUNCH["c_l"], "rows": rows,
              "force_zero_fraction": zero, "force_slope_N_per_m_s": float(np.polyfit(f * v_star, force, 1)[0]),
              "free_real_eigenvalue": float(max(real, key=abs)) if real else math.nan,
              "farthest_m": float(dist[best]), "farthest_fraction": float(f[best]),
              "farthest_hops": int(ok[best]["hops"]),
              "over_4m_fractions": [float(far.min()), float(far.max())] if far.size else None,
              "over_4m_speeds_m_s": [float(far.min() * v_star), float(far.max() * v_star)] if far.size else None,
              "distance_by_speed": [[r["v_l"], r["distance_m"]] for r in ok],
              "paper": {**PAPER_LAUNCH, "far_fractions": [PAPER_LAUNCH["far_low"] / PAPER_LAUNCH["v_star"],
                                                          PAPER_LAUNCH["far_high"] / PAPER_LAUNCH["v_star"]]}}
    path = plot or (str(Path(out_dir) / "steinkamp_fig12.png") if out_dir else None)
    if path:
        plt = pyplot()

        fig, (a1, a2) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
        a1.plot(f * v_star, dist, "o-", ms=3)
        a1.axhline(PAPER_LAUNCH["far_m"], color="grey", lw=0.5)
        lo, hi = result["paper"]["far_fractions"]
        a1.axvspan(lo * v_star, hi * v_star, color="orange", alpha=0.2, label="paper: > 4 m (scaled by v*)")
        a1.set_ylabel("distance hopped after release (m)")
        a1.legend(fontsize=7)
        a2.plot(f * v_star, force * 1e3, "o-", ms=3)
        a2.axhline(0.0, color="k", lw=0.5)
        a2.axvline(v_star, color="r", lw=0.8, label=f"free gait speed v* = {v_star:.3f} m/s")
        a2.set_xlabel("hand speed v_l (m/s)")
        a2.set_ylabel("mean hand force on the hopper (mN)")
        a2.legend(fontsize=7)
        a1.set_title(f"Fig. 12-13: launch with k_l = c_l = 0.5; force zero at {zero:.4f} v*", fontsize=9)
        result["figure"] = save(fig, path, dpi=120, tight=True)
    return result


def format_fig12(r: dict) -> str:
    p = r["paper"]
    lines = [f"Steinkamp-hopper Fig. 12-13: launch from the held gait (k_l = {r['k_l']}, c_l = {r['c_l']}), "
             f"free gait speed v* = {r['v_star']:.4f} m/s (paper {p['v_star']})",
             f"{'v_l/v*':>7}{'v_l m/s':>9}{'force mN':>10}{'hops':>6}{'distance m':>12}{'offset':>10}"]
    for row in r["rows"]:
        if not row["converged"]:
            lines.append(f"{row['fraction']:>7.3f}{row['v_l']:>9.4f}   no held gait found")
            continue
        lines.append(f"{row['fraction']:>7.3f}{row['v_l']:>9.4f}{row['mean_force_N'] * 1e3:>10.3f}{row['hops']:>6d}"
                     f"{row['distance_m']:>12.2f}{row['release_offset']:>10.2e}")
    far = r["over_4m_fractions"]
    lines.append(f"farthest: {r['farthest_m']:.2f} m ({r['farthest_hops']} hops) at v_l = "
                 f"{r['farthest_fraction']:.3f} v*; "
                 + (f"more than 4 m for {far[0]:.3f} <= v_l/v* <= {far[1]:.3f} ({r['over_4m_speeds_m_s'][0]:.3f} <= "
                    f"v_l <= {r['over_4m_speeds_m_s'][1]:.3f} m/s, width {r['over_4m_speeds_m_s'][1] - r['over_4m_speeds_m_s'][0]:.3f})"
                    if far else "never more than 4 m")
                 + f" (paper: more than 4 m for {p['far_low']} < v_l < {p['far_high']}, i.e. "
                 f"{p['far_fractions'][0]:.3f} < v_l/v* < {p['far_fractions'][1]:.3f})")
    lines.append(f"mean force crosses zero at v_l = {r['force_zero_fraction']:.4f} v* (paper: near v*, not at it, "
                 f"Fig. 13); slope {r['force_slope_N_per_m_s']:+.3f} N per m/s "
                 f"(paper: decreasing, forces ~{p['force_N']} N)")
    lam = r["free_real_eigenvalue"]
    if r["force_slope_N_per_m_s"] < 0:
        lines.append(f"  the force falls with v_l as the paper's: the free speed mode is unstable (real eigenvalue "
                     f"{lam:.3f}), so a slow hopper slows further and the hand pushes, a fast one is held back")
    else:
        lines.append("  the force on the hopper rises with v_l where the paper's falls; the paper's own argument "
                     "(its speed mode is unstable: a slow hopper slows further, so the hand pushes) applied to this "
                     f"model's speed mode (real eigenvalue {lam:.3f}"
                     + (": stable, a slow hopper speeds up, so the hand holds it back) predicts this sign"
                        if abs(lam) < 1 else ") does not explain this sign"))
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- Fig. 5 and the short-period gait


SHORT_SEEDS = (0.15, 0.25, 0.35, 0.5)


def short_period_search(rm, fp, seeds=SHORT_SEEDS) -> list[dict]:
    """Sec. 4.1's short-period gait: Newton from ballistic seeds, each the
    strike after a flight from the identified gait's lift-off state with its
    vertical speed scaled by a factor in ``seeds`` (shorter flights than the
    long-period gait's).  One row per seed: what Newton found."""
    traj = simulate(rm.model, np.concatenate([fp.z, [0.0]]), "stance", rm.params, section="strike", crossings=1,
                    **SOLVER)
    lift = traj.events_named("liftoff")[0].x_after
    rows = []
    for factor in seeds:
        x = lift.copy()
        x[6] *= factor
        hop = simulate(rm.model, x, "flight", rm.params, section="strike", crossings=1, **SOLVER)
        if not hop.outcome.ok:
            rows.append({"seed_factor": factor, "found": False, "message": f"seed flight: {hop.outcome}"})
            continue
        seed = hop.events_named("strike")[-1]
        res = find_fixed_point(rm, seed.x_after[:6])
        row = {"seed_factor": factor, "seed_flight_s": float(seed.t), "found": bool(res.converged),
               "message": res.message}
        if res.converged:
            g = gait_metrics(rm.model, rm.params, res.z)
            st = stability(rm, res.z)
            row.update(period_s=g.period_s, stance_s=g.stance_s, swing_rad=g.swing_rad,
                       leg_rate_at_strike=g.retraction_rad_s, max_modulus=st.max_modulus,
                       eigenvalues=[[e.real, e.imag] for e in st.eigenvalues],
                       same_as_fitted=bool(np.max(np.abs(res.z - fp.z)) < 1e-6))
        rows.append(row)
    return rows


def steinkamp_fig5(out_dir: Path | None = None, plot: str | None = None, *, seeds=SHORT_SEEDS) -> dict:
    """Fig. 5: the foot centre's path over two hops of the identified gait (the
    small loop where the landing path and the lift-off path cross) and the
    body-leg angle theta over a hop; and the search for the short-period
    gait of sec. 4.1."""
    rm, fp = identified_gait()
    traj = simulate(rm.model, np.concatenate([fp.z, [0.0]]), "stance", rm.params, section="strike", crossings=2,
                    **SOLVER)
    path = foot_path(rm.model, rm.p, traj)
    strikes, lifts = traj.events_named("strike"), traj.events_named("liftoff")
    loops = []
    crossings = self_intersections(path)
    for e in strikes[:-1]:
        # a loop around a strike: the landing path crosses the lift-off path; the outermost
        # crossing bounds it (the path touches itself again at the strike's cusp)
        around = [(i, j, pt) for i, j, pt in crossings if traj.t[i] < e.t < traj.t[j]]
        if not around:
            continue
        i, j, point = min(around, key=lambda c: c[0] - c[1])
        span = path[i:j + 2]
        loops.append({"t_out_s": float(traj.t[i]), "t_back_s": float(traj.t[j]), "x_m": float(point[0]),
                      "height_m": float(point[1] - rm.p.r_f), "crossings": len(around),
                      "width_m": float(span[:, 0].max() - span[:, 0].min()),
                      "rise_m": float(span[:, 1].max() - span[:, 1].min())})
    fl = rm.model.mode_index("flight")
    one = traj.t <= strikes[0].t
    theta = np.where(traj.mode == fl, traj.x[:, 4], traj.x[:, 2])
    th = theta[one]
    rows = short_period_search(rm, fp, seeds)
    others = [r for r in rows if r["found"] and not r["same_as_fitted"]]
    result = {"loops": loops, "liftoff_s": float(lifts[0].t), "period_s": float(strikes[0].t),
              "theta_min_rad": float(th.min()), "theta_max_rad": float(th.max()),
              "theta_at_strike_rad": float(fp.z[2]), "theta_at_liftoff_rad": float(lifts[0].x_before[2]),
              "short_period_search": rows,
              "short_period_found": any(r["period_s"] < strikes[0].t for r in others),
              "paper": {"loop": "a small loop made by the foot as it pivots and lifts off",
                        "short_period": "always quite unstable, no leg retraction at strike"}}
    path_png = plot or (str(Path(out_dir) / "steinkamp_fig5.png") if out_dir else None)
    if path_png:
        plt = pyplot()

        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6))
        a1.plot(path[:, 0] * 1e3, (path[:, 1] - rm.p.r_f) * 1e3, "-", lw=0.8)
        for lp in loops:
            a1.plot(lp["x_m"] * 1e3, lp["height_m"] * 1e3, "ro", mfc="none", ms=10)
        a1.set_xlabel("foot centre along the ramp (mm)")
        a1.set_ylabel("foot centre height - r_f (mm)")
        a1.set_title("Fig. 5c: foot path over two hops (red: where the path crosses itself)", fontsize=9)
        a2.plot(traj.t[one] * 1e3, th, "-")
        a2.axvline(lifts[0].t * 1e3, color="grey", lw=0.5)
        a2.set_xlabel("time since strike (ms); grey: lift-off")
        a2.set_ylabel("body-leg angle theta (rad)")
        a2.set_title("Fig. 5d: relative angle over a hop", fontsize=9)
        result["figure"] = save(fig, path_png, dpi=120, tight=True)
    return result


def format_fig5(r: dict) -> str:
    lines = ["Steinkamp-hopper Fig. 5: foot path and body-leg angle on the identified gait "
             f"(period {r['period_s'] * 1e3:.2f} ms, lift-off at {r['liftoff_s'] * 1e3:.2f} ms)"]
    if r["loops"]:
        for lp in r["loops"]:
            lines.append(f"foot path loop: leaves at {lp['t_out_s'] * 1e3:.1f} ms, back at "
                         f"{lp['t_back_s'] * 1e3:.1f} ms "
                         f"(across the strike at {r['period_s'] * 1e3:.1f} ms; {lp['crossings']} self-crossings), "
                         f"outermost {lp['height_m'] * 1e3:.2f} mm above the ramp; loop "
                         f"{lp['width_m'] * 1e3:.1f} mm long, {lp['rise_m'] * 1e3:.2f} mm high (paper: a small loop as "
                         "the foot pivots and lifts off)")
    else:
        lines.append("no loop in the foot path (paper: a small loop as the foot pivots and lifts off)")
    lines.append(f"body-leg angle theta over a hop: {r['theta_min_rad']:.3f} .. {r['theta_max_rad']:.3f} rad; "
                 f"{r['theta_at_strike_rad']:.3f} at strike, {r['theta_at_liftoff_rad']:.3f} at lift-off "
                 "(paper Fig. 5d: measured and simulated curves, no numbers in the text)")
    lines.append("short-period gait (sec. 4.1: always quite unstable, no retraction at strike), Newton from "
                 "ballistic seeds (lift-off vertical speed scaled):")
    for row in r["short_period_search"]:
        if not row["found"]:
            lines.append(f"  seed x{row['seed_factor']:g}: {row['message']}")
        elif row["same_as_fitted"]:
            lines.append(f"  seed x{row['seed_factor']:g}: the identified (long-period) gait")
        else:
            lines.append(f"  seed x{row['seed_factor']:g} (flight {row['seed_flight_s'] * 1e3:.0f} ms): "
                         "a gait of period "
                         f"{row['period_s'] * 1e3:.1f} ms (stance {row['stance_s'] * 1e3:.1f} ms), "
                         f"leg swing {row['swing_rad']:.3f} rad, leg rate at strike {row['leg_rate_at_strike']:.2f} "
                         f"rad/s, max |lambda| {row['max_modulus']:.3f}")
    lines.append("short-period gait " + ("found" if r["short_period_found"] else
                                         "not found: no seed converged to a gait shorter than the identified one"))
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


# --------------------------------------------------------------- the eigenvalue disagreement
def c1_steps(count: int = 12) -> tuple:
    """Swing dampings from the identified c1 (the 6.5 s decay) towards 0.837
    (the paper's "dimensionless modal damping" read as eq. 3's c1), geometric."""
    return tuple(float(v) for v in np.geomspace(IDENTIFIED["params"]["c1"], 0.837, count + 1)[1:])


def steinkamp_damping(out_dir: Path | None = None, plot: str | None = None, *, c1_values=None,
                      first_steps: int | None = None) -> dict:
    """What the swing damping does to the eigenvalues (sec. 5.1): c1 of
    eq. 3 stepped from the identified value (the 6.5 s decay) towards
    0.837 (:func:`c1_steps`), the gait refitted to the observed period,
    stance and speed at each step (:func:`refit_gait`: r0x, EI, L, from the
    previous step), the clamped leg's swing decay time that c1 gives; and
    the sign of b in eq. 2 (the identified set with b = -1).  ``first_steps``:
    only the first that many of the steps (each is a refit of the gait)."""
    c1_values = c1_steps() if c1_values is None else c1_values
    if first_steps is not None:
        c1_values = tuple(c1_values)[:first_steps]
    rm, fp = identified_gait()
    model, params, z = rm.model, dict(rm.params), fp.z.copy()
    rows, stop = [], None
    for c1 in c1_values:
        try:
            fit = refit_gait(rm.with_params(**{**params, "c1": float(c1)}), z)
        except LocomotorRuntimeError as err:
            stop = {"c1": float(c1), "message": str(err)}
            break
        worst = max(abs(t.weighted) for t in fit.targets)
        if worst > 1.0:
            stop = {"c1": float(c1), "message": f"the refit misses the observed gait ({worst:.1f} tolerances)"}
            break
        params, z = dict(fit.params), fit.z
        rmc = ReturnMap(model, "strike", params, **SOLVER)
        st = stability(rmc, z)
        modes = [m for m in label_modes(model, params, z, st.jacobian) if m["label"] != "along-flow"]
        g = gait_metrics(model, params, z)
        rows.append({"c1": float(c1), "fitted": {n: params[n] for n in GAIT_FREE},
                     "swing_rad": g.swing_rad, "leg_rate_at_strike": g.retraction_rad_s,
                     "max_modulus": st.max_modulus,
                     "modes": [{"label": m["label"], "modulus": m["modulus"], "argument": m["argument"]}
                               for m in modes],
                     "decay_time_s": float(clamped_leg_decay_times(params)[0])})
    b_params = {**rm.params, "b": -1.0}
    rmb = ReturnMap(model, "strike", b_params, **SOLVER)
    it = rmb.iterate(fp.z, 50)
    newton = find_fixed_point(rmb, fp.z)
    result = {"rows": rows, "stopped": stop, "paper": PAPER_EIGENVALUES,
              "b_minus_one": {"hops": int(it.completed), "outcome": str(it.outcome),
                              "newton": newton.message, "converged": bool(newton.converged)}}
    return result


def format_damping(r: dict) -> str:
    p = r["paper"]
    lines = ["Steinkamp-hopper sec. 5.1: the refitted gait's eigenvalues as the swing damping c1 grows "
             f"(paper: speed {p['speed']} real, totter |l| {p['totter_modulus']} at arg {p['totter_arg']})",
             f"{'c1':>7}{'decay s':>9}{'swing':>7}{'leg rate':>9}   modes (label |lambda| arg)"]
    for row in r["rows"]:
        shown = [m for k, m in enumerate(row["modes"])      # one of each complex pair
                 if k == 0 or (m["label"], round(m["modulus"], 9)) != (row["modes"][k - 1]["label"],
                                                                     round(row["modes"][k - 1]["modulus"], 9))]
        modes = ", ".join(f"{m['label']} {m['modulus']:.3f} {m['argument']:.3f}" for m in shown)
        lines.append(f"{row['c1']:>7.4f}{row['decay_time_s']:>9.3f}{row['swing_rad']:>7.3f}"
                     f"{row['leg_rate_at_strike']:>9.2f}   {modes}")
    if r["stopped"]:
        lines.append(f"no refitted gait at c1 = {r['stopped']['c1']:.4f}: {r['stopped']['message']}")
    lines.append("  (decay s: the clamped leg's swing decay time that c1 gives at the refitted stiffness, "
                 "measured 6.5 s; swing: the leg's forward swing in flight, observed ~0.4 rad)")
    lines.append("  the paper tuned its damping the other way round (sec. 3.2, 4.1): c2 and c3 to the period, "
                 "the step length and the long-period (totter) eigenvalue; the identified default does the same "
                 "with every stated target (steinkamp-fig9), so these rows show what c1 alone does from there")
    b = r["b_minus_one"]
    lines.append(f"b = -1 in eq. 2 (the identified set otherwise): {b['hops']} hops from the identified gait "
                 f"({b['outcome']}); Newton from it: {b['newton']}")
    return "\n".join(lines)
