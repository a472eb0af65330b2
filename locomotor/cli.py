"""The ``locomotor`` command: a thin layer over the public API.

Errors print one line on stderr; nothing aborts with a traceback.  The exit
status says the outcome (``EXIT_CODES``): 0 completed (a fixed point
found), 1 a runtime failure (a return map undefined, an unusable cache),
2 bad input, 3 the model fell, 4 a run stopped short (a step or event limit,
Zeno, a section never reached, a step too small, a non-finite state), 5 no
fixed point found, 6 an output file could not be written (whatever the outcome; the result is
on stdout and the file's content in a temporary file named on stderr),
130 interrupted.  Output
paths are checked, and their missing folders created, before computing.

Every command takes ``--json``: stdout then holds one strict, compact JSON
object (a NaN or infinite number is null), messages and progress go to
stderr, and bad input prints ``{"error": ..., "exit_code": ...}`` as well as
its line on stderr.  One thing has one name in every command (and the same
name, with ``_``, in the Python API): ``--crossings N`` / ``--t-end T`` for
the length of a run; ``--method``, ``--rtol``, ``--atol``, ``--max-steps``,
``--max-events``, ``--max-step`` on every command that integrates;
``--out FILE`` for the file a command exists to write, ``--plot FILE`` for
a PNG figure and ``--html FILE`` for a page beside it, ``--out-dir DIR`` for
a folder (``reproduce``).  The old names (``--strides``, ``--time``,
``reproduce --out``) still work and warn on stderr (``DEPRECATED_OPTIONS``).
Long work shows progress on stderr (:class:`locomotor.progress.Progress`):
a bar on a terminal, plain lines on a pipe, once it has taken 2 s
(``LOCOMOTOR_PROGRESS_DELAY=SECONDS`` changes that; ``sweep`` shows it at once).
"""
from __future__ import annotations

import contextlib
import importlib
import json
import math
import os
import sys
import tempfile
import time
import warnings
from functools import wraps
from pathlib import Path

import click
import numpy as np

from .analysis import ReturnMap, continuation, find_fixed_point, stability, switch_at_period_doubling
from .model import INT64_MAX, LocomotorRuntimeError, ModelError, check_integer, check_number
from .models import get_model, model_names
from .suggest import did_you_mean
from .outputs import NotARegularFile, figure_format, output_target, write_file
from .progress import Progress
from .plots import plot_basin, plot_bifurcation, plot_sweep, plot_trajectory, plot_viability, pyplot, time_unit
from .report import (
    basin_report, continuation_report, model_report, reproduce_report, sweep_report, viability_report, write_page,
)
from .reproduce import ENTRIES, entry_options, run_entry
from .simulate import simulate, solver_defaults
from .sweep import SweepInterrupted, SweepWarning, parse_range, sweep
from .sweep.robustness import basin, viability
from .viz import frames as make_frames
from .viz.frames import frame_times, playback_speed
from .viz.render import check_animation_path, save_animation

EXIT_OK, EXIT_RUNTIME, EXIT_BAD_INPUT, EXIT_FELL, EXIT_STOPPED, EXIT_NOT_CONVERGED, EXIT_WRITE = 0, 1, 2, 3, 4, 5, 6
EXIT_INTERRUPTED = 130
EXIT_CODES = {
    EXIT_OK: "completed; a fixed point found",
    EXIT_RUNTIME: "runtime failure (return map undefined, compiled-code cache unusable)",
    EXIT_BAD_INPUT: "bad input (the message names the option and what is allowed)",
    EXIT_FELL: "simulate: the model fell (a terminal event)",
    EXIT_STOPPED: "simulate: stopped short (step or event limit, zeno, section not reached, "
                  "step too small, non-finite state)",
    EXIT_NOT_CONVERGED: "fixed-point, report: no fixed point found; continue: no first point",
    EXIT_WRITE: "an output could not be written (the result is kept, see stderr)",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
}
OUTCOME_EXIT = {"completed": EXIT_OK, "fell": EXIT_FELL, "interrupted": EXIT_INTERRUPTED}
# the API's advice names SolverOptions fields; the CLI names its own options
CLI_ADVICE = {"`max_steps`": "--max-steps", "`max_events`": "--max-events", "`t_max`": "--t-end",
              "`record_every`": "--record-every", "`record_events`": "--record-events"}


# old option -> its name now, per command: still accepted, with a warning line on stderr
DEPRECATED_OPTIONS = {
    "simulate": {"--strides": "--crossings", "--time": "--t-end"},
    "animate": {"--strides": "--crossings", "--time": "--t-end"},
    "report": {"--strides": "--crossings", "--time": "--t-end"},
    "reproduce": {"--out": "--out-dir"},
}


class _Command(click.Command):
    """A command that accepts its deprecated option names (one warning line each)."""

    def parse_args(self, ctx, args):
        renames = DEPRECATED_OPTIONS.get(self.name, {})
        out, given = [], {}
        for i, arg in enumerate(args):
            if arg == "--":
                out += args[i:]
                break
            name, eq, value = arg.partition("=")
            if name in renames:
                click.echo(f"warning: {name} is deprecated; use {renames[name]}", err=True)
                arg = renames[name] + eq + value
            new = renames.get(name, name)
            if new in renames.values():
                if given.setdefault(new, name) != name:
                    raise click.UsageError(f"give {new} or its deprecated name {given[new] if name == new else name}, "
                                           "not both", ctx=ctx)
            out.append(arg)
        return super().parse_args(ctx, out)


class _Group(click.Group):
    """The ``locomotor`` group: with ``--json``, click's own usage errors (a
    missing argument, an unknown option) also print the JSON error object."""

    command_class = _Command

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        argv = list(sys.argv[1:] if args is None else args)
        head = argv[:argv.index("--")] if "--" in argv else argv
        if not standalone_mode or "--json" not in head:
            return super().main(argv, prog_name, complete_var, standalone_mode, **extra)
        try:
            code = super().main(argv, prog_name, complete_var, standalone_mode=False, **extra)
        except click.ClickException as exc:
            _fail(exc.format_message(), exc.exit_code, True)
        except click.exceptions.Abort:
            _fail("interrupted", EXIT_INTERRUPTED, True)
        sys.exit(code if isinstance(code, int) else EXIT_OK)


def _fail(message: str, code: int, as_json: bool):
    """Exit ``code`` after one line on stderr (and the JSON error object on stdout)."""
    line = " ".join(str(message).split())
    click.echo(f"error: {line}", err=True)
    if as_json and not _json_sent():   # stdout holds one object: the result when it was printed
        _emit_json({"error": line, "exit_code": code})
    sys.exit(code)


