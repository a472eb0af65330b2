"""Paper against computed: what each reproduction compares, in one shape.

An entry's comparisons are a list of :class:`Comparison`, made from the
result dict the entry returns (the numbers it already prints) by the
function registered for it in ``COMPARISONS``; ``run_entry`` stores them in
the result under ``"comparisons"`` (JSON and ``--html`` show them).  A
comparison is numeric (the paper's value, or its range, and an absolute
tolerance) or qualitative (a claim of the paper, what the computation
shows, and whether they agree).  The tolerances say how closely the paper
states a number: a value printed to n digits gets half a unit in its last
digit unless the paper calls it approximate ("about", "~"), then the
spread the note names.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

QUALITATIVE = "qualitative"

__all__ = ["QUALITATIVE", "Comparison", "COMPARISONS", "comparisons_of"]


@dataclass(frozen=True)
class Comparison:
    """One paper-vs-computed line.

    ``paper``: a number, a (low, high) range, or the paper's claim (text,
    qualitative).  ``computed``: a number, the computed finding (text), or
    None when the run did not produce it.  ``tolerance``: the largest
    absolute difference that agrees, or ``QUALITATIVE``; then ``agrees``
    says whether the finding agrees with the claim.  ``note``: where the
    paper's number is and, where they disagree, why.
    """

    name: str
    paper: float | tuple[float, float] | str
    computed: float | str | None
    tolerance: float | str
    agrees: bool | None = None
    note: str = ""

    @property
    def qualitative(self) -> bool:
        return self.tolerance == QUALITATIVE

    @property
    def difference(self) -> float | None:
        """computed - paper (for a range: the distance outside it, signed); None if not numeric."""
        if self.qualitative or not isinstance(self.computed, (int, float)) or not math.isfinite(self.computed):
            return None
        if isinstance(self.paper, (tuple, list)):
            low, high = self.paper
            return self.computed - high if self.computed > high else min(0.0, self.computed - low)
        return float(self.computed) - float(self.paper)

    @property
    def ok(self) -> bool:
        if self.qualitative:
            return bool(self.agrees)
        d = self.difference
        return bool(d is not None and abs(d) <= float(self.tolerance))

    def as_dict(self) -> dict:
        return {"name": self.name, "paper": list(self.paper) if isinstance(self.paper, tuple) else self.paper,
                "computed": self.computed, "tolerance": self.tolerance, "difference": self.difference,
                "agrees": self.ok, "note": self.note}

    @classmethod
    def from_dict(cls, d: dict) -> "Comparison":
        paper = tuple(d["paper"]) if isinstance(d["paper"], list) else d["paper"]
        agrees = d.get("agrees") if d["tolerance"] == QUALITATIVE else None
        return cls(d["name"], paper, d["computed"], d["tolerance"], agrees, d.get("note", ""))


def _modulus(pair) -> float:
    return abs(complex(pair[0], pair[1]))


# ------------------------------------------------------------------ the entries
def _slip_seyfarth(r: dict) -> list[Comparison]:
    lam = max(_modulus(e) for e in r["eigenvalues"])
    return [Comparison("self-stable running at k = 20 kN/m, touchdown angle 68 deg",
                       "Seyfarth et al. 2002: stable running at this leg stiffness and angle",
                       f"{r['verdict']}, max |lambda| = {lam:.6f}", QUALITATIVE, r["verdict"] == "stable",
                       "the apex return map at fixed energy (1 m apex at 5 m/s)")]


def _akh_fig2(r: dict) -> list[Comparison]:
    out = [Comparison(f"det DR at k = {row['k']:.4g} (eq. 17)", row["det_eq17"], row["det_numeric"], 1e-7,
                      note="AKH-factored Fig. 2a: numeric det agrees with eq. 17 to better than 1e-7")
           for row in r["rows"]]
    out.append(Comparison("eigenvalues complex for every k", "AKH-factored sec. 3.1.3: complex in every case",
                          "complex in every case" if r["all_complex"] else "not all complex", QUALITATIVE,
                          bool(r["all_complex"])))
    for row in r["rows"]:
        expected = "asymptotically stable" if row["k"] < 1 else "neutral" if row["k"] == 1 else "unstable"
        out.append(Comparison(f"k = {row['k']:.4g}: " + ("spirals in" if row["k"] < 1 else "neutral"
                                                          if row["k"] == 1 else "spirals out"),
                              "Fig. 2b-d: k < 1 spirals in, k = 1 neutral, k > 1 spirals out",
                              f"{row['verdict']}, |lambda| = {row['abs_eigenvalues'][0]:.8f}", QUALITATIVE,
                              row["verdict"] == expected))
    return out


def _akh_table1(r: dict) -> list[Comparison]:
    return [
        Comparison("max | |det DR| - Table 1 |", 0.0, r["max_abs_difference"], 1e-7,
                   note=f"AKH-clock Table 1 closed forms on {r['n_fixed_points']} symmetric fixed points"),
        Comparison("every pair Table 2 allows occurs", "AKH-clock Table 2: allowed region pairs",
                   "all found" if r["all_allowed_found"] else "some allowed pair not found on the grid",
                   QUALITATIVE, bool(r["all_allowed_found"])),
        Comparison("pairs Table 2 disallows never occur", "AKH-clock Table 2: disallowed region pairs",
                   "none found" if r["disallowed_never_occur"] else "a disallowed pair occurs", QUALITATIVE,
                   bool(r["disallowed_never_occur"])),
        Comparison("phi_o < 0 necessary for asymptotic stability", "AKH-clock sec. 2.2 (under its side condition)",
                   "holds on every point" if r["condition_holds_everywhere"] else "violated on some point",
                   QUALITATIVE, bool(r["condition_holds_everywhere"])),
    ]


def _slip_policy_map(r: dict) -> list[Comparison]:
    return [
        Comparison("max |det DR - eq. 17| over the map", 0.0, r["max_abs_difference"], 1e-7,
                   note="AKH-factored eq. 17 on every fixed point of the (k, omega) grid"),
        Comparison("det < 1 necessary for asymptotic stability", "AKH-factored eq. 17 and sec. 3.1.3",
                   "holds on every point" if r["condition_holds_everywhere"] else "violated on some point",
                   QUALITATIVE, bool(r["condition_holds_everywhere"])),
    ]


def _rhex_fig6(r: dict) -> list[Comparison]:
    speed = r.get("computed_speed_range_m_s")
    sr = r.get("computed_specific_resistance_range")
    note = ("the paper's numbers are the robot's (RHex sec. 5), not its simulation's: the model with "
            "SimSect's parameters over this clock grid")
    return [
        Comparison("fastest mean forward speed on the grid [m/s]", tuple(r["paper_speed_range_m_s"]),
                   speed[1] if speed else None, 0.0, note=note + "; agrees when inside the robot's range"),
        Comparison("lowest specific resistance on the grid", tuple(r["paper_specific_resistance_range"]),
                   sr[0] if sr else None, 0.0, note="RHex sec. 5.2 experiments; agrees when inside their range"),
    ]


def _modes(r: dict) -> dict:
    return {m["label"]: m for m in r.get("modes", [])}


def _steinkamp_fig9(r: dict) -> list[Comparison]:
    p, modes = r["paper"], _modes(r)
    speed, totter = modes.get("speed"), modes.get("totter")
    out = [
        Comparison("speed eigenvalue", p["speed"], speed["modulus"] if speed else None, 0.005,
                   note="Steinkamp-hopper sec. 5.1, 'about 1.03': half a unit in its last digit"),
        Comparison("|lambda_totter|", p["totter_modulus"], totter["modulus"] if totter else None, 0.005,
                   note="sec. 5.1: 0.985; a target of the identification (steinkamp-fig9 lists its residual)"),
        Comparison("arg lambda_totter [rad]", p["totter_arg"], totter["argument"] if totter else None, 0.05,
                   note="sec. 5.1: 0.558 rad, 'about 11 hops a cycle' (0.05 rad: one hop in 11)"),
        Comparison("characteristic time [s]", 3.0, r["characteristic_time_s"], 0.5,
                   note="sec. 5.1: 'about 3 s'"),
    ]
    worst = max(modes.values(), key=lambda m: m["modulus"], default=None)
    out.append(Comparison("verdict", "unstable, by its speed mode (> 1)", r["verdict"]
                          + (f", by its {worst['label']} mode (|lambda| = {worst['modulus']:.5f})" if worst else ""),
                          QUALITATIVE, r["verdict"] == "unstable" and worst is not None and worst["label"] == "speed",
                          "Steinkamp-hopper sec. 5.1"))
    return out


def _steinkamp_fall(r: dict) -> list[Comparison]:
    return [
        Comparison("hops to a fall from the linear estimate", float(r["paper"]["hops"]),
                   r["linear_estimate_hops"], 70.0,
                   note="Steinkamp-hopper sec. 5.2: 'about 700 steps' from 1e-13 at 1.03 (10%); here "
                        f"from {r['perturbation']:g}"),
        Comparison("hops to a fall, simulated", float(r["paper"]["hops"]), float(r["hops_perturbed"]), 70.0,
                   note=f"perturbed by {r['perturbation']:g} along the leading eigenvector ({r['outcome_perturbed']})"),
        Comparison("max |lambda|", r["paper"]["max_modulus"], r["max_modulus"], 0.005,
                   note="sec. 5.2: 1.03"),
    ]


def _steinkamp_fig6b(r: dict) -> list[Comparison]:
    return [
        Comparison("foot-height modulation period [hops]", float(r["paper"]["modulation_period_hops"]),
                   r["modulation_period_hops"], 1.0, note="Steinkamp-hopper Fig. 6b: 'about 11 hops'"),
        Comparison("2 pi / arg(lambda_totter) [hops]", r["paper"]["totter_period_hops"], r["totter_period_hops"],
                   1.0, note="sec. 5.1: 2 pi / 0.558"),
        Comparison("|lambda_totter|", 0.985, r["totter"]["modulus"], 0.005, note="sec. 5.1"),
    ]


def _steinkamp_fig10(r: dict) -> list[Comparison]:
    end = r["end_max_modulus"]
    return [Comparison("no stable gait near the device", r["paper"],
                       f"max |lambda| {r['start_max_modulus']:.5f} -> {end:.5f} after {r['trials']} trials",
                       QUALITATIVE, bool(end is not None and end > 1.0),
                       "Steinkamp-hopper sec. 5.2, Fig. 10: random descent over c2, c3, r0x")]


def _dilmac_ch2(r: dict) -> list[Comparison]:
    th, fp = r["thesis_initial_values"], r["fixed_point"]
    out = [Comparison(f"{name} at slope {r['slope']}", th[name], fp[name], 0.5 * 10.0 ** -_decimals(th[name]),
                      note="Dilmac-thesis eq. 2.5-2.8, the fixed point of the simplest walker at slope about 0.004")
           for name in ("theta", "theta_dot", "phi_dot")]
    out.append(Comparison("phi at slope " + str(r["slope"]), th["phi"], fp["phi"], 0.005,
                          note="at heelstrike phi = 2 theta (Garcia et al. 1998), 0.3068 from the thesis's own "
                               "theta = 0.1534: its phi = 0.33 is not on that line"))
    out.append(Comparison("slope at which theta* = 0.1534", 0.004, r["slope_where_theta_star_is_0.1534"], 0.0005,
                          note="sec. 2.3: 'a slope of about 0.004'"))
    return out


def _decimals(value: float) -> int:
    text = repr(float(value))
    return len(text.split(".")[1]) if "." in text and "e" not in text else 0


def _qualitative_claims(r: dict) -> list[Comparison]:
    return [Comparison(c["claim"].split(":")[0], c["claim"], c["computed"], QUALITATIVE, bool(c["agrees"]),
                       c.get("why", "")) for c in r.get("paper_vs_computed", [])]


def _dilmac_ch3(r: dict) -> list[Comparison]:
    thesis = r["transfer_function_eq3.15"]["thesis_eq3.16_den"]
    den = r["transfer_function_eq3.15"]["den"]
    why = ("Dilmac-thesis eq. 3.16 against eq. 3.15 with Table 3.1 (0.5%: its 3-4 printed digits); the "
           "thesis's s^3 and s^2 coefficients are those of L = 0.015 H, ten times Table 3.1's inductance, "
           "which the model keeps (preset dilmac-eq3.16 has L = 0.015 H)")
    out = [Comparison(f"eq. 3.16 denominator, s^{3 - i}", thesis[i], den[i], 0.005 * abs(thesis[i]), note=why)
           for i in range(3)]
    out.append(Comparison("eq. 3.16 numerator", 0.005, r["transfer_function_eq3.15"]["num"][0], 0.000025,
                          note="eq. 3.15's numerator is k_m = 0.05 (Table 3.1); the thesis prints a tenth of it"))
    return out + _qualitative_claims(r)


def _dilmac_ch4(r: dict) -> list[Comparison]:
    return _qualitative_claims(r)


def _dilmac_ch5(r: dict) -> list[Comparison]:
    run = r["runs"].get("table-5.3", {})
    return [
        Comparison("initial beta_f [deg]", 151.97, run.get("beta_f0_deg"), 0.005,
                   note="Dilmac-thesis Table 5.3"),
        Comparison("initial l0 - l_f [m]", 2.0, run.get("l0_minus_lf0_m"), 0.5, note="Dilmac-thesis Table 5.3"),
    ]


def _rhex_fig7(r: dict) -> list[Comparison]:
    rng = r.get("computed_lifetime_range_min")
    sr = r.get("computed_specific_resistance_range")
    runs = [run for run in r["vs_t_c"] + r["vs_phi_s"] if run.get("lifetime_min") is not None]
    # "different controller parameters yielding the same speed result in different battery
    # lifetimes": among pairs of gaits whose speeds differ by less than 2 %, the largest lifetime ratio
    pair, ratio = None, 1.0
    for i, a in enumerate(runs):
        for b in runs[i + 1:]:
            va, vb = a["forward_speed_m_s"], b["forward_speed_m_s"]
            if abs(va - vb) <= 0.02 * max(va, vb):
                q = max(a["lifetime_min"], b["lifetime_min"]) / min(a["lifetime_min"], b["lifetime_min"])
                if q > ratio:
                    pair, ratio = (a, b), q
    found = ("no two gaits within 2 % of each other's speed" if pair is None else
             "; ".join(f"t_c = {g['t_c']:.3g} s, phi_s = {g['phi_s']:.3g} rad: {g['forward_speed_m_s']:.3f} m/s, "
                       f"{g['lifetime_min']:.2f} min" for g in pair) + f" (x{ratio:.2f})")
    return [
        Comparison("longest battery lifetime on the two curves [min]", r["paper_lifetime_max_min"],
                   rng[1] if rng else None, 5.0,
                   note="RHex sec. 4.4: 'up to 20 minutes', a round figure (one significant digit: 5 min). The "
                        "drain is the hips' summed motor currents, as the paper's battery law has it; a PWM "
                        "drive's battery current or another Peukert exponent (1.2 assumed) would lengthen it "
                        "(docs/models/rhex.md)"),
        Comparison("same speed, different lifetimes", "RHex sec. 4.4: controller parameters giving the same "
                   "speed give different battery lifetimes", found, QUALITATIVE, pair is not None and ratio > 1.1,
                   "agrees when two gaits within 2 % in speed differ by more than 10 % in lifetime"),
        Comparison("lowest specific resistance on the curves", tuple(r["paper_specific_resistance_range"]),
                   sr[0] if sr else None, 0.0, note="RHex sec. 5.2 experiments (the robot's, not its "
                                                    "simulation's); agrees when inside their range"),
    ]


def _steinkamp_fig5(r: dict) -> list[Comparison]:
    loops = r["loops"]
    loop_text = (", ".join(f"{lp['width_m'] * 1e3:.1f} mm long, {lp['rise_m'] * 1e3:.2f} mm high, the landing path "
                           f"crossing the lift-off path {lp['crossings']} times" for lp in loops)
                 if loops else "no self-crossing of the foot path")
    others = [row for row in r["short_period_search"] if row["found"] and not row["same_as_fitted"]]
    found = ("; ".join(f"seed x{row['seed_factor']:g}: period {row['period_s'] * 1e3:.1f} ms, max |lambda| "
                       f"{row['max_modulus']:.3f}" for row in others) or "Newton converged from no seed")
    return [
        Comparison("a small loop in the foot path", r["paper"]["loop"], loop_text, QUALITATIVE, bool(loops),
                   "Steinkamp-hopper Fig. 5a, c; the path over two hops of the fitted gait"),
        Comparison("a short-period gait besides the long-period one",
                   "Steinkamp-hopper sec. 4.1: most often two periodic motions, the short one always quite "
                   "unstable, without leg retraction at strike",
                   f"period of the fitted gait {r['period_s'] * 1e3:.1f} ms; other gaits found: {found}",
                   QUALITATIVE, bool(r["short_period_found"]),
                   "Newton from ballistic seeds (the fitted lift-off's vertical speed scaled down); a gait "
                   "longer than the fitted one is not the paper's short-period solution"),
    ]


def _steinkamp_fig8(r: dict) -> list[Comparison]:
    slope = r["slope_small_delta"]
    smallest = min(row["delta"] for row in r["rows"])
    return [
        Comparison("linear convergence of Delta/delta as delta -> 0",
                   "Steinkamp-hopper Fig. 8c: the models agree to first order (Delta/delta proportional to delta)",
                   f"slope of log(Delta/delta) against log(delta) {slope:.4f} at the smallest delta",
                   QUALITATIVE, abs(slope - 1.0) < 0.5,
                   "agrees when the slope is nearer 1 (first order) than 0 or 2"),
        Comparison("round-off floor of Delta/delta", "Fig. 8c: Delta/delta ~ 1e-5 at delta ~ 10^-5.5, where "
                   "round-off takes over",
                   f"smallest Delta/delta {r['min_ratio']:.1e} at delta = {r['delta_at_min']:.1e}",
                   QUALITATIVE, r["delta_at_min"] > smallest,
                   "where the floor lies is the integrator's accuracy, not the models': here (rtol 1e-13) "
                   f"Delta/delta still falls at the smallest delta tried ({smallest:.0e}), so no floor is seen"),
    ]


def _steinkamp_damping(r: dict) -> list[Comparison]:
    p, rows = r["paper"], r["rows"]

    def distance(row):          # in units of Fig. 9's tolerances
        m = {x["label"]: x for x in row["modes"]}
        if "speed" not in m or "totter" not in m:
            return math.inf
        return max(abs(m["speed"]["modulus"] - p["speed"]) / 0.005,
                   abs(m["totter"]["modulus"] - p["totter_modulus"]) / 0.005,
                   abs(m["totter"]["argument"] - p["totter_arg"]) / 0.05)

    best = min(rows, key=distance, default=None)
    modes = {x["label"]: x for x in best["modes"]} if best and math.isfinite(distance(best)) else {}
    where = f"the refit nearest the paper's eigenvalues, c1 = {best['c1']:.4f}" if best else "no refit"
    out = [
        Comparison(f"speed eigenvalue ({where})", p["speed"],
                   modes["speed"]["modulus"] if modes else None, 0.005,
                   note="Steinkamp-hopper sec. 5.1 (as steinkamp-fig9); nearest: the largest of the three "
                        "differences in units of their tolerances is smallest"),
        Comparison("|lambda_totter| (same refit)", p["totter_modulus"],
                   modes["totter"]["modulus"] if modes else None, 0.005, note="sec. 5.1"),
        Comparison("arg lambda_totter [rad] (same refit)", p["totter_arg"],
                   modes["totter"]["argument"] if modes else None, 0.05, note="sec. 5.1"),
    ]
    if rows:
        # modal damping c1^2 = 2 m_v / T: each row's decay time gives the c1 of the measured 6.5 s
        c1_measured = rows[0]["c1"] * math.sqrt(rows[0]["decay_time_s"] / 6.5)
        out.append(Comparison("c1 of the measured 6.5 s swing decay (eq. 3)", 0.837, c1_measured, 0.0005,
                              note="sec. 3.2: 'about 6.5 s corresponding to a dimensionless modal damping of "
                                   "c1 = 0.837'; eq. 3's C = R^T diag(c1^2, c2^2) R with the clamped leg's "
                                   "modal mass gives this c1; refits towards 0.837 "
                                   + (f"stop at c1 = {r['stopped']['c1']:.4f}" if r["stopped"] else "all converge")))
    return out


def _akh_clock_grid(r: dict) -> list[Comparison]:
    P = r["paper"]
    fc, fp = r["fit_error_cartesian_pct"], r["fit_error_pitch_pct"]
    fpr, apr = r["fixed_point_correlation"], r["apex_correlation"]
    grid = f"on {r['runs']} runs" + ("" if r["runs"] == P["runs"] else f" (the paper's grid: {P['runs']})")
    not_z = {k: v for k, v in fpr.items() if k != "z"}
    return [
        Comparison("share of runs passing A1", P["stable"] / P["runs"], r["passed_fraction"], 0.005,
                   note=f"AKH-clock sec. 3.2: {P['stable']} of {P['runs']} (29 %: half a unit in 1 %); "
                        f"computed {grid}" + "".join(f"; {n}" for n in r.get("notes", []) if "A1.3" in n)),
        Comparison("Cartesian fitting error, mean [%]", P["fit_error_cartesian_pct"][0], fc[0], 0.005,
                   note=f"AKH-clock eq. 18, {fc[2]} fits (runs passing A1 but for its aerial phases)"),
        Comparison("Cartesian fitting error, standard deviation [%]", P["fit_error_cartesian_pct"][1], fc[1], 0.005),
        Comparison("pitch fitting error, mean [%]", P["fit_error_pitch_pct"][0], fp[0], 0.005),
        Comparison("pitch fitting error, standard deviation [%]", P["fit_error_pitch_pct"][1], fp[1], 0.005),
        Comparison("fitted fixed points with all |lambda| < 1.05", P["share_all_abs_lambda_below_1.05"],
                   r["share_all_abs_lambda_below_1.05"], 0.005, note="AKH-clock sec. 3.2.3: 92 %"),
        Comparison("fixed-point correlation hexapod vs template above 0.5 (but z)",
                   f"AKH-clock Fig. 4: r > {P['fixed_point_correlation_min']} for theta, zdot, thetadot",
                   ", ".join(f"{k} {v:.3f}" for k, v in fpr.items()), QUALITATIVE,
                   bool(not_z) and all(v > P["fixed_point_correlation_min"] for v in not_z.values())),
        Comparison("apex correlation above 0.85",
                   f"AKH-clock Fig. 5: r > {P['apex_correlation_min']} for apex height and forward speed",
                   ", ".join(f"{k} {v:.3f}" for k, v in apr.items()), QUALITATIVE,
                   bool(apr) and all(v > P["apex_correlation_min"] for v in apr.values())),
        Comparison("max | |det DR| - Table 1 | on the symmetric fitted fixed points", 0.0,
                   r["table1_max_abs_difference"], 1e-7,
                   note=f"AKH-clock Table 1 on {r['table1_cases']} symmetric fixed points"),
    ]


def _free_speed_note(v: float) -> str:
    return ("Steinkamp-hopper Fig. 11-12: 'v* ~ 0.551'; here the speed of the identified gait, which targets the "
            f"observed ~0.5 m/s (steinkamp-fig9), {v:.4f} m/s; the launch speeds are compared as fractions of v*")


def _steinkamp_fig11(r: dict) -> list[Comparison]:
    p = r["paper"]
    k, c = r["k_l"], r["c_l"]
    i_small = min(range(len(k)), key=lambda i: k[i])
    edge = [(cl, m) for cl, m in zip(c, r["smallest_k_row"]) if cl > 0.03 and m is not None and math.isfinite(m)]
    return [
        Comparison("v_l = the free gait's speed [m/s]", p["v_l"], r["v_l"], 0.0005, note=_free_speed_note(r["v_l"])),
        Comparison("held hopper stable over most of the (k_l, c_l) plane", "Steinkamp-hopper Fig. 11: a stable "
                   "fixed point over the majority of the parameter space shown",
                   f"stable at {100 * r['stable_share']:.0f} % of the {100 * r['converged_share']:.0f} % of the grid "
                   "with a fixed point", QUALITATIVE, r["stable_share"] * r["converged_share"] > 0.5,
                   "agrees when more than half of the grid points have a stable fixed point"),
        Comparison("lowest max |lambda| over the plane", p["min_max_modulus"], r["min_max_modulus"], 0.05,
                   note="sec. 6.1: 'a maximum eigenvalue as low as 0.8' (half a unit in its last digit)"),
        Comparison("max |lambda| -> 1 as k_l -> 0 for c_l > ~0.03", "Fig. 11: the |lambda| = 1 contour meets "
                   "k_l -> 0 for c_l > ~0.03, max |lambda| approaching exactly 1",
                   f"at k_l = {k[i_small]:g}: max |lambda| " + ", ".join(f"{m:.4f}" for _, m in edge)
                   + f" for c_l = {edge[0][0]:g}..{edge[-1][0]:g}" if edge else "no fixed point at the smallest k_l",
                   QUALITATIVE, bool(edge) and all(abs(m - 1.0) < 0.05 for _, m in edge),
                   "agrees when every max |lambda| at the smallest k_l of the grid is within 0.05 of 1; the entry's "
                   "report says which eigenvalue tends to 1"),
    ]


def _steinkamp_fig12(r: dict) -> list[Comparison]:
    p = r["paper"]
    lo, hi = p["far_fractions"]
    rows = [row for row in r["rows"] if row["converged"]]
    in_range = [abs(row["mean_force_N"]) for row in rows if lo <= row["fraction"] <= hi]
    far = r["over_4m_fractions"]
    zero = r["force_zero_fraction"]
    return [
        Comparison("free gait speed v* [m/s]", p["v_star"], r["v_star"], 0.0005, note=_free_speed_note(r["v_star"])),
        Comparison("more than 4 m hopped for a range of launch speeds",
                   f"Fig. 12: more than {p['far_m']:g} m for {p['far_low']} < v_l < {p['far_high']} "
                   f"({lo:.3f} < v_l/v* < {hi:.3f})",
                   (f"more than {p['far_m']:g} m for {far[0]:.3f} <= v_l/v* <= {far[1]:.3f}" if far else
                    f"never: at most {r['farthest_m']:.2f} m ({r['farthest_hops']} hops) at v_l = "
                    f"{r['farthest_fraction']:.3f} v*"),
                   QUALITATIVE, bool(far) and far[0] <= 1.0 <= far[1],
                   "the release's offset from the free gait grows with |v_l - v*|; the free gait's max |lambda| "
                   "sets how many hops an offset lasts (steinkamp-fig9)"),
        Comparison("mean launch force decreasing in v_l", "Fig. 12: smooth, monotonically decreasing",
                   f"slope {r['force_slope_N_per_m_s']:+.3f} N per m/s", QUALITATIVE,
                   r["force_slope_N_per_m_s"] < 0.0,
                   "the paper's argument: an unstable speed mode (here real eigenvalue "
                   f"{r['free_real_eigenvalue']:.3f}) makes a slow hopper slow further, so the hand pushes"),
        Comparison("mean force crosses zero near v*, not at it", "Fig. 13: crosses zero very near v*, "
                   "does not vanish at v*", f"crosses zero at v_l = {zero:.4f} v*", QUALITATIVE,
                   math.isfinite(zero) and 0.0 < abs(zero - 1.0) <= 0.01,
                   "agrees when the crossing (interpolated between the grid's speeds) is off v* by at most the "
                   "grid's step, 0.01 v*"),
        Comparison("size of the launch force", f"Fig. 12: 'about {p['force_N']} N', a penny on a finger",
                   f"largest |mean force| {max(in_range):.4f} N for {lo:.3f} <= v_l/v* <= {hi:.3f}"
                   if in_range else "no held gait in the paper's speed range", QUALITATIVE,
                   bool(in_range) and p["force_N"] / 10 ** 0.5 <= max(in_range) <= p["force_N"] * 10 ** 0.5,
                   "an order of magnitude: agrees within half a decade"),
    ]


COMPARISONS: dict[str, Callable[[dict], list[Comparison]]] = {
    "slip-seyfarth": _slip_seyfarth,
    "akh-fig2": _akh_fig2,
    "akh-table1": _akh_table1,
    "slip-policy-map": _slip_policy_map,
    "rhex-fig6": _rhex_fig6,
    "steinkamp-fig9": _steinkamp_fig9,
    "steinkamp-fig6b": _steinkamp_fig6b,
    "steinkamp-fig10": _steinkamp_fig10,
    "steinkamp-fall": _steinkamp_fall,
    "dilmac-ch2": _dilmac_ch2,
    "dilmac-ch3": _dilmac_ch3,
    "dilmac-ch4": _dilmac_ch4,
    "dilmac-ch5": _dilmac_ch5,
    "rhex-fig7": _rhex_fig7,
    "steinkamp-fig5": _steinkamp_fig5,
    "steinkamp-fig8": _steinkamp_fig8,
    "steinkamp-fig11": _steinkamp_fig11,
    "steinkamp-fig12": _steinkamp_fig12,
    "steinkamp-damping": _steinkamp_damping,
    "akh-clock-grid": _akh_clock_grid,
}


def comparisons_of(name: str, result: dict) -> list[Comparison]:
    """The comparisons of entry ``name`` made from its ``result``; [] for an entry without any."""
    fn = COMPARISONS.get(name)
    return fn(result) if fn is not None else []
