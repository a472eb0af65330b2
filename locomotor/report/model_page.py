"""The model report: summary, gait, eigenvalues, cobweb, mode timeline, animation.

Nothing here is model-specific: every model gets the same page from its
declaration (its Param docs say where each default comes from) and from
the analysis layer.
"""
from __future__ import annotations

import inspect
import math
import re
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .. import viz
from ..analysis import ReturnMap, ReturnMapError, find_fixed_point, stability
from ..engine import status as st
from ..model import ModelError, check_integer
from ..models import get_model
from ..plots import plot_iterates, pyplot, time_unit
from ..simulate import deprecated_keyword, simulate
from .analysis_pages import _ticks
from .page import Markup, esc, fmt, page, section, svg_of_figure, table

__all__ = ["ModelReport", "model_report", "timeline_svg", "time_unit", "cobweb_start"]

MODE_COLOURS = ("#4e79a7", "#f28e2b", "#59a14f", "#b07aa1", "#edc948", "#76b7b2", "#e15759", "#9c755f")


@dataclass
class ModelReport:
    """What the page shows, as numbers (the tests read them), and the page.

    Attributes
    ----------
    model : Model
        The model.
    params : dict
        The parameters analysed.
    section : str or None
        The section of the gait (None: no gait analysed).
    fixed_point : dict or None
        The fixed point by coordinate name.
    converged : bool
        Whether Newton converged.
    message : str
        Its message, or why there is no gait.
    eigenvalues : list
        The fixed point's eigenvalues.
    verdict : str or None
        stable, unstable or neutral.
    characteristic_time : float or None
        period / ln max|lambda|.
    period : float or None
        The gait's period.
    outcome : str
        How the page's run ended.
    cobweb : dict
        The cobweb's start (offset ``delta`` along the eigenvector of
        ``eigenvalue``), its first and last distance to the fixed point and
        its returns; empty when there is none.
    html : str
        The page.
    """

    model: object
    params: dict
    section: str | None = None
    fixed_point: dict | None = None
    converged: bool = False
    message: str = ""
    eigenvalues: list = field(default_factory=list)
    verdict: str | None = None
    characteristic_time: float | None = None
    period: float | None = None
    outcome: str = ""
    cobweb: dict = field(default_factory=dict)
    html: str = ""


# ------------------------------------------------------------------ summary
def _description_html(text: str) -> str:
    """A model docstring's reStructuredText as HTML without a renderer:
    paragraphs, ``inline literals`` as code, and the indented body of a
    ``::`` paragraph or a ``.. math::`` directive (its LaTeX source) as
    preformatted text, so no markup shows raw."""
    out, block = [], False
    for para in re.split(r"\n\s*\n", text.strip("\n")):
        if block and para.startswith((" ", "\t")):
            out.append(f'<pre style="white-space: pre-wrap">{esc(inspect.cleandoc(para))}</pre>')
            continue
        block = False
        if para.strip() == ".. math::":
            block = True
            continue
        if para.rstrip().endswith("::"):
            block, para = True, para.rstrip()[:-1]
        html = re.sub(r"``(.+?)``", r"<code>\1</code>", str(esc(" ".join(para.split()))), flags=re.S)
        out.append(f"<p>{html}</p>")
    return "".join(out)


