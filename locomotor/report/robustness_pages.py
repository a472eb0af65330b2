"""Pages of a basin of attraction and of a viability kernel
(``locomotor basin --html``, ``locomotor viability --html``): the map
coloured by outcome, each cell's numbers on hover or click, the fixed point
marked, the grid and the settings stated.

A picture is a claim: the legend lists only the outcomes the grid has,
each with its count, and a grid where nothing converges (all undecided,
all failing, or no viable state) says so in words above its map.
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np

from ..analysis.returnmap import outcome_of_return
from ..analysis.robustness import (
    BASIN_ALGORITHM, BASIN_LABELS, CONVERGES, FAILS, FAILS_AT_ONCE, LEAVES_GRID, NOT_ON_SECTION, OTHER_ORBIT, UNDECIDED,
    VIABILITY_ALGORITHM,
)
from .analysis_pages import ColourScale, _Axes, _edges
from .page import esc, fmt, page, section, table

__all__ = ["basin_report", "viability_report"]

# the colours of plots.plot_basin, so the page and the PNG read alike
BASIN_COLOURS = {CONVERGES: "#2c7fb8", OTHER_ORBIT: "#fdae61", FAILS: "#bdbdbd", UNDECIDED: "#f7f7f7"}
VIABLE, LEADS_OUT = 0, 1
VIABILITY_CELLS = {VIABLE: ("viable: leads into the kernel", "#2c7fb8"),
                   LEADS_OUT: ("leads to a state outside the kernel", "#fdae61"),
                   FAILS_AT_ONCE: ("fails at once", "#bdbdbd"),
                   LEAVES_GRID: ("leaves the grid", "#9e6ab8")}
OUTSIDE_KERNEL = "#d8d8d8"


def _swatch(colour: str) -> str:
    return (f'<span style="display:inline-block;width:12px;height:12px;background:{colour};border:1px solid #999;'
            'vertical-align:middle"></span>')


def _legend(entries) -> str:
    """``entries``: (key, words, colour, count); only those with a count > 0."""
    return "<p>" + " ".join(f'<span class="lm-legend" data-label="{esc(str(key))}" data-count="{count}">'
                            f"{_swatch(colour)} {esc(words)} ({count})</span>"
                            for key, words, colour, count in entries if count) + "</p>"


def _map(xs, ys, colour_of, info_of, xlabel: str, ylabel: str | None, figure: str, label: str,
         extra=lambda ax: "", scale: ColourScale | None = None) -> str:
    """A grid of cells (ys None: one row), each filled by ``colour_of(i, j)``
    and carrying ``info_of(i, j)``; ``extra(ax)`` draws on top (a marker)."""
    xe = _edges(xs)
    ye = _edges(ys) if ys is not None else np.array([0.0, 1.0])
    ax = _Axes((xe[0], xe[-1]), (ye[0], ye[-1]), height=440 if ys is not None else 170,
               width=820 if scale is not None else 720, right=120 if scale is not None else 20)
    cells = []
    for i in range(len(ye) - 1):
        for j in range(len(xs)):
            x0, x1 = ax.x(xe[j]), ax.x(xe[j + 1])
            y0, y1 = ax.y(ye[i + 1]), ax.y(ye[i])
            cells.append(f'<rect class="lm-cell" x="{x0:.2f}" y="{y0:.2f}" width="{x1 - x0 + 0.3:.2f}" '
                         f'height="{y1 - y0 + 0.3:.2f}" fill="{colour_of(i, j)}" data-info="{esc(info_of(i, j))}"/>')
    bar = "" if scale is None else scale.bar(ax.box[1], ax.box[3], ax.box[2] + 16)
    svg = ax.svg("".join(cells) + ax.frame(xlabel, ylabel or "") + extra(ax) + bar, label)
    pin = f"pin-{figure}"
    return (f'<div class="figure" data-figure="{figure}" data-pin="{pin}">{svg}</div>'
            f'<div class="lm-pinned" id="{pin}">click a cell for its numbers</div>')


def _star(cx: float, cy: float, r: float = 9.0) -> str:
    pts = []
    for k in range(10):
        rr = r if k % 2 == 0 else 0.42 * r
        a = math.pi / 2 + k * math.pi / 5
        pts.append(f"{cx + rr * math.cos(a):.2f},{cy - rr * math.sin(a):.2f}")
    return " ".join(pts)


def _map_settings(rmap, rows: list, action: str | None = None) -> list:
    """The map's own settings as table rows: model, section, constants,
    parameters (those off their defaults), solver, t_max."""
    defaults = {q.name: q.default for q in rmap.model.params}
    changed = {k: v for k, v in rmap.params.items() if v != defaults.get(k) and k != action}
    opts = rmap.opts
    return [["model", rmap.model.name],
            ["section", f"{rmap.section.name} ({rmap.section.mode}.{rmap.section.event})"],
            ["section constants", ", ".join(f"{k} = {fmt(v, 10)}" for k, v in rmap.fixed.items()) or "—"],
            ["parameters", ", ".join(f"{k} = {fmt(v, 10)}" if k != action else f"{k}: the action (below)"
                                     for k, v in rmap.params.items())
             + (f" (off the defaults: {', '.join(changed)})" if changed else " (the model's defaults)")],
            *rows,
            ["solver", f"{opts.method}, rtol {opts.rtol:g}, atol {opts.atol:g}; at most {rmap.t_max:g} "
                       "time units per return"]]


def _axes_rows(coords, axes) -> list:
    return [[f"grid: {c}", f"{len(ax)} values from {fmt(float(ax[0]), 8)} to {fmt(float(ax[-1]), 8)}"]
            for c, ax in zip(coords, axes)]


def _stored_row(result, algorithm: int) -> list:
    if result.store is None:
        return ["computed", f"in memory, {result.points_computed} points (no store)"]
    return ["store", f"{result.store} (algorithm version {algorithm}; "
                     f"{result.points_computed} points computed by the run that wrote this page)"]


# ------------------------------------------------------------------ basins
def _basin_words(b, rm) -> str:
    """What a point's iterates did, in words, from the stored numbers alone
    (BasinResult.outcome names a failure's event by running the point again;
    a page of many cells reads the engine's status instead)."""
    def at(index):
        k, r = int(b.label[index]), int(b.returns[index])
        if k == CONVERGES:
            return f"converges to the gait in {r} returns"
        if k == OTHER_ORBIT:
            return f"settles on another orbit of period {int(b.period[index])} after {r} returns"
        if k == FAILS and int(b.status[index]) == NOT_ON_SECTION:
            return "fails: not a point of the section (its check refuses it)"
        if k == FAILS:
            return f"fails at return {r}: {outcome_of_return(rm.model, int(b.status[index])).message}"
        return f"undecided after {b.max_returns} returns"
    return at


def _failure_kinds(b, rm) -> Counter:
    fails = b.label == FAILS
    kinds = Counter()
    for status, n in zip(*np.unique(b.status[fails], return_counts=True)):
        name = ("not on the section" if int(status) == NOT_ON_SECTION
                else outcome_of_return(rm.model, int(status)).status.replace("_", " "))
        kinds[name] += int(n)
    return kinds


def basin_summary(b) -> str:
    """The basin in one paragraph, saying outright when nothing converges."""
    counts = b.counts()
    n = b.label.size
    if counts["undecided"] == n:
        return (f"Every one of the {n} grid points is undecided: none converged, failed or closed another orbit "
                f"within {b.max_returns} return{'s' if b.max_returns != 1 else ''}. This grid says nothing about the basin yet; more returns "
                "(--returns) decide more points.")
    if counts["fails"] == n:
        return (f"Every one of the {n} grid points fails: no point of this grid converges to the gait, "
                "and none survives to be undecided.")
    if counts["converges"] == 0:
        return ("No point of this grid converges to the gait: "
                + ", ".join(f"{v} {k}" for k, v in counts.items() if v) + ".")
    dist = b.boundary_distance
    return (f"{counts['converges']} of {n} grid points ({fmt(100 * b.fraction, 4)} %) converge to the gait; "
            f"the basin's area on this grid is {fmt(b.area, 6)}; the nearest grid point that does not converge is "
            + (f"{fmt(dist, 6)} from the fixed point." if math.isfinite(dist) else "none: every point converges."))


def basin_report(b) -> str:
    """The page of a :class:`~locomotor.analysis.robustness.BasinResult`.

    Parameters
    ----------
    b : BasinResult
        A basin (:func:`locomotor.basin`), with its return map.

    Returns
    -------
    str
        A standalone HTML page: the summary and outcome counts, the grid and settings, and for one or two
        coordinates the map of every point's outcome (the fixed point starred) and of the returns to converge.
    """
    rm = b.rmap
    counts = b.counts()
    words = _basin_words(b, rm)
    zstar = b.fixed_point
    coords = b.coords
    kinds = _failure_kinds(b, rm)
    settings = _map_settings(rm, [
        ["fixed point", ", ".join(f"{c} = {fmt(float(v), 10)}" for c, v in zip(coords, zstar))],
        *_axes_rows(coords, b.axes),
        ["returns per point", f"at most {b.max_returns}"],
        ["converged", f"within {b.tol:g} of the fixed point (max norm, relative to max(1, |z*|))"],
        ["other orbits", f"periods up to {b.max_period}, closing to {b.tol / 100:g}"],
        _stored_row(b, BASIN_ALGORITHM),
    ])
    parts = [section("Basin of attraction", f"<p class=\"lm-summary\">{esc(basin_summary(b))}</p>"
                     + table(["outcome", "points"], [[k, v] for k, v in counts.items() if v]
                             + [[f"fails: {k}", v] for k, v in sorted(kinds.items())], numeric=(1,)), "summary"),
             section("Grid and settings", table(["", ""], settings), "settings")]
    if len(coords) <= 2:
        xs = b.axes[0]
        ys = b.axes[1] if len(coords) == 2 else None
        label = b.label if ys is not None else b.label[:, None]

        def index(i, j):
            return (j, i) if ys is not None else (j,)

        def info(i, j):
            idx = index(i, j)
            lines = [f"{c} = {b.axes[k][idx[k]]:.8g}" for k, c in enumerate(coords)]
            return "\n".join(lines + [words(idx)])

        inside = all(ax[0] <= v <= ax[-1] for ax, v in zip(b.axes, zstar))

        def marker(ax):
            cx = ax.x(zstar[0])
            cy = ax.y(zstar[1]) if ys is not None else ax.y(0.5)
            text = "fixed point (the gait): " + ", ".join(f"{c} = {v:.10g}" for c, v in zip(coords, zstar))
            return (f'<polygon class="lm-fixed-point" points="{_star(cx, cy)}" fill="#111" stroke="#fff" '
                    f'stroke-width="1" data-info="{esc(text)}"/>') if inside else ""

        legend = _legend([(BASIN_LABELS[k], BASIN_LABELS[k], BASIN_COLOURS[k], counts[BASIN_LABELS[k]])
                          for k in BASIN_LABELS])
        where = ("the star marks the fixed point" if inside else
                 "the fixed point lies outside this grid, so it is not marked")
        body = _map(xs, ys, lambda i, j: BASIN_COLOURS[int(label[j, i])], info,
                    coords[0], coords[1] if ys is not None else None, "basin", "basin of attraction map", marker)
        parts.append(section("Outcome of every grid point", body + legend + f"<p class=\"note\">{esc(where)}; "
                             "hover or click a cell for its numbers.</p>", "basin"))
        if counts["converges"]:
            ret = b.returns if ys is not None else b.returns[:, None]
            conv = b.label == CONVERGES
            scale = ColourScale(b.returns[conv].astype(float), "returns to converge", False)

            def colour(i, j):
                return scale.colour(float(ret[j, i])) if label[j, i] == CONVERGES else OUTSIDE_KERNEL

            body = _map(xs, ys, colour, info, coords[0], coords[1] if ys is not None else None, "returns",
                        "returns to converge map", marker, scale)
            parts.append(section("Returns to converge", body + f"<p>Converging points take "
                                 f"{int(b.returns[conv].min())} to {int(b.returns[conv].max())} returns; grey: "
                                 "does not converge.</p>", "returns"))
    else:
        parts.append(section("Outcome of every grid point", f"<p>A basin over {len(coords)} coordinates is not "
                             "drawn: the counts above are its whole account.</p>", "basin"))
    subtitle = "; ".join(f"{v} {k}" for k, v in counts.items() if v) + f" of {b.label.size} grid points"
    return page(f"locomotor basin: {rm.model.name} on {rm.section.name}", subtitle, parts, "basin")


# ------------------------------------------------------------------ viability
def viability_summary(v) -> str:
    n, k = v.kernel.size, int(v.kernel.sum())
    if k == 0:
        return (f"The viability kernel is empty: from none of the {n} grid states does any sequence of "
                f"{v.action} values avoid failing (on this grid).")
    return (f"{k} of {n} grid states ({fmt(100 * v.fraction, 4)} %) are viable: from each, some sequence of "
            f"{v.action} values never fails; the largest share of viable actions at a state is "
            f"{fmt(float(v.measure.max()), 4)}.")


def viability_report(v) -> str:
    """The page of a :class:`~locomotor.analysis.robustness.ViabilityResult`.

    Parameters
    ----------
    v : ViabilityResult
        A viability kernel (:func:`locomotor.viability`), with its return map.

    Returns
    -------
    str
        A standalone HTML page: the summary and counts, the grid and settings, for one coordinate the map
        of every state under every action, and for one or two the kernel with each state's share of viable
        actions.
    """
    rm = v.rmap
    unit = f" [{v.action_unit}]" if v.action_unit else ""
    cell = np.where(v.next_index < 0, v.next_index, np.where(v.viable, VIABLE, LEADS_OUT))
    cell_counts = {c: int(np.sum(cell == c)) for c in VIABILITY_CELLS}
    settings = _map_settings(rm, [
        *_axes_rows(v.coords, v.axes),
        [f"action: {v.action}", f"{len(v.actions)} values from {fmt(float(v.actions[0]), 8)} to "
                                f"{fmt(float(v.actions[-1]), 8)}{unit}, chosen anew at every return"],
        ["images", "snapped to the nearest grid state; one beyond half a cell of the grid's ends leaves it"],
        ["kernel", f"after {v.sweeps} sweeps of backward iteration from the whole grid"],
        _stored_row(v, VIABILITY_ALGORITHM),
    ], action=v.action)
    rows = [["states in the kernel", int(v.kernel.sum())], ["states outside it", int((~v.kernel).sum())]]
    rows += [[f"state and action: {VIABILITY_CELLS[c][0]}", n] for c, n in cell_counts.items() if n]
    parts = [section("Viability kernel", f"<p class=\"lm-summary\">{esc(viability_summary(v))}</p>"
                     + table(["", "count"], rows, numeric=(1,)), "summary"),
             section("Grid and settings", table(["", ""], settings), "settings")]
    flat_axes = v.axes
    states = np.stack([m.ravel() for m in np.meshgrid(*flat_axes, indexing="ij")], axis=1)

    def state_lines(s):
        return [f"{c} = {states[s, k]:.8g}" for k, c in enumerate(v.coords)]

    kernel, measure = v.kernel.ravel(), v.measure.ravel()
    if len(v.coords) == 1:
        xs, acts = v.axes[0], v.actions

        def info(i, j):
            image = int(v.next_index[j, i])
            where = (VIABILITY_CELLS[image][0] if image < 0 else
                     f"image nearest {', '.join(state_lines(image))} ({'in' if kernel[image] else 'outside'} "
                     "the kernel)")
            return "\n".join(state_lines(j) + [f"{v.action} = {acts[i]:.8g}{unit}", where,
                                              "state in the kernel" if kernel[j] else "state outside the kernel"])

        body = _map(xs, acts, lambda i, j: VIABILITY_CELLS[int(cell[j, i])][1], info, v.coords[0],
                    f"{v.action}{unit}", "actions", "viable actions map")
        legend = _legend([(VIABILITY_CELLS[c][0], VIABILITY_CELLS[c][0], VIABILITY_CELLS[c][1], n)
                          for c, n in cell_counts.items()])
        parts.append(section("Every state under every action", body + legend, "actions"))
    if len(v.coords) <= 2:
        xs = v.axes[0]
        ys = v.axes[1] if len(v.coords) == 2 else None
        scale = ColourScale(np.array([0.0, 1.0]), "share of viable actions", False)

        def flat(i, j):
            return j * len(ys) + i if ys is not None else j

        def colour(i, j):
            s = flat(i, j)
            return scale.colour(float(measure[s])) if kernel[s] else OUTSIDE_KERNEL

        def info(i, j):
            s = flat(i, j)
            return "\n".join(state_lines(s) + ([f"in the kernel; share of viable actions {measure[s]:.4g}"]
                                               if kernel[s] else ["outside the kernel"]))

        body = _map(xs, ys, colour, info, v.coords[0], v.coords[1] if ys is not None else None, "kernel",
                    "viability kernel map", scale=scale)
        legend = _legend([("outside", "outside the kernel", OUTSIDE_KERNEL, int((~kernel).sum()))])
        parts.append(section("The kernel and each state's share of viable actions", body + legend, "kernel"))
    else:
        parts.append(section("The kernel", f"<p>A kernel over {len(v.coords)} coordinates is not drawn: the "
                             "counts above are its whole account.</p>", "kernel"))
    subtitle = f"{int(v.kernel.sum())} of {v.kernel.size} states viable under {v.action}"
    return page(f"locomotor viability: {rm.model.name} on {rm.section.name}", subtitle, parts, "viability")
