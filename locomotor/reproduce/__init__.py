"""Reproducible results: one entry per paper result (``locomotor reproduce``).

Each entry computes its numbers, writes its figures and returns a dict;
``run_entry`` prints either a report or the dict as JSON.
"""
from __future__ import annotations

import functools
import importlib
import inspect
import json
import math
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import click
import numpy as np

from ..analysis import ReturnMap, find_fixed_point, stability
from ..model import ModelError
from ..models.slip import apex_energy
from ..suggest import did_you_mean
from ..outputs import copy_file
from ..plots import flagship_figure
from ..simulate import simulate
from .comparisons import comparisons_of

__all__ = ["ENTRIES", "Entry", "run_entry", "slip_seyfarth", "with_comparisons"]


@dataclass(frozen=True)
class Entry:
    """A ``locomotor reproduce`` entry: what it reproduces, the function that computes it and its report.

    Parameters
    ----------
    title : str
        One line: the paper's result.
    target : str
        ``"module:function"``; the function takes ``(out_dir, plot)`` and
        keyword options and returns a dict.
    report : callable, optional
        ``report(result)``: the printed report (None: the result as JSON).
    """
    title: str
    target: str  # "module:function" taking (out_dir, plot) and returning a dict
    report: Callable[[dict], str] | None = None

    def function(self):
        module, fn = self.target.split(":")
        return getattr(importlib.import_module(module), fn)


def slip_seyfarth(out_dir: Path | None = None, plot: str | None = None, *, perturbation: float = 0.03,
                  returns: int = 12) -> dict:
    """The flagship job: the SLIP running gait at Seyfarth et al.'s parameters
    (m = 80 kg, L0 = 1 m, k = 20 kN/m, touchdown angle 68 deg, the energy of a
    1 m apex at 5 m/s), its eigenvalue by two independent Jacobians, and the
    return-map iterates from a perturbed apex.

    Parameters
    ----------
    out_dir : str or pathlib.Path, optional
        The folder of the figure (None: no figure unless ``plot``).
    plot : str, optional
        The figure's path, instead of ``out_dir``.
    perturbation : float, optional
        The apex height added to the fixed point for the iterates (m).
    returns : int, optional
        The returns iterated.

    Returns
    -------
    dict
        The numbers (fixed point, eigenvalues by both Jacobians, iterates) and
        the figure's path.

    Raises
    ------
    ModelError
        No fixed point found.
    """
    energy = apex_energy(80.0, 9.81, 1.0, 5.0)
    rm = ReturnMap("slip", "apex", fixed={"E": energy})
    fp = find_fixed_point(rm, [1.0])
    if not fp.converged:
        raise ModelError(f"no SLIP fixed point found: {fp.message}")
    st_fd = stability(rm, fp.z, method="fd")
    st_var = stability(rm, fp.z, method="variational")
    start = fp.z + perturbation
    it = rm.iterate(start, returns)
    mode, x0 = rm.lift(start)
    traj = simulate(rm.model, x0, mode, rm.params, section="apex", crossings=4)
    result = {
        "model": "slip", "params": rm.params, "energy_J": energy,
        "fixed_point": {"apex_height_m": float(fp.z[0]),
                        "apex_speed_m_s": float(rm.lift(fp.z)[1][2])},
        "residual": fp.residual, "iterations": fp.iterations, "period_s": fp.period,
        "eigenvalues": [[float(e.real), float(e.imag)] for e in st_fd.eigenvalues],
        "eigenvalues_variational": [[float(e.real), float(e.imag)] for e in st_var.eigenvalues],
        "jacobian_difference": float(np.max(np.abs(st_fd.jacobian - st_var.jacobian))),
        "abs_det": st_fd.abs_det, "verdict": st_fd.verdict,
        "characteristic_time_s": st_fd.characteristic_time,
        "perturbed_start_m": float(start[0]),
        "iterates_m": [float(v) for v in it.z[:, 0]],
    }
    path = plot or (str(Path(out_dir) / "slip_seyfarth.png") if out_dir else None)
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        flagship_figure(traj, it, rm.coords, fp.z, path, rmap=rm)
        result["figure"] = path
    return result