def _json_sent() -> bool:
    ctx = click.get_current_context(silent=True)
    return bool(ctx and ctx.find_root().meta.get("locomotor.json_sent"))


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


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _friendly(fn):
    @wraps(fn)
    def wrapper(*args, **kwargs):
        as_json = bool(kwargs.get("as_json"))
        try:
            return fn(*args, **kwargs)
        except ModelError as exc:
            _fail(_one_line(exc), EXIT_BAD_INPUT, as_json)
        except LocomotorRuntimeError as exc:
            _fail(_one_line(exc), EXIT_RUNTIME, as_json)
        except KeyboardInterrupt:
            if as_json and not _json_sent():
                _emit_json({"error": "interrupted", "exit_code": EXIT_INTERRUPTED})
            click.echo("interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)
        except BrokenPipeError:  # stdout closed early (| head): stop quietly
            try:
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            except (OSError, ValueError, AttributeError):
                pass
            sys.exit(EXIT_WRITE)
        except OSError as exc:  # an output that failed after its check
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"{where}{exc.strerror or _one_line(exc)}", EXIT_WRITE, as_json)
    return wrapper


def _strict(o):
    """``o`` with numpy values as Python ones and non-finite floats as None."""
    if isinstance(o, dict):
        return {str(k): _strict(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_strict(v) for v in o]
    if isinstance(o, np.ndarray):
        return _strict(o.tolist())
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, (complex, np.complexfloating)):
        return [_strict(o.real), _strict(o.imag)]
    if isinstance(o, os.PathLike):
        return os.fspath(o)
    return o


def _emit_json(obj) -> None:
    """One strict, compact JSON object on stdout (the one format of every command)."""
    click.echo(json.dumps(_strict(obj), allow_nan=False))
    ctx = click.get_current_context(silent=True)
    if ctx is not None:
        ctx.find_root().meta["locomotor.json_sent"] = True


def _progress(desc: str, total=None, delay: float = 2.0, **options):
    """Progress of ``desc`` on stderr, shown once the work has taken
    ``delay`` seconds (``LOCOMOTOR_PROGRESS_DELAY`` overrides it)."""
    try:
        delay = float(os.environ.get("LOCOMOTOR_PROGRESS_DELAY", delay))
    except ValueError:
        pass
    return Progress(desc, total, delay=delay, **options)


def _note(message: str, as_json: bool) -> None:
    """A message: on stdout in text mode, on stderr beside JSON."""
    click.echo(message, err=as_json)


def prepare_output(path: str | None, option: str, folder: bool = False) -> str | None:
    """Check before computing that ``path`` (a file, or a folder with
    ``folder``) can be written, creating missing parent folders (every
    command does); a ModelError naming ``option`` otherwise."""
    if path is None:
        return None
    target = Path(path)
    try:
        if not folder:
            try:
                target = output_target(path)
            except NotARegularFile:
                # a device, FIFO or socket is refused when the result is
                # written (exit 6, the result kept); opening it here could block
                return path
        if folder:
            target.mkdir(parents=True, exist_ok=True)
            tempfile.TemporaryFile(dir=target).close()
            return path
        if target.is_dir():
            raise ModelError(f"{option} {path}: is a folder; allowed: a file path")
        target.parent.mkdir(parents=True, exist_ok=True)
        existed = target.exists()
        with open(target, "a"):
            pass
        if not existed:
            target.unlink()
    except OSError as exc:
        raise ModelError(f"{option} {path}: cannot be written ({exc.strerror or exc}); "
                         "allowed: a path in a writable folder") from None
    return path


def write_or_keep(path: str, write, suffix: str, as_json: bool) -> bool:
    """Write ``path`` by ``write(tmp)`` under the rule of :mod:`locomotor.outputs`
    (through symbolic links, a regular file or a new one, a temporary file
    renamed); if that fails, write to a temporary file instead and say both
    on stderr.  True when ``path`` was written."""
    try:
        write_file(path, write)
        _note(f"wrote {path}", as_json)
        return True
    except OSError as exc:
        reason = exc.strerror or str(exc)
    fd, kept = tempfile.mkstemp(prefix="locomotor-", suffix=suffix)
    os.close(fd)
    try:
        write(kept)
        click.echo(f"error: cannot write {path} ({reason}); kept the output in {kept}", err=True)
    except OSError as exc2:
        click.echo(f"error: cannot write {path} ({reason}) nor {kept} ({exc2.strerror or exc2})", err=True)
    return False


def _count(option: str, value, low: int = 1):
    return None if value is None else check_integer(option, value, low, INT64_MAX)


def _solver_settings(method, rtol, atol, max_steps, max_events, max_step=None) -> dict:
    """Solver keywords of simulate/ReturnMap, each checked under its option's name."""
    out = {"method": method,
           "rtol": check_number("--rtol", rtol, 1e-14, 1e-2, "both"),
           "atol": check_number("--atol", atol, 0.0, math.inf)}
    if max_step is not None:
        out["max_step"] = check_number("--max-step", max_step, 0.0, math.inf, "high")
    if max_steps is not None:
        out["max_steps"] = _count("--max-steps", max_steps)
    if max_events is not None:
        out["max_events"] = _count("--max-events", max_events)
    return out


def _cli_message(message: str) -> str:
    for api, cli in CLI_ADVICE.items():
        message = message.replace(api, cli)
    return message


def _finite(v):
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="locomotor")
def main():
    """Hybrid dynamics of legged locomotion: simulate models, find their
    periodic gaits and ask whether those gaits are stable."""


def _summary(doc: str | None) -> str:
    """The first paragraph of a docstring on one line (whole sentences)."""
    return " ".join((doc or "").strip().split("\n\n")[0].split())


_json_opt = click.option("--json", "as_json", is_flag=True,
                         help="One strict JSON object on stdout (a NaN or infinite number is null); messages, "
                              "progress and errors on stderr, an error also as {\"error\": ...} on stdout.")


@main.command("models")
@click.argument("model", required=False)
@_json_opt
@_friendly
def models_cmd(model, as_json):
    """The models (or only MODEL): their parameters (units, defaults,
    ranges), modes, sections, presets and initial conditions."""
    out = {}
    for name in ([get_model(model).name] if model is not None else model_names()):
        m = get_model(name)
        out[name] = {
            "doc": _summary(m.doc),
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
        _emit_json(out)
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
_rtol_opt = click.option("--rtol", type=float, default=1e-10, show_default=True,
                         help="Relative tolerance, in [1e-14, 1e-2].")
_atol_opt = click.option("--atol", type=float, default=1e-10, show_default=True,
                         help="Absolute tolerance, > 0 (independent of --rtol).")
# click.INT accepts any size: the range is checked with the option's name
_max_steps_opt = click.option("--max-steps", type=int, default=None,
                              help="Stop a run after this many steps (default 1000000).")
_max_events_opt = click.option("--max-events", type=int, default=None,
                               help="Stop a run after this many events (default 100000).")
_max_step_opt = click.option("--max-step", "max_step", type=float, default=None,
                             help="Largest integrator step (default: none); set it to the time scale of a "
                                  "threshold that is not polynomial in time along the flow.")


_t_max_opt = click.option("--t-max", "t_max", type=float, default=1e3, show_default=True,
                          help="Longest time of one return; longer ones count as failed.")


def _solver_opts(fn):
    """The integrator's options, the same on every command that integrates."""
    for option in (_max_step_opt, _max_events_opt, _max_steps_opt, _atol_opt, _rtol_opt, _method_opt):
        fn = option(fn)
    return fn


def _run_length_opts(crossings_help: str, t_end_help: str):
    """--crossings / --t-end / --section: how long a run is, the same on every command."""
    def decorate(fn):
        fn = click.option("--section", default=None,
                          help="Section counted by --crossings (default: the model's first).")(fn)
        fn = click.option("--t-end", "t_end", type=float, default=None, help=t_end_help)(fn)
        return click.option("--crossings", type=int, default=None, help=crossings_help)(fn)
    return decorate


@main.command("simulate")
@click.argument("model")
@_param_opt
@_preset_opt
@click.option("--x0", "x0", multiple=True, metavar="NAME=VALUE", help="Initial state (all states of the mode).")
@click.option("--mode", default=None, help="Initial mode (default: the model's).")
@click.option("--initial", default=None, help="A named initial condition of the model (see `models`).")
@_run_length_opts("Stop after N crossings of the section.",
                  "Stop at this time (model time units; with --crossings, whichever comes first; "
                  "default 10 when neither is given).")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the samples as CSV (missing folders are created).")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write a PNG of the states (missing folders are created).")
