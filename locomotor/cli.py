"""The ``locomotor`` command: a thin layer over the public API.

Errors in what the user typed print one line on stderr and exit with status
2; nothing aborts with a traceback.
"""
from __future__ import annotations

import json
import math
import sys
from functools import wraps

import click
import numpy as np

from .model import ModelError
from .models import get_model, model_names


def _pairs(values, what: str) -> dict[str, float]:
    out = {}
    for item in values:
        if "=" not in item:
            raise ModelError(f"{what} {item!r} must look like NAME=VALUE")
        name, raw = item.split("=", 1)
        try:
            out[name.strip()] = float(raw)
        except ValueError:
            raise ModelError(f"{what} {name.strip()!r}: {raw!r} is not a number") from None
    return out


def _friendly(fn):
    @wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ModelError as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)
    return wrapper


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, complex):
        return [o.real, o.imag]
    raise TypeError(type(o))


def _finite(v):
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="locomotor")
def main():
    """Hybrid dynamics of legged locomotion: simulate models, find their
    periodic gaits and ask whether those gaits are stable."""


@main.command("models")
@click.option("--json", "as_json", is_flag=True, help="One JSON object on stdout.")
@_friendly
def models_cmd(as_json):
    """The models, their parameters (units, defaults, ranges), modes and sections."""
    out = {}
    for name in model_names():
        m = get_model(name)
        out[name] = {
            "doc": (m.doc or "").strip().splitlines()[0] if m.doc else "",
            "params": [{"name": p.name, "unit": p.unit, "default": p.default, "range": p.range_text(),
                        "doc": p.doc} for p in m.params],
            "modes": [{"name": md.name, "states": list(md.states),
                       "events": [{"name": e.name, "kind": e.kind, "target": e.target,
                                   "direction": e.direction} for e in md.events]} for md in m.modes],
            "sections": [{"name": s.name, "mode": s.mode, "event": s.event, "coords": list(s.coords),
                          "fixed": [{"name": q.name, "unit": q.unit, "default": q.default}
                                    for q in s.fixed]} for s in m.sections],
            "presets": list(m.presets),
            "initial_conditions": {k: {"mode": md, "state": dict(v)} for k, (md, v) in m.initial_conditions.items()},
        }
    if as_json:
        click.echo(json.dumps(out, indent=1))
        return
    for name, info in out.items():
        click.echo(f"{name}: {info['doc']}")
        for p in info["params"]:
            click.echo(f"    -p {p['name']}={p['default']:g}  [{p['unit'] or '-'}] range {p['range']}  {p['doc']}")
        for md in info["modes"]:
            evs = ", ".join(f"{e['name']}({e['kind']}{' -> ' + e['target'] if e['target'] else ''})"
                            for e in md["events"])
            click.echo(f"    mode {md['name']} ({', '.join(md['states'])}): {evs}")
        for s in info["sections"]:
            fixed = "".join(f", fixed {q['name']}={q['default']:g} {q['unit']}" for q in s["fixed"])
            click.echo(f"    section {s['name']}: {s['mode']}.{s['event']} -> ({', '.join(s['coords'])}){fixed}")
        if info["presets"]:
            click.echo(f"    presets: {', '.join(info['presets'])}")
        if info["initial_conditions"]:
            click.echo(f"    initial conditions (--initial): {', '.join(info['initial_conditions'])}")


_param_opt = click.option("-p", "--param", "params", multiple=True, metavar="NAME=VALUE",
                          help="Set a model parameter (repeatable).")
_preset_opt = click.option("--preset", default=None, help="Start from a named parameter preset.")
_method_opt = click.option("--method", type=click.Choice(["dop853", "dopri5", "rk4"]), default="dop853",
                           show_default=True, help="Integrator.")
_rtol_opt = click.option("--rtol", type=float, default=1e-10, show_default=True, help="Relative tolerance.")


