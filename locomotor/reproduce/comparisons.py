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
        return d is not None and abs(d) <= float(self.tolerance)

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
                   note="sec. 5.1: 0.985; the fit matches the observed gait, not these eigenvalues"),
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
}


def comparisons_of(name: str, result: dict) -> list[Comparison]:
    """The comparisons of entry ``name`` made from its ``result``; [] for an entry without any."""
    fn = COMPARISONS.get(name)
    return fn(result) if fn is not None else []