@click.option("--record-every", "record_every", type=int, default=1, show_default=True,
              help="Keep every N-th step as a sample (0: only the samples at events), for long runs.")
@click.option("--record-events", "record_events", type=int, default=100_000, show_default=True,
              help="Log the first N events with their samples; later ones are counted only.")
@_solver_opts
@_json_opt
@_friendly
def simulate_cmd(model, params, preset, x0, mode, initial, crossings, t_end, section, out, plot, record_every,
                 record_events, method, rtol, atol, max_steps, max_events, max_step, as_json):
    """Simulate MODEL and report the outcome, events and final state.

    Exit status: 0 completed, 3 fell, 4 stopped short (a limit, zeno, section
    not reached...), 2 bad input, 6 an output could not be written."""
    m = get_model(model)
    all_default = not (params or preset or x0 or mode or initial)
    crossings = _count("--crossings", crossings)
    if t_end is not None:
        t_end = check_number("--t-end", t_end, 0.0, math.inf, "high")
    solver = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    prepare_output(out, "--out")
    prepare_output(plot, "--plot")
    record_every = check_integer("--record-every", record_every, 0, INT64_MAX)
    record_events = check_integer("--record-events", record_events, 0, INT64_MAX)
    traj = simulate(m, _pairs(x0, "state") or None, mode, _pairs(params, "parameter"), preset=preset,
                    initial=initial, t_end=t_end, section=section, crossings=crossings,
                    record_every=record_every, record_events=record_events, **solver)
    names = m.mode(traj.mode_final).states
    message = _cli_message(traj.outcome.message)
    code = OUTCOME_EXIT.get(traj.outcome.status, EXIT_STOPPED)
    if as_json:
        counts: dict[str, int] = {}
        for e in traj.events:
            counts[e.name] = counts.get(e.name, 0) + 1
        _emit_json({"model": m.name, "params": m.params_dict(traj.params),
                    "outcome": {"status": traj.outcome.status, "message": message, "reason": traj.outcome.reason},
                    "exit_code": code, "t_final": traj.t_final, "steps": traj.n_steps,
                    "events": traj.n_events, "events_logged": len(traj.events), "event_counts": counts, "section_crossings": traj.crossings,
                    "mode_final": traj.mode_final, "x_final": dict(zip(names, traj.x_final)),
                    "samples": len(traj.t), "out": out, "plot": plot})
    else:
        click.echo(f"outcome: {traj.outcome.status}: {message}"
                   + (f" ({traj.outcome.reason})" if traj.outcome.reason else ""))
        logged = "" if len(traj.events) == traj.n_events else f" (the first {len(traj.events)} logged)"
        click.echo(f"t = {traj.t_final:.12g}, steps {traj.n_steps}, events {traj.n_events}{logged}, "
                   f"section crossings {traj.crossings}")
        seq = traj.mode_sequence()
        click.echo(f"modes: {' > '.join(seq[:12])}{' ...' if len(seq) > 12 else ''}")
        click.echo("final state (" + traj.mode_final + "): " +
                   ", ".join(f"{n}={v:.12g}" for n, v in zip(names, traj.x_final)))
        if all_default and m.no_gait_reason:
            click.echo(_no_gait_line(m))
    written = True
    if out:
        written &= write_or_keep(out, lambda path: _write_csv(traj, path), ".csv", as_json)
    if plot:
        written &= write_or_keep(plot, lambda path: _plot_trajectory(traj, path), ".png", as_json)
    sys.exit(code if written else EXIT_WRITE)


def _write_figure(fig, path, as_json, dpi: int = 110) -> bool:
    """``write_or_keep`` of a figure, to exactly ``path``; the figure is closed."""
    fmt = figure_format(fig, path)
    try:
        return write_or_keep(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format=fmt), f".{fmt}", as_json)
    finally:
        pyplot().close(fig)


def _plot_trajectory(traj, path):
    axes = plot_trajectory(traj, dense=800)
    fig = axes[0].figure
    try:
        fig.tight_layout()
        fig.savefig(path, dpi=110, format="png")
    finally:
        pyplot().close(fig)


def _write_csv(traj, path):
    names = list(dict.fromkeys(s for md in traj.model.modes for s in md.states))
    with open(path, "w") as fh:
        fh.write(",".join(["t", "mode"] + names) + "\n")
        cols = [traj.state(n) for n in names]
        for i in range(len(traj.t)):
            vals = ["" if math.isnan(c[i]) else repr(float(c[i])) for c in cols]
            fh.write(",".join([repr(float(traj.t[i])), traj.mode_names[int(traj.mode[i])]] + vals) + "\n")


def _no_gait_line(model) -> str:
    return f"{model.name} has no default gait: {model.no_gait_reason}"


def _start_of(rm, guess) -> np.ndarray:
    """The start of a fixed point's search: the map's default guess, with
    the coordinates ``--guess`` names replaced (checked)."""
    given = _pairs(guess, "coordinate")
    if not given:
        return rm.default_guess()
    return rm.point({**dict(zip(rm.coords, rm.default_guess())), **given})


