"""Reproductions of AKH-factored Fig. 2 and AKH-clock Tables 1-2.

``akh_fig2(out_dir)``: dimensionless SLIP (``slip-akh``, recirculation policy
eq. 15 with l = 0, alpha_A = pi, omega = 14) at E-bar = 2.1, gamma = 13, for
k in {1/6, 0.5, 1, 2, 3.3}: the symmetric fixed point (z0, zdot0) at liftoff,
the eigenvalues of DR, the numeric det(DR), the eq. 17 value and their
difference (the paper: < 1e-7), and Fig. 2a-d (det comparison; iterates of
the return map for k = 3.3, 1/6, 1; every 9th / 5th / every iterate).

``akh_table1(out_dir)``: ``rhex-slip`` over a grid of clock parameters
(t_c, duty t_s/t_c, phi_s, phi_o), at least one symmetric fixed point in
every region pair that AKH-clock Table 2 allows for phi_o < 0, = 0, > 0, the
numeric |det(DR)| against Table 1, the check that disallowed pairs never
occur, and the sec. 2.2 condition (phi_o < 0 necessary for asymptotic
stability under the side condition) on every point: a stability map with
verdict and |det| per point.

``slip_policy_map(out_dir)``: the same kind of map for slip-akh over (k, omega).

Numbers come from the compiled engine when it is importable (variational
Jacobians, ``locomotor.engine``) and from the scipy reference executor
otherwise; ``backend`` forces one.  The fixed points are found by shooting
from mid-stance (:mod:`locomotor.analysis.symmetric_orbits`), which finds the
symmetric ones: the ones the closed forms are about.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..analysis import ReturnMap, ReturnMapError, closed_forms as cf, jacobian_variational, reference as ref
from ..analysis.symmetric_orbits import symmetric_fixed_points
from ..analysis.symmetry import engine_runner
from ..model import LocomotorRuntimeError, ModelError
from ..models.rhex_slip import rhex_slip
from ..models.slip_akh import akh_leg_angle, slip_akh
from ..plots import pyplot

__all__ = ["akh_fig2", "akh_table1", "slip_policy_map", "FIG2_K", "liftoff_jacobian", "liftoff_map"]

FIG2_K = (1 / 6, 0.5, 1.0, 2.0, 3.3)
FIG2_PARAMS = {"gamma": 13.0, "l": 0.0, "alpha_A": math.pi, "omega": 14.0}
FIG2_E = 2.1


# ------------------------------------------------------------------ plumbing
def _use_engine(backend) -> bool:
    """Whether the compiled engine computes the numbers (``auto``: when importable)."""
    if backend == "reference":
        return False
    try:
        from .. import engine  # noqa: F401  (a probe, so it stays here: does the compiled engine import, numba and all?)
    except ImportError:
        if backend == "engine":
            raise
        return False
    return True


def _liftoff_return_map(model, params, E, rtol):
    return ReturnMap(model, "liftoff", params, {"E": E}, rtol=rtol, atol=rtol)


def liftoff_map(model, params, E, backend="auto", rtol=1e-12):
    """z -> R(z) on the liftoff section (the lifted state is a flight state).

    A failed return raises :class:`~locomotor.analysis.ReturnMapError`
    (engine) or :class:`~locomotor.model.ModelError` (reference executor)."""
    if not _use_engine(backend):
        sec = model.section("liftoff")
        p = model.param_vector(params)
        s = np.array([E], float)
        return lambda z: ref.reference_return_map(model, z, p, sec.name, s).z_next
    return _liftoff_return_map(model, params, E, rtol)


def liftoff_jacobian(model, z, params, E, backend="auto", rtol=1e-12):
    """(R(z), DR(z), source): engine variational equations, else the reference executor.

    A failed return raises :class:`~locomotor.model.ModelError` naming z."""
    z = np.asarray(z, float)
    if not _use_engine(backend):
        o = ref.reference_return_map(model, z, model.param_vector(params), "liftoff", np.array([E], float), var=True)
        return o.z_next, o.jacobian, "reference"
    rm = _liftoff_return_map(model, params, E, rtol)
    try:
        image, J = rm(z), jacobian_variational(rm, z)
    except ReturnMapError as exc:
        raise ModelError(f"return from z = {z} did not reach liftoff ({exc.outcome})") from None
    return image, J, "engine"


def _runner(model, backend):
    if not _use_engine(backend):
        return None
    er = engine_runner()
    return lambda m, mode, x, pp: er.run_chart(m, mode, x, pp, False)


def _verdict(ev, tol=1e-9):
    r = float(np.max(np.abs(ev)))
    if r < 1.0 - tol:
        return "asymptotically stable"
    if r <= 1.0 + tol:
        return "neutral"
    return "unstable"


def _c(v):
    return [float(np.real(v)), float(np.imag(v))]


# ------------------------------------------------------------------ Fig. 2
def _single_revolution(fps, params):
    """Keep the fixed points whose leg recirculates only once in flight
    (AKH-factored appendix: phi(t_TD) in (3 pi/2, 2 pi) itself, not modulo 2 pi);
    others (long hops with several leg revolutions) exist too."""
    out = []
    for fp in fps:
        phi = akh_leg_angle(fp.flight_time, fp.z[0], fp.z[1], params["k"], params.get("l", 0.0),
                            params["alpha_A"], params["omega"])
        if 1.5 * math.pi <= phi <= 2.0 * math.pi + 1e-9:
            out.append(fp)
    return out


def akh_fig2(out_dir=None, *, backend: str = "auto", iterations: int = 450, plots: bool = True,
             zeta_grid=None) -> dict:
    """AKH-factored Fig. 2: numbers (returned) and Fig. 2a-d (written to ``out_dir``).

    ``zeta_grid``: the mid-stance leg lengths scanned for symmetric fixed
    points (default 80 points in [0.6, 0.995])."""
    zgrid = np.linspace(0.6, 0.995, 80) if zeta_grid is None else np.asarray(zeta_grid, float)
    model = slip_akh("recirculation")
    runner = _runner(model, backend)
    rows = []
    for k in FIG2_K:
        params = dict(FIG2_PARAMS, k=k)
        fps = _single_revolution(symmetric_fixed_points(model, params, FIG2_E, zgrid, runner=runner), params)
        if not fps:
            raise ModelError(f"no symmetric fixed point found for k = {k}")
        fp = fps[0]
        zn, J, source = liftoff_jacobian(model, fp.z, params, FIG2_E, backend)
        ev = np.linalg.eigvals(J)
        det = float(np.linalg.det(J))
        d17 = cf.flight_det_eq17(fp.z[0], fp.z[1], k, FIG2_PARAMS["omega"])
        rows.append({
            "k": k, "z0": float(fp.z[0]), "zdot0": float(fp.z[1]), "residual": float(np.max(np.abs(zn - fp.z))),
            "eigenvalues": [_c(e) for e in ev], "abs_eigenvalues": [float(abs(e)) for e in ev],
            "complex": bool(np.all(np.abs(ev.imag) > 0)), "det_numeric": det, "det_eq17": d17,
            "difference": det - d17, "verdict": _verdict(ev), "flight_time": fp.flight_time,
            "stance_time": fp.stance_time, "jacobian_source": source,
        })
    result = {
        "figure": "AKH-factored Fig. 2", "E": FIG2_E, **FIG2_PARAMS, "rows": rows,
        "max_abs_difference": max(abs(r["difference"]) for r in rows),
        "agrees_1e-7": all(abs(r["difference"]) < 1e-7 for r in rows),
        "all_complex": all(r["complex"] for r in rows),
    }
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        if plots:
            result["files"] = _fig2_plots(model, rows, out, backend, iterations)
        (out / "akh_fig2.json").write_text(json.dumps(result, indent=2))
    return result


def _fig2_plots(model, rows, out: Path, backend, iterations):
    plt = pyplot()

    files = []
    fig, ax = plt.subplots(figsize=(5, 4))
    ks = [r["k"] for r in rows]
    ax.plot(ks, [r["det_numeric"] for r in rows], "+", ms=12, label="det DR (numeric)")
    ax.plot(ks, [r["det_eq17"] for r in rows], "o", mfc="none", label="eq. 17")
    ax.axhline(1.0, color="0.7", lw=0.8)
    ax.set_xlabel("k")
    ax.set_ylabel("det")
    ax.set_title("AKH-factored Fig. 2a")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "akh_fig2a.png", dpi=120)
    plt.close(fig)
    files.append(str(out / "akh_fig2a.png"))
    byk = {r["k"]: r for r in rows}
    for panel, k, every, dz in (("b", 3.3, 9, 0.001), ("c", 1 / 6, 5, 0.004), ("d", 1.0, 1, 0.004)):
        r = byk[k]
        R = liftoff_map(model, dict(FIG2_PARAMS, k=k), FIG2_E, backend)
        z = np.array([r["z0"], r["zdot0"]]) + np.array([0.0, dz])
        pts = [z]
        for _ in range(iterations):
            try:
                z = R(z)
            except (ModelError, LocomotorRuntimeError):
                break
            pts.append(z)
        pts = np.array(pts)[::every]
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=3)
        ax.plot([r["z0"]], [r["zdot0"]], "r+", ms=10)
        ax.locator_params(nbins=5)
        ax.set_xlabel("z0")
        ax.set_ylabel("zdot0")
        ax.set_title(f"AKH-factored Fig. 2{panel}: k = {k:.4g}" + (f", every {every}th" if every > 1 else ""))
        fig.tight_layout()
        name = out / f"akh_fig2{panel}.png"
        fig.savefig(name, dpi=120)
        plt.close(fig)
        files.append(str(name))
    return files


# ------------------------------------------------------------------ Table 1 / 2
TABLE1_MODEL = {"c_tt": 2.0, "c_tp": 4.0, "c_pp": 2.0, "J": 0.75, "gamma": 13.0}
TABLE1_GRID = {
    "phi_o": (-0.4, -0.15, -0.1, 0.0, 0.1, 0.15, 0.4),
    "phi_s": (0.3, 0.6, 0.8, 1.0, 1.4),
    "t_c": (1.0, 2.0, 3.0, 4.0),
    "duty": (0.4, 0.45),
}


def akh_table1(out_dir=None, *, backend: str = "auto", grid: dict | None = None, E: float = 2.1,
               plots: bool = True, zeta_grid=None) -> dict:
    """AKH-clock Tables 1-2 on rhex-slip over a clock-parameter grid (module docstring).

    ``grid`` overrides entries of TABLE1_GRID; ``zeta_grid`` the mid-stance
    leg lengths scanned (default 41 points in [0.7, 0.9])."""
    g = dict(TABLE1_GRID, **(grid or {}))
    model = rhex_slip(**TABLE1_MODEL)
    runner = _runner(model, backend)
    cache: dict = {}
    zgrid = np.linspace(0.7, 0.9, 41) if zeta_grid is None else np.asarray(zeta_grid, float)
    points = []
    for t_c in g["t_c"]:
        for duty in g["duty"]:
            for phi_s in g["phi_s"]:
                for phi_o in g["phi_o"]:
                    clock = {"t_c": t_c, "t_s": duty * t_c, "phi_s": phi_s, "phi_o": phi_o}
                    for fp in symmetric_fixed_points(model, clock, E, zgrid, runner=runner, cache=cache):
                        a = math.acos(fp.z[0]) + fp.z[1]
                        tlo = cf.clock_time(a, t_c, duty * t_c, phi_s, phi_o)
                        pair = (cf.clock_region(tlo, t_c, duty * t_c),
                                cf.clock_region(tlo + fp.flight_time, t_c, duty * t_c))
                        row = {"clock": clock, "z": [float(v) for v in fp.z], "pair": list(pair),
                               "flight_time": float(fp.flight_time)}
                        if 0 in pair:
                            row["note"] = "touchdown beyond the half period (multiple revolution): not in Table 1"
                            points.append(row)
                            continue
                        try:
                            zn, J, source = liftoff_jacobian(model, fp.z, clock, E, backend)
                        except ModelError as exc:
                            row["note"] = str(exc)
                            points.append(row)
                            continue
                        ev = np.linalg.eigvals(J)
                        det = abs(float(np.linalg.det(J)))
                        t1 = cf.clock_det_table1(pair, fp.z[0], fp.z[2], fp.z[3], t_c, duty * t_c, phi_s, phi_o)
                        verdict = _verdict(ev)
                        cond = cf.clock_stability_condition(phi_o, fp.z[0], fp.z[2], fp.z[3],
                                                            verdict == "asymptotically stable")
                        row.update({
                            "residual": float(np.max(np.abs(zn - fp.z))), "abs_det_numeric": det,
                            "abs_det_table1": t1, "difference": det - t1,
                            "abs_eigenvalues": sorted(float(abs(e)) for e in ev), "verdict": verdict,
                            "allowed_table2": bool(cf.transition_allowed(pair, phi_o)),
                            "side_condition": cond["side_condition"], "condition_ok": cond["ok"],
                            "jacobian_source": source,
                        })
                        points.append(row)
    good = [r for r in points if "abs_det_numeric" in r and r["residual"] < 1e-8]
    summary = {}
    for sign, label in ((-1, "phi_o<0"), (0, "phi_o=0"), (1, "phi_o>0")):
        sel = [r for r in good if (r["clock"]["phi_o"] > 0) - (r["clock"]["phi_o"] < 0) == sign]
        found = sorted({tuple(r["pair"]) for r in sel})
        allowed = cf.allowed_transitions(sign)
        summary[label] = {
            "allowed": [list(q) for q in allowed],
            "found": [list(q) for q in found],
            "counts": {f"{q[0]}->{q[1]}": sum(1 for r in sel if tuple(r["pair"]) == q) for q in found},
            "every_allowed_pair_found": all(q in found for q in allowed),
            "disallowed_found": [list(q) for q in found if q not in allowed],
        }
    result = {
        "table": "AKH-clock Tables 1-2", "model": "rhex-slip", "model_params": TABLE1_MODEL, "E": E,
        "grid": {k: list(v) for k, v in g.items()}, "points": points, "summary": summary,
        "n_fixed_points": len(good),
        "max_abs_difference": max((abs(r["difference"]) for r in good), default=float("nan")),
        "disallowed_never_occur": all(not s["disallowed_found"] for s in summary.values()),
        "all_allowed_found": all(s["every_allowed_pair_found"] for s in summary.values()),
        "condition_holds_everywhere": all(r["condition_ok"] for r in good),
    }
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        if plots and good:
            result["files"] = _table1_plot(good, out)
        (out / "akh_table1.json").write_text(json.dumps(result, indent=2))
    return result


def _table1_plot(good, out: Path):
    plt = pyplot()

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    pairs = sorted({tuple(r["pair"]) for r in good})
    for q in pairs:
        sel = [r for r in good if tuple(r["pair"]) == q]
        axes[0].plot([r["abs_det_table1"] for r in sel], [r["abs_det_numeric"] for r in sel], "o",
                     mfc="none", label=f"{q[0]}->{q[1]}")
        axes[1].plot([r["clock"]["phi_o"] for r in sel], [r["abs_det_numeric"] for r in sel], "o",
                     mfc="none", label=f"{q[0]}->{q[1]}")
    lo = min(r["abs_det_table1"] for r in good)
    hi = max(r["abs_det_table1"] for r in good)
    axes[0].plot([lo, hi], [lo, hi], "k-", lw=0.6)
    axes[0].set_xlabel("|det| Table 1")
    axes[0].set_ylabel("|det DR| numeric")
    axes[1].axhline(1.0, color="0.7", lw=0.8)
    axes[1].axvline(0.0, color="0.7", lw=0.8)
    axes[1].set_xlabel("phi_o")
    axes[1].set_ylabel("|det DR|")
    axes[0].legend(fontsize=8)
    fig.suptitle("AKH-clock Table 1 on rhex-slip")
    fig.tight_layout()
    name = out / "akh_table1.png"
    fig.savefig(name, dpi=120)
    plt.close(fig)
    return [str(name)]


# ------------------------------------------------------------------ SLIP policy map
def slip_policy_map(out_dir=None, *, ks=(0.25, 0.5, 1.0, 2.0, 3.0), omegas=(10.0, 14.0, 18.0),
                    backend: str = "auto", E: float = FIG2_E) -> dict:
    """Stability map of slip-akh (recirculation) over (k, omega): verdict and
    det per point, with eq. 17's prediction (det < 1 necessary for asymptotic
    stability) checked on every point."""
    model = slip_akh("recirculation")
    runner = _runner(model, backend)
    cache: dict = {}
    rows = []
    for w in omegas:
        for k in ks:
            params = dict(FIG2_PARAMS, k=k, omega=w)
            for fp in _single_revolution(symmetric_fixed_points(model, params, E, np.linspace(0.6, 0.995, 80),
                                                                runner=runner, cache=cache), params):
                zn, J, source = liftoff_jacobian(model, fp.z, params, E, backend)
                ev = np.linalg.eigvals(J)
                det = float(np.linalg.det(J))
                d17 = cf.flight_det_eq17(fp.z[0], fp.z[1], k, w)
                verdict = _verdict(ev)
                rows.append({"k": k, "omega": w, "z": [float(v) for v in fp.z], "det_numeric": det,
                             "det_eq17": d17, "difference": det - d17, "verdict": verdict,
                             "abs_eigenvalues": sorted(float(abs(e)) for e in ev),
                             "necessary_condition_ok": bool(not (verdict == "asymptotically stable" and d17 >= 1.0))})
    result = {"model": "slip-akh-recirculation", "E": E, "rows": rows,
              "max_abs_difference": max((abs(r["difference"]) for r in rows), default=float("nan")),
              "condition_holds_everywhere": all(r["necessary_condition_ok"] for r in rows)}
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "slip_policy_map.json").write_text(json.dumps(result, indent=2))
    return result


# ------------------------------------------------------------------ text output for the CLI
def format_fig2(result: dict) -> str:
    """The Fig. 2 numbers as a table (for ``locomotor reproduce akh-fig2``)."""
    lines = [f"AKH-factored Fig. 2: slip-akh recirculation, E = {result['E']}, gamma = {result['gamma']}, "
             f"alpha_A = pi, omega = {result['omega']}"]
    lines.append(f"{'k':>7} {'z0':>15} {'zdot0':>15} {'eigenvalues':>32} {'|lambda|':>11} "
                 f"{'det DR':>15} {'eq. 17':>15} {'difference':>11}  verdict")
    for r in result["rows"]:
        re_, im = r["eigenvalues"][0]
        lines.append(f"{r['k']:7.4f} {r['z0']:15.12f} {r['zdot0']:15.12f} {re_:14.10f} +-{abs(im):.10f}i "
                     f"{r['abs_eigenvalues'][0]:11.8f} {r['det_numeric']:15.12f} {r['det_eq17']:15.12f} "
                     f"{r['difference']:11.2e}  {r['verdict']}")
    lines.append(f"max |det DR - eq. 17| = {result['max_abs_difference']:.2e} "
                 f"({'agrees' if result['agrees_1e-7'] else 'does NOT agree'} to 1e-7); eigenvalues "
                 f"{'complex in every case' if result['all_complex'] else 'not all complex'}")
    return "\n".join(lines)


def format_table1(result: dict) -> str:
    """The Table 1/2 summary (for ``locomotor reproduce akh-table1``)."""
    lines = [f"AKH-clock Tables 1-2 on rhex-slip ({result['n_fixed_points']} symmetric fixed points)"]
    for label, s in result["summary"].items():
        counts = ", ".join(f"{k}: {v}" for k, v in s["counts"].items()) or "none"
        lines.append(f"  {label}: found {counts}; every allowed pair found: {s['every_allowed_pair_found']}; "
                     f"disallowed found: {s['disallowed_found'] or 'none'}")
    lines.append(f"  max | |det DR| - Table 1 | = {result['max_abs_difference']:.2e}")
    lines.append(f"  disallowed pairs never occur: {result['disallowed_never_occur']}; "
                 f"sec. 2.2 condition holds on every point: {result['condition_holds_everywhere']}")
    return "\n".join(lines)