@main.command("simulate")
@click.argument("model")
@_param_opt
@_preset_opt
@click.option("--x0", "x0", multiple=True, metavar="NAME=VALUE", help="Initial state (all states of the mode).")
@click.option("--mode", default=None, help="Initial mode (default: the model's).")
@click.option("--initial", default=None, help="A named initial condition of the model (see `models`).")
@click.option("--strides", type=int, default=None, help="Stop after N crossings of the section.")
@click.option("--section", default=None, help="Section counted by --strides (default: the model's first).")
@click.option("--time", "t_end", type=float, default=None, help="Stop at this time.")
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="Write the samples as CSV.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="Write a PNG of the states.")
@_method_opt
@_rtol_opt
@_friendly
def simulate_cmd(model, params, preset, x0, mode, initial, strides, section, t_end, out, plot, method, rtol):
    """Simulate MODEL and report the outcome, events and final state."""
    from .simulate import simulate

    m = get_model(model)
    if strides is not None and strides < 1:
        raise ModelError(f"--strides {strides} must be >= 1")
    traj = simulate(m, _pairs(x0, "state") or None, mode, _pairs(params, "parameter"), preset=preset,
                    initial=initial, t_end=t_end, section=section, crossings=strides, method=method, rtol=rtol,
                    atol=rtol)
    click.echo(f"outcome: {traj.outcome}")
    click.echo(f"t = {traj.t_final:.12g}, steps {traj.n_steps}, events {len(traj.events)}, "
               f"section crossings {traj.crossings}")
    click.echo(f"modes: {' > '.join(traj.mode_sequence()[:12])}{' ...' if len(traj.mode_sequence()) > 12 else ''}")
    names = m.mode(traj.mode_final).states
    click.echo("final state (" + traj.mode_final + "): " +
               ", ".join(f"{n}={v:.12g}" for n, v in zip(names, traj.x_final)))
    if out:
        _write_csv(traj, out)
        click.echo(f"wrote {out}")
    if plot:
        from .plots import plot_trajectory, pyplot

        axes = plot_trajectory(traj, dense=800)
        fig = axes[0].figure
        fig.tight_layout()
        fig.savefig(plot, dpi=110)
        pyplot().close(fig)
        click.echo(f"wrote {plot}")


def _write_csv(traj, path):
    names = list(dict.fromkeys(s for md in traj.model.modes for s in md.states))
    with open(path, "w") as fh:
        fh.write(",".join(["t", "mode"] + names) + "\n")
        cols = [traj.state(n) for n in names]
        for i in range(len(traj.t)):
            vals = ["" if math.isnan(c[i]) else repr(float(c[i])) for c in cols]
            fh.write(",".join([repr(float(traj.t[i])), traj.mode_names[int(traj.mode[i])]] + vals) + "\n")


def default_guess(rmap) -> np.ndarray:
    """The model's default state reduced onto the section (when it lies in
    the section's mode), else ones."""
    model = rmap.model
    start = model.section_start_mode(rmap.section).name
    if model.x0 and (model.initial_mode or model.modes[0].name) == start:
        x = model.state_vector(start, model.x0)
        return rmap.engine.kernel.reduce_state(rmap.engine.tables, rmap.section_index, x, rmap.p, rmap.s, rmap.dim)
    return np.ones(rmap.dim)