def _e_folding_words(ct: float) -> str:
    """A signed characteristic time (period / ln max|lambda|) in words."""
    if not math.isfinite(ct):
        return "max |lambda| = 1: a perturbation neither grows nor decays to first order"
    return (f"a perturbation along the slowest mode {'decays' if ct < 0 else 'grows'} by a factor e in "
            f"{abs(ct):.4f} s (period / |ln max|lambda||)")


def _report_slip(r: dict) -> str:
    lines = [
        "SLIP running gait, Seyfarth et al. (2002) parameters: m = 80 kg, L0 = 1 m, k = 20 kN/m,",
        f"touchdown angle 68 deg, E = {r['energy_J']:.4f} J (1 m apex at 5 m/s)",
        f"fixed point: apex height {r['fixed_point']['apex_height_m']:.12f} m, "
        f"apex speed {r['fixed_point']['apex_speed_m_s']:.12f} m/s",
        f"  residual {r['residual']:.2e} after {r['iterations']} Newton iterations; stride time {r['period_s']:.9f} s",
        "eigenvalue (finite differences): " + ", ".join(f"{a:.10f}{b:+.10f}j" for a, b in r["eigenvalues"]),
        "eigenvalue (variational):        " + ", ".join(f"{a:.10f}{b:+.10f}j" for a, b in r["eigenvalues_variational"]),
        f"  the two Jacobians differ by {r['jacobian_difference']:.1e}",
        f"|det| = {r['abs_det']:.10f}; verdict: {r['verdict']}; "
        + _e_folding_words(r["characteristic_time_s"]),
        f"iterates from {r['perturbed_start_m']:.4f} m: " + ", ".join(f"{v:.6f}" for v in r["iterates_m"][:6]) + ", ...",
    ]
    if "figure" in r:
        lines.append(f"wrote {r['figure']}")
    return "\n".join(lines)


def _lazy_report(target: str) -> Callable[[dict], str]:
    def report(result: dict) -> str:
        module, fn = target.split(":")
        return getattr(importlib.import_module(module), fn)(result)

    return report


ENTRIES: dict[str, Entry] = {
    "slip-seyfarth": Entry("SLIP running gait at Seyfarth's parameters (the flagship job)",
                           "locomotor.reproduce:slip_seyfarth", _report_slip),
    "akh-fig2": Entry("AKH-factored Fig. 2: det(DR) numeric vs eq. 17, iterates for k in {1/6, .5, 1, 2, 3.3}",
                      "locomotor.reproduce.akh:akh_fig2", _lazy_report("locomotor.reproduce.akh:format_fig2")),
    "akh-table1": Entry("AKH-clock Tables 1-2: rhex-slip symmetric fixed points per region pair, |det| vs Table 1",
                        "locomotor.reproduce.akh:akh_table1", _lazy_report("locomotor.reproduce.akh:format_table1")),
    "slip-policy-map": Entry("slip-akh stability map over the recirculation policy (k, omega)",
                             "locomotor.reproduce.akh:slip_policy_map", None),
    "rhex-fig6": Entry("RHex Fig. 6: hexapod speed and turning rate vs t_c, phi_s (t_s = t_c/2, phi_o = 0)",
                       "locomotor.reproduce.rhex:rhex_fig6", _lazy_report("locomotor.reproduce.rhex:format_fig6")),
    "rhex-fig7": Entry("RHex Fig. 7: hexapod battery lifetime vs t_c (phi_s = 0.15) and vs phi_s (t_c = 0.6 s)",
                       "locomotor.reproduce.rhex:rhex_fig7", _lazy_report("locomotor.reproduce.rhex:format_fig7")),
}
ENTRIES["steinkamp-fig9"] = Entry(
    "Steinkamp-hopper Fig. 9: eigenvalues of the fitted gait with the unit circle, paper's beside",
    "locomotor.reproduce.steinkamp:steinkamp_fig9", _lazy_report("locomotor.reproduce.steinkamp:format_fig9"))
ENTRIES["steinkamp-fig5"] = Entry(
    "Steinkamp-hopper Fig. 5: foot path (its loop at lift-off), body-leg angle; the short-period gait search",
    "locomotor.reproduce.steinkamp:steinkamp_fig5", _lazy_report("locomotor.reproduce.steinkamp:format_fig5"))
ENTRIES["steinkamp-fig6b"] = Entry(
    "Steinkamp-hopper Fig. 6b: foot height vs distance off the cycle, modulation vs 2 pi / arg(lambda_totter)",
    "locomotor.reproduce.steinkamp:steinkamp_fig6b", _lazy_report("locomotor.reproduce.steinkamp:format_fig6b"))