@main.command("fixed-point")
@click.argument("model")
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant (e.g. E for the SLIP apex).")
@click.option("--guess", "guess", multiple=True, metavar="NAME=VALUE", help="Start of the search, by coordinate name.")
@click.option("--jacobian", type=click.Choice(["fd", "variational"]), default="fd", show_default=True)
@_json_opt
@_solver_opts
@_friendly
def fixed_point_cmd(model, params, preset, section, fixed, guess, jacobian, as_json, method, rtol, atol,
                    max_steps, max_events, max_step):
    """Find a fixed point of MODEL's return map; eigenvalues, |det|, verdict.

    Exit status: 0 found, 5 not found, 1 the return map undefined at the
    fixed point, 2 bad input."""
    m = get_model(model)
    if m.no_gait_reason and not (params or preset or section or fixed or guess):
        if as_json:
            _emit_json({"model": m.name, "converged": False, "no_gait_reason": m.no_gait_reason})
        else:
            click.echo(_no_gait_line(m))
        sys.exit(EXIT_NOT_CONVERGED)   # no fixed point, as `report` says of the same model
    rm = ReturnMap(model, section, _pairs(params, "parameter"), _pairs(fixed, "section constant"),
                   preset=preset, **_solver_settings(method, rtol, atol, max_steps, max_events, max_step))
    start = _start_of(rm, guess)
    with _progress(f"fixed-point {rm.model.name}", unit=None) as working:
        working.stage("Newton")
        fp = find_fixed_point(rm, start)
        if fp.converged:
            working.stage("stability")
            s = stability(rm, fp.z, method=jacobian)
    result = {"model": rm.model.name, "section": rm.section.name, "params": rm.params, "fixed": rm.fixed,
              "converged": fp.converged, "message": _cli_message(fp.message), "iterations": fp.iterations,
              "residual": _finite(fp.residual), "fixed_point": fp.as_dict(), "period": _finite(fp.period)}
    if fp.converged:
        d = s.as_dict()
        result.update({k: d[k] for k in ("eigenvalues", "abs_det", "verdict", "tolerance",
                                          "characteristic_time", "jacobian", "jacobian_method")})
        result["characteristic_time"] = _finite(result["characteristic_time"])
    if as_json:
        _emit_json(result)
    else:
        click.echo(f"{rm.model.name}, section {rm.section.name}: "
                   + ("converged" if fp.converged else f"NOT converged ({_cli_message(fp.message)})")
                   + f" after {fp.iterations} iterations, residual {fp.residual:.3g}")
        click.echo("fixed point: " + ", ".join(f"{k}={v:.12g}" for k, v in fp.as_dict().items()))
        if fp.converged:
            click.echo(f"period: {fp.period:.12g}")
            click.echo("eigenvalues: " + ", ".join(f"{e.real:.10g}{e.imag:+.10g}j" for e in s.eigenvalues))
            click.echo(f"|det|: {s.abs_det:.12g}")
            click.echo(f"verdict: {s.verdict} (an |lambda| within {s.tol:g} of 1 counts as neutral)")
            click.echo(f"characteristic time: {s.characteristic_time_text(time_unit(rm.model))}")
    if not fp.converged:
        sys.exit(EXIT_NOT_CONVERGED)


@main.command("demo")
@click.option("--plot", type=click.Path(dir_okay=False), default="slip_gait.png", show_default=True,
              help="The figure to write (PNG).")
@_json_opt
@_solver_opts
@_friendly
def demo_cmd(plot, as_json, method, rtol, atol, max_steps, max_events, max_step):
    """The flagship job: Seyfarth's SLIP running gait, its stability, a figure.

    The solver options are the defaults of its runs."""
    prepare_output(plot, "--plot")
    solver = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    try:
        with _progress("demo slip-seyfarth", unit=None) as working, solver_defaults(**solver):
            run_entry("slip-seyfarth", out_dir=None, plot=plot, as_json=as_json, working=working)
    except OSError as exc:   # the figure: the result is on stdout already, the error says where the file is kept
        click.echo(f"error: {exc.strerror or _one_line(exc)}", err=True)
        sys.exit(EXIT_WRITE)


@main.command("reproduce")
@click.argument("name", required=False)
@click.option("--list", "list_", is_flag=True, help="List the reproducible results.")
@click.option("--out-dir", "out_dir", type=click.Path(file_okay=False), default="out", show_default=True,
              help="Folder for the figures and files (created if missing).")
@click.option("--grid-size", default=None, metavar="N,N,...",
              help="akh-clock-grid: points per parameter (t_c, duty, phi_s, phi_o), default 3,5,11,11.")
@click.option("--store", default=None, type=click.Path(file_okay=False),
              help="akh-clock-grid: the resumable sweep store (default OUT_DIR/akh_clock_grid.zarr).")
@click.option("--executor", default=None, type=click.Choice(["local", "serial", "dask"]),
              help="akh-clock-grid: where the runs go (default local processes).")
@click.option("--workers", default=None, type=int, help="akh-clock-grid: worker processes.")
@click.option("--html", "html_out", type=click.Path(dir_okay=False), default=None,
              help="Also write the report page: paper vs computed, the figures (self-contained HTML).")
@_json_opt
@_solver_opts
@_friendly
def reproduce_cmd(name, list_, out_dir, grid_size, store, executor, workers, as_json, method, rtol, atol,
                  max_steps, max_events, max_step, html_out=None):
    """Reproduce a result of the papers (see --list).

    The solver options are the defaults of the entry's runs; a setting
    that the entry fixes itself (a paper's tolerance) is kept."""
    if list_ or name is None:
        if as_json:
            _emit_json({key: entry.title for key, entry in ENTRIES.items()})
            return
        for key, entry in ENTRIES.items():
            click.echo(f"{key:18s} {entry.title}")
        return
    if name not in ENTRIES:
        raise ModelError(f"unknown result {name!r}; available: {', '.join(ENTRIES)}{did_you_mean(name, ENTRIES)}")
    prepare_output(out_dir, "--out-dir", folder=True)
    options = {}
    if grid_size is not None:
        try:
            options["grid_size"] = tuple(int(v) for v in grid_size.split(","))
        except ValueError:
            raise ModelError(f"--grid-size {grid_size!r} must be comma-separated integers") from None
    if executor is not None:
        options["executor"] = executor
    if workers is not None:
        options["workers"] = workers
    if store is not None or "store" in entry_options(name):
        options["store"] = store or str(Path(out_dir) / f"{name.replace('-', '_')}.zarr")
    prepare_output(html_out, "--html")
    solver = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    try:
        with _progress(f"reproduce {name}", unit=None) as working, solver_defaults(**solver):
            result = run_entry(name, out_dir=out_dir, as_json=as_json, options=options, working=working)
    except OSError as exc:
        click.echo(f"error: writing into {out_dir} failed: {exc.strerror or exc}", err=True)
        if html_out and getattr(exc, "result", None) is not None:   # the page still shows the numbers
            _write_reproduce_page(name, exc.result, html_out, as_json)
        sys.exit(EXIT_WRITE)
    if html_out:
        _write_reproduce_page(name, result, html_out, as_json)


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
@_json_opt
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="Write the bifurcation diagram (PNG).")
@click.option("--html", "html_out", type=click.Path(dir_okay=False), default=None,
              help="Write the bifurcation diagram as a page, every point's numbers on hover or click.")