@main.command("fixed-point")
@click.argument("model")
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant (e.g. E for the SLIP apex).")
@click.option("--guess", "guess", multiple=True, metavar="NAME=VALUE", help="Start of the search, by coordinate name.")
@click.option("--jacobian", type=click.Choice(["fd", "variational"]), default="fd", show_default=True)
@click.option("--json", "as_json", is_flag=True, help="One JSON object on stdout, nothing else.")
@_method_opt
@_rtol_opt
@_friendly
def fixed_point_cmd(model, params, preset, section, fixed, guess, jacobian, as_json, method, rtol):
    """Find a fixed point of MODEL's return map; eigenvalues, |det|, verdict."""
    from .analysis import ReturnMap, find_fixed_point, stability

    rm = ReturnMap(model, section, _pairs(params, "parameter"), _pairs(fixed, "section constant"),
                   preset=preset, method=method, rtol=rtol, atol=rtol)
    g = _pairs(guess, "coordinate")
    if g:
        base = dict(zip(rm.coords, default_guess(rm)))
        base.update(g)
        start = rm.point(base)
    else:
        start = default_guess(rm)
    fp = find_fixed_point(rm, start)
    result = {"model": rm.model.name, "section": rm.section.name, "params": rm.params, "fixed": rm.fixed,
              "converged": fp.converged, "message": fp.message, "iterations": fp.iterations,
              "residual": _finite(fp.residual), "fixed_point": fp.as_dict(), "period": _finite(fp.period)}
    if fp.converged:
        s = stability(rm, fp.z, method=jacobian)
        d = s.as_dict()
        result.update({k: d[k] for k in ("eigenvalues", "abs_det", "verdict", "tolerance",
                                          "characteristic_time", "jacobian", "jacobian_method")})
        result["characteristic_time"] = _finite(result["characteristic_time"])
    if as_json:
        click.echo(json.dumps(result, default=_json_default))
    else:
        click.echo(f"{rm.model.name}, section {rm.section.name}: "
                   + ("converged" if fp.converged else f"NOT converged ({fp.message})")
                   + f" after {fp.iterations} iterations, residual {fp.residual:.3g}")
        click.echo("fixed point: " + ", ".join(f"{k}={v:.12g}" for k, v in fp.as_dict().items()))
        if fp.converged:
            click.echo(f"period: {fp.period:.12g}")
            click.echo("eigenvalues: " + ", ".join(f"{e.real:.10g}{e.imag:+.10g}j" for e in s.eigenvalues))
            click.echo(f"|det|: {s.abs_det:.12g}")
            click.echo(f"verdict: {s.verdict} (neutral within {s.tol:g} of |lambda| = 1)")
            click.echo(f"characteristic time: {s.characteristic_time:.6g}")
    if not fp.converged:
        sys.exit(1)


@main.command("demo")
@click.option("--plot", type=click.Path(dir_okay=False), default="slip_gait.png", show_default=True)
@click.option("--json", "as_json", is_flag=True)
@_friendly
def demo_cmd(plot, as_json):
    """The flagship job: Seyfarth's SLIP running gait, its stability, a figure."""
    from .reproduce import run_entry

    run_entry("slip-seyfarth", out_dir=None, plot=plot, as_json=as_json)


@main.command("reproduce")
@click.argument("name", required=False)
@click.option("--list", "list_", is_flag=True, help="List the reproducible results.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out", show_default=True,
              help="Folder for the figures.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object on stdout.")
@_friendly
def reproduce_cmd(name, list_, out_dir, as_json):
    """Reproduce a result of the papers (see --list)."""
    from .reproduce import ENTRIES, run_entry

    if list_ or name is None:
        for key, entry in ENTRIES.items():
            click.echo(f"{key:18s} {entry.title}")
        return
    run_entry(name, out_dir=out_dir, as_json=as_json)


@main.command("continue")
@click.argument("model")
@click.argument("param")
@click.option("--from", "start", type=float, required=True, help="One end of the parameter range (the first point).")
@click.option("--to", "stop", type=float, required=True, help="The other end of the range.")
@click.option("--at", type=float, default=None, help="Parameter value of the first point (default: --from).")
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant (e.g. E for the SLIP apex).")
@click.option("--guess", "guess", multiple=True, metavar="NAME=VALUE",
              help="Start of the first fixed-point search, by coordinate name.")
@click.option("--directions", type=click.Choice(["forward", "backward", "both"]), default="forward",
              show_default=True, help="Follow the branch from the first point towards --to, away from it, or both.")