def _summary(model, params: dict, rm) -> str:
    doc = (model.doc or "").strip()
    modes = []
    for m in model.modes:
        events = "; ".join(f"{e.name} ({e.kind}" + (f" to {e.target}" if e.target else "")
                           + (f": {e.terminal}" if e.terminal else "") + ")" for e in m.events)
        modes.append([m.name, ", ".join(m.states), events or "—"])
    prows, classes = [], []
    for q in model.params:
        value = params[q.name]
        changed = value != q.default
        prows.append([q.name, Markup(esc(fmt(value, 10)) + (" (set)" if changed else ""), ' class="num"'),
                      fmt(q.default, 10), q.unit or "—", q.range_text(), q.doc or "—"])
        classes.append("changed" if changed else "")
    sections = [[s.name, s.mode, s.event, ", ".join(s.coords),
                 ", ".join(f"{f.name} = {fmt(rm.fixed.get(f.name) if rm and rm.section is s else f.default, 10)}"
                           f"{' ' + f.unit if f.unit else ''}" for f in s.fixed) or "—",
                 (s.doc or "").strip() or "—"] for s in model.sections]
    # the first sentence: a full stop after a word, before a capital, outside parentheses ("(J. Biomech. 1998)")
    first, rest = doc.split("\n\n", 1) if "\n\n" in doc else (doc, "")
    for stop in re.finditer(r"(?<=[a-z0-9)]{3})\.\s+(?=[A-Z])", doc):
        head = doc[:stop.start()]
        if len(head) < len(first) and head.count("(") == head.count(")"):
            first, rest = head, doc[stop.end():]
            break
    body = ""
    if doc:   # the first sentence, the rest (often long: equations, readings of the paper) folded
        body = (f"<p>{esc(first if first.endswith('.') or not rest else first + '.')}</p>" + (f"<details><summary>the model's description"
                f"</summary>{_description_html(rest)}</details>" if rest else ""))
    body += "<h3>Modes</h3>" + table(["mode", "states", "events"], modes)
    body += "<h3>Parameters</h3>" + table(["name", "value", "default", "unit", "allowed", "where the default comes from"],
                                          prows, row_classes=classes, numeric=(2,))
    if sections:
        body += "<h3>Poincaré sections</h3>" + table(
            ["section", "mode", "event", "coordinates", "constants", ""], sections)
    return section(f"Model {model.name}", body, "summary")


# ------------------------------------------------------------------ gait and stability
def _eigen_figure(eigenvalues, title: str) -> str:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(3.8, 3.8))
    t = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(np.cos(t), np.sin(t), color="#888", lw=1.0, label="unit circle")
    ev = np.asarray(eigenvalues, complex)
    ax.plot(ev.real, ev.imag, "x", color="#c33", ms=9, mew=2, label="eigenvalues")
    r = max(1.15, float(np.max(np.abs(ev))) * 1.1 if ev.size else 1.15)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axhline(0, color="#ddd", lw=0.6, zorder=0)
    ax.axvline(0, color="#ddd", lw=0.6, zorder=0)
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return f'<div class="figure" data-figure="eigenvalues">{svg_of_figure(fig)}</div>'


def cobweb_start(rm, fp_z, jacobian, returns: int):
    """Where a cobweb of a fixed point starts so that what it shows is the
    gait's own behaviour near z*: z* + delta v, v the (real part of the)
    eigenvector of DR of largest |lambda| (the slowest to decay, so the last
    to show on a cobweb), max-norm 1, and delta the largest of a halving
    sequence from 5 % of |z*| for which all ``returns`` returns stay defined
    (a gait's basin can be small: the simplest walker falls from 2 % off).

    Returns (iterates, delta, eigenvalue) or None when no start as close as
    1e-6 |z*| keeps every return defined."""
    eigenvalues, vectors = np.linalg.eig(np.asarray(jacobian, float))
    k = int(np.argmax(np.abs(eigenvalues)))
    v = np.real(vectors[:, k])
    if not np.any(v):   # a complex pair's vector with no real part: its imaginary part spans the same plane
        v = np.imag(vectors[:, k])
    v = v / np.max(np.abs(v))
    if abs(v[0]) > 0 and v[0] < 0:   # first coordinate above z*: the cobweb starts to the right
        v = -v
    scale = max(float(np.max(np.abs(fp_z))), 0.05)
    delta = 0.05 * scale
    while delta >= 1e-6 * scale:
        try:
            it = rm.iterate(np.asarray(fp_z, float) + delta * v, returns)
        except ModelError:
            it = None
        if it is not None and it.completed == returns:
            return it, delta, complex(eigenvalues[k])
        delta /= 2.0
    return None