@_solver_opts
@_friendly
def continue_cmd(model, param, start, stop, at, params, preset, section, fixed, guess, directions, ds, ds_max,
                 max_points, cascade, coord, as_json, plot, method, rtol, atol, max_steps, max_events, max_step,
                 html_out=None):
    """Follow the branch of fixed points of MODEL's return map in PARAM
    (pseudo-arclength), with its folds, period doublings, Neimark-Sacker
    points, branch points and complex-real transitions."""
    if cascade < 0:
        raise ModelError(f"--cascade {cascade} must be >= 0")
    prepare_output(plot, "--plot")
    prepare_output(html_out, "--html")
    rm = ReturnMap(model, section, _pairs(params, "parameter"), _pairs(fixed, "section constant"),
                   preset=preset, **_solver_settings(method, rtol, atol, max_steps, max_events, max_step))
    if param not in rm.model.param_names:
        raise ModelError(f"unknown parameter {param!r}; valid: {', '.join(rm.model.param_names)}"
                         + did_you_mean(param, rm.model.param_names))
    first_at = start if at is None else at
    rm_start = rm.with_params(**{param: first_at})
    g = _pairs(guess, "coordinate")
    base = dict(zip(rm.coords, rm_start.default_guess()))
    base.update(g)
    z0 = rm_start.point(base)
    opts = dict(ds=ds, ds_max=ds_max, ds_min=min(1e-7, ds), max_points=max_points)
    with _progress(f"continue {rm.model.name} in {param}", unit="pt") as working:
        def found(value):
            working.update()
            working.note(f"{param} = {value:.6g}")

        branches = [continuation(rm, param, start, stop, z0, at=at, directions=directions, progress=found, **opts)]
        while len(branches) <= cascade and branches[-1].special("period-doubling"):
            working.stage(f"period-{2 * branches[-1].period} branch")
            branches.append(switch_at_period_doubling(branches[-1], progress=found, **opts))
    if as_json:
        out = branches[0].as_dict()
        out["period_doubled"] = [b.as_dict() for b in branches[1:]]
        _emit_json(out)
    else:
        for b in branches:
            click.echo(f"{rm.model.name}, section {rm.section.name}, period {b.period}: {len(b.points)} points in "
                       f"{param}; " + "; ".join(f"{k}: {v}" for k, v in b.messages.items()))
            if not b.points:
                continue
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
    written = True
    if plot:
        ax = plot_bifurcation(branches, coord=coord)
        ax.figure.tight_layout()
        written &= _write_figure(ax.figure, plot, as_json)
    if html_out and branches[0].points:
        html = continuation_report(branches, coord=coord)
        written &= write_or_keep(html_out, lambda path: write_page(html, path), ".html", as_json)
    if not branches[0].points:
        sys.exit(EXIT_NOT_CONVERGED)
    if not written:
        sys.exit(EXIT_WRITE)



def _metric_functions(items) -> dict:
    """--metric NAME=MODULE:FUNCTION -> {NAME: function}."""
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


def _grid_values(grid, option: str = "grid") -> dict:
    """``NAME=START:STOP:N`` or ``NAME=V1,V2,...`` items as name -> values."""
    values = {}
    for item in grid:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ModelError(f"{option} {item!r} must look like NAME=START:STOP:N")
        if name.strip() in values:
            raise ModelError(f"{option} {name.strip()!r} is given twice")
        values[name.strip()] = parse_range(text.strip())
    return values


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
@click.option("--crossings", type=int, default=None,
              help="Simulate until N crossings of the section (the simulate and both jobs).")
@click.option("--t-end", "t_end", type=float, default=None,
              help="Simulate up to this time instead (model time units, > 0).")
@click.option("--chunk", "chunk", multiple=True, metavar="NAME=SIZE", help="Points per chunk along a dim.")
@_t_max_opt
@click.option("--executor", default=None, type=click.Choice(["local", "serial", "dask"]),
              help="Where the chunks run: local processes (the default), serially in this process, or Dask.")
@click.option("--dask", "dask", default=None, metavar="ADDRESS|local",
              help="Run on a Dask scheduler (or start a LocalCluster with 'local'); implies --executor dask.")
@click.option("--workers", type=int, default=None, help="Worker processes (default: one per core).")
@click.option("--no-warm-start", "cold", is_flag=True,
              help="Start every point from the guess, not from a solved neighbour.")
@_json_opt
@_solver_opts
@_friendly
def sweep_cmd(model, grid, store, job, params, preset, section, fixed, guess, x0, metric, crossings, t_end,
              chunk, t_max, executor, dask, workers, cold, as_json, method, rtol, atol, max_steps, max_events,
              max_step):
    """Sweep MODEL over a grid: fixed points and stability, or simulations."""
    grid_values = _grid_values(grid)
    chunks = {k: int(v) for k, v in _pairs(chunk, "chunk").items()} or None
    if dask and executor not in (None, "dask"):
        raise ModelError(f"--dask needs --executor dask (or none), got --executor {executor}")
    executor = "dask" if dask else executor or "local"
    settings = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    if job != "fixed-point":
        if t_end is not None:
            t_end = check_number("--t-end", t_end, 0.0, math.inf, "high")
        settings.update(t_end=t_end, crossings=_count("--crossings", crossings), x0=_pairs(x0, "state") or None)
    start = time.perf_counter()
    caught = warnings.catch_warnings(record=True)
    seen = caught.__enter__()
    warnings.simplefilter("always", SweepWarning)
    try:
        ds = sweep(model, grid_values, job=job, store=store, executor=executor,
                   address=dask, workers=workers, progress=True,
                   metrics=_metric_functions(metric), guess=_pairs(guess, "coordinate") or None,
                   section=section, params=_pairs(params, "parameter"), fixed=_pairs(fixed, "section constant"),
                   preset=preset, chunks=chunks, warm_start=not cold, t_max=t_max, **settings)
    except SweepInterrupted as exc:
        click.echo(exc.message, err=True)
        if as_json:
            _emit_json({"error": exc.message, "exit_code": EXIT_INTERRUPTED, "done": exc.done, "points": exc.total})
        sys.exit(EXIT_INTERRUPTED)
    except KeyboardInterrupt:  # before any chunk ran: nothing to lose
        message = "sweep interrupted before it started; run the same command again to start it"
        click.echo(message, err=True)
        if as_json:
            _emit_json({"error": message, "exit_code": EXIT_INTERRUPTED})
        sys.exit(EXIT_INTERRUPTED)
    finally:
        caught.__exit__(None, None, None)
        for w in seen:
            if issubclass(w.category, SweepWarning):
                click.echo(f"warning: {w.message}", err=True)
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    seconds = time.perf_counter() - start
    done = int(ds["done"].values.sum())
    result = {"model": ds.attrs["model"], "store": store, "job": job, "dims": dict(ds["done"].sizes),
              "points": int(ds["done"].size), "done": done, "seconds": seconds,
              "outcomes": _count_codes(ds, "outcome"), "verdicts": _count_codes(ds, "verdict"),
              "simulation_outcomes": _count_codes(ds, "sim_outcome"),
              "metric_errors": {name: counts for name in (m.partition("=")[0].strip() for m in metric)
                                if (counts := {k: v for k, v in _count_codes(ds, f"{name}_error").items()
                                               if k != "none"})}}
    if as_json:
        _emit_json(result)
        return
    click.echo(f"{result['model']}: {done} of {result['points']} points in {store} "
               f"({seconds:.1f} s this run)")
    for key in ("outcomes", "verdicts", "simulation_outcomes"):
        if result[key]:
            click.echo(f"{key.replace('_', ' ')}: " + ", ".join(f"{k} {v}" for k, v in result[key].items()))
    for name, counts in result["metric_errors"].items():
        click.echo(f"metric {name} failed: " + ", ".join(f"{k} {v}" for k, v in counts.items()))


