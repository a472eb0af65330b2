"""Rich notebook views: ``_repr_html_`` of the result objects, a compact
table and (where there is something to draw) a small inline SVG figure.

Every view is plain HTML with the figure inlined as SVG (no files, no
network), so a notebook saved with its outputs shows them anywhere.  The
sweep's xarray Dataset gets its view through the ``ds.locomotor`` accessor
(xarray keeps its own ``_repr_html_``).

The result objects live in lower layers, which do not import this one: the
views are attached to their classes here, when :mod:`locomotor.viz` is
imported (``import locomotor`` imports it), and the accessor is registered
through the sweep store's hook the first time the store loads xarray.
"""
from __future__ import annotations

import html
import io
import json
import math
import re

import numpy as np

from ..analysis import ContinuationResult, FixedPointResult, Stability
from ..plots import plot_bifurcation, plot_sweep, plot_trajectory, pyplot
from ..simulate import Trajectory
from ..sweep import store as sweep_store

__all__ = ["svg_of", "fixed_point_html", "stability_html", "trajectory_html", "continuation_html",
           "sweep_html", "SweepView", "register_sweep_accessor", "register_views"]

VERDICT_COLOURS = {"stable": "#1a7f37", "unstable": "#cf222e", "neutral": "#9a6700"}
_STYLE = ("border-collapse: collapse; font-family: monospace; font-size: 12px; margin: 4px 0;")
_CELL = "border: 1px solid #ddd; padding: 2px 8px; text-align: left;"


def _num(v, digits: int = 10) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (complex, np.complexfloating)):
        if abs(v.imag) < 1e-300:
            return _num(v.real, digits)
        return f"{v.real:.{digits}g} {'+' if v.imag >= 0 else '-'} {abs(v.imag):.{digits}g}i"
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.{digits}g}" if math.isfinite(v) else str(float(v))
    return str(v)


def _table(rows, header: str) -> str:
    body = "".join(f"<tr><th style='{_CELL}'>{html.escape(str(k))}</th>"
                   f"<td style='{_CELL}'>{v}</td></tr>" for k, v in rows)
    return (f"<table class='lm-table' style='{_STYLE}'><caption style='text-align: left; "
            f"font-weight: bold;'>{html.escape(header)}</caption>{body}</table>")


def _verdict(v: str) -> str:
    return f"<span style='color: {VERDICT_COLOURS.get(v, '#333')}; font-weight: bold;'>{html.escape(v)}</span>"


def svg_of(fig, close: bool = True) -> str:
    """``fig`` as an inline <svg> element: no XML prologue, no metadata,
    no namespace URLs (an HTML parser needs none), so nothing to fetch."""
    buf = io.StringIO()
    try:
        fig.savefig(buf, format="svg", bbox_inches="tight")
    finally:
        if close:
            pyplot().close(fig)
    svg = buf.getvalue()
    svg = svg[svg.index("<svg"):]
    svg = re.sub(r"<metadata>.*?</metadata>", "", svg, flags=re.S)
    svg = re.sub(r'\s+xmlns(:\w+)?="[^"]*"', "", svg)
    return svg


def _figure(width: float = 4.2, height: float = 2.6):
    return pyplot().subplots(figsize=(width, height), dpi=72)


def _wrap(table: str, figure: str = "") -> str:
    fig = f"<div class='lm-figure' style='display: inline-block; vertical-align: top;'>{figure}</div>" if figure else ""
    return (f"<div class='lm-result' style='display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start;'>"
            f"<div>{table}</div>{fig}</div>")


# ---------------------------------------------------------------- fixed point, stability
def fixed_point_html(fp) -> str:
    """A fixed point: its coordinates, residual, iterations, period and
    whether Newton converged (and why not)."""
    names = fp.coords or tuple(f"z{i}" for i in range(len(fp.z)))
    status = ("<span style='color: #1a7f37; font-weight: bold;'>converged</span>" if fp.converged
              else "<span style='color: #cf222e; font-weight: bold;'>not converged</span>")
    rows = [(n, _num(v, 12)) for n, v in zip(names, fp.z)]
    rows += [("residual |R(z) - z|", _num(fp.residual, 3)), ("Newton iterations", fp.iterations),
             ("period", _num(fp.period, 10)), ("status", status), ("message", html.escape(fp.message))]
    return _wrap(_table(rows, "fixed point"))


