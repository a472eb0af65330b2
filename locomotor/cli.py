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



def _metric_functions(items) -> dict:
    """--metric NAME=MODULE:FUNCTION -> {NAME: function}."""
    import importlib

    out = {}
    for item in items:
        name, sep, target = item.partition("=")
        module, sep2, attr = target.partition(":")
        if not (sep and sep2 and name.strip() and module and attr):
            raise ModelError(f"metric {item!r} must look like NAME=MODULE:FUNCTION")
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise ModelError(f"metric {name.strip()!r}: cannot load {target!r} ({exc})") from None
        out[name.strip()] = fn
    return out


def _count_codes(ds, name) -> dict:
    if name not in ds.data_vars:
        return {}
    done = ds["done"].values
    values = ds[name].values[done]
    meanings = ds[name].attrs["flag_meanings"].split()
    codes = ds[name].attrs["flag_values"]
    return {m: int(np.sum(values == c)) for c, m in zip(codes, meanings) if np.any(values == c)}


@main.command("sweep")
@click.argument("model")
@click.option("--grid", "grid", multiple=True, required=True, metavar="NAME=START:STOP:N",
              help="A swept parameter, section constant or coordinate (repeatable; or NAME=V1,V2,...).")
@click.option("--store", type=click.Path(file_okay=False), required=True,
              help="Zarr folder for the results; run the same command again to resume.")
@click.option("--job", type=click.Choice(["fixed-point", "simulate", "both"]), default="fixed-point",
              show_default=True)
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant.")
@click.option("--guess", "guess", multiple=True, metavar="NAME=VALUE", help="Newton start, by coordinate name.")
@click.option("--x0", "x0", multiple=True, metavar="NAME=VALUE", help="Initial state of the simulate job.")
@click.option("--metric", "metric", multiple=True, metavar="NAME=MODULE:FUNCTION",
              help="A metric of the simulation: a function of the trajectory returning a float.")
@click.option("--t-end", "t_end", type=float, default=None, help="Simulation end time.")
@click.option("--crossings", type=int, default=None, help="Simulation length in section crossings.")
@click.option("--chunk", "chunk", multiple=True, metavar="NAME=SIZE", help="Points per chunk along a dim.")
@click.option("--t-max", "t_max", type=float, default=1e3, show_default=True,
              help="Longest time of one return; longer ones count as failed.")
@click.option("--dask", "dask", default=None, metavar="ADDRESS|local",
              help="Run on a Dask scheduler (or start a LocalCluster with 'local').")
@click.option("--workers", type=int, default=None, help="Worker processes (default: one per core).")
@click.option("--no-warm-start", "cold", is_flag=True,
              help="Start every point from the guess, not from a solved neighbour.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object on stdout, no progress bar.")
@_method_opt
@_rtol_opt
@_friendly
def sweep_cmd(model, grid, store, job, params, preset, section, fixed, guess, x0, metric, t_end, crossings,
              chunk, t_max, dask, workers, cold, as_json, method, rtol):
    """Sweep MODEL over a grid: fixed points and stability, or simulations."""
    import time

    from .sweep import SweepInterrupted, parse_range, sweep

    grid_values = {}
    for item in grid:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ModelError(f"grid {item!r} must look like NAME=START:STOP:N")
        if name.strip() in grid_values:
            raise ModelError(f"grid {name.strip()!r} is given twice")
        grid_values[name.strip()] = parse_range(text.strip())
    chunks = {k: int(v) for k, v in _pairs(chunk, "chunk").items()} or None
    settings = {}
    if job != "fixed-point":
        settings.update(t_end=t_end, crossings=crossings, x0=_pairs(x0, "state") or None)
    start = time.perf_counter()
    try:
        ds = sweep(model, grid_values, job=job, store=store, executor="dask" if dask else "local",
                   address=dask, workers=workers, progress=None if not as_json else False,
                   metrics=_metric_functions(metric), guess=_pairs(guess, "coordinate") or None,
                   section=section, params=_pairs(params, "parameter"), fixed=_pairs(fixed, "section constant"),
                   preset=preset, chunks=chunks, method=method, rtol=rtol, atol=rtol,
                   warm_start=not cold, t_max=t_max, **settings)
    except SweepInterrupted as exc:
        click.echo(exc.message, err=True)
        sys.exit(130)
    except KeyboardInterrupt:  # before any chunk ran: nothing to lose
        click.echo("sweep interrupted before it started; run the same command again to start it", err=True)
        sys.exit(130)
    seconds = time.perf_counter() - start
    done = int(ds["done"].values.sum())
    result = {"model": ds.attrs["model"], "store": store, "job": job, "dims": dict(ds["done"].sizes),
              "points": int(ds["done"].size), "done": done, "seconds": seconds,
              "outcomes": _count_codes(ds, "outcome"), "verdicts": _count_codes(ds, "verdict"),
              "simulation_outcomes": _count_codes(ds, "sim_outcome")}
    if as_json:
        click.echo(json.dumps(result, default=_json_default))
        return
    click.echo(f"{result['model']}: {done} of {result['points']} points in {store} "
               f"({seconds:.1f} s this run)")
    for key in ("outcomes", "verdicts", "simulation_outcomes"):
        if result[key]:
            click.echo(f"{key.replace('_', ' ')}: " + ", ".join(f"{k} {v}" for k, v in result[key].items()))


@main.command("plot-sweep")
@click.argument("store", type=click.Path(exists=True, file_okay=False))
@click.option("--var", default=None, help="Variable to draw (default: the verdict); NAME[i] picks an entry.")
@click.option("--x", "x", default=None, help="Swept dim along x (default: the last).")
@click.option("--y", "y", default=None, help="Swept dim along y (default: the one before).")
@click.option("--select", "select", multiple=True, metavar="NAME=VALUE", help="Value of another swept dim.")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="PNG to write.")
@_friendly
def plot_sweep_cmd(store, var, x, y, select, out):
    """Heat map of a sweep STORE (complete or not), the stable region outlined."""
    from .plots import plot_sweep

    plot_sweep(store, var, x=x, y=y, select=_pairs(select, "select"), path=out)
    click.echo(f"wrote {out}")


if __name__ == "__main__":  # pragma: no cover
    main()
