"""Pages of a sweep store (heat maps) and of continuation results
(the bifurcation diagram), drawn as SVG elements that carry their numbers
(``data-info``: hover shows them, click pins them under the figure)."""
from __future__ import annotations

import json
import math

import numpy as np

from ..model import ModelError
from ..models import get_model
from ..plots import LOG_CENTRED, TITLES, bifurcation_diagram, time_unit
from ..sweep import messages, open_sweep
from ..sweep.store import SweepPlane
from .page import Markup, esc, fmt, page, section, table

__all__ = ["sweep_report", "continuation_report"]

VERDICT_NAMES = {0: "stable", 1: "unstable", 2: "neutral", -1: "no fixed point"}
VERDICT_COLOURS = {0: "#4c9a5b", 1: "#d0603f", 2: "#e8c547", -1: "#9a9a9a"}
# viridis at 9 stops, interpolated linearly
_VIRIDIS = ((68, 1, 84), (71, 44, 122), (59, 81, 139), (44, 113, 142), (33, 144, 141), (39, 173, 129),
            (92, 200, 99), (170, 220, 50), (253, 231, 37))


def _interpolated(stops, u: float) -> str:
    """The colour at ``u`` in [0, 1] (clipped) of a scale given by evenly spaced RGB ``stops``."""
    u = min(1.0, max(0.0, u)) * (len(stops) - 1)
    i = min(int(u), len(stops) - 2)
    f = u - i
    c = [round(a + (b - a) * f) for a, b in zip(stops[i], stops[i + 1])]
    return "#%02x%02x%02x" % tuple(c)


def _viridis(u: float) -> str:
    return _interpolated(_VIRIDIS, u)


# a diverging scale (ColorBrewer RdBu, reversed) at 7 stops: blue below the centre, white at it, red above
_DIVERGING = ((33, 102, 172), (103, 169, 207), (209, 229, 240), (247, 247, 247), (253, 219, 199), (239, 138, 98),
              (178, 24, 43))


def _diverging(u: float) -> str:
    return _interpolated(_DIVERGING, u)


class ColourScale:
    """Value -> colour of a heat map and the colour bar that explains it:
    ``log_centred`` (a log scale symmetric about 1, white at 1, blue below,
    red above) or linear viridis from ``lo`` to ``hi``."""

    def __init__(self, finite: np.ndarray, label: str, log_centred: bool):
        self.label, self.log_centred = label, log_centred
        if log_centred:
            positive = finite[finite > 0]
            decades = float(np.max(np.abs(np.log10(positive)))) if positive.size else 1.0
            self.decades = max(decades, 0.1)
            self.lo, self.hi = 10.0 ** -self.decades, 10.0 ** self.decades
        else:
            self.lo, self.hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)

    def unit_interval(self, v: float) -> float:
        if self.log_centred:
            return 0.5 + 0.5 * math.log10(max(v, 1e-300)) / self.decades
        return (v - self.lo) / ((self.hi - self.lo) or 1.0)

    def colour(self, v: float) -> str:
        u = self.unit_interval(v)
        return _diverging(u) if self.log_centred else _viridis(u)

    def ticks(self) -> list[float]:
        if self.log_centred:
            whole = int(math.floor(self.decades))
            step = max(1, math.ceil(2 * whole / 6)) if whole else 1
            if whole == 0:
                return [self.lo, 1.0, self.hi]
            decades = sorted({k for k in range(0, whole + 1, step)} | {-k for k in range(0, whole + 1, step)})
            return [10.0 ** k for k in decades]
        return _ticks(self.lo, self.hi)

    def bar(self, top: float, bottom: float, x: float) -> str:
        """The colour bar as SVG: a strip from ``top`` to ``bottom`` at ``x``, ticks and the label."""
        n = 48
        h = (bottom - top) / n
        out = []
        for k in range(n):
            u = (k + 0.5) / n
            colour = _diverging(u) if self.log_centred else _viridis(u)
            out.append(f'<rect x="{x}" y="{bottom - (k + 1) * h:.2f}" width="14" height="{h + 0.3:.2f}" '
                       f'fill="{colour}"/>')
        out.append(f'<rect class="lm-colour-bar" x="{x}" y="{top}" width="14" height="{bottom - top}" fill="none" '
                   f'stroke="#333"/>')
        for t in self.ticks():
            y = bottom - (bottom - top) * self.unit_interval(t)
            out.append(f'<line x1="{x + 14}" x2="{x + 18}" y1="{y:.1f}" y2="{y:.1f}" stroke="#333"/>'
                       f'<text x="{x + 21}" y="{y + 4:.1f}" font-size="11">{fmt(t, 3)}</text>')
        mid = (top + bottom) / 2
        if 6.8 * len(self.label) <= bottom - top + 30:
            out.append(f'<text x="{x + 76}" y="{mid:.1f}" font-size="12" text-anchor="middle" '
                       f'transform="rotate(-90 {x + 76} {mid:.1f})">{esc(self.label)}</text>')
        else:   # a short bar (a 1-D sweep's band): the label above it, running left over the empty margin
            out.append(f'<text x="{x + 100}" y="{top - 6}" font-size="12" text-anchor="end">{esc(self.label)}</text>')
        return "".join(out)