def eigenvalue_figure(eigenvalues, title: str = ""):
    """The eigenvalues in the complex plane with the unit circle."""
    fig, ax = _figure(2.8, 2.8)
    t = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(t), np.sin(t), color="#888", lw=1)
    ev = np.asarray(eigenvalues, dtype=complex)
    inside = np.abs(ev) < 1
    ax.plot(ev.real[inside], ev.imag[inside], "o", color="#1a7f37", label="|lambda| < 1")
    ax.plot(ev.real[~inside], ev.imag[~inside], "o", color="#cf222e", label="|lambda| >= 1")
    r = max(1.2, 1.1 * float(np.max(np.abs(ev))) if ev.size else 1.2)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axhline(0, color="#ddd", lw=0.8, zorder=0)
    ax.axvline(0, color="#ddd", lw=0.8, zorder=0)
    ax.set_xlabel("Re", fontsize=8)
    ax.set_ylabel("Im", fontsize=8)
    ax.tick_params(labelsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    return fig


def stability_html(st) -> str:
    """A stability result: the verdict, eigenvalues with their moduli,
    det, period and characteristic time, and the eigenvalues on the unit
    circle."""
    names = st.coords or tuple(f"z{i}" for i in range(len(st.z)))
    rows = [("verdict", _verdict(st.verdict)), ("max |lambda|", _num(st.max_modulus, 10))]
    rows += [(f"lambda{i}", f"{_num(complex(e), 10)} (|.| = {_num(abs(e), 8)})") for i, e in enumerate(st.eigenvalues)]
    rows += [("det", _num(st.det, 10)), ("period", _num(st.period, 10)),
             ("characteristic time", html.escape(st.characteristic_time_text())),
             ("Jacobian", html.escape(st.method)), ("at", ", ".join(f"{n} = {_num(v, 10)}" for n, v in zip(names, st.z)))]
    return _wrap(_table(rows, "stability"), svg_of(eigenvalue_figure(st.eigenvalues, st.verdict)))


# ---------------------------------------------------------------- trajectory
def trajectory_html(traj, dense: int = 300) -> str:
    """A run: model, outcome, time, steps, events by name, the final state,
    and its states against time (resampled from the dense output)."""
    counts: dict[str, int] = {}
    for e in traj.events:
        counts[e.name] = counts.get(e.name, 0) + 1
    colour = "#1a7f37" if traj.outcome.ok else "#cf222e"
    rows = [("model", html.escape(traj.model.name)),
            ("outcome", f"<span style='color: {colour}; font-weight: bold;'>{html.escape(traj.outcome.status)}</span>"
                        f": {html.escape(traj.outcome.message)}"),
            ("t", f"{_num(float(traj.t[0]), 6)} to {_num(traj.t_final, 10)}"),
            ("steps", traj.n_steps), ("section crossings", traj.crossings),
            ("events", ", ".join(f"{html.escape(k)} {v}" for k, v in counts.items()) or "none"),
            ("final mode", html.escape(traj.mode_final)),
            ("final state", ", ".join(f"{n} = {_num(v, 8)}" for n, v in
                                      zip(traj.model.mode(traj.mode_final).states, traj.x_final)))]
    figure = ""
    if len(traj.t) > 1 and traj.t_final > traj.t[0]:
        names = list(dict.fromkeys(s for m in traj.model.modes for s in m.states))[:4]
        axes = plot_trajectory(traj, states=names, dense=dense)
        fig = axes[0].figure
        fig.set_size_inches(4.6, 0.95 * len(names) + 0.5)
        fig.set_dpi(72)
        for ax in axes:
            ax.tick_params(labelsize=7)
            ax.yaxis.label.set_size(8)
        figure = svg_of(fig)
    return _wrap(_table(rows, "trajectory"), figure)


# ---------------------------------------------------------------- continuation
def continuation_html(res) -> str:
    """A continuation branch: the range, its points (stable ones counted),
    the special points located on it, why each direction stopped, and the
    bifurcation diagram."""
    stable = int(np.sum(res.stable)) if res.points else 0
    rows = [("model", html.escape(res.rmap.model.name)), ("parameter", html.escape(res.param)),
            ("from, to", f"{_num(res.start, 8)}, {_num(res.stop, 8)}"),
            ("points", f"{len(res.points)} ({stable} stable)")]
    if res.points:
        rows.append((f"{res.param} covered", f"{_num(float(np.min(res.params)), 8)} to "
                                             f"{_num(float(np.max(res.params)), 8)}"))
    for s in res.special_points:
        rows.append((f"{s.label} ({s.kind})", f"{res.param} = {_num(s.param, 10)}"
                     + ("" if s.located else " (not located: " + html.escape(s.message) + ")")))
    for direction, msg in res.messages.items():
        rows.append((f"stopped ({direction})", html.escape(msg)))
    figure = ""
    if len(res.points) > 1:
        fig, ax = _figure(4.2, 2.8)
        plot_bifurcation([res], ax=ax)
        ax.tick_params(labelsize=7)
        figure = svg_of(fig)
    return _wrap(_table(rows, "continuation"), figure)


# ---------------------------------------------------------------- sweep
def sweep_html(ds) -> str:
    """A sweep dataset: model, swept dims with their ranges, points done,
    counts of verdicts and outcomes, and its heat map."""

    spec = json.loads(ds.attrs["sweep_spec"])
    done = int(np.sum(ds["done"].values))
    total = int(ds["done"].size)
    rows = [("model", html.escape(str(ds.attrs.get("model", "")))), ("job", html.escape(str(spec.get("job", ""))))]
    for d in spec["grid"]:
        vals = ds[d["name"]].values
        unit = f" {d['unit']}" if d.get("unit") else ""
        rows.append((f"{d['name']} ({len(vals)})", f"{_num(float(vals[0]), 8)} to {_num(float(vals[-1]), 8)}{unit}"))
    rows.append(("points done", f"{done} of {total}"))
    if "verdict" in ds.data_vars:
        codes = {-1: "no fixed point", 0: "stable", 1: "unstable", 2: "neutral"}
        verdicts = ds["verdict"].values[ds["done"].values.astype(bool)]
        for code, name in codes.items():
            n = int(np.sum(verdicts == code))
            if n:
                rows.append((name, n))
    figure = ""
    if done:
        fig, ax = _figure(4.6, 3.0)
        plot_sweep(ds, ax=ax)
        ax.tick_params(labelsize=7)
        figure = svg_of(fig)
    return _wrap(_table(rows, "sweep"), figure)


class SweepView:
    """``ds.locomotor``: a sweep dataset's notebook view (``_repr_html_``)."""

    def __init__(self, ds):
        self._ds = ds

    def _repr_html_(self) -> str:
        return sweep_html(self._ds)

    def __repr__(self) -> str:
        ds = self._ds
        return (f"SweepView({ds.attrs.get('model', '')}: {int(np.sum(ds['done'].values))} of "
                f"{int(ds['done'].size)} points done)")


def register_sweep_accessor() -> None:
    """Register ``ds.locomotor`` on xarray Datasets (once; needs xarray)."""
    import xarray as xr  # the sweep extra: only a sweep store calls this, after it has loaded xarray

    if not hasattr(xr.Dataset, "locomotor"):
        xr.register_dataset_accessor("locomotor")(SweepView)


def register_views() -> None:
    """Give the result objects their notebook views (``_repr_html_``) and
    the sweep datasets their accessor (``ds.locomotor``)."""
    for cls, view in ((FixedPointResult, fixed_point_html), (Stability, stability_html),
                      (ContinuationResult, continuation_html), (Trajectory, trajectory_html)):
        cls._repr_html_ = view
    if register_sweep_accessor not in sweep_store.XARRAY_HOOKS:
        sweep_store.XARRAY_HOOKS.append(register_sweep_accessor)


register_views()