ENTRIES["steinkamp-fig10"] = Entry(
    "Steinkamp-hopper Fig. 10: random-descent optimisation of max |lambda| over c2, c3, r0x",
    "locomotor.reproduce.steinkamp:steinkamp_fig10", _lazy_report("locomotor.reproduce.steinkamp:format_fig10"))
ENTRIES["steinkamp-fig8"] = Entry(
    "Steinkamp-hopper Fig. 8: slot in leg vs slot in body in zero-g flight, Delta/delta vs delta",
    "locomotor.reproduce.steinkamp:steinkamp_fig8", _lazy_report("locomotor.reproduce.steinkamp:format_fig8"))
ENTRIES["steinkamp-fig11"] = Entry(
    "Steinkamp-hopper Fig. 11: max |lambda| of the hand-held hopper over (k_l, c_l) at the free gait's speed",
    "locomotor.reproduce.steinkamp:steinkamp_fig11", _lazy_report("locomotor.reproduce.steinkamp:format_fig11"))
ENTRIES["steinkamp-fig12"] = Entry(
    "Steinkamp-hopper Fig. 12-13: distance hopped after release and mean launch force vs launch speed",
    "locomotor.reproduce.steinkamp:steinkamp_fig12", _lazy_report("locomotor.reproduce.steinkamp:format_fig12"))
ENTRIES["steinkamp-damping"] = Entry(
    "Steinkamp-hopper sec. 5.1: eigenvalues of the gait refitted at larger swing damping c1, and b = -1",
    "locomotor.reproduce.steinkamp:steinkamp_damping", _lazy_report("locomotor.reproduce.steinkamp:format_damping"))
ENTRIES["steinkamp-fall"] = Entry(
    "Steinkamp-hopper sec. 5.2: hops to a fall from a 1e-10 perturbation vs the linear estimate",
    "locomotor.reproduce.steinkamp:steinkamp_fall", _lazy_report("locomotor.reproduce.steinkamp:format_fall"))
ENTRIES["akh-clock-grid"] = Entry(
    "AKH-clock sec. 3.2 / App. A: 1815 hexapod runs, criteria A1, rhex-slip fits, fixed points, Fig. 3-5",
    "locomotor.reproduce.akh_clock:akh_clock_grid", _lazy_report("locomotor.reproduce.akh_clock:format_grid"))
for _name, (_title, _target, _report) in {
    "dilmac-ch2": ("Dilmac-thesis ch. 2: compass gait from eq. 2.5-2.8, Fig. 2.6-2.7", "ch2", "report_ch2"),
    "dilmac-ch3": ("Dilmac-thesis ch. 3: SLIP with DC-motor hip and PID, Fig. 3.8-3.13", "ch3", "report_ch3"),
    "dilmac-ch4": ("Dilmac-thesis ch. 4: bipedal SLIP, Fig. 4.8-4.16", "ch4", "report_ch4"),
    "dilmac-ch5": ("Dilmac-thesis ch. 5: bar-mass robot, Fig. 5.3-5.10", "ch5", "report_ch5"),
}.items():
    ENTRIES[_name] = Entry(_title, f"locomotor.reproduce.dilmac:{_target}",
                           _lazy_report(f"locomotor.reproduce.dilmac:{_report}"))


def _clean(o):
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (complex, np.complexfloating)):
        return [_clean(o.real), _clean(o.imag)]
    return o


def entry_options(name: str) -> tuple[str, ...]:
    """The keyword options an entry takes beyond (out_dir, plot)."""
    sig = inspect.signature(ENTRIES[name].function())
    return tuple(k for k, q in sig.parameters.items() if q.kind is q.KEYWORD_ONLY)