def _cobweb(rm, fp_z, jacobian, returns: int) -> tuple[str, str, dict]:
    """The cobweb figure (inline SVG), what it shows in words, and its numbers
    (start offset, distances of the first and last iterate from z*)."""
    found = cobweb_start(rm, fp_z, jacobian, returns)
    if found is None:
        return "", (f"No start near the fixed point (down to 1e-6 of |z*| along the slowest eigenvector) "
                    f"kept {returns} returns defined, so there is no cobweb."), {}
    it, delta, lam = found
    distance = np.max(np.abs(it.z - np.asarray(fp_z, float)), axis=1)
    numbers = {"delta": delta, "eigenvalue": lam, "first_distance": float(distance[0]),
               "last_distance": float(distance[-1]), "returns": it.completed}
    start_words = (f"It starts at z* + {fmt(delta, 3)} v, v the eigenvector of the eigenvalue of largest modulus "
                   f"λ = {fmt(lam.real if lam.imag == 0 else lam, 6)} (|λ| = {fmt(abs(lam), 6)}), the largest offset of a halving sequence "
                   f"from 5 % of |z*| for which all {returns} returns stay defined; the distance to z* goes "
                   f"from {fmt(distance[0], 3)} to {fmt(distance[-1], 3)} "
                   + ("(the iterates converge)." if distance[-1] < distance[0] else "(the iterates move away)."))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.6, 4.4))
    coord = rm.coords[0]
    if rm.dim == 1:
        plot_iterates(it, rm.coords, ax=ax, fixed_point=fp_z, rmap=rm)
        words = (f"The return map R({coord}) (black) over the range of the iterates, the identity (grey) and "
                 f"{it.completed} returns from {coord} = {fmt(it.z[0, 0], 8)}. " + start_words)
    else:
        z = it.z[:, 0]
        lo, hi = float(np.nanmin(z)), float(np.nanmax(z))
        pad = 0.15 * (hi - lo + 1e-9 * max(1.0, abs(hi)))
        grid = np.linspace(lo - pad, hi + pad, 120)
        Z = np.tile(np.asarray(fp_z, float), (grid.size, 1))
        Z[:, 0] = grid
        images, _, statuses = rm.batch(Z)
        curve = np.where(statuses == st.SECTION, images[:, 0], np.nan)
        ax.plot([grid[0], grid[-1]], [grid[0], grid[-1]], color="#999", lw=0.8, label="identity")
        ax.plot(grid, curve, color="k", lw=1.2, label=f"R({coord}), others at z*")
        xs, ys = [z[0]], [z[0]]
        for k in range(len(z) - 1):
            xs += [z[k], z[k + 1]]
            ys += [z[k + 1], z[k + 1]]
        ax.plot(xs, ys, color="#36c", lw=1, label="iterates")
        ax.plot(z[:-1], z[1:], "o", ms=3, color="#36c")
        ax.plot(fp_z[0], fp_z[0], "*", color="#c33", ms=10)
        # the iterates' square: the curve can run far off it (the walker's falls to 0), hiding the cobweb
        ax.set_xlim(grid[0], grid[-1])
        ax.set_ylim(grid[0], grid[-1])
        ax.set_xlabel(f"{coord}$_k$")
        ax.set_ylabel(f"{coord}$_{{k+1}}$")
        ax.legend(fontsize=7, loc="best")
        ax.set_title(f"{it.completed} returns", fontsize=9)
        others = ", ".join(rm.coords[1:])
        words = (f"The section has {rm.dim} coordinates: the curve is the map of {coord} with the others "
                 f"({others}) held on the fixed point; the cobweb follows the first coordinate of "
                 f"{it.completed} true returns from a start off the fixed point, whose other "
                 "coordinates move too, so its steps need not land on the curve. " + start_words)
    from matplotlib.ticker import MaxNLocator  # matplotlib (~0.3 s at import) only when a figure is drawn

    for axis in (ax.xaxis, ax.yaxis):   # a narrow range's ticks (0.1950 ... 0.2100) ran into each other
        axis.set_major_locator(MaxNLocator(4))
    fig.tight_layout()
    return f'<div class="figure" data-figure="cobweb">{svg_of_figure(fig)}</div>', words, numbers


