"""Reproductions of Dilmac-thesis ch. 2-5: figures and summaries.

Each ``chN(out_dir=None, plot=None)`` runs the chapter's model from the
thesis's tables and returns a summary (a dict of plain numbers and strings);
with ``out_dir`` it also writes ``dilmac_chN.json`` and the figures there, PNG
files named after the thesis's figures (``plot``, the path of one figure, is
accepted for the ``locomotor reproduce`` interface and ignored: each chapter
has several).  :data:`REPORTS` format a summary as text and :data:`ENTRIES`
lists ``name -> (title, "module:function", report)`` for the registry in
:mod:`locomotor.reproduce`.

What the thesis shows, what these runs find and where the two differ is in
the model modules' docstrings (:mod:`locomotor.models.compass_gait`,
``slip_motor``, ``bslip``, ``bar_robot``); the summaries carry the numbers.

* ch. 2: the thesis's initial values (eq. 2.5-2.8) against the simplest
  walker's gait (``compass-gait``, preset ``dilmac-ch2``), the slope at which
  they are the fixed point, eigenvalues; Fig. 2.6-2.7.
* ch. 3: ``slip-motor`` from Tables 3.1-3.3: touchdown-angle errors, speeds,
  the fall, the apex fixed point at Table 3.3's energy with the PID in the
  loop; Fig. 3.8-3.13.
* ch. 4: ``bslip`` from Tables 4.1-4.2: mode sequence (Fig. 4.2), touchdown
  angles, the stride-map fixed point; Fig. 4.8-4.16.
* ch. 5: ``bar-robot`` from Tables 5.2-5.4: mode sequences, energy, the
  thesis's beta_f = 151.97 deg check; Fig. 5.3-5.10.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..analysis import ReturnMap, find_fixed_point, stability
from ..models import bar_robot as BR, bslip as BS, compass_gait as CG, slip_motor as SM
from ..plots import pyplot
from ..simulate import simulate

__all__ = ["ch2", "ch3", "ch4", "ch5", "CHAPTERS", "REPORTS", "ENTRIES"]


def _api():
    return simulate, ReturnMap, find_fixed_point, stability


def _dense(traj, n: int = 1500):
    """The trajectory on a uniform time grid (for plots)."""
    t = np.linspace(traj.t[0], traj.t[-1], n)
    x, mode = traj.sample(t)
    model = traj.model

    def state(name):
        out = np.full(n, np.nan)
        for i, m in enumerate(model.modes):
            if name in m.states:
                rows = mode == i
                out[rows] = x[rows, m.states.index(name)]
        return out

    names = [model.modes[int(i)].name for i in mode]
    return SimpleNamespace(t=t, x=x, mode=mode, names=names, state=state)


def _save(fig, out_dir, name):
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    path = Path(out_dir) / f"{name}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return str(path)


def _eig(values):
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def _clean(o):
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (float, np.floating)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.bool_,)):
        return bool(o)
    return o


def _finish(result: dict, out_dir, name: str) -> dict:
    result = _clean(result)
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        path = Path(out_dir) / f"{name}.json"
        path.write_text(json.dumps(result, indent=1))
        result["json"] = str(path)
    return result


def _time_plot(plt, t, series, out_dir, name, ylabel, *, switch=None, ticks=None, ref=None, xlabel="time [s]"):
    fig, ax = plt.subplots(figsize=(7, 3.2))
    for y, label in series:
        ax.plot(t, y, label=label)
    if ref is not None:
        ax.axhline(ref, ls="--", color="k", lw=0.8, label="reference")
    if switch is not None:
        ax2 = ax.twinx()
        ax2.step(t, switch, where="post", color="0.6", lw=0.8)
        ax2.set_yticks(range(len(ticks)), ticks)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if len(series) > 1 or ref is not None:
        ax.legend(loc="best", fontsize=8)
    path = _save(fig, out_dir, name)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------
def ch2(out_dir=None, plot=None, *, steps: int = 12) -> dict:
    """Compass gait in the simplest-walker limit (preset ``dilmac-ch2``) from
    eq. 2.5-2.8, and the slope at which those values are the fixed point."""
    simulate, ReturnMap, find_fixed_point, stability = _api()
    # scipy.optimize/integrate cost ~0.7 s at import; only this computation needs them
    from scipy.optimize import brentq

    model = CG.compass_gait()
    base = dict(model.presets["dilmac-ch2"])
    th = CG.GARCIA_STATE_DILMAC
    gamma0 = base["gamma"]

    def fixed_point(gamma):
        rm = ReturnMap(model, section="heelstrike", params=dict(base, gamma=gamma))
        x = CG.from_simplest(th["theta"], th["theta_dot"], 2 * th["theta"], th["phi_dot"], gamma)
        fp = find_fixed_point(rm, [x["stance"], x["stance_dot"], x["swing_dot"]])
        return rm, fp

    def garcia(fp, gamma):
        return CG.to_simplest([fp.z[0], 2 * gamma - fp.z[0], fp.z[1], fp.z[2]], gamma)

    slope_theta = brentq(lambda g: garcia(fixed_point(g)[1], g)[0] - th["theta"], 0.0035, 0.0045, xtol=1e-10)
    slope_theta_dot = brentq(lambda g: garcia(fixed_point(g)[1], g)[1] - th["theta_dot"], 0.0035, 0.0045,
                             xtol=1e-10)
    rm, fp = fixed_point(gamma0)
    st = stability(rm, fp.z)
    gfp = garcia(fp, gamma0)
    x0 = CG.from_simplest(th["theta"], th["theta_dot"], th["phi"], th["phi_dot"], gamma0)
    traj = simulate(model, x0=x0, mode="stance", params=base, t_end=steps * 3.853)
    strikes = traj.events_named("heelstrike")
    result = {
        "model": "compass-gait, preset dilmac-ch2 (a = 0, m/mh = 1e-7, g = l = 1: the simplest walker)",
        "thesis_initial_values": dict(th),
        "slope_where_theta_star_is_0.1534": slope_theta,
        "slope_where_theta_dot_star_is_-0.1561": slope_theta_dot,
        "slope": gamma0,
        "fixed_point": dict(zip(("theta", "theta_dot", "phi", "phi_dot"), gfp)),
        "fixed_point_converged": fp.converged,
        "step_time": rm.period(fp.z),
        "eigenvalues": _eig(st.eigenvalues),
        "verdict": st.verdict,
        "run": {"outcome": traj.outcome.status, "heelstrikes": len(strikes),
                "after_last_heelstrike": list(CG.to_simplest(strikes[-1].x_after, gamma0)) if strikes else None},
    }
    if out_dir is not None:
        plt = pyplot()
        d = _dense(traj)
        theta = gamma0 - d.state("stance")
        phi = d.state("swing") - d.state("stance")
        result["figures"] = [
            _time_plot(plt, d.t, [(theta, "theta")], out_dir, "fig2.6_theta", "theta [rad]",
                       xlabel="time [sqrt(l/g)]"),
            _time_plot(plt, d.t, [(phi, "phi"), (2 * theta, "2 theta")], out_dir, "fig2.7_phi", "phi [rad]",
                       xlabel="time [sqrt(l/g)]"),
        ]
    return _finish(result, out_dir, "dilmac_ch2")


def report_ch2(r: dict) -> str:
    f = r["fixed_point"]
    lines = [
        "Dilmac-thesis ch. 2: compass gait = simplest walker (preset dilmac-ch2)",
        "thesis eq. 2.5-2.8: theta = 0.1534, theta' = -0.1561, phi = 0.33, phi' = -0.0073",
        f"fixed point at slope {r['slope']}: theta = {f['theta']:.6f}, theta' = {f['theta_dot']:.6f}, "
        f"phi = {f['phi']:.6f}, phi' = {f['phi_dot']:.6f}",
        f"slope with theta* = 0.1534: {r['slope_where_theta_star_is_0.1534']:.7f}; "
        f"with theta'* = -0.1561: {r['slope_where_theta_dot_star_is_-0.1561']:.7f}",
        "eigenvalues: " + ", ".join(f"{a:.5f}{b:+.5f}j" for a, b in r["eigenvalues"]) + f" ({r['verdict']})",
        f"run from eq. 2.5-2.8: {r['run']['outcome']}, {r['run']['heelstrikes']} heelstrikes",
    ]
    return "\n".join(lines + [f"wrote {p}" for p in r.get("figures", [])])


# ---------------------------------------------------------------------------
def _apex_gait(model, energy_of, mode0, x0, guess, *, tol=None, **solver) -> dict:
    """The apex return map at the body energy of the initial condition
    (``energy_of``, the model module's body_energy): its fixed point from
    ``guess`` and its stability, as result entries."""
    _, ReturnMap, find_fixed_point, stability = _api()
    pv = model.param_vector(preset="dilmac")
    E = energy_of(model.state_vector(mode0, x0), mode0, pv)
    rm = ReturnMap(model, section="apex", preset="dilmac", fixed={"E": E}, **solver)
    fp = find_fixed_point(rm, guess) if tol is None else find_fixed_point(rm, guess, tol=tol)
    st = stability(rm, fp.z)
    return {
        "energy_J": E,
        "apex_fixed_point": fp.as_dict(), "apex_fixed_point_converged": fp.converged,
        "apex_speed_m_s": float(rm.lift(fp.z)[1][2]),
        "eigenvalues": _eig(st.eigenvalues), "verdict": st.verdict,
    }


def _foot(x, y, xf, theta, l0):
    """Foot position and leg angle along a dense run: in stance the foot is
    pinned at xf and the angle follows the hip; in flight the foot is at the
    end of the leg of rest length l0 held at theta."""
    down = ~np.isnan(xf)
    theta = theta.copy()
    theta[down] = np.arctan2(y[down], x[down] - xf[down])
    return np.where(down, xf, x - l0 * np.cos(theta)), np.where(down, 0.0, y - l0 * np.sin(theta)), theta


def ch3(out_dir=None, plot=None, *, t_end: float = 3.0) -> dict:
    """SLIP with the DC-motor hip and the PID (Tables 3.1-3.3)."""
    simulate = _api()[0]
    model = SM.slip_motor()
    pv = model.param_vector(preset="dilmac")
    p = model.params_dict(pv)
    ref = math.degrees(p["theta_ref"])
    mode0, x0 = SM.INITIAL_CONDITIONS["table-3.3"]
    traj = simulate(model, x0=x0, mode=mode0, preset="dilmac", t_end=t_end)
    longer = simulate(model, x0=x0, mode=mode0, preset="dilmac", t_end=10.0)
    per_deg = simulate(model, x0=x0, mode=mode0, preset="dilmac-gains-per-deg", t_end=10.0)
    num, den = SM.motor_transfer_function(pv)

    def td(tr):
        return [math.degrees(e.x_before[4]) - ref for e in tr.events_named("touchdown")]

    overshoot = _flight_overshoot_deg(longer, ref)
    result = {
        "model": "slip-motor, preset dilmac (Tables 3.1-3.3; PID gains per rad)",
        "transfer_function_eq3.15": {"num": num, "den": den,
                                     "thesis_eq3.16_den": [3.75e-6, 1.265e-4, 2.55e-3, 0.0]},
        "touchdown_angle_error_deg": td(longer),
        "touchdown_angle_error_deg_gains_per_deg": td(per_deg),
        "liftoff_speed_m_s": [e.x_after[2] for e in longer.events_named("liftoff")],
        "x_hip_at_3s": float(traj.x_final[0]) if t_end == 3.0 else None,
        "outcome": str(longer.outcome), "end_time": longer.t_final,
        "outcome_gains_per_deg": str(per_deg.outcome), "end_time_gains_per_deg": per_deg.t_final,
        "flight_overshoot_deg": overshoot,
        **_apex_gait(model, SM.body_energy, mode0, x0, [1.045, math.radians(97.5), 0.0, 0.0, 0.01],
                     tol=1e-10, rtol=1e-12, atol=1e-12),
    }
    result["paper_vs_computed"] = [{
        "claim": "sec. 3.4, Fig. 3.12: the PID sets the touchdown angle 'without any overshoot'",
        "computed": (f"the leg passes 97 deg in each of the {len(overshoot)} flights that reach it, by up to "
                     f"{max(overshoot):.2f} deg; at the touchdowns "
                     f"{min(result['touchdown_angle_error_deg']):.2f} to {max(result['touchdown_angle_error_deg']):.2f} deg "
                     "above the reference"),
        "agrees": False,
        "why": ("the thesis's claim: the motor's angle integrates its voltage, so the leg comes to rest only "
                "at V = 0, i.e. with the PID integral back where it started (0 at liftoff); the error must "
                "change sign, so any Ki > 0 overshoots; 1.7 deg is under 1% of Fig. 3.12's 0-180 deg axis"),
    }]
    if out_dir is not None:
        plt = pyplot()
        d = _dense(traj)
        x, y, xf = d.state("x"), d.state("y"), d.state("xf")
        foot_x, foot_y, theta = _foot(x, y, xf, d.state("theta"), p["l0"])
        sw = np.isnan(xf).astype(int)
        ticks = ["stance", "flight"]
        figs = [
            _time_plot(plt, d.t, [(x, "x-h")], out_dir, "fig3.8_x_hip", "x-h [m]", switch=sw, ticks=ticks),
            _time_plot(plt, d.t, [(y, "y-h")], out_dir, "fig3.9_y_hip", "y-h [m]", switch=sw, ticks=ticks),
            _time_plot(plt, d.t, [(foot_x, "xf")], out_dir, "fig3.10_x_foot", "x-foot [m]", switch=sw, ticks=ticks),
            _time_plot(plt, d.t, [(foot_y, "yf")], out_dir, "fig3.11_y_foot", "y-foot [m]", switch=sw, ticks=ticks),
            _time_plot(plt, d.t, [(np.degrees(theta), "theta")], out_dir, "fig3.12_theta", "theta [deg]",
                       switch=sw, ticks=ticks, ref=ref),
        ]
        figs.append(_path_plot(plt, x, y, out_dir, "fig3.13_trajectory"))
        result["figures"] = figs
    return _finish(result, out_dir, "dilmac_ch3")


def _flight_overshoot_deg(traj, ref_deg: float) -> list[float]:
    """For each flight that reaches the reference, how far (deg) the leg
    angle goes past it afterwards (the recorded steps)."""
    theta = np.degrees(traj.state("theta"))
    flight = traj.mode == traj.mode_names.index("flight")
    out, start = [], None
    for i in range(len(traj.t) + 1):
        inside = i < len(traj.t) and flight[i]
        if inside and start is None:
            start = i
        elif not inside and start is not None:
            seg = theta[start:i]
            reached = np.flatnonzero(seg >= ref_deg)
            if reached.size:
                out.append(float(np.max(seg[reached[0]:]) - ref_deg))
            start = None
    return out


def _comparison_lines(r: dict) -> list[str]:
    lines = ["paper vs computed:"]
    for c in r.get("paper_vs_computed", []):
        lines.append(f"  thesis: {c['claim']}")
        lines.append(f"  computed: {c['computed']}  -> {'agrees' if c['agrees'] else 'DISAGREES'}")
        lines.append(f"  why: {c['why']}")
    return lines


def _path_plot(plt, x, y, out_dir, name):
    """The hip's path in the sagittal plane, to scale."""
    fig, ax = plt.subplots(figsize=(7, 2.6))
    ax.plot(x, y)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    path = _save(fig, out_dir, name)
    plt.close(fig)
    return path


def report_ch3(r: dict) -> str:
    fp = r["apex_fixed_point"]
    lines = [
        "Dilmac-thesis ch. 3: SLIP with DC-motor hip and PID (preset dilmac, gains per rad)",
        "theta/V = {} / ({} s^3 + {} s^2 + {} s)  [thesis eq. 3.16: 0.005 / (3.75e-6 s^3 + 1.265e-4 s^2 "
        "+ 2.55e-3 s), i.e. L = 0.015 H]".format(r["transfer_function_eq3.15"]["num"][0],
                                                *r["transfer_function_eq3.15"]["den"][:3]),
        "touchdown angle - 97 deg: " + ", ".join(f"{v:.3f}" for v in r["touchdown_angle_error_deg"]),
        "  gains per degree:       " + ", ".join(f"{v:.3f}" for v in r["touchdown_angle_error_deg_gains_per_deg"]),
        "liftoff speed [m/s]: " + ", ".join(f"{v:.3f}" for v in r["liftoff_speed_m_s"]),
        f"run: {r['outcome']} at t = {r['end_time']:.3f} s",
        f"apex fixed point at E = {r['energy_J']:.4f} J: y = {fp['y']:.6f} m, vx = {r['apex_speed_m_s']:.6f} m/s, "
        f"leg at apex {math.degrees(fp['theta']):.4f} deg (converged: {r['apex_fixed_point_converged']})",
        "eigenvalues: " + ", ".join(f"{a:.4g}{b:+.2g}j" for a, b in r["eigenvalues"]) + f" ({r['verdict']})",
    ] + _comparison_lines(r)
    return "\n".join(lines + [f"wrote {p}" for p in r.get("figures", [])])


# ---------------------------------------------------------------------------
def _touchdown_error(e, ref_deg):
    i = (4 if e.name == "touchdown_r" else 7) if e.from_mode.endswith("flight") else 5
    return (math.degrees(e.x_before[i]) - ref_deg + 180.0) % 360.0 - 180.0


def ch4(out_dir=None, plot=None, *, t_end: float = 5.0) -> dict:
    """Bipedal SLIP (Tables 4.1-4.2)."""
    simulate = _api()[0]
    model = BS.bslip()
    pv = model.param_vector(preset="dilmac")
    p = model.params_dict(pv)
    ref = math.degrees(p["theta_td"])
    mode0, x0 = BS.INITIAL_CONDITIONS["table-4.2"]
    traj = simulate(model, x0=x0, mode=mode0, preset="dilmac", t_end=t_end)
    longer = simulate(model, x0=x0, mode=mode0, preset="dilmac", t_end=max(t_end, 10.0))
    seq = traj.mode_sequence()
    liftoffs = [e for e in longer.events if e.name.startswith("liftoff")]
    backward = next((e for e in liftoffs if e.x_after[2] < 0.0), None)
    result = {
        "model": "bslip, preset dilmac (Tables 4.1-4.2; hip motors of Table 3.1, P gain per rad)",
        "mode_sequence": seq,
        "double_stance_visits": seq.count("double_stance"),
        "touchdown_angle_error_deg": [_touchdown_error(e, ref) for e in traj.events if e.name.startswith("touchdown")],
        "liftoff_speed_m_s": [e.x_after[2] for e in traj.events if e.name.startswith("liftoff")],
        "outcome": str(traj.outcome), "x_hip_end": float(traj.x_final[0]),
        # a round guess near the stride of Fig. 4.2: Newton does the rest
        **_apex_gait(model, BS.body_energy, mode0, x0, [1.05, -4.5, 0.6, 0.0, 0.0, 0.0, 0.03]),
        "longer_run": {"t_end": longer.t_final, "outcome": str(longer.outcome),
                       "liftoff_speed_m_s": [e.x_after[2] for e in liftoffs],
                       "x_hip_max_m": float(np.nanmax(longer.state("x"))),
                       "first_backward_liftoff_s": backward.t if backward else None},
    }
    lam = max(abs(complex(a, b)) for a, b in result["eigenvalues"])
    speeds = result["longer_run"]["liftoff_speed_m_s"]
    forward = [v for v in speeds if v > 0]
    result["paper_vs_computed"] = [{
        "claim": "sec. 4.3, Fig. 4.8: 'the system goes ahead during the simulation'",
        "computed": (f"ahead up to x = {result['longer_run']['x_hip_max_m']:.2f} m; liftoff speed "
                     f"{forward[0]:.2f} -> {forward[-1]:.2f} m/s over {len(forward)} liftoffs, "
                     + (f"then {speeds[len(forward)]:.2f} m/s (backwards) at t = {backward.t:.2f} s; "
                        if backward else "")
                     + f"run to {longer.t_final:.2f} s: {longer.outcome.status}"),
        "agrees": backward is None and longer.outcome.ok,
        "why": (f"the model with the thesis's parameters: Table 4.2's start is not on a gait, and the stride "
                f"gait at its energy is unstable (largest |eigenvalue| {lam:.2f}), so the speed drifts down "
                "stride by stride until the fixed 105 deg touchdown throws the body back; the thesis shows "
                "no time axis for Fig. 4.8, and its first strides (forward) agree"),
    }]
    if out_dir is not None:
        plt = pyplot()
        d = _dense(traj)
        x, y = d.state("x"), d.state("y")
        order = ["right_stance", "left_flight", "left_stance", "right_flight", "double_stance"]
        sw = np.array([order.index(n) for n in d.names])
        ticks = ["RS", "LF", "LS", "RF", "DS"]
        feet = {}
        for side in ("r", "l"):
            foot_x, foot_y, th = _foot(x, y, d.state(f"xf_{side}"), d.state(f"th_{side}"), p["l0"])
            feet[side] = (foot_x, foot_y, np.degrees(np.mod(th, 2 * np.pi)))
        figs = []
        for name, v, label in (("fig4.8_x_hip", x, "x-h [m]"), ("fig4.9_y_hip", y, "y-h [m]"),
                               ("fig4.10_x_right_foot", feet["r"][0], "x right foot [m]"),
                               ("fig4.11_y_right_foot", feet["r"][1], "y right foot [m]"),
                               ("fig4.12_x_left_foot", feet["l"][0], "x left foot [m]"),
                               ("fig4.13_y_left_foot", feet["l"][1], "y left foot [m]"),
                               ("fig4.14_right_angle", feet["r"][2], "right leg angle [deg]"),
                               ("fig4.15_left_angle", feet["l"][2], "left leg angle [deg]")):
            figs.append(_time_plot(plt, d.t, [(v, label)], out_dir, name, label, switch=sw, ticks=ticks,
                                   ref=ref if name.startswith(("fig4.14", "fig4.15")) else None))
        figs.append(_path_plot(plt, x, y, out_dir, "fig4.16_trajectory"))
        result["figures"] = figs
    return _finish(result, out_dir, "dilmac_ch4")


def report_ch4(r: dict) -> str:
    fp = r["apex_fixed_point"]
    short = {"right_stance": "RS", "left_flight": "LF", "left_stance": "LS", "right_flight": "RF",
             "double_stance": "DS"}
    lines = [
        "Dilmac-thesis ch. 4: bipedal SLIP (preset dilmac)",
        "modes: " + " ".join(short[m] for m in r["mode_sequence"]),
        "touchdown angle - 105 deg: " + ", ".join(f"{v:.3f}" for v in r["touchdown_angle_error_deg"]),
        "liftoff speed [m/s]: " + ", ".join(f"{v:.3f}" for v in r["liftoff_speed_m_s"]),
        f"run: {r['outcome']}",
        f"stride fixed point at E = {r['energy_J']:.4f} J: apex y = {fp['y']:.6f} m, "
        f"vx = {r['apex_speed_m_s']:.6f} m/s (converged: {r['apex_fixed_point_converged']})",
        "eigenvalues: " + ", ".join(f"{a:.4g}{b:+.2g}j" for a, b in r["eigenvalues"]) + f" ({r['verdict']})",
    ] + _comparison_lines(r)
    return "\n".join(lines + [f"wrote {p}" for p in r.get("figures", [])])


# ---------------------------------------------------------------------------
def ch5(out_dir=None, plot=None, *, t_end: float = 10.0) -> dict:
    """Bar-mass robot from Tables 5.2 (double stance), 5.3 (front stance)
    and 5.4 (flight); no controller."""
    simulate, *_ = _api()
    model = BR.bar_robot()
    result = {"model": "bar-robot (sec. 5.2.1 constants: k = 50 N/m, m = 10 kg, l0 = 5 m, d = 6 m)",
              "runs": {}}
    figs = []
    for key in ("table-5.2", "table-5.3", "table-5.4"):
        pv = model.param_vector(preset=key)
        mode0, x0 = BR.INITIAL_CONDITIONS[key]
        traj = simulate(model, x0=x0, mode=mode0, preset=key, t_end=t_end)
        names = [traj.mode_names[int(i)] for i in traj.mode]
        e = np.array([BR.body_energy(x, n, pv) for x, n in zip(traj.x, names)])
        run = {
            "mode_sequence": traj.mode_sequence(),
            "outcome": str(traj.outcome), "end_time": traj.t_final,
            "energy_J": e[0], "energy_drift_J": float(np.max(np.abs(e - e[0]))),
            "events": [[ev.t, ev.name] for ev in traj.events],
        }
        if key == "table-5.3":
            xs = model.mode(mode0).named(model.state_vector(mode0, x0))
            run["beta_f0_deg"] = math.degrees(BR.br_beta_front(xs, xs.xfoot_f, pv))
            run["l0_minus_lf0_m"] = -BR.br_len_f6_h(xs, xs, 0.0, pv)
        result["runs"][key] = run
        if out_dir is not None:
            plt = pyplot()
            d = _dense(traj)
            alpha = np.degrees(d.state("alpha"))
            x, y = d.state("x"), d.state("y")
            order = ["double_stance", "front_stance", "rear_stance", "flight"]
            sw = np.array([order.index(n) for n in d.names])
            kw = {"switch": sw, "ticks": ["DS", "FS", "RS", "FL"]}
            if key == "table-5.2":
                figs.append(_time_plot(plt, d.t, [(alpha, "alpha")], out_dir, "fig5.3_alpha", "alpha [deg]", **kw))
                figs.append(_time_plot(plt, d.t, [(y, "y")], out_dir, "fig5.4_y_hip", "y [m]", **kw))
            elif key == "table-5.3":
                h = 0.5 * pv[4]
                a = d.state("alpha")
                fx, fy = x + h * np.cos(a), y + h * np.sin(a)
                xf = d.state("xfoot_f")
                down = ~np.isnan(xf)
                beta = np.where(down, np.degrees(np.arctan2(fy, fx - np.where(down, xf, 0.0)) - a), np.nan)
                lf = np.where(down, np.hypot(fx - np.where(down, xf, 0.0), fy), np.nan)
                figs.append(_time_plot(plt, d.t, [(x, "x")], out_dir, "fig5.6_x_hip", "x [m]", **kw))
                figs.append(_time_plot(plt, d.t, [(y, "y")], out_dir, "fig5.7_y_hip", "y [m]", **kw))
                figs.append(_time_plot(plt, d.t, [(beta, "beta_f")], out_dir, "fig5.8_beta_f",
                                       "beta_f [deg] (front foot down)", **kw))
                figs.append(_time_plot(plt, d.t, [(lf, "l_f")], out_dir, "fig5.9_l_f", "l_f [m] (front foot down)",
                                       **kw))
                figs.append(_time_plot(plt, d.t, [(alpha, "alpha")], out_dir, "fig5.10_alpha", "alpha [deg]", **kw))
            else:
                figs.append(_time_plot(plt, d.t, [(y, "y")], out_dir, "table5.4_y", "y [m]", **kw))
                figs.append(_time_plot(plt, d.t, [(alpha, "alpha")], out_dir, "table5.4_alpha", "alpha [deg]", **kw))
    if figs:
        result["figures"] = figs
    return _finish(result, out_dir, "dilmac_ch5")


def report_ch5(r: dict) -> str:
    short = {"double_stance": "DS", "front_stance": "FS", "rear_stance": "RS", "flight": "FL"}
    lines = ["Dilmac-thesis ch. 5: robot with a bar mass on the hip (no control)"]
    for key, run in r["runs"].items():
        lines.append(f"{key}: " + " ".join(short[m] for m in run["mode_sequence"])
                     + f"; {run['outcome']} at t = {run['end_time']:.3f} s; "
                     f"energy {run['energy_J']:.3f} J, drift {run['energy_drift_J']:.1e} J")
        if "beta_f0_deg" in run:
            lines.append(f"  initial beta_f = {run['beta_f0_deg']:.2f} deg (thesis: 151.97), "
                         f"l0 - l_f = {run['l0_minus_lf0_m']:.3f} m (thesis: 2)")
    return "\n".join(lines + [f"wrote {p}" for p in r.get("figures", [])])


CHAPTERS = {"dilmac-ch2": ch2, "dilmac-ch3": ch3, "dilmac-ch4": ch4, "dilmac-ch5": ch5}
REPORTS = {"dilmac-ch2": report_ch2, "dilmac-ch3": report_ch3, "dilmac-ch4": report_ch4, "dilmac-ch5": report_ch5}
ENTRIES = {
    "dilmac-ch2": ("Dilmac-thesis ch. 2: compass gait, the slope of eq. 2.5-2.8",
                   "locomotor.reproduce.dilmac:ch2", report_ch2),
    "dilmac-ch3": ("Dilmac-thesis ch. 3: SLIP with DC-motor hip and PID",
                   "locomotor.reproduce.dilmac:ch3", report_ch3),
    "dilmac-ch4": ("Dilmac-thesis ch. 4: bipedal SLIP with double stance",
                   "locomotor.reproduce.dilmac:ch4", report_ch4),
    "dilmac-ch5": ("Dilmac-thesis ch. 5: robot with a bar mass on the hip",
                   "locomotor.reproduce.dilmac:ch5", report_ch5),
}