@contextlib.contextmanager
def _store_argument():
    """Errors of reading a store, advising what this command takes: the
    store's own advice names the sweep command's --store option."""
    try:
        yield
    except ModelError as exc:
        raise ModelError(str(exc).replace("give another --store", "give the folder of a sweep store as STORE")) from None


@main.command("plot-sweep")
@click.argument("store", type=click.Path(exists=True, file_okay=False))
@click.option("--var", default=None, help="Variable to draw (default: the verdict); NAME[i] picks an entry.")
@click.option("--x", "x", default=None, help="Swept dim along x (default: the last).")
@click.option("--y", "y", default=None, help="Swept dim along y (default: the one before).")
@click.option("--select", "select", multiple=True, metavar="NAME=VALUE", help="Value of another swept dim.")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="PNG to write.")
@_json_opt
@_friendly
def plot_sweep_cmd(store, var, x, y, select, out, as_json):
    """Heat map of a sweep STORE (complete or not), the stable region outlined."""
    prepare_output(out, "--out")
    with _store_argument():
        ax = plot_sweep(store, var, x=x, y=y, select=_pairs(select, "select"))
    shown = {"var": var, "x": ax.get_xlabel(), "y": ax.get_ylabel(), "title": ax.get_title()}
    written = _write_figure(ax.figure, out, as_json)
    if as_json:
        _emit_json({"store": store, **shown, "out": out, "written": written,
                    "exit_code": EXIT_OK if written else EXIT_WRITE})
    if not written:
        sys.exit(EXIT_WRITE)


@main.command("animate")
@click.argument("model")
@_param_opt
@_preset_opt
@click.option("--initial", default=None, help="A named initial condition of the model (see `models`).")
@_run_length_opts("Animate N crossings of the section (default 3 when the model has a section).",
                  "Animate up to this time instead of --crossings (model time units; default 5 without a section).")
@click.option("--fps", type=float, default=25.0, show_default=True,
              help="Frames per second of playback (a GIF plays 20, 25 or 50 exactly).")
@click.option("--speed", type=float, default=None,
              help="Model time units shown per second of playback (default: the run plays in about 4 s).")
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="File to write: .gif, .mp4 (needs ffmpeg), .html, or .png (every frame overlaid in one still; missing folders are created).")
@_solver_opts
@_json_opt
@_friendly
def animate_cmd(model, params, preset, initial, crossings, t_end, section, fps, speed, out, method, rtol, atol,
                max_steps, max_events, max_step, as_json):
    """Animate MODEL from its default start (or --initial) into --out.

    Frames are resampled at uniform times from the run's dense output, with
    the time, the mode and the last event shown.  A run that falls or stops
    short is animated up to where it ended, and the exit status says so (3
    fell, 4 stopped short); 2 bad input, 6 the file could not be written."""
    m = get_model(model)
    if m.drawing is None:
        raise ModelError(f"model {m.name!r} declares no drawing; it cannot be animated")
    if crossings is not None and t_end is not None:
        raise ModelError("give --crossings or --t-end, not both")
    if section is not None and t_end is not None:
        raise ModelError("--section names the section --crossings counts; give --crossings with it, not --t-end")
    crossings = _count("--crossings", crossings)
    if t_end is not None:
        t_end = check_number("--t-end", t_end, 0.0, math.inf)
    elif crossings is None:
        if m.sections:
            crossings = 3
        else:
            t_end = 5.0
    fps = check_number("--fps", fps, 0.0, 240.0, "high")
    if speed is not None:
        speed = check_number("--speed", speed, 0.0, math.inf)
    if t_end is not None:
        frame_times(0.0, t_end, fps, speed or playback_speed(t_end))  # too many frames is bad input, before the run
    ext = check_animation_path(out)
    prepare_output(out, "--out")
    solver = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    traj = simulate(m, None, None, _pairs(params, "parameter"), preset=preset, initial=initial, t_end=t_end,
                    section=section if crossings is not None else None, crossings=crossings, **solver)
    code = OUTCOME_EXIT.get(traj.outcome.status, EXIT_STOPPED)
    fr = make_frames(traj, fps=fps, speed=speed)
    message = _cli_message(traj.outcome.message)
    if code != EXIT_OK:
        click.echo(f"{traj.outcome.status}: {message}"
                   + (f" ({traj.outcome.reason})" if traj.outcome.reason else "")
                   + f"; animated up to t = {traj.t_final:.6g}", err=True)
    written = write_or_keep(out, lambda path: save_animation(fr, path, title=f"{m.name}: {traj.outcome.status}"),
                            ext, as_json)
    if as_json:
        _emit_json({"model": m.name, "params": m.params_dict(traj.params), "out": out, "written": written,
                    "frames": len(fr), "fps": fps, "speed": fr.speed, "t_first": fr.times[0], "t_last": fr.times[-1],
                    "t_final": traj.t_final, "events": len(traj.events), "views": list(fr.views),
                    "outcome": {"status": traj.outcome.status, "message": message, "reason": traj.outcome.reason},
                    "exit_code": code if written else EXIT_WRITE})
    else:
        click.echo(f"{m.name}: {len(fr)} frames, t = {fr.times[0]:.6g} to {fr.times[-1]:.6g}, "
                   f"{fps:g} fps, {fr.speed:g} model time units per second, {len(traj.events)} events")
    sys.exit(code if written else EXIT_WRITE)


def _write_reproduce_page(name, result, html_out, as_json):
    entry = ENTRIES[name]
    text = entry.report(result) if entry.report is not None else None
    html = reproduce_report(name, entry.title, result, text)
    if not write_or_keep(html_out, lambda path: write_page(html, path), ".html", as_json):
        sys.exit(EXIT_WRITE)


@main.command("report")
@click.argument("model")
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section of the gait (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant (e.g. E for the SLIP apex).")
@click.option("--returns", type=int, default=12, show_default=True, help="Returns drawn in the cobweb.")
@click.option("--crossings", type=int, default=3, show_default=True,
              help="Crossings of the section simulated from the fixed point for the timeline and the animation.")
@click.option("--t-end", "t_end", type=float, default=None,
              help="Length of the simulation shown when there is no gait (model time units, default 10).")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="The HTML page to write.")