@click.option("--ds", type=float, default=0.02, show_default=True,
              help="First arclength step (the parameter in units of the range).")
@click.option("--ds-max", type=float, default=0.1, show_default=True, help="Largest arclength step.")
@click.option("--max-points", type=int, default=400, show_default=True, help="Most points per direction.")
@click.option("--cascade", type=int, default=0, show_default=True,
              help="Switch to the period-2 branch at the first period doubling, and so on, this many times.")
@click.option("--coord", default=None, help="Coordinate on the figure's vertical axis (or max_modulus).")
@click.option("--json", "as_json", is_flag=True, help="Every point and special point as one strict JSON object.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="Write the bifurcation diagram (PNG).")
@_method_opt
@_rtol_opt
@_friendly
def continue_cmd(model, param, start, stop, at, params, preset, section, fixed, guess, directions, ds, ds_max,
                 max_points, cascade, coord, as_json, plot, method, rtol):
    """Follow the branch of fixed points of MODEL's return map in PARAM
    (pseudo-arclength), with its folds, period doublings, Neimark-Sacker
    points, branch points and complex-real transitions."""
    from .analysis import ReturnMap, continuation, switch_at_period_doubling

    if cascade < 0:
        raise ModelError(f"--cascade {cascade} must be >= 0")
    rm = ReturnMap(model, section, _pairs(params, "parameter"), _pairs(fixed, "section constant"),
                   preset=preset, method=method, rtol=rtol, atol=rtol)
    if param not in rm.model.param_names:
        raise ModelError(f"unknown parameter {param!r}; valid: {', '.join(rm.model.param_names)}")
    first_at = start if at is None else at
    rm_start = rm.with_params(**{param: first_at})
    g = _pairs(guess, "coordinate")
    base = dict(zip(rm.coords, default_guess(rm_start)))
    base.update(g)
    z0 = rm_start.point(base)
    opts = dict(ds=ds, ds_max=ds_max, ds_min=min(1e-7, ds), max_points=max_points)
    branches = [continuation(rm, param, start, stop, z0, at=at, directions=directions, **opts)]
    while len(branches) <= cascade and branches[-1].special("period-doubling"):
        branches.append(switch_at_period_doubling(branches[-1], **opts))
    if as_json:
        out = branches[0].as_dict()
        out["period_doubled"] = [b.as_dict() for b in branches[1:]]
        click.echo(json.dumps(out, allow_nan=False))
    else:
        for b in branches:
            click.echo(f"{rm.model.name}, section {rm.section.name}, period {b.period}: {len(b.points)} points in "
                       f"{param}; " + "; ".join(f"{k}: {v}" for k, v in b.messages.items()))
            width = max(10, max((len(c) for c in b.coords), default=0))
            click.echo(f"  {param:>14s}  " + "  ".join(f"{c:>{width}s}" for c in b.coords)
                       + "    max|lambda|  verdict")
            for p in b.points:
                click.echo(f"  {p.param:14.8g}  " + "  ".join(f"{v:{width}.8g}" for v in p.z)
                           + f"  {p.max_modulus:13.6g}  {p.verdict}")
            for sp in b.special_points:
                ev = ", ".join(f"{e.real:.6g}{e.imag:+.6g}j" for e in sp.eigenvalues)
                click.echo(f"  {sp.label} {sp.kind} at {param} = {sp.param:.12g}: "
                           + ", ".join(f"{c}={v:.10g}" for c, v in zip(b.coords, sp.z))
                           + f"; eigenvalues {ev}" + ("" if sp.located else f" ({sp.message})"))
    if plot:
        from .plots import plot_bifurcation, pyplot, save

        ax = plot_bifurcation(branches, coord=coord)
        ax.figure.tight_layout()
        save(ax.figure, plot)
        pyplot()
        if not as_json:
            click.echo(f"wrote {plot}")
    if not branches[0].points:
        sys.exit(1)


if __name__ == "__main__":  # pragma: no cover
    main()