def run_entry(name: str, out_dir: str | None = "out", plot: str | None = None, as_json: bool = False,
              options: dict | None = None, working=None) -> dict:
    """Run entry ``name``; ``options`` are keyword options of that entry
    (:func:`entry_options`).  ``working``: a progress display
    (:class:`locomotor.progress.Progress`), closed when the computing ends,
    before the result is printed.

    Parameters
    ----------
    name : str
        The entry (``locomotor reproduce --list``).
    out_dir : str, optional
        The folder of its figures and files (None: none, unless ``plot``).
    plot : str, optional
        The path of its main figure.
    as_json : bool, optional
        Print the result as JSON, not the report.
    options : dict, optional
        Keyword options of the entry.
    working : Progress, optional
        Closed when the computing ends.

    Returns
    -------
    dict
        The result, with its comparisons.

    Raises
    ------
    ModelError
        An unknown entry or option.
    OSError
        A file could not be moved to its place (it is kept where it was made, named in the message).
    """
    if name not in ENTRIES:
        raise ModelError(f"unknown result {name!r}; available: {', '.join(ENTRIES)}{did_you_mean(name, ENTRIES)}")
    entry = ENTRIES[name]
    fn = entry.function()
    options = dict(options or {})
    unknown = [k for k in options if k not in entry_options(name)]
    if unknown:
        raise ModelError(f"{name} has no option {unknown[0]!r}; its options: "
                         f"{', '.join(entry_options(name)) or 'none'}")
    if options:
        fn = functools.partial(fn, **options)
    if not out_dir and plot is None:
        result = with_comparisons(name, fn(None))
        if working is not None:
            working.close()
        _show(entry, result, as_json)
        return result
    # The figures and files are made in a private folder first and moved to
    # their places at the end, so that a folder that fills up or goes away
    # half way loses nothing: the numbers are printed, and files that could
    # not be moved stay where they were made, named in the error.
    work = Path(tempfile.mkdtemp(prefix=f"locomotor-{name}-"))
    moves = []                       # (made here, goes there)
    kwargs = {}
    if plot is not None:
        # a name with a suffix: a figure is saved to exactly its path, whatever --plot is
        kwargs["plot"] = str(work / "plot" / (Path(plot).name if Path(plot).suffix else "figure.png"))
        (work / "plot").mkdir()
    if out_dir:
        (work / "out").mkdir()
    result = with_comparisons(name, fn(work / "out" if out_dir else None, **kwargs))
    if working is not None:
        working.close()
    if plot is not None:
        moves.append((Path(kwargs["plot"]), Path(plot)))
        result = _relocated(result, kwargs["plot"], str(plot))
    if out_dir:
        final = Path(out_dir)
        made = work / "out"
        moves += [(path, final / path.relative_to(made))
                  for path in sorted(p for p in made.rglob("*") if p.is_file())]
        result = _relocated(result, str(made), str(final))
    failed = []
    for path, target in moves:
        try:
            copy_file(path, target)
        except OSError as exc:
            failed.append((target, exc))
    _show(entry, result, as_json, unwritten={str(target) for target, _ in failed})
    if failed:
        target, exc = failed[0]
        error = OSError(exc.errno, f"{len(failed)} file(s) not written (first: {target}: "
                        f"{exc.strerror or exc}); they are kept in {work}")
        error.result = result   # what was computed, for a caller that writes it elsewhere (reproduce --html)
        raise error
    shutil.rmtree(work, ignore_errors=True)
    return result


def with_comparisons(name: str, result: dict) -> dict:
    """``result`` with its paper-vs-computed comparisons (:mod:`.comparisons`) under ``"comparisons"``.

    Parameters
    ----------
    name : str
        The entry.
    result : dict
        Its result.

    Returns
    -------
    dict
    """
    return {**result, "comparisons": [c.as_dict() for c in comparisons_of(name, result)]}


def _show(entry, result, as_json: bool, unwritten: set[str] = frozenset()) -> None:
    """Print the result; an entry's "wrote PATH" line for a file that could
    not be written says so instead (the error after it says where it is kept)."""
    if as_json:
        click.echo(json.dumps(_clean(result), allow_nan=False))
    elif entry.report is not None:
        lines = entry.report(result).split("\n")
        click.echo("\n".join(f"not written: {line[6:]}" if line.startswith("wrote ") and line[6:] in unwritten
                             else line for line in lines))
    else:
        click.echo(json.dumps(_clean(result), indent=1))


def _relocated(value, old: str, new: str):
    """``value`` with every path under ``old`` (a string) moved under ``new``."""
    if isinstance(value, Path):
        return Path(_relocated(str(value), old, new))
    if isinstance(value, str):
        return new + value[len(old):] if value.startswith(old) else value
    if isinstance(value, dict):
        return {k: _relocated(v, old, new) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_relocated(v, old, new) for v in value)
    return value
