"""RHex Fig. 6 and 7 (Saranli, Buehler & Koditschek, "RHex: a simple and
highly mobile hexapod robot", IJRR 20(7) 2001, sec. 4.4).  Fig. 6: mean
forward speed over 5 s of running, and mean yaw rate over 5 s of turning in
place, against the clock period t_c and the slow sweep phi_s with t_s =
t_c / 2, phi_o = 0; the specific resistance P / (m g v) of each running
point.  Fig. 7: the battery lifetime against t_c (phi_s = 0.15 rad) and
against phi_s (t_c = 0.6 s), with each point's specific resistance."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..analysis.returnmap import ReturnMap
from ..engine import CallbackError
from ..model import ModelError, check_integer, check_number
from ..models.rhex import STATES, rhex, rhex_state
from ..plots import pyplot, save
from ..simulate import simulate
from . import _clean

PAPER_SPEED = (0.45, 0.55)          # m/s, RHex sec. 5 (the robot)
PAPER_SPECIFIC_RESISTANCE = (2.21, 3.74)   # RHex sec. 5.2 experiments


def rhex_gait_guess(model, params=None, section: str = "strobe", strides: int = 10):
    """A start for Newton on the gait's ``strobe`` or ``apex`` map: the
    reduced state after ``strides`` clock periods of running from a level
    drop (``apex``: the last apex by then, whose contact pattern becomes the
    section constant ``stance``).  Returns (guess by coordinate name,
    section constants)."""
    strides = check_integer("strides", strides, 1, 100000)
    if section not in ("strobe", "apex"):
        raise ModelError(f"section = {section!r}; allowed: 'strobe', 'apex'")
    params = dict(params or {})
    tr = simulate(model, rhex_state(params=params), "run", params, section="run.stride", crossings=strides,
                  record_every=0)
    if not tr.outcome.ok:
        raise ModelError(f"no guess: the gait did not run {strides} strides from a drop ({tr.outcome})")
    n = len(STATES)
    fixed = {}
    x = tr.x_final[:n]
    if section == "apex":
        apexes = tr.events_named("apex")
        if not apexes:
            raise ModelError(f"no guess: no apex in {strides} strides")
        x = apexes[-1].x_after[:n]
        fixed = {"stance": float(sum(2 ** i for i in range(6) if model.mode("run").named(x).c[i] > 0.5))}
        if fixed["stance"] == 0.0:
            raise ModelError("no guess: the last apex is in flight (no leg down)")
    rm = ReturnMap(model, section, params, fixed)
    z = rm.engine.reduce(rm.section_index, np.asarray(x, dtype=float), rm.p, rm.s, rm.dim)
    if not np.all(np.isfinite(z)):
        raise ModelError(f"no guess: at the strobe after {strides} strides the contact pattern is not "
                         "tripod A in stance, B in flight")
    return dict(zip(rm.coords, (float(v) for v in z))), fixed


def _yaw(x):
    """Heading of a state (by name: rhex's ``run`` layout)."""
    q = np.array([x.qw, x.qx, x.qy, x.qz])
    w, a, b, c = q / np.linalg.norm(q)
    # heading of the body's y axis (forward) in the ground plane
    return math.atan2(-2.0 * (a * b - w * c), 1.0 - 2.0 * (a * a + c * c))


def _run(model, params, duration):
    try:
        tr = simulate(model, rhex_state(), "run", params, t_end=duration, record_every=0)
    except (ZeroDivisionError, CallbackError):
        # the compiled run raised this when a transition (a clock phase
        # switch) fell exactly on t_end, as 5 s did for t_c = 0.8 s, t_s =
        # t_c/2 (no longer seen on the contact model); a 1e-9 longer run
        # steps past it and changes no mean
        try:
            tr = simulate(model, rhex_state(), "run", params, t_end=duration * (1.0 + 1e-9), record_every=0)
        except (ZeroDivisionError, CallbackError):
            return {"outcome": "degenerate-leg", "reason": "a leg reached psi = +-pi/2 or zero length",
                    "duration_s": None, "forward_speed_m_s": None, "lateral_drift_m": None,
                    "net_translation_m": None, "yaw_rate_rad_s": None, "mean_power_W": None,
                    "battery_used": None, "slide_switches": None}
    run = model.mode("run")
    yaw = np.unwrap([_yaw(run.named(r[:run.dim])) for r in tr.x])
    t = tr.t_final
    xf = run.named(tr.x_final[:run.dim])
    return {
        "outcome": tr.outcome.status, "reason": tr.outcome.reason, "duration_s": t,
        "forward_speed_m_s": float(xf.y / t) if t > 0 else None,
        "lateral_drift_m": float(xf.x),
        "net_translation_m": float(math.hypot(xf.x, xf.y)),
        "yaw_rate_rad_s": float((yaw[-1] - yaw[0]) / t) if t > 0 else None,
        "mean_power_W": float(xf.energy / t) if t > 0 else None,
        "battery_used": float(1.0 - xf.charge),
        # stick-slide switches of any toe (Coulomb friction, mu)
        "slide_switches": sum(e.name.startswith("slide-") for e in tr.events),
    }


def rhex_fig6(out_dir=None, plot: str | None = None, *, n_tc: int = 5, n_phis: int = 5,
              t_c_range=(0.4, 0.8), phi_s_range=(0.2, 1.0), duration: float = 5.0) -> dict:
    """The Fig. 6 grid; every run's outcome is recorded."""
    n_tc = check_integer("n_tc", n_tc, 2, 50)
    n_phis = check_integer("n_phis", n_phis, 2, 50)
    duration = check_number("duration", duration, 0.0, 600.0, unit="s")
    lo, hi = (check_number("t_c_range", v, 0.05, 5.0, unit="s") for v in t_c_range)
    plo, phi = (check_number("phi_s_range", v, 0.0, 2 * math.pi, unit="rad") for v in phi_s_range)
    model = rhex()
    m, g = 7.0, 9.81
    t_cs = np.linspace(lo, hi, n_tc)
    phis = np.linspace(plo, phi, n_phis)
    speed = np.full((n_tc, n_phis), np.nan)
    yaw_rate = np.full((n_tc, n_phis), np.nan)
    sr = np.full((n_tc, n_phis), np.nan)
    runs = []
    for i, tc in enumerate(t_cs):
        for j, ps in enumerate(phis):
            base = {"t_c": float(tc), "t_s": float(tc) / 2, "phi_s": float(ps), "phi_o": 0.0}
            run = _run(model, base, duration)
            turn = _run(model, {**base, "turn": 1.0}, duration)
            if run["outcome"] == "completed":
                speed[i, j] = run["forward_speed_m_s"]
                if run["forward_speed_m_s"] > 0:
                    sr[i, j] = run["mean_power_W"] / (m * g * run["forward_speed_m_s"])
            if turn["outcome"] == "completed":
                yaw_rate[i, j] = turn["yaw_rate_rad_s"]
            runs.append({**base, "running": run, "turning": turn})
    done = np.isfinite(speed)
    result = {
        "model": "rhex", "duration_s": duration, "t_c": t_cs, "phi_s": phis,
        "forward_speed_m_s": speed, "yaw_rate_rad_s": yaw_rate, "specific_resistance": sr,
        "computed_speed_range_m_s": [float(np.nanmin(speed)), float(np.nanmax(speed))] if done.any() else None,
        "computed_specific_resistance_range": ([float(np.nanmin(sr)), float(np.nanmax(sr))]
                                               if np.isfinite(sr).any() else None),
        "paper_speed_range_m_s": PAPER_SPEED,
        "paper_specific_resistance_range": PAPER_SPECIFIC_RESISTANCE,
        "runs_completed": int(done.sum()), "runs": runs,
        "turning_runs_completed": int(np.isfinite(yaw_rate).sum()),
        "computed_yaw_rate_range_rad_s": ([float(np.nanmin(yaw_rate)), float(np.nanmax(yaw_rate))]
                                          if np.isfinite(yaw_rate).any() else None),
        "turning_net_translation_range_m": ([min(r["turning"]["net_translation_m"] for r in runs
                                                 if r["turning"]["outcome"] == "completed"),
                                             max(r["turning"]["net_translation_m"] for r in runs
                                                 if r["turning"]["outcome"] == "completed")]
                                            if np.isfinite(yaw_rate).any() else None),
        "mu": float(model.param_vector({}).mu),
        "median_slide_switches": float(np.median([r["running"]["slide_switches"] for r in runs
                                                  if r["running"]["slide_switches"] is not None])),
    }
    return _written(result, _figure, "rhex_fig6", out_dir, plot)


def _written(result: dict, figure, stem: str, out_dir, plot) -> dict:
    """``result`` with its figure drawn by ``figure`` (to ``plot``, or
    out_dir/STEM.png) and, with an ``out_dir``, itself as out_dir/STEM.json."""
    path = plot or (str(Path(out_dir) / f"{stem}.png") if out_dir else None)
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        figure(result, path)
        result["figure"] = path
    if out_dir:
        result["json"] = str(Path(out_dir) / f"{stem}.json")
        Path(result["json"]).write_text(json.dumps(_clean(result), indent=1))
    return result


def _figure(r, path):
    plt = pyplot()

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for ax, key, title, unit in zip(axes, ("forward_speed_m_s", "yaw_rate_rad_s", "specific_resistance"),
                                    ("(a) mean forward speed", "(b) in-place turning yaw rate",
                                     "specific resistance P/(m g v)"), ("m/s", "rad/s", "")):
        data = np.asarray(r[key], dtype=float)
        tc, ps = np.asarray(r["t_c"], dtype=float), np.asarray(r["phi_s"], dtype=float)
        half_tc, half_ps = 0.5 * (tc[1] - tc[0]), 0.5 * (ps[1] - ps[0])
        # cells centred on the grid points
        im = ax.imshow(data.T, origin="lower", aspect="auto", cmap="viridis",
                       extent=(tc[0] - half_tc, tc[-1] + half_tc, ps[0] - half_ps, ps[-1] + half_ps))
        fig.colorbar(im, ax=ax, label=unit)
        ax.set_xlabel("t_c [s]")
        ax.set_ylabel("phi_s [rad]")
        ax.set_title(title)
        for i, tc in enumerate(r["t_c"]):
            for j, ps in enumerate(r["phi_s"]):
                if not np.isfinite(data[i, j]):
                    ax.plot(tc, ps, "rx")
    fig.suptitle(f"rhex, t_s = t_c/2, phi_o = 0, {r['duration_s']:g} s per run (x: run ended early); "
                 f"RHex reports {PAPER_SPEED[0]}-{PAPER_SPEED[1]} m/s")
    save(fig, path, tight=True)


def _inside(values, span) -> int:
    v = np.asarray(values, dtype=float).ravel()
    return int(np.sum((v >= span[0]) & (v <= span[1])))


def format_fig6(r: dict) -> str:
    lo_hi = r["computed_speed_range_m_s"]
    sr = r["computed_specific_resistance_range"]
    lines = [
        f"RHex Fig. 6: rhex over t_c x phi_s ({len(r['t_c'])} x {len(r['phi_s'])}), t_s = t_c/2, phi_o = 0, "
        f"{r['duration_s']:g} s per run; {r['runs_completed']} of {len(r['runs'])} running runs completed",
        f"  mean forward speed: computed {lo_hi[0]:.3f} to {lo_hi[1]:.3f} m/s; "
        f"paper (robot): {PAPER_SPEED[0]}-{PAPER_SPEED[1]} m/s" if lo_hi else "  no run completed",
        f"  Fig. 6's own values exist only in the figure: the robot's measured speed (RHex sec. 5.2) is the "
        f"comparison; {_inside(r['forward_speed_m_s'], PAPER_SPEED)} of {r['runs_completed']} completed runs "
        "lie inside it",
        f"  specific resistance: computed {sr[0]:.2f} to {sr[1]:.2f}; paper (experiments): "
        f"{PAPER_SPECIFIC_RESISTANCE[0]}-{PAPER_SPECIFIC_RESISTANCE[1]}" if sr else "  no specific resistance",
        f"  turning in place: {r['turning_runs_completed']} of {len(r['runs'])} runs completed"
        + (f", yaw rate {r['computed_yaw_rate_range_rad_s'][0]:.3f} to {r['computed_yaw_rate_range_rad_s'][1]:.3f} "
           f"rad/s, net translation {r['turning_net_translation_range_m'][0]:.2f} to "
           f"{r['turning_net_translation_range_m'][1]:.2f} m in {r['duration_s']:g} s"
           if r["computed_yaw_rate_range_rad_s"] else ""),
        f"  Coulomb friction at SimSect.rc's mu = {r['mu']:g}: toes stick and slide (median "
        f"{r['median_slide_switches']:.0f} stick-slide switches per {r['duration_s']:g} s run)",
        "  t_c [s] \\ phi_s [rad]: " + " ".join(f"{v:7.3f}" for v in r["phi_s"]),
    ]
    for tc, row in zip(r["t_c"], np.asarray(r["forward_speed_m_s"], dtype=float)):
        lines.append(f"  {tc:6.3f}  " + " ".join("   fell" if not np.isfinite(v) else f"{v:7.3f}" for v in row))
    if r.get("figure"):
        lines.append(f"  figure: {r['figure']}")
    return "\n".join(lines)


# --- Fig. 7: battery lifetime ------------------------------------------------
PAPER_LIFETIME_MIN = 20.0   # "up to 20 minutes", RHex sec. 4.4 (Fig. 7)
# "up to about" read as: a longest lifetime within 25 % of it agrees
LIFETIME_AGREEMENT = 0.25
# the battery laws compared side by side: (name, battery_law, peukert);
# the first is the model's default (RHex sec. 4.2 with the PWM electronics)
BATTERY_LAWS = (("PWM, Peukert 1.2", 1.0, 1.2), ("motor currents, Peukert 1.2", 0.0, 1.2),
                ("PWM, Peukert 1.0", 1.0, 1.0), ("motor currents, Peukert 1.0", 0.0, 1.0))


def battery_lifetime(model, params, *, transient: float = 10.0, window: float = 20.0) -> dict:
    """Battery lifetime of a running gait from a steady window.

    The battery law dC/dt = -1/f(I(t)) (RHex sec. 4.2) has a rate that
    depends on the current alone, not on C, so C(t) = 1 - U(t) with U the
    integral of the rate, and the lifetime is where U = 1.  The run goes
    ``transient`` seconds (rounded up to whole clock periods) from a drop,
    then a ``window`` of n whole periods, which drain dC each on average;
    the charge C_0 left after the transient lasts floor(C_0 / dC) more
    periods, and the rest is run from the window's end (the same phase)
    with the charge then left until the ``battery`` event.  That is exact
    when the gait is periodic over the window (every later period drains
    what a window's period did; the window's strobe residual says how
    periodic it is): it then equals the run to C = 0.  Peukert's f is
    nonlinear, so a mean current through f would not be exact; the mean
    rate is.  Should the last period not empty the battery (a gait far from
    periodic), the mean rate's t_0 + C_0 / rate is used.
    """
    p = model.param_vector(params)
    n0 = max(1, math.ceil(transient / p.t_c - 1e-9))
    n1 = max(1, math.ceil(window / p.t_c - 1e-9))
    first = simulate(model, rhex_state(), "run", params, section="run.stride", crossings=n0, record_every=0)
    out = {"outcome": first.outcome.status, "reason": first.outcome.reason, "transient_s": first.t_final,
           "window_s": None, "lifetime_s": None, "lifetime_min": None, "forward_speed_m_s": None,
           "mean_power_W": None, "specific_resistance": None, "equivalent_current_A": None,
           "window_strobe_residual": None}
    if not first.outcome.ok:
        return out
    run = model.mode("run")
    x0 = run.named(np.array(first.x_final[:run.dim], dtype=float))
    second = simulate(model, np.asarray(x0), "run", params, section="run.stride", crossings=n1, record_every=0)
    out.update(outcome=second.outcome.status, reason=second.outcome.reason)
    if not second.outcome.ok:
        return out
    x1 = run.named(np.array(second.x_final[:run.dim], dtype=float))
    t_w = second.t_final
    rate = (x0.charge - x1.charge) / t_w
    # whole periods at the window's drain per period, then the last,
    # partial period run from the window's end with the charge left then
    per_period = (x0.charge - x1.charge) / n1
    whole = math.floor(x0.charge / per_period)
    last = run.named(np.array(x1, dtype=float))
    last.charge = x0.charge - whole * per_period
    tail = simulate(model, np.asarray(last), "run", params, t_end=2.0 * p.t_c, record_every=0)
    if tail.outcome.reason == "the battery is empty":
        lifetime = first.t_final + whole * p.t_c + tail.t_final
    else:   # the gait is not periodic enough for the last period: the mean rate
        lifetime = first.t_final + x0.charge / rate
    v = math.hypot(x1.x - x0.x, x1.y - x0.y) / t_w
    power = (x1.energy - x0.energy) / t_w
    # the constant current that drains at the window's mean rate (f^-1 of 1/rate)
    current = p.battery_ah / p.battery_hours * (rate * 3600.0 * p.battery_hours) ** (1.0 / p.peukert)
    rm = ReturnMap(model, "strobe", params)
    z0 = rm.engine.reduce(rm.section_index, np.asarray(x0, dtype=float), rm.p, rm.s, rm.dim)
    z1 = rm.engine.reduce(rm.section_index, np.asarray(x1, dtype=float), rm.p, rm.s, rm.dim)
    out.update(window_s=t_w, lifetime_s=lifetime, lifetime_min=lifetime / 60.0, forward_speed_m_s=v,
               mean_power_W=power, specific_resistance=power / (p.m * p.g * v) if v > 0 else None,
               equivalent_current_A=current, window_strobe_residual=float(np.max(np.abs(z1 - z0))))
    return out


def full_run_lifetime(model, params, t_max: float = 1e5) -> dict:
    """The lifetime by running the gait until the ``battery`` event (C = 0)."""
    # tens of minutes of running: millions of steps and hundreds of
    # thousands of contact events, past simulate's default limits
    tr = simulate(model, rhex_state(), "run", params, t_end=t_max, record_every=0,
                  max_steps=10 ** 9, max_events=10 ** 8)
    empty = tr.outcome.reason == "the battery is empty"
    return {"outcome": tr.outcome.status, "reason": tr.outcome.reason, "time_s": tr.t_final,
            "lifetime_s": tr.t_final if empty else None}


def rhex_fig7(out_dir=None, plot: str | None = None, *, n_tc: int = 9, n_phis: int = 10,
              t_c_range=(0.4, 0.8), phi_s_range=(0.1, 1.0), phi_s_a: float = 0.15, t_c_b: float = 0.6,
              transient: float = 10.0, window: float = 20.0, check_full_run: bool = True) -> dict:
    """RHex Fig. 7: battery lifetime (a) against t_c at phi_s = 0.15 rad and
    (b) against phi_s at t_c = 0.6 s, t_s = t_c/2 and phi_o = 0 as in Fig. 6
    (the paper's caption names only the swept and the fixed parameter);
    lifetime from a steady window (:func:`battery_lifetime`), and one point
    also run to C = 0 as a check.  A loop, not :func:`locomotor.sweep`:
    t_s = t_c/2 ties two parameters, which a product grid cannot, and a
    point costs about 0.1 s."""
    n_tc = check_integer("n_tc", n_tc, 2, 50)
    n_phis = check_integer("n_phis", n_phis, 2, 50)
    lo, hi = (check_number("t_c_range", v, 0.05, 5.0, unit="s") for v in t_c_range)
    plo, phi = (check_number("phi_s_range", v, 0.0, 2 * math.pi, unit="rad") for v in phi_s_range)
    phi_s_a = check_number("phi_s_a", phi_s_a, 0.0, 2 * math.pi, unit="rad")
    t_c_b = check_number("t_c_b", t_c_b, 0.05, 5.0, unit="s")
    transient = check_number("transient", transient, 0.0, 600.0, unit="s")
    window = check_number("window", window, 0.0, 600.0, unit="s")
    model = rhex()

    def gait(tc, ps):
        return {"t_c": float(tc), "t_s": float(tc) / 2, "phi_s": float(ps), "phi_o": 0.0}

    def point(g):
        # the charge does not act on the motion: each law is the same gait
        # drained differently
        runs = [battery_lifetime(model, {**g, "battery_law": law, "peukert": k}, transient=transient,
                                 window=window) for _, law, k in BATTERY_LAWS]
        return {**g, **runs[0], "lifetime_min_by_law": {name: run["lifetime_min"]
                                                         for (name, _, _), run in zip(BATTERY_LAWS, runs)}}

    curve_a = [point(gait(tc, phi_s_a)) for tc in np.linspace(lo, hi, n_tc)]
    curve_b = [point(gait(t_c_b, ps)) for ps in np.linspace(plo, phi, n_phis)]
    lifetimes = [r["lifetime_min"] for r in curve_a + curve_b if r["lifetime_min"] is not None]
    srs = [r["specific_resistance"] for r in curve_a + curve_b if r["specific_resistance"] is not None]
    result = {
        "model": "rhex", "battery": "two 12 V 2.2 Ah sealed lead-acid in series (24 V); main columns: "
                                    f"{BATTERY_LAWS[0][0]} (exponent assumed)",
        "battery_laws": [name for name, _, _ in BATTERY_LAWS],
        "computed_lifetime_range_min_by_law": {
            name: [min(v), max(v)] if (v := [r["lifetime_min_by_law"][name] for r in curve_a + curve_b
                                             if r["lifetime_min_by_law"][name] is not None]) else None
            for name, _, _ in BATTERY_LAWS},
        "transient_s": transient, "window_s": window, "phi_s_a": phi_s_a, "t_c_b": t_c_b,
        "vs_t_c": curve_a, "vs_phi_s": curve_b,
        "computed_lifetime_range_min": [min(lifetimes), max(lifetimes)] if lifetimes else None,
        "computed_specific_resistance_range": [min(srs), max(srs)] if srs else None,
        "paper_lifetime_max_min": PAPER_LIFETIME_MIN,
        "paper_specific_resistance_range": PAPER_SPECIFIC_RESISTANCE,
        "runs_completed": sum(r["lifetime_s"] is not None for r in curve_a + curve_b),
        "runs": len(curve_a) + len(curve_b),
    }
    if check_full_run:
        done = [r for r in curve_b if r["lifetime_s"] is not None]
        if done:
            pick = done[len(done) // 2]
            full = full_run_lifetime(model, gait(pick["t_c"], pick["phi_s"]))
            result["full_run_check"] = {"t_c": pick["t_c"], "phi_s": pick["phi_s"],
                                        "window_lifetime_s": pick["lifetime_s"], **full,
                                        "relative_difference": (abs(full["lifetime_s"] - pick["lifetime_s"])
                                                                / full["lifetime_s"]
                                                                if full["lifetime_s"] else None)}
    return _written(result, _figure7, "rhex_fig7", out_dir, plot)


def _figure7(r, path):
    plt = pyplot()

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex="col")
    for col, (key, xname, title) in enumerate((("vs_t_c", "t_c", f"(a) phi_s = {r['phi_s_a']:g} rad"),
                                                ("vs_phi_s", "phi_s", f"(b) t_c = {r['t_c_b']:g} s"))):
        runs = r[key]
        xs = np.array([run[xname] for run in runs])
        life = np.array([np.nan if run["lifetime_min"] is None else run["lifetime_min"] for run in runs])
        sr = np.array([np.nan if run["specific_resistance"] is None else run["specific_resistance"]
                       for run in runs])
        ax = axes[0, col]
        ax.plot(xs, life, "o-", label="computed (steady window)")
        ax.axhline(PAPER_LIFETIME_MIN, color="gray", ls="--", label="RHex: up to about 20 min")
        for x, v in zip(xs, life):
            if not np.isfinite(v):
                ax.plot(x, 0.0, "rx")
        ax.set_ylabel("battery lifetime [min]")
        ax.set_title(title)
        ax.legend(fontsize=8)
        ax = axes[1, col]
        ax.plot(xs, sr, "s-", color="C1", label="P / (m g v)")
        ax.axhspan(*PAPER_SPECIFIC_RESISTANCE, color="C1", alpha=0.15, label="RHex experiments")
        ax.set_ylabel("specific resistance")
        ax.set_xlabel(f"{xname} [{'s' if xname == 't_c' else 'rad'}]")
        ax.legend(fontsize=8)
    fig.suptitle("rhex, RHex Fig. 7: t_s = t_c/2, phi_o = 0 (x: run fell)")
    save(fig, path, tight=True)


def format_fig7(r: dict) -> str:
    rng = r["computed_lifetime_range_min"]
    sr = r["computed_specific_resistance_range"]
    lines = [
        f"RHex Fig. 7: rhex battery lifetime, t_s = t_c/2, phi_o = 0; {r['runs_completed']} of {r['runs']} "
        f"gaits ran the transient and window",
        f"  lifetime: computed {rng[0]:.1f} to {rng[1]:.1f} min; paper: up to about "
        f"{PAPER_LIFETIME_MIN:g} min" if rng else "  no lifetime computed",
        f"  specific resistance: computed {sr[0]:.2f} to {sr[1]:.2f}; paper (experiments): "
        f"{PAPER_SPECIFIC_RESISTANCE[0]}-{PAPER_SPECIFIC_RESISTANCE[1]}" if sr else "  no specific resistance",
    ]
    for name, span in r.get("computed_lifetime_range_min_by_law", {}).items():
        if span:
            verdict = ("its longest stays below" if span[1] < (1 - LIFETIME_AGREEMENT) * PAPER_LIFETIME_MIN else
                       "its longest exceeds" if span[1] > (1 + LIFETIME_AGREEMENT) * PAPER_LIFETIME_MIN else
                       f"its longest agrees, within {LIFETIME_AGREEMENT:.0%}, with")
            lines.append(f"  law {name}: {span[0]:.1f} to {span[1]:.1f} min ({verdict} the paper's "
                         f"'up to about {PAPER_LIFETIME_MIN:g} min')")
    for key, name, unit in (("vs_t_c", "t_c", "s"), ("vs_phi_s", "phi_s", "rad")):
        other = f"phi_s = {r['phi_s_a']:g} rad" if key == "vs_t_c" else f"t_c = {r['t_c_b']:g} s"
        laws = r.get("battery_laws", [])[1:]
        lines.append(f"  ({'a' if key == 'vs_t_c' else 'b'}) {other}:  {name} [{unit}]  lifetime [min]  "
                     "v [m/s]  SR  I_eq [A]" + "".join(f"  | {law} [min]" for law in laws))
        for run in r[key]:
            if run["lifetime_min"] is None:
                lines.append(f"      {run[name]:6.3f}  {run['outcome']}: {run['reason']}")
            else:
                others = "".join(
                    f"  | {v:7.2f}" if (v := run.get("lifetime_min_by_law", {}).get(law)) is not None else "  |     --"
                    for law in laws)
                lines.append(f"      {run[name]:6.3f}  {run['lifetime_min']:8.2f}  {run['forward_speed_m_s']:6.3f}  "
                             f"{run['specific_resistance']:5.2f}  {run['equivalent_current_A']:5.2f}{others}")
    check = r.get("full_run_check")
    if check and check.get("lifetime_s"):
        lines.append(f"  check at t_c = {check['t_c']:g} s, phi_s = {check['phi_s']:.3f} rad: run to C = 0 "
                     f"{check['lifetime_s']:.2f} s, steady window {check['window_lifetime_s']:.2f} s "
                     f"(relative difference {check['relative_difference']:.1e})")
    elif check:
        lines.append(f"  check run to C = 0: {check['outcome']} ({check['reason']})")
    if r.get("figure"):
        lines.append(f"  figure: {r['figure']}")
    return "\n".join(lines)
