"""RHex Fig. 6 (Saranli, Buehler & Koditschek, "RHex: a simple and highly
mobile hexapod robot", IJRR 20(7) 2001, sec. 4.4): mean forward speed over
5 s of running, and mean yaw rate over 5 s of turning in place, against the
clock period t_c and the slow sweep phi_s with t_s = t_c / 2, phi_o = 0;
the specific resistance P / (m g v) of each running point."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..model import check_integer, check_number

PAPER_SPEED = (0.45, 0.55)          # m/s, RHex sec. 5 (the robot)
PAPER_SPECIFIC_RESISTANCE = (2.21, 3.74)   # RHex sec. 5.2 experiments


def _yaw(x):
    w, a, b, c = x[3:7] / np.linalg.norm(x[3:7])
    # heading of the body's y axis (forward) in the ground plane
    return math.atan2(-2.0 * (a * b - w * c), 1.0 - 2.0 * (a * a + c * c))


def _run(model, params, duration):
    from ..simulate import simulate
    from ..models.rhex import rhex_state

    try:
        tr = simulate(model, rhex_state(), "run", params, t_end=duration, record_every=0)
    except ZeroDivisionError:
        # the compiled run raises this when a transition (a clock phase
        # switch) falls exactly on t_end, as 5 s does for t_c = 0.8 s, t_s =
        # t_c/2; a 1e-9 longer run steps past it and changes no mean
        try:
            tr = simulate(model, rhex_state(), "run", params, t_end=duration * (1.0 + 1e-9), record_every=0)
        except ZeroDivisionError:
            return {"outcome": "degenerate-leg", "reason": "a leg reached psi = +-pi/2 or zero length",
                    "duration_s": None, "forward_speed_m_s": None, "lateral_drift_m": None,
                    "net_translation_m": None, "yaw_rate_rad_s": None, "mean_power_W": None,
                    "battery_used": None}
    n = len(model.modes[0].states)
    xs = tr.x[:, :n]
    yaw = np.unwrap([_yaw(r) for r in xs])
    t = tr.t_final
    xf = tr.x_final
    return {
        "outcome": tr.outcome.status, "reason": tr.outcome.reason, "duration_s": t,
        "forward_speed_m_s": float(xf[1] / t) if t > 0 else None,
        "lateral_drift_m": float(xf[0]),
        "net_translation_m": float(math.hypot(xf[0], xf[1])),
        "yaw_rate_rad_s": float((yaw[-1] - yaw[0]) / t) if t > 0 else None,
        "mean_power_W": float(xf[32] / t) if t > 0 else None,
        "battery_used": float(1.0 - xf[33]),
    }


def rhex_fig6(out_dir=None, plot: str | None = None, *, n_tc: int = 5, n_phis: int = 5,
              t_c_range=(0.4, 0.8), phi_s_range=(0.2, 1.0), duration: float = 5.0) -> dict:
    """The Fig. 6 grid; every run's outcome is recorded."""
    from ..models.rhex import rhex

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
            slip = _run(model, {**base, "mu": 0.5}, duration)
            if run["outcome"] == "completed":
                speed[i, j] = run["forward_speed_m_s"]
                if run["forward_speed_m_s"] > 0:
                    sr[i, j] = run["mean_power_W"] / (m * g * run["forward_speed_m_s"])
            if turn["outcome"] == "completed":
                yaw_rate[i, j] = turn["yaw_rate_rad_s"]
            runs.append({**base, "running": run, "turning": turn,
                         "running_mu_0.5": {"outcome": slip["outcome"], "reason": slip["reason"],
                                            "time_s": slip["duration_s"]}})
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
        "runs_slipping_at_mu_0.5": sum(r["running_mu_0.5"]["outcome"] != "completed" for r in runs),
    }
    path = plot or (str(Path(out_dir) / "rhex_fig6.png") if out_dir else None)
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        _figure(result, path)
        result["figure"] = path
    if out_dir:
        import json

        from . import _clean

        result["json"] = str(Path(out_dir) / "rhex_fig6.json")
        Path(result["json"]).write_text(json.dumps(_clean(result), indent=1))
    return result


def _figure(r, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def format_fig6(r: dict) -> str:
    lo_hi = r["computed_speed_range_m_s"]
    sr = r["computed_specific_resistance_range"]
    lines = [
        f"RHex Fig. 6: rhex over t_c x phi_s ({len(r['t_c'])} x {len(r['phi_s'])}), t_s = t_c/2, phi_o = 0, "
        f"{r['duration_s']:g} s per run; {r['runs_completed']} of {len(r['runs'])} running runs completed",
        f"  mean forward speed: computed {lo_hi[0]:.3f} to {lo_hi[1]:.3f} m/s; "
        f"paper (robot): {PAPER_SPEED[0]}-{PAPER_SPEED[1]} m/s" if lo_hi else "  no run completed",
        f"  specific resistance: computed {sr[0]:.2f} to {sr[1]:.2f}; paper (experiments): "
        f"{PAPER_SPECIFIC_RESISTANCE[0]}-{PAPER_SPECIFIC_RESISTANCE[1]}" if sr else "  no specific resistance",
        f"  at SimSect.rc's friction 0.5, {r['runs_slipping_at_mu_0.5']} of {len(r['runs'])} runs end in slip",
        "  t_c [s] \\ phi_s [rad]: " + " ".join(f"{v:7.3f}" for v in r["phi_s"]),
    ]
    for tc, row in zip(r["t_c"], np.asarray(r["forward_speed_m_s"], dtype=float)):
        lines.append(f"  {tc:6.3f}  " + " ".join("   fell" if not np.isfinite(v) else f"{v:7.3f}" for v in row))
    if r.get("figure"):
        lines.append(f"  figure: {r['figure']}")
    return "\n".join(lines)