# ------------------------------------------------------------------ timeline
def timeline_svg(traj, width: int = 1000, unit: str = "") -> str:
    """The mode timeline: a band per visit of a mode, then one lane per
    event name with a tick at each event (thinned to one in k where they
    would stand closer than 4 px, the lane's label says so), and a time
    axis with round ticks in ``unit``; hover or click a band or tick for
    its numbers."""
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    span = (t1 - t0) or 1.0
    # lanes in natural order (touchdown-2 before touchdown-10), so a leg's events sit next to each other
    names = sorted(dict.fromkeys(e.name for e in traj.events),
                   key=lambda n: [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", n)])
    counts = {name: sum(e.name == name for e in traj.events) for name in names}
    left = 12 + (max((len(n) for n in names), default=0) * 7 + 12 if names else 0)
    right, top, band, lane = 16, 22, 24, 16
    inner = width - left - right
    height = top + band + 8 + lane * len(names) + 34

    def x(t):
        return left + inner * (t - t0) / span

    parts = []
    visits = []
    start = 0
    for i in range(1, len(traj.t) + 1):
        if i == len(traj.t) or traj.mode[i] != traj.mode[start]:
            visits.append((int(traj.mode[start]), float(traj.t[start]), float(traj.t[i - 1])))
            start = i
    merged = []
    for m, a, b in visits:   # samples at an event appear in both modes: join touching visits of one mode
        if merged and merged[-1][0] == m and a <= merged[-1][2]:
            merged[-1] = (m, merged[-1][1], b)
        else:
            merged.append((m, a, b))
    for m, a, b in merged:
        name = traj.mode_names[m]
        info = f"mode {name}\nfrom t = {a:.6g}\nto   t = {b:.6g}\nlasting {b - a:.6g}" + (f" {unit}" if unit else "")
        parts.append(f'<rect class="lm-mode" x="{x(a):.2f}" y="{top}" width="{max(x(b) - x(a), 0.5):.2f}" '
                     f'height="{band}" fill="{MODE_COLOURS[m % len(MODE_COLOURS)]}" data-info="{esc(info)}"/>')
    for k, name in enumerate(names):
        y0 = top + band + 8 + k * lane
        events = [e for e in traj.events if e.name == name]
        step = max(1, math.ceil(len(events) * 4.0 / inner))
        parts.append(f'<text x="{left - 6}" y="{y0 + lane - 4}" font-size="11" text-anchor="end">{esc(name)}</text>')
        parts.append(f'<line x1="{left}" x2="{width - right}" y1="{y0 + lane / 2}" y2="{y0 + lane / 2}" '
                     f'stroke="#ddd"/>')
        for e in events[::step]:
            info = f"event {e.name} at t = {e.t:.9g}" + (f" {unit}" if unit else "") + \
                f"\n{e.from_mode} -> {e.to_mode or '(end)'}"
            if step > 1:
                info += f"\none in {step} of the {len(events)} {name} events drawn"
            parts.append(f'<line class="lm-event" x1="{x(e.t):.2f}" x2="{x(e.t):.2f}" y1="{y0 + 1}" '
                         f'y2="{y0 + lane - 1}" stroke="#222" stroke-width="1.5" data-info="{esc(info)}"/>')
    lx = left
    for m, name in enumerate(traj.mode_names):
        if not any(v[0] == m for v in merged):
            continue
        parts.append(f'<rect x="{lx}" y="4" width="10" height="10" fill="{MODE_COLOURS[m % len(MODE_COLOURS)]}"/>'
                     f'<text x="{lx + 14}" y="13" font-size="11">{esc(name)}</text>')
        lx += 24 + 7 * len(name)
    thinned = [f"{n}: 1 in {math.ceil(c * 4.0 / inner)} of {c} drawn" for n, c in counts.items()
               if math.ceil(c * 4.0 / inner) > 1]
    if thinned:
        parts.append(f'<text x="{width - right}" y="13" font-size="11" text-anchor="end" fill="#555">'
                     f'{esc("; ".join(thinned))}</text>')
    axis_y = top + band + 8 + lane * len(names) + 4
    parts.append(f'<line x1="{left}" x2="{width - right}" y1="{axis_y}" y2="{axis_y}" stroke="#333"/>')
    for t in _ticks(t0, t1, 8):
        parts.append(f'<line x1="{x(t):.1f}" x2="{x(t):.1f}" y1="{axis_y}" y2="{axis_y + 4}" stroke="#333"/>'
                     f'<text x="{x(t):.1f}" y="{axis_y + 16}" font-size="11" text-anchor="middle">{t:g}</text>')
    parts.append(f'<text x="{left - 6}" y="{axis_y + 16}" font-size="11" text-anchor="end">'
                 f'{esc("t [" + unit + "]" if unit and unit != "time units" else "t")}</text>')
    return (f'<svg viewBox="0 0 {width} {height}" width="{width}" height="{height}" role="img" '
            f'aria-label="mode timeline">' + "".join(parts) + "</svg>")


def _timeline(traj, what: str) -> str:
    seq = traj.mode_sequence()
    body = (f'<div class="figure" data-figure="timeline" data-pin="pin-timeline">{timeline_svg(traj, unit=time_unit(traj.model))}</div>'
            f'<div class="lm-pinned" id="pin-timeline">click a mode or an event for its numbers</div>'
            f"<p class=\"note\">{esc(what)}: {len(traj.events)} events to t = {traj.t_final:.6g}, outcome "
            f"<b>{esc(traj.outcome.status)}</b> ({esc(traj.outcome.message)}); modes "
            f"{esc(' > '.join(seq[:14]))}{' ...' if len(seq) > 14 else ''}.</p>")
    return section("Mode timeline", body, "timeline")


def _animation(traj) -> str:
    try:
        frames = viz.frames(traj)   # the default speed plays the run in about four seconds
    except ModelError as exc:   # the model declares no drawing
        return section("Animation", f'<p class="note no-animation">No animation: {esc(str(exc))}</p>', "animation")
    body = viz.html_player(frames, element_id="lm-player-main")
    return section("Animation", f'<div data-figure="animation">{body}</div>', "animation")


# ------------------------------------------------------------------ the page
def model_report(model, params: dict | None = None, *, section_name: str | None = None, preset: str | None = None,
                 fixed: dict | None = None, returns: int = 12, crossings: int = 3, t_end: float | None = None,
                 animation: bool = True, progress: Callable[[str], None] | None = None,
                 strides: int | None = None, time: float | None = None, **solver) -> ModelReport:
    """Analyse ``model`` at ``params`` and build its report page.

    With a gait (the model's defaults have one, or parameters or a section
    are given): the fixed point from the model's default guess, its
    stability (finite-difference Jacobian), the cobweb of ``returns``
    returns, and ``crossings`` returns to the section from the fixed point
    for the timeline and the animation.  Without one
    (``Model.no_gait_reason``, or Newton does not converge) the page says
    why and shows a simulation of the defaults up to ``t_end`` (default 10
    time units).  ``progress``: called with the name of each step as it
    starts.  ``solver``: solver options of every run (``method``, ``rtol``,
    ``atol``, ``max_steps``, ``max_events``, ``max_step``).  ``strides`` and
    ``time`` are deprecated names of ``crossings`` and ``t_end``.

    Parameters
    ----------
    model : Model or str
        The model, or a registered model's name.
    params : dict, optional
        Parameter values by name.
    section_name : str, optional
        The section of the gait (default: the model's first).
    preset : str, optional
        One of the model's presets.
    fixed : dict, optional
        The section's constants by name.
    returns : int, optional
        The cobweb's returns.
    crossings : int, optional
        Returns from the fixed point for the timeline and animation.
    t_end : float, optional
        The length of the run shown when there is no gait.
    animation : bool, optional
        Include the animation (for a model with a drawing).
    progress : callable, optional
        Called with each step's name as it starts.
    strides, time : optional
        Deprecated names of ``crossings`` and ``t_end``.
    **solver
        Solver settings of every run (``method``, ``rtol``, ...).

    Returns
    -------
    ModelReport
        The numbers and the page (``.html``).
    """
    crossings = deprecated_keyword("model_report", "strides", strides, "crossings", crossings, 3)
    t_end = deprecated_keyword("model_report", "time", time, "t_end", t_end, None)
    step = progress or (lambda name: None)
    m = get_model(model)
    returns = check_integer("returns", returns, 1, 10_000)
    crossings = check_integer("crossings", crossings, 1, 1_000)
    params = dict(params or {})
    p = m.params_dict(m.param_vector(params, preset))
    rep = ModelReport(m, p, section_name)
    parts = []
    no_gait = m.no_gait_reason if not (params or preset or section_name or fixed) else None
    rm = None
    if m.sections and no_gait is None:
        rm = ReturnMap(m, section_name, params, fixed, preset=preset, **solver)
        rep.section = rm.section.name
    parts.append(_summary(m, p, rm))
    traj = None
    if rm is not None:
        step("fixed point")
        fp = find_fixed_point(rm, rm.default_guess())
        rep.converged, rep.message = fp.converged, fp.message
        st = None
        if fp.converged:
            step("stability")
            try:
                st = stability(rm, fp.z)
            except ReturnMapError as exc:
                # a degenerate fixed point: the map is undefined beside it
                # (a grazing touchdown, a fall one perturbation away)
                rep.fixed_point = fp.as_dict()
                rep.verdict, rep.period = "degenerate", float(fp.period)
                rep.message = f"the return map is undefined next to the fixed point ({exc})"
                rows = [[c, Markup(fmt(v, 12), ' class="num"')] for c, v in zip(rm.coords, fp.z)]
                parts.append(section(
                    "The gait's fixed point",
                    f"<p class=\"no-gait\">Newton converged to a degenerate fixed point on section "
                    f"<b>{esc(rm.section.name)}</b>: its stability cannot be computed, because "
                    f"{esc(rep.message)}. The simulation of the defaults follows.</p>"
                    + table(["coordinate", "fixed point z*"], rows), "gait"))
        if st is not None:
            rep.fixed_point = fp.as_dict()
            rep.eigenvalues = [complex(e) for e in st.eigenvalues]
            rep.verdict, rep.period = st.verdict, float(fp.period)
            rep.characteristic_time = float(st.characteristic_time)
            time_unit_name = time_unit(m)
            rows = [[c, Markup(fmt(v, 12), ' class="num"')] for c, v in zip(rm.coords, fp.z)]
            fixed_text = ", ".join(f"{k} = {fmt(v, 10)}" for k, v in rm.fixed.items())
            body = (f"<p>Section <b>{esc(rm.section.name)}</b>"
                    + (f" at {esc(fixed_text)}" if fixed_text else "")
                    + f": Newton {esc(fp.message)} in {fp.iterations} iterations from the model's default guess"
                    + (f" (its start run for {rm.section.warm_up} crossings of the section)"
                       if rm.section.warm_up else "")
                    + f", residual {fmt(fp.residual, 3)}; return time (period) "
                    f"<span class=\"num\">{fmt(fp.period, 10)}</span>.</p>"
                    + table(["coordinate", "fixed point z*"], rows))
            parts.append(section("The gait's fixed point", body, "gait"))
            erows = [[Markup(fmt(complex(e), 10), ' class="num"'), Markup(fmt(abs(e), 10), ' class="num"'),
                      Markup(fmt(math.atan2(e.imag, e.real), 6), ' class="num"')] for e in st.eigenvalues]
            body = (_eigen_figure(st.eigenvalues, f"{m.name}: eigenvalues of DR at z*")
                    + '<div class="figure">'
                    + table(["eigenvalue λ", "|λ|", "arg λ [rad]"], erows)
                    + f"<p>Verdict: <span class=\"verdict\" data-verdict=\"{esc(st.verdict)}\">{esc(st.verdict)}"
                    f"</span> (max |λ| = {fmt(st.max_modulus, 10)}; neutral within {st.tol:g} of 1); "
                    f"|det DR| = {fmt(st.abs_det, 10)}.</p>"
                    f"<p>Characteristic time: <span class=\"num\">{esc(st.characteristic_time_text(time_unit_name))}</span>.</p>"
                    f"<p class=\"note\">Jacobian by central differences (error estimate {fmt(st.jacobian_error, 2)}).</p>"
                    "</div>")
            parts.append(section("Stability", body, "stability"))
            step("cobweb")
            fig, words, rep.cobweb = _cobweb(rm, fp.z, st.jacobian, returns)
            parts.append(section("Return-map cobweb", fig + f'<p class="note">{esc(words)}</p>', "cobweb"))
            mode, x0 = rm.lift(fp.z)
            step("simulation")
            traj = simulate(m, x0, mode, rm.params, section=rm.section.name, crossings=crossings, **solver)
            what = f"{crossings} returns to section {rm.section.name} from the fixed point"
        elif not fp.converged:
            parts.append(section("The gait's fixed point",
                                 f"<p>No fixed point found from the model's default guess: {esc(fp.message)}. "
                                 "The simulation of the defaults follows.</p>", "gait"))
    else:
        reason = no_gait or "the model declares no Poincaré section"
        parts.append(section("No gait at the defaults",
                             f"<p class=\"no-gait\">{esc(m.name)} has no default gait: {esc(reason)}. "
                             "The page shows the simulation of its defaults instead.</p>", "gait"))
    if traj is None:
        step("simulation")
        traj = simulate(m, None, None, params, preset=preset, t_end=t_end if t_end is not None else 10.0, **solver)
        what = f"the simulation of the defaults (start mode {traj.mode_names[int(traj.mode[0])]})"
    rep.outcome = traj.outcome.status
    parts.append(_timeline(traj, what))
    if animation:
        step("animation")
        parts.append(_animation(traj))
    subtitle = (f"section {rep.section}: {rep.verdict}" if rep.verdict else
                "no gait: simulation of the defaults" if not rep.converged else "")
    rep.html = page(f"locomotor report: {m.name}", subtitle, parts, "model")
    return rep