@_json_opt
@_solver_opts
@_friendly
def report_cmd(model, params, preset, section, fixed, returns, crossings, t_end, out, as_json, method, rtol, atol,
               max_steps, max_events, max_step):
    """Write MODEL's report page: its summary, the gait's fixed point, the
    eigenvalues on the unit circle, the cobweb, the mode timeline and the
    animation, in one self-contained HTML file.

    Exit status: 0 written, 5 no fixed point found (the page says so and
    shows the simulation), 1 a degenerate fixed point (the return map
    undefined beside it; the page says so), 2 bad input, 6 the page could
    not be written."""
    m = get_model(model)
    returns = check_integer("--returns", returns, 1, 10_000)
    crossings = check_integer("--crossings", crossings, 1, 1_000)
    if t_end is not None:
        t_end = check_number("--t-end", t_end, 0.0, math.inf, "high")
    solver = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    prepare_output(out, "--out")
    # bad input is one line: what can be checked at once is, before progress may show
    m.param_vector(_pairs(params, "parameter"), preset)
    if section is not None:
        m.section(section)
    with _progress(f"report {m.name}", unit=None) as working:
        rep = model_report(m, _pairs(params, "parameter"), section_name=section, preset=preset,
                           fixed=_pairs(fixed, "section constant") or None, returns=returns, crossings=crossings,
                           t_end=t_end, progress=working.stage, **solver)
    written = write_or_keep(out, lambda path: write_page(rep.html, path), ".html", as_json)
    # the page shows a fixed point only when Newton converged; otherwise it
    # says there is none (no gait at the defaults, or no convergence): exit 5;
    # a degenerate one (the map undefined beside it) exits 1, as fixed-point does
    code = (EXIT_WRITE if not written else EXIT_NOT_CONVERGED if not rep.converged
            else EXIT_RUNTIME if rep.verdict == "degenerate" else EXIT_OK)
    if as_json:
        _emit_json({"model": m.name, "section": rep.section, "converged": rep.converged,
                    "fixed_point": rep.fixed_point, "verdict": rep.verdict,
                    "eigenvalues": [[e.real, e.imag] for e in rep.eigenvalues],
                    "characteristic_time": _finite(rep.characteristic_time) if rep.characteristic_time is not None
                    else None, "outcome": rep.outcome, "message": rep.message, "out": out, "written": written,
                    "exit_code": code})
    sys.exit(code)


@main.command("report-sweep")
@click.argument("store", type=click.Path(exists=True, file_okay=False))
@click.option("--x", "x", default=None, help="Swept dim along x (default: the last).")
@click.option("--y", "y", default=None, help="Swept dim along y (default: the one before).")
@click.option("--select", "select", multiple=True, metavar="NAME=VALUE", help="Value of another swept dim.")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="The HTML page to write.")
@_json_opt
@_friendly
def report_sweep_cmd(store, x, y, select, out, as_json):
    """Write the page of a sweep STORE (complete or not): heat maps of the
    verdict and of max |lambda|, every point's numbers on hover or click."""
    prepare_output(out, "--out")
    with _store_argument():
        html = sweep_report(store, x=x, y=y, select=_pairs(select, "select"))
    written = write_or_keep(out, lambda path: write_page(html, path), ".html", as_json)
    if as_json:
        _emit_json({"store": store, "out": out, "written": written, "exit_code": EXIT_OK if written else EXIT_WRITE})
    if not written:
        sys.exit(EXIT_WRITE)



def _robustness_map(model, params, preset, section, fixed, guess, settings, t_max):
    """The return map and its fixed point that a robustness command measures
    (the fixed point searched from ``--guess`` or the model's own start)."""
    rm = ReturnMap(model, section, _pairs(params, "parameter"), _pairs(fixed, "section constant"),
                   preset=preset, t_max=t_max, **settings)
    start = _start_of(rm, guess)
    fp = find_fixed_point(rm, start)
    if not fp.converged:
        raise _NoFixedPoint(f"no fixed point of {rm.model.name} on section {rm.section.name} from "
                            f"{', '.join(f'{k}={v:g}' for k, v in zip(rm.coords, start))}: "
                            f"{_cli_message(fp.message)}; try --guess")
    return rm, fp


class _NoFixedPoint(Exception):
    pass


def _store_opts(fn):
    """--store and where its chunks run, as the sweep command takes them."""
    for option in reversed([
        click.option("--store", type=click.Path(file_okay=False), default=None,
                     help="Zarr folder: results saved chunk by chunk; the same command again resumes "
                          "(on a complete store it computes nothing)."),
        click.option("--executor", default=None, type=click.Choice(["local", "serial", "dask"]),
                     help="Where the chunks run (with --store: local processes by default; without: "
                          "this process, the whole grid at once)."),
        click.option("--dask", "dask", default=None, metavar="ADDRESS|local",
                     help="Run on a Dask scheduler (or a LocalCluster with 'local'); implies --executor dask."),
        click.option("--workers", type=int, default=None, help="Worker processes (default: one per core)."),
        click.option("--chunk", "chunk", multiple=True, metavar="NAME=SIZE",
                     help="Points per chunk along a grid dimension (with --store or --executor)."),
    ]):
        fn = option(fn)
    return fn


def _where_to_run(grid_names, store, executor, dask, workers, chunk) -> dict:
    """The sweep machinery's keywords of a robustness command's options."""
    if dask and executor not in (None, "dask"):
        raise ModelError(f"--dask needs --executor dask (or none), got --executor {executor}")
    executor = "dask" if dask else executor
    if workers is not None:
        workers = _count("--workers", workers)
    sizes = {k: int(v) for k, v in _pairs(chunk, "chunk").items()}
    unknown = [k for k in sizes if k not in grid_names]
    if unknown:
        raise ModelError(f"--chunk {unknown[0]!r}: allowed: a grid dimension ({', '.join(grid_names)})")
    if sizes and store is None and executor is None:
        raise ModelError("--chunk needs --store or --executor (the whole grid is computed at once without them)")
    chunks = [sizes.get(k, 10 ** 9) for k in grid_names] if sizes else None
    return {"store": store, "executor": executor, "workers": workers, "address": dask,
            "progress": True if (store is not None or executor is not None) else None, "chunks": chunks}


@contextlib.contextmanager
def _stored_run(as_json: bool, what: str):
    """A robustness command on the sweep machinery: Ctrl-C exits 130 with
    the interruption's message (what is stored stays), as the sweep
    command does."""
    try:
        yield
    except SweepInterrupted as exc:
        click.echo(exc.message, err=True)
        if as_json:
            _emit_json({"error": exc.message, "exit_code": EXIT_INTERRUPTED, "done": exc.done, "points": exc.total})
        sys.exit(EXIT_INTERRUPTED)
    except KeyboardInterrupt:
        message = f"{what} interrupted before any chunk was stored; run the same command again to start it"
        click.echo(message, err=True)
        if as_json:
            _emit_json({"error": message, "exit_code": EXIT_INTERRUPTED})
        sys.exit(EXIT_INTERRUPTED)


def _quiet_unless_in_memory(where: dict, desc: str):
    """The command's own progress for a grid computed at once; the sweep
    machinery shows its own (points stored, per chunk)."""
    return _progress(desc, unit=None) if where["progress"] is None else contextlib.nullcontext()


def _store_note(result, as_json: bool) -> None:
    """Where a stored result is and what this run added to it (stderr: the
    result on stdout is the same whether computed now or read back)."""
    if result.store is not None:
        click.echo(f"store {result.store}: {result.points_computed} points computed this run", err=True)


@main.command("basin")
@click.argument("model")
@click.option("--grid", "grid", multiple=True, required=True, metavar="COORD=START:STOP:N",
              help="Values of a section coordinate (one per coordinate; or COORD=V1,V2,...).")
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant (e.g. E for the SLIP apex).")
@click.option("--guess", "guess", multiple=True, metavar="NAME=VALUE", help="Start of the fixed point's search.")
@click.option("--returns", type=int, default=50, show_default=True, help="Returns per point at most, >= 1.")
@click.option("--tol", type=float, default=1e-6, show_default=True,
              help="Distance from the fixed point that counts as converged (max norm, relative), in (0, 1).")