def _ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    from matplotlib.ticker import MaxNLocator  # matplotlib (~0.3 s at import) only when a figure is drawn

    if not (math.isfinite(lo) and math.isfinite(hi)) or lo == hi:
        return [lo]
    return [t for t in MaxNLocator(n).tick_values(lo, hi) if lo - 1e-12 * abs(hi - lo) <= t <= hi + 1e-12 * abs(hi - lo)]


class _Axes:
    """Linear data-to-pixel maps and the axes' SVG (frame, ticks, labels)."""

    def __init__(self, xlim, ylim, width=720, height=440, left=70, right=20, top=20, bottom=50):
        self.xlim, self.ylim = xlim, ylim
        self.width, self.height = width, height
        self.box = (left, top, width - right, height - bottom)

    def x(self, v):
        a, _, b, _ = self.box
        lo, hi = self.xlim
        return a + (b - a) * (v - lo) / ((hi - lo) or 1.0)

    def y(self, v):
        _, a, _, b = self.box
        lo, hi = self.ylim
        return b - (b - a) * (v - lo) / ((hi - lo) or 1.0)

    def frame(self, xlabel: str, ylabel: str) -> str:
        l, t, r, b = self.box
        out = [f'<rect x="{l}" y="{t}" width="{r - l}" height="{b - t}" fill="none" stroke="#333"/>']
        for v in _ticks(*self.xlim):
            x = self.x(v)
            out.append(f'<line x1="{x:.1f}" x2="{x:.1f}" y1="{b}" y2="{b + 5}" stroke="#333"/>'
                       f'<text x="{x:.1f}" y="{b + 18}" font-size="11" text-anchor="middle">{v:.6g}</text>')
        for v in (_ticks(*self.ylim) if ylabel else ()):   # a 1-D sweep's band has no vertical scale
            y = self.y(v)
            out.append(f'<line x1="{l - 5}" x2="{l}" y1="{y:.1f}" y2="{y:.1f}" stroke="#333"/>'
                       f'<text x="{l - 8}" y="{y + 4:.1f}" font-size="11" text-anchor="end">{v:.6g}</text>')
        out.append(f'<text x="{(l + r) / 2}" y="{self.height - 10}" font-size="12" text-anchor="middle">'
                   f"{esc(xlabel)}</text>")
        out.append(f'<text x="14" y="{(t + b) / 2}" font-size="12" text-anchor="middle" '
                   f'transform="rotate(-90 14 {(t + b) / 2})">{esc(ylabel)}</text>')
        return "".join(out)

    def svg(self, body: str, label: str) -> str:
        return (f'<svg viewBox="0 0 {self.width} {self.height}" width="{self.width}" height="{self.height}" '
                f'role="img" aria-label="{esc(label)}">{body}</svg>')


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around grid values (half way between neighbours)."""
    v = np.asarray(v, float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


# ------------------------------------------------------------------ sweeps
def sweep_report(store, *, x: str | None = None, y: str | None = None, select: dict | None = None) -> str:
    """The page of a sweep store (complete or not): heat maps of the
    verdict and of max |lambda| over two swept dims (others at ``select``,
    default their first value), each cell's numbers on hover or click.

    Parameters
    ----------
    store : str, os.PathLike or xarray.Dataset
        A sweep store or its dataset.
    x, y : str, optional
        The swept dims of the maps (default: the last two).
    select : dict, optional
        Values of the other swept dims.

    Returns
    -------
    str
        A standalone HTML page.
    """
    ds = store if hasattr(store, "data_vars") else open_sweep(store)
    plane = SweepPlane(ds, x, y, select)
    x, y, grid, units, fixed_dims = plane.x, plane.y, plane.grid, plane.units, plane.fixed
    sub = ds.isel(plane.index) if plane.index else ds
    order = plane.order
    done = sub["done"].transpose(*order).values.astype(bool)
    if y is None:
        done = done[None, :]
    names = list(ds.attrs.get("coordinate_names", []))

    def field(name, *extra):
        if name not in sub.data_vars:
            return None
        da = sub[name]
        da = da.transpose(*order, *[d for d in da.dims if d not in order])
        v = da.values
        return v[None, ...] if y is None else v

    verdict = field("verdict")
    maxmod = field("max_modulus")
    fixed_point = field("fixed_point")
    eig = field("eigenvalues")
    try:
        msg = messages(sub)
        msg = np.asarray(msg).transpose([list(sub["done"].dims).index(d) for d in order])
        msg = msg[None, :] if y is None else msg
    except KeyError:   # a simulate job has no fixed-point outcome
        msg = None
    # every other variable of one value per point: numbers (metrics, sim_time...) and coded outcomes
    skip = {"done", "warm_start", "verdict", "outcome", "map_status", "max_modulus", "fixed_point", "eigenvalues",
            "jacobian"}
    scalars = {name: field(name) for name, da in sub.data_vars.items()
               if name not in skip and set(da.dims) <= set(order)}
    coded = {name: dict(zip(sub[name].attrs["flag_values"], sub[name].attrs["flag_meanings"].split()))
             for name in scalars if "flag_values" in sub[name].attrs}
    xs = ds[x].values
    ys = ds[y].values if y is not None else np.array([0.0])

    def info(i, j):
        lines = [f"{x} = {xs[j]:.8g}" + (f" {units[x]}" if units[x] else "")]
        if y is not None:
            lines.append(f"{y} = {ys[i]:.8g}" + (f" {units[y]}" if units[y] else ""))
        if not done[i, j]:
            return "\n".join(lines + ["not computed yet"])
        solved = verdict is None or int(verdict[i, j]) >= 0   # else Newton's last iterate is no fixed point
        if verdict is not None:
            lines.append(f"verdict: {VERDICT_NAMES.get(int(verdict[i, j]), int(verdict[i, j]))}")
        if solved and maxmod is not None and np.isfinite(maxmod[i, j]):
            lines.append(f"max |lambda| = {maxmod[i, j]:.8g}")
        if solved and fixed_point is not None:
            for k, c in enumerate(names or range(fixed_point.shape[-1])):
                if np.isfinite(fixed_point[i, j, k]):
                    lines.append(f"{c} = {fixed_point[i, j, k]:.10g}")
        if solved and eig is not None:
            ev = [e for e in eig[i, j] if np.isfinite(e)]
            if ev:
                lines.append("eigenvalues: " + ", ".join(fmt(complex(e), 6) for e in ev))
        for name, v in scalars.items():
            value = v[i, j]
            if name in coded:
                lines.append(f"{name}: {coded[name].get(int(value), int(value))}")
            elif name == "period" and not solved:
                continue
            elif np.issubdtype(np.asarray(value).dtype, np.number) and np.isfinite(value):
                lines.append(f"{name} = {value:.8g}")
        if msg is not None:
            lines.append(str(msg[i, j]))
        return "\n".join(lines)

    xe, ye = _edges(xs), _edges(ys)

    def heat(colour_of, label, figure, scale=None):
        ax = _Axes((xe[0], xe[-1]), (ye[0], ye[-1]) if y is not None else (0, 1), height=440 if y else 160,
                   width=820 if scale is not None else 720, right=120 if scale is not None else 20)
        cells = []
        for i in range(len(ys)):
            for j in range(len(xs)):
                x0, x1 = ax.x(xe[j]), ax.x(xe[j + 1])
                y0, y1 = (ax.y(ye[i + 1]), ax.y(ye[i])) if y is not None else (ax.y(1), ax.y(0))
                fill = colour_of(i, j) if done[i, j] else "#ffffff"
                cells.append(f'<rect class="lm-cell" x="{x0:.2f}" y="{y0:.2f}" width="{x1 - x0 + 0.3:.2f}" '
                             f'height="{y1 - y0 + 0.3:.2f}" fill="{fill}" data-info="{esc(info(i, j))}"/>')
        ylabel = (f"{y} [{units[y]}]" if units[y] else y) if y is not None else ""
        xlabel = f"{x} [{units[x]}]" if units[x] else x
        bar = "" if scale is None else scale.bar(ax.box[1], ax.box[3], ax.box[2] + 16)
        svg = ax.svg("".join(cells) + ax.frame(xlabel, ylabel) + bar, label)
        pin = f"pin-{figure}"
        return (f'<div class="figure" data-figure="{figure}" data-pin="{pin}">{svg}</div>'
                f'<div class="lm-pinned" id="{pin}">click a cell for its numbers</div>')

    def continuous(values, name, figure, missing="no value"):
        finite = values[done & np.isfinite(values)]
        attrs = ds[name].attrs
        unit = attrs.get("units", "") or ("model time" if name == "sim_time" else "")
        if unit == "model time":
            try:
                unit = time_unit(get_model(ds.attrs.get("model", "")))
            except ModelError:
                pass
        if name in LOG_CENTRED:
            label = f"{LOG_CENTRED[name]} (no unit; log scale, white at 1)"
        else:
            label = f"{attrs.get('long_name', name)}" + (f" [{unit}]" if unit else "")
        scale = ColourScale(finite, label, name in LOG_CENTRED)

        def colour(i, j):
            v = values[i, j]
            return scale.colour(v) if np.isfinite(v) else "#d8d8d8"

        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (math.nan, math.nan)
        words = (f"<p>{esc(LOG_CENTRED.get(name) or str(attrs.get('long_name', name)))} from {fmt(lo, 6)} to {fmt(hi, 6)}"
                 + (f" {esc(unit)}" if unit and name not in LOG_CENTRED else "")
                 + (" on a log scale centred on 1: blue below 1, white at 1, red above"
                    if name in LOG_CENTRED else "") + f"; grey: {esc(missing)}.</p>")
        title = TITLES.get(name) or (str(attrs.get("long_name", name))[:1].upper() + str(attrs.get("long_name", name))[1:])
        return section(title, heat(colour, f"{title} heat map", figure, scale) + words, figure)

    def categorical(values, meanings, figure, title):
        named = {"completed": "#4c9a5b", "converged": "#4c9a5b", "fell": "#d0603f"}
        others = iter(("#e8c547", "#4e79a7", "#b07aa1", "#76b7b2", "#9c755f", "#9a9a9a", "#e15759", "#edc948"))
        palette = {c: named.get(m) or next(others, "#000") for c, m in sorted(meanings.items())}
        counts = {c: int(np.sum((values == c) & done)) for c in meanings}
        legend = " ".join(f'<span style="display:inline-block;width:12px;height:12px;background:{palette[c]};'
                          f'vertical-align:middle"></span> {esc(m)} ({counts[c]})' for c, m in meanings.items()
                          if counts[c])
        body = heat(lambda i, j: palette.get(int(values[i, j]), "#000"), f"{title} heat map", figure)
        return section(title, body + f"<p>{legend}</p>", figure)

    parts = []
    n_done, n_all = int(np.sum(ds["done"].values)), int(ds["done"].size)
    meta = [["model", ds.attrs.get("model", "")], ["job", ds.attrs.get("job", "")],
            ["section", ds.attrs.get("section") or "—"],
            ["section constants", ", ".join(f"{k} = {fmt(v, 10)}" for k, v in
                                            _as_dict(ds.attrs.get("section_constants")).items()) or "—"],
            ["swept", "; ".join(f"{d}: {len(ds[d])} values from {fmt(float(ds[d].min()), 8)} "
                                f"to {fmt(float(ds[d].max()), 8)}" for d in grid)],
            ["points computed", f"{n_done} of {n_all}"]]
    if fixed_dims:
        meta.append(["drawn at", ", ".join(f"{k} = {fmt(v, 8)}" for k, v in fixed_dims.items())])
    parts.append(section("Sweep", table(["", ""], meta), "summary"))
    if verdict is not None:
        counts = {VERDICT_NAMES.get(c, str(c)): int(np.sum((verdict == c) & done)) for c in (0, 1, 2, -1)}
        legend = " ".join(f'<span style="display:inline-block;width:12px;height:12px;background:{VERDICT_COLOURS[c]};'
                          f'vertical-align:middle"></span> {esc(VERDICT_NAMES[c])} ({counts[VERDICT_NAMES[c]]})'
                          for c in (0, 1, 2, -1))
        parts.append(section("Stability verdict", heat(lambda i, j: VERDICT_COLOURS.get(int(verdict[i, j]), "#000"),
                                                       "verdict heat map", "verdict") + f"<p>{legend}</p>",
                             "verdict"))
    if maxmod is not None:
        parts.append(continuous(maxmod, "max_modulus", "max_modulus", "no fixed point"))
    for name, values in scalars.items():
        if name in coded and name.startswith("sim_"):
            parts.append(categorical(values, coded[name], name, "Outcome of the simulation"))
        elif name not in coded and name not in ("iterations", "residual", "period"):
            parts.append(continuous(values.astype(float), name, name,
                                    "no fixed point" if name == "abs_det" else "no value"))
    title = f"locomotor sweep: {ds.attrs.get('model', '')}"
    return page(title, f"{n_done} of {n_all} points computed", parts, "sweep")


def _as_dict(v) -> dict:
    if isinstance(v, dict):
        return v
    if isinstance(v, str):
        try:
            return json.loads(v)
        except ValueError:
            return {}
    return {}


# ------------------------------------------------------------------ continuation
def _hover_radii(centres: np.ndarray, largest: float, smallest: float = 1.5) -> np.ndarray:
    """Per hover target, a size (radius, or a square's half diagonal) small
    enough that no target covers the centre of another, whatever the order
    of drawing: under 0.45 of the distance to its nearest neighbour."""
    if len(centres) < 2:
        return np.full(len(centres), largest)
    d = np.sqrt(((centres[:, None, :] - centres[None, :, :]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    return np.clip(0.45 * d.min(axis=1), smallest, largest)


def _merge_close(marks, to_px, within: float = 3.5):
    """Marks closer than ``within`` pixels on the page become one target
    (their numbers joined), so that every target keeps a centre of its own."""
    groups: list[list] = []
    centres: list[tuple[float, float]] = []
    for m in marks:
        px, py = to_px(m)
        for g, (gx, gy) in zip(groups, centres):
            if (px - gx) ** 2 + (py - gy) ** 2 < within ** 2:
                g.append(m)
                break
        else:
            groups.append([m])
            centres.append((px, py))
    return groups, np.array(centres).reshape(len(centres), 2)


def continuation_report(results, coord: str | None = None) -> str:
    """The page of one or more continuation results (a branch and the
    period-doubled ones switched to from it): the bifurcation diagram
    (``coord`` of the fixed point, or ``max_modulus``, against the
    parameter; stable solid, unstable dashed; every point of a period-n
    orbit), every point's numbers on hover or click, and the special points
    in a table.  The diagram is drawn from the same
    :func:`~locomotor.plots.bifurcation_diagram` as the PNG of
    :func:`~locomotor.plots.plot_bifurcation`.

    Parameters
    ----------
    results : ContinuationResult or sequence of them
        The branches.
    coord : str, optional
        The coordinate drawn, or ``"max_modulus"``.

    Returns
    -------
    str
        A standalone HTML page.

    Raises
    ------
    ModelError
        No continuation points, or an unknown ``coord``.
    """
    results = list(results) if isinstance(results, (list, tuple)) else [results]
    results = [r for r in results if r.points]
    if not results:
        raise ModelError("no continuation points to draw")
    first = results[0]
    diagram = bifurcation_diagram(results, coord)
    xlim, ylim = diagram.limits()
    ax = _Axes(xlim, ylim, width=960, height=500)   # the card's width: crowded cascades need the room
    param = first.param
    body = []
    for cv in diagram.curves:
        d = " ".join(f"{ax.x(a):.2f},{ax.y(b):.2f}" for a, b in zip(cv.x, cv.y) if np.isfinite(b))
        dash = "" if cv.stable else ' stroke-dasharray="6 4"'
        body.append(f'<polyline class="lm-curve" points="{d}" fill="none" stroke="{cv.colour}" '
                    f'stroke-width="{1.8 if cv.stable else 1.2}"{dash}/>')
    l, t, r, b = ax.box
    labels = diagram.label_offsets(lambda x, y: (ax.x(x) - l, b - ax.y(y)), 12.0, (0, 0, r - l, b - t))
    text = []
    for m, (dx, dy) in zip(diagram.specials, labels):
        tie = diagram.leader((dx, dy), 0.62 * 12.0 * len(m.label), 12.0)
        if tie is not None:
            body.append(f'<line class="lm-leader" x1="{ax.x(m.x):.2f}" y1="{ax.y(m.y):.2f}" '
                        f'x2="{ax.x(m.x) + tie[0]:.2f}" y2="{ax.y(m.y) - tie[1]:.2f}" stroke="{m.colour}" '
                        f'stroke-width="0.7"/>')
        text.append(f'<text class="lm-label" x="{ax.x(m.x) + dx:.2f}" y="{ax.y(m.y) - dy - 2:.2f}" font-size="12" '
                    f'fill="{m.colour}">{esc(m.label)}</text>')

    def px(m):
        return ax.x(m.x), ax.y(m.y)

    # the special points' squares under the branch points: every target's size keeps clear of every other centre
    groups_sp, centres_sp = _merge_close(diagram.specials, px)
    groups_pt, centres_pt = _merge_close(diagram.points, px)
    # a branch point on top of a special point's centre joins the special point's target
    keep = []
    for g, (cx, cy) in zip(groups_pt, centres_pt):
        d = np.hypot(centres_sp[:, 0] - cx, centres_sp[:, 1] - cy) if len(centres_sp) else np.array([np.inf])
        if d.min() < 3.5:
            groups_sp[int(np.argmin(d))].extend(g)
        else:
            keep.append((g, (cx, cy)))
    groups_pt = [g for g, _ in keep]
    centres_pt = np.array([c for _, c in keep]).reshape(len(keep), 2)
    # squares come first, so only later squares can cover a square's centre; a point must clear every centre
    square_sizes = _hover_radii(centres_sp, 6.0 * math.sqrt(2.0))
    point_sizes = _hover_radii(np.vstack([centres_pt, centres_sp]), 3.2)[:len(centres_pt)]
    for (cx, cy), size, group in zip(centres_sp, square_sizes, groups_sp):
        half = size / math.sqrt(2.0)
        info = "\n\n".join(dict.fromkeys(m.info for m in group))
        body.append(f'<rect class="lm-special" x="{cx - half:.2f}" y="{cy - half:.2f}" width="{2 * half:.2f}" '
                    f'height="{2 * half:.2f}" fill="{group[0].colour}" stroke="#111" stroke-width="0.8" '
                    f'data-info="{esc(info)}"/>')
    for (cx, cy), size, group in zip(centres_pt, point_sizes, groups_pt):
        info = "\n\n".join(dict.fromkeys(m.info for m in group))
        body.append(f'<circle class="lm-point" cx="{cx:.2f}" cy="{cy:.2f}" r="{size:.2f}" '
                    f'fill="{group[0].colour}" fill-opacity="0.55" data-info="{esc(info)}"/>')
    svg = ax.svg("".join(body) + "".join(text) + ax.frame(diagram.xlabel, diagram.ylabel), "bifurcation diagram")
    kinds = dict.fromkeys((m.label, m.kind, m.colour) for m in diagram.specials)
    legend = (" ".join(f'<span style="color:{colour}">━</span> period {r.period}'
                       for r, (_, colour) in zip(results, diagram.branches))
              + " — solid: stable, dashed: unstable; every point of a period-n orbit is drawn"
              + "".join(f'; <span style="color:{colour}">■</span> {esc(label)}: {esc(kind)}'
                        for label, kind, colour in kinds))
    fig = (f'<div class="figure" data-figure="bifurcation" data-pin="pin-bifurcation">{svg}</div>'
           f'<div class="lm-pinned" id="pin-bifurcation">click a point for its numbers</div><p>{legend}</p>')
    rows = []
    for res in results:
        for sp in res.special_points:
            rows.append([f"period {res.period}", sp.label, sp.kind, Markup(fmt(sp.param, 12), ' class="num"'),
                         # one number a line: a row of a 4-D orbit's numbers runs past the card
                         Markup("<br>".join(esc(f"{k} = {v:.10g}") for k, v in zip(res.coords, sp.z)), ' class="num"'),
                         Markup("<br>".join(esc(fmt(complex(e), 6)) for e in sp.eigenvalues), ' class="num"'),
                         "located" if sp.located else sp.message])
    special = table(["branch", "label", "kind", param, "fixed point", "eigenvalues", ""], rows) if rows else \
        "<p>No special point on these branches.</p>"
    summary = table(["branch", "points", f"{param} range", "stable points", "messages"],
                    [[f"period {r.period}", len(r.points), f"{fmt(float(np.min(r.params)), 8)} to "
                      f"{fmt(float(np.max(r.params)), 8)}", int(np.sum(r.stable)),
                      "; ".join(f"{k}: {v}" for k, v in r.messages.items())] for r in results])
    parts = [section("Branches", f"<p>{esc(first.rmap.model.name)}, section {esc(first.rmap.section.name)}, "
                                 f"continued in {esc(param)} by pseudo-arclength.</p>" + summary, "summary"),
             section("Bifurcation diagram", fig, "bifurcation"),
             section("Special points", special, "special")]
    return page(f"locomotor continuation: {first.rmap.model.name} in {param}",
                f"{sum(len(r.points) for r in results)} points, "
                f"{sum(len(r.special_points) for r in results)} special points", parts, "continuation")