@_t_max_opt
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write the basin coloured by outcome (PNG or SVG).")
@click.option("--plot-returns", type=click.Path(dir_okay=False), default=None,
              help="Write the basin coloured by the returns to converge.")
@click.option("--html", "html_out", type=click.Path(dir_okay=False), default=None,
              help="Write the basin's report page (HTML).")
@_store_opts
@_json_opt
@_solver_opts
@_friendly
def basin_cmd(model, grid, params, preset, section, fixed, guess, returns, tol, t_max, plot, plot_returns, html_out,
              store, executor, dask, workers, chunk, as_json, method, rtol, atol, max_steps, max_events, max_step):
    """The basin of attraction of MODEL's gait on a grid of its section.

    Every grid point is iterated up to --returns times and classified:
    converges to the gait, settles on another orbit, fails (falls, or the
    section is not reached), or undecided.  Exit status: 0, 5 no fixed point
    to measure, 2 bad input."""
    grid_values = _grid_values(grid)
    returns = _count("--returns", returns)
    tol = check_number("--tol", tol, 0.0, 1.0)
    t_max = check_number("--t-max", t_max, 0.0, math.inf)
    plot = prepare_output(plot, "--plot")
    plot_returns = prepare_output(plot_returns, "--plot-returns")
    html_out = prepare_output(html_out, "--html")
    settings = _solver_settings(method, rtol, atol, max_steps, max_events, max_step)
    try:
        rm, fp = _robustness_map(model, params, preset, section, fixed, guess, settings, t_max)
    except _NoFixedPoint as exc:
        _fail(str(exc), EXIT_NOT_CONVERGED, as_json)
    where = _where_to_run(list(rm.coords), store, executor, dask, workers, chunk)
    with _stored_run(as_json, "basin"), _quiet_unless_in_memory(where, f"basin of {rm.model.name}"):
        b = basin(rm, fp, grid_values, max_returns=returns, tol=tol, **where)
    _store_note(b, as_json)
    result = {"model": rm.model.name, "section": rm.section.name, "params": rm.params, "fixed": rm.fixed,
              "fixed_point": fp.as_dict(), "grid": {c: [float(ax[0]), float(ax[-1]), len(ax)]
                                                    for c, ax in zip(b.coords, b.axes)},
              "max_returns": returns, "tol": tol, "counts": b.counts(), "fraction": b.fraction,
              "area": b.area, "boundary_distance": _finite(b.boundary_distance), "store": b.store}
    written = True
    if plot or plot_returns:
        for path, by in ((plot, "label"), (plot_returns, "returns")):
            if path:
                written &= _write_figure(plot_basin(b, by=by).figure, path, as_json)
    if html_out:
        written &= write_or_keep(html_out, lambda path: write_page(basin_report(b), path), ".html", as_json)
    if as_json:
        _emit_json(result)
    else:
        counts = ", ".join(f"{v} {k}" for k, v in b.counts().items() if v)
        click.echo(f"{rm.model.name}, section {rm.section.name}: basin of the gait at "
                   + ", ".join(f"{k}={v:.10g}" for k, v in fp.as_dict().items()))
        click.echo(f"grid: {' x '.join(f'{c} {ax[0]:g}..{ax[-1]:g} ({len(ax)})' for c, ax in zip(b.coords, b.axes))}"
                   f"; at most {returns} returns")
        click.echo(f"{counts}: {100 * b.fraction:.2f} % converge, area {b.area:.6g}")
        click.echo(f"nearest point that does not converge: {b.boundary_distance:.6g} from the gait")
    if not written:
        sys.exit(EXIT_WRITE)


@main.command("viability")
@click.argument("model")
@click.option("--grid", "grid", multiple=True, required=True, metavar="COORD=START:STOP:N",
              help="Values of a section coordinate (one per coordinate; or COORD=V1,V2,...).")
@click.option("--action", "action", required=True, metavar="PARAM=START:STOP:N",
              help="The parameter chosen anew at every return, and its values.")
@_param_opt
@_preset_opt
@click.option("--section", default=None, help="Poincare section (default: the model's first).")
@click.option("--fixed", "fixed", multiple=True, metavar="NAME=VALUE", help="Section constant (e.g. E for the SLIP apex).")
@_t_max_opt
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write the viable actions of every state and the kernel (PNG or SVG; one coordinate).")
@click.option("--html", "html_out", type=click.Path(dir_okay=False), default=None,
              help="Write the kernel's report page (HTML).")
@_store_opts
@_json_opt
@_solver_opts
@_friendly
def viability_cmd(model, grid, action, params, preset, section, fixed, t_max, plot, html_out, store, executor, dask,
                  workers, chunk, as_json, method, rtol, atol, max_steps, max_events, max_step):
    """The viability kernel of MODEL on a grid of its section, with an action
    (a parameter) chosen at every return: the states from which some
    sequence of actions never fails, and each state's share of viable actions."""
    grid_values = _grid_values(grid)
    actions = _grid_values([action], "--action")
    (name, values), = actions.items()
    t_max = check_number("--t-max", t_max, 0.0, math.inf)
    plot = prepare_output(plot, "--plot")
    html_out = prepare_output(html_out, "--html")
    rm = ReturnMap(model, section, _pairs(params, "parameter"), _pairs(fixed, "section constant"), preset=preset,
                   t_max=t_max, **_solver_settings(method, rtol, atol, max_steps, max_events, max_step))
    where = _where_to_run([*rm.coords, name], store, executor, dask, workers, chunk)
    with _stored_run(as_json, "viability"), _quiet_unless_in_memory(where, f"viability of {rm.model.name}"):
        v = viability(rm, grid_values, name, values, **where)
    _store_note(v, as_json)
    result = {"model": rm.model.name, "section": rm.section.name, "params": rm.params, "fixed": rm.fixed,
              "action": name, "actions": [float(values[0]), float(values[-1]), len(values)],
              "grid": {c: [float(ax[0]), float(ax[-1]), len(ax)] for c, ax in zip(v.coords, v.axes)},
              "kernel_states": int(v.kernel.sum()), "states": int(v.kernel.size), "fraction": v.fraction,
              "largest_viable_share": float(v.measure.max()), "store": v.store}
    written = True
    if plot:
        written = _write_figure(plot_viability(v).figure, plot, as_json)
    if html_out:
        written &= write_or_keep(html_out, lambda path: write_page(viability_report(v), path), ".html", as_json)
    if as_json:
        _emit_json(result)
    else:
        click.echo(f"{rm.model.name}, section {rm.section.name}: action {name} over {values[0]:g}..{values[-1]:g} "
                   f"({len(values)} values)")
        click.echo(f"kernel: {int(v.kernel.sum())} of {v.kernel.size} states ({100 * v.fraction:.1f} %); "
                   f"largest share of viable actions {float(v.measure.max()):.3f}")
    if not written:
        sys.exit(EXIT_WRITE)


# last: a command declared below this line would be missing from `python -m locomotor.cli`
if __name__ == "__main__":  # pragma: no cover
    main()
