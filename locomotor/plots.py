"""Figures: trajectories with their modes and events, return-map iterates.

matplotlib is imported here only, with the Agg backend unless one is
already chosen, so that the CLI and batch jobs run without a display.
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .analysis.returnmap import Iterates
from .analysis.robustness import BASIN_LABELS, CONVERGES, FAILS_AT_ONCE, LEAVES_GRID
from .engine import status as st
from .model import ModelError
from .outputs import save_figure
from .simulate import Trajectory
from .suggest import did_you_mean
from .sweep import open_sweep
from .sweep.store import SweepPlane

__all__ = ["pyplot", "plot_trajectory", "plot_iterates", "map_curve", "flagship_figure", "save", "time_unit",
           "plot_basin", "plot_viability"]

_SI_TOKENS = {"kg", "m", "s", "N", "A", "V", "H", "ohm", "W", "J"}
# variables whose natural scale is a ratio to 1 (a modulus of an eigenvalue, a determinant): log, centred on 1
LOG_CENTRED = {"max_modulus": "max |λ|", "abs_det": "|det DR|"}
TITLES = {"max_modulus": "Largest eigenvalue modulus max |λ| (the gait is stable where it is below 1)",
          "abs_det": "|det DR|: how the return map scales volumes of the section (below 1: it contracts them)",
          "period": "Time of one return (the stride period)", "sim_time": "End time of the simulation"}


def time_unit(model) -> str:
    """The unit of the model's time: seconds when its parameters carry SI
    units (a mass in kg, a length in m...), else the model is dimensionless
    (time scaled, e.g. by sqrt(l/g)) and says "time units".

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    str
        ``"s"`` or ``"time units"``.

    Examples
    --------
    >>> import locomotor as lm
    >>> from locomotor.plots import time_unit
    >>> time_unit(lm.get_model("slip")), time_unit(lm.get_model("simplest-walker"))
    ('s', 'time units')
    """
    for q in model.params:
        if _SI_TOKENS & set(re.split(r"[\s/^()*0-9.-]+", q.unit or "")):
            return "s"
    return "time units"


def pyplot():
    """matplotlib.pyplot on the Agg backend, unless a notebook's inline
    backend is active (then that one, so figures still show)."""
    import matplotlib  # here, not at the top: matplotlib costs every start of the package, and few runs draw

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - backend already fixed
            pass
    import matplotlib.pyplot as plt  # matplotlib (~0.3 s at import) only when a figure is drawn

    return plt


def _mode_spans(ax, traj: Trajectory):
    colors = ["#dde8f5", "#f5e6d8", "#e0f0dc", "#efdcef", "#f0f0d0", "#dcefef"]
    start = 0
    for i in range(1, len(traj.t) + 1):
        if i == len(traj.t) or traj.mode[i] != traj.mode[start]:
            ax.axvspan(traj.t[start], traj.t[i - 1], color=colors[int(traj.mode[start]) % len(colors)],
                       lw=0, zorder=0)
            start = i


def plot_trajectory(traj: Trajectory, states: Sequence[str] | None = None, axes=None, dense: int = 0):
    """Each state against time, modes shaded, events as vertical lines.

    ``dense`` > 0 resamples at that many evenly spaced times (the engine's
    steps are long where the flow is smooth).

    Parameters
    ----------
    traj : Trajectory
        The run.
    states : sequence of str, optional
        The states drawn, one axis each (default: all).
    axes : array of matplotlib.axes.Axes, optional
        Where to draw, one per state (default: a new figure).
    dense : int, optional
        Resample at this many times (0: the run's own samples).

    Returns
    -------
    numpy.ndarray of matplotlib.axes.Axes
    """
    plt = pyplot()
    names = list(states) if states else [s for s in dict.fromkeys(
        s for m in traj.model.modes for s in m.states)]
    if axes is None:
        fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(7, 1.6 * len(names) + 0.6))
    axes = np.atleast_1d(axes)
    if dense:
        ts = np.linspace(traj.t[0], traj.t[-1], dense)
        xs, modes = traj.sample(ts)
    for ax, name in zip(axes, names):
        _mode_spans(ax, traj)
        if dense:
            col = np.full(len(ts), np.nan)
            for i, mode in enumerate(traj.model.modes):
                if name in mode.states:
                    col[modes == i] = xs[modes == i, mode.states.index(name)]
            ax.plot(ts, col, color="k", lw=1.2)
        else:
            ax.plot(traj.t, traj.state(name), color="k", lw=1.2)
        for ev in traj.events:
            ax.axvline(ev.t, color="#c33" if ev.to_mode != ev.from_mode else "#999", lw=0.6, ls=":")
        ax.set_ylabel(name)
    unit = time_unit(traj.model)
    axes[-1].set_xlabel("t [s]" if unit == "s" else "t (dimensionless)")
    axes[0].set_title(f"{traj.model.name}: {traj.outcome.status}, modes {' > '.join(traj.mode_sequence()[:6])}"
                      + (" ..." if len(traj.mode_sequence()) > 6 else ""), fontsize=9)
    return axes


def map_curve(rmap, lo: float, hi: float, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """A 1-D return map evaluated at ``n`` points of [lo, hi] (one compiled
    batch); NaN where the map is undefined (the model fell, ...).

    Parameters
    ----------
    rmap : ReturnMap
        A map with one coordinate.
    lo, hi : float
        The interval.
    n : int, optional
        The number of points.

    Returns
    -------
    z, image : numpy.ndarray
        The points and R(z) at each (NaN where undefined: an apex of 0.9 m
        at this energy is below the touchdown height).

    Examples
    --------
    >>> import locomotor as lm
    >>> from locomotor.plots import map_curve
    >>> z, image = map_curve(lm.ReturnMap("slip", "apex", fixed={"E": 1900.0}), 0.9, 1.1, 3)
    >>> z, image.round(6)
    (array([0.9, 1. , 1.1]), array([     nan, 0.936513, 0.987476]))
    """
    zs = np.linspace(lo, hi, n)
    images, _, statuses = rmap.batch(zs[:, None])
    values = np.where(statuses == st.SECTION, images[:, 0], np.nan)
    return zs, values


def plot_iterates(it: Iterates, coords: Sequence[str], ax=None, fixed_point=None, rmap=None):
    """A cobweb (1-D maps) or the iterates in the plane of the first two
    coordinates.  With ``rmap`` (the map that made the iterates), a 1-D
    cobweb also shows the map itself over the plotted range.

    Parameters
    ----------
    it : Iterates
        The iterates (:meth:`ReturnMap.iterate`).
    coords : sequence of str
        The section's coordinate names (axis labels).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    fixed_point : array_like, optional
        Marked when given.
    rmap : ReturnMap, optional
        The map that made the iterates, drawn under a 1-D cobweb.

    Returns
    -------
    matplotlib.axes.Axes
    """
    plt = pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(4.5, 4.5))
    z = it.z
    if z.shape[1] == 1:
        lo, hi = np.nanmin(z), np.nanmax(z)
        pad = 0.1 * (hi - lo + 1e-9)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="#999", lw=0.8, label="identity")
        if rmap is not None:
            zs, values = map_curve(rmap, lo - pad, hi + pad)
            ax.plot(zs, values, color="k", lw=1.2, label="return map")
        xs, ys = [z[0, 0]], [z[0, 0]]
        for k in range(len(z) - 1):
            xs += [z[k, 0], z[k + 1, 0]]
            ys += [z[k + 1, 0], z[k + 1, 0]]
        ax.plot(xs, ys, color="#36c", lw=1)
        ax.plot(z[:-1, 0], z[1:, 0], "o", ms=3, color="#36c")
        ax.set_xlabel(f"{coords[0]}$_k$")
        ax.set_ylabel(f"{coords[0]}$_{{k+1}}$")
        if fixed_point is not None:
            ax.plot(fixed_point[0], fixed_point[0], "*", color="#c33", ms=10)
    else:
        ax.plot(z[:, 0], z[:, 1], "-o", ms=3, lw=0.6, color="#36c")
        ax.plot(z[0, 0], z[0, 1], "s", color="k", ms=5)
        if fixed_point is not None:
            ax.plot(fixed_point[0], fixed_point[1], "*", color="#c33", ms=10)
        ax.set_xlabel(coords[0])
        ax.set_ylabel(coords[1])
    ax.set_title(f"{it.completed} returns", fontsize=9)
    return ax


def flagship_figure(traj: Trajectory, it: Iterates, coords, fixed_point, path: str, rmap=None):
    """Body path, states over time and the return-map iterates in one PNG.

    Parameters
    ----------
    traj : Trajectory
        A run of the gait (its ``y`` and ``vy`` are drawn).
    it : Iterates
        Return-map iterates.
    coords : sequence of str
        The section's coordinate names.
    fixed_point : array_like
        The fixed point, marked on the map.
    path : str
        The PNG written.
    rmap : ReturnMap, optional
        The map, drawn under a 1-D cobweb.
    """
    plt = pyplot()
    fig = plt.figure(figsize=(11, 6.5))
    gs = fig.add_gridspec(3, 2, width_ratios=[1.6, 1])
    ax_path = fig.add_subplot(gs[0, 0])
    ts = np.linspace(traj.t[0], traj.t[-1], 600)
    xs, modes = traj.sample(ts)
    ax_path.plot(xs[:, 0], xs[:, 1], color="k", lw=1.2)
    for ev in traj.events:
        if ev.name in ("touchdown", "liftoff"):
            ax_path.plot(ev.x_before[0], ev.x_before[1], "v" if ev.name == "touchdown" else "^",
                         color="#c33" if ev.name == "touchdown" else "#36c", ms=5)
    ax_path.set_xlabel("x [m]")
    ax_path.set_ylabel("y [m]")
    ax_path.set_title("body path (v touchdown, ^ liftoff)", fontsize=9)
    axes = [fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[2, 0])]
    plot_trajectory(traj, ["y", "vy"], axes=np.array(axes), dense=600)
    ax_map = fig.add_subplot(gs[:, 1])
    plot_iterates(it, coords, ax=ax_map, fixed_point=fixed_point, rmap=rmap)
    fig.tight_layout()
    save(fig, path)


def save(fig, path, dpi: int = 110, tight: bool = False) -> str:
    """Write ``fig`` to exactly ``path`` (its folder made if missing; the
    rule of :mod:`locomotor.outputs`) and close it; ``tight``: lay it out first.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed after writing).
    path : str or os.PathLike
        The file; its suffix gives the format.
    dpi : int, optional
        Resolution of a raster format.
    tight : bool, optional
        Lay the figure out first.

    Returns
    -------
    str
        The path written.
    """
    if tight:
        fig.tight_layout()
    try:
        save_figure(fig, path, dpi=dpi)
    finally:
        pyplot().close(fig)
    return str(path)


# ---------------------------------------------------------------- continuation
SPECIAL_COLOURS = {"fold": "#c33", "period-doubling": "#36c", "neimark-sacker": "#393", "branch-point": "#939",
                   "complex-real": "#777"}
BRANCH_COLOURS = ("#111", "#36c", "#c63", "#393", "#939")
_SPECIAL_STYLE = {kind: ("s", colour) for kind, colour in SPECIAL_COLOURS.items()}


@dataclass
class DiagramCurve:
    """One drawn line: iterate ``iterate`` of branch ``branch`` over a run of
    points of one stability (stable: solid, else dashed)."""

    branch: int
    iterate: int
    x: np.ndarray
    y: np.ndarray
    stable: bool
    colour: str


@dataclass
class DiagramMark:
    """A point of the diagram that carries its numbers (``info``): one
    iterate of one point of a branch, or of a special point (``label`` and
    ``kind`` set)."""

    x: float
    y: float
    branch: int
    iterate: int
    info: str
    colour: str
    label: str = ""
    kind: str = ""


@dataclass
class BifurcationDiagram:
    """What a bifurcation diagram shows, as data: the matplotlib figure
    (:func:`plot_bifurcation`) and the report page's SVG are both drawn from
    it, so the two cannot show different things.

    ``curves``: every iterate of every branch (a period-n orbit has n),
    split where the stability changes; ``points``: every iterate of every
    computed point; ``specials``: every iterate of every special point;
    ``branches``: (legend text, colour) per branch.

    Attributes
    ----------
    param : str
        The continued parameter.
    xlabel, ylabel, title : str
        The axis labels and the title.
    curves : list of DiagramCurve
        Every iterate of every branch, split where the stability changes.
    points : list of DiagramMark
        Every iterate of every computed point.
    specials : list of DiagramMark
        Every iterate of every special point.
    branches : list of (str, str)
        The legend text and colour of each branch.
    """

    param: str
    xlabel: str
    ylabel: str
    title: str
    curves: list[DiagramCurve]
    points: list[DiagramMark]
    specials: list[DiagramMark]
    branches: list[tuple[str, str]]

    def limits(self, xpad: float = 0.04, ypad: float = 0.08) -> tuple[tuple[float, float], tuple[float, float]]:
        """Data limits around every curve and mark, padded by these fractions of the ranges."""
        xs = np.concatenate([c.x for c in self.curves] + [[m.x for m in self.points + self.specials]])
        ys = np.concatenate([c.y for c in self.curves] + [[m.y for m in self.points + self.specials]])
        xs, ys = xs[np.isfinite(xs)], ys[np.isfinite(ys)]
        xlo, xhi = (float(xs.min()), float(xs.max())) if xs.size else (0.0, 1.0)
        ylo, yhi = (float(ys.min()), float(ys.max())) if ys.size else (0.0, 1.0)
        dx, dy = (xhi - xlo) or max(abs(xlo), 1.0), (yhi - ylo) or max(abs(ylo), 1.0)
        return (xlo - xpad * dx, xhi + xpad * dx), (ylo - ypad * dy, yhi + ypad * dy)

    def label_offsets(self, to_pixels, font_px: float, bounds) -> list[tuple[float, float]]:
        """Where each special point's label goes, as the offset (right, up)
        in pixels of its lower-left corner from the mark: the first of
        eight places around the mark, at growing distances, that overlaps
        no label placed before, no other mark and stays inside ``bounds``
        (left, bottom, right, top in pixels, y up); among places that all
        collide, the one covering fewest branch points.  ``to_pixels(x, y)``
        maps data to pixels (y up) for the renderer that asks."""
        marks = [to_pixels(m.x, m.y) for m in self.specials]
        dots = np.array([to_pixels(m.x, m.y) for m in self.points]) if self.points else np.zeros((0, 2))
        placed: list[tuple[float, float, float, float]] = []
        out = []
        half = 6.0
        for k, (m, (px, py)) in enumerate(zip(self.specials, marks)):
            w, h = 0.62 * font_px * max(len(m.label), 1), font_px
            best, best_cost = None, math.inf
            for gap in (4.0, 12.0, 24.0, 40.0):
                for ux, uy in ((1, 1), (-1, 1), (1, -1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1)):
                    x0 = px + (half + gap if ux > 0 else -half - gap - w if ux < 0 else -w / 2)
                    y0 = py + (half + gap if uy > 0 else -half - gap - h if uy < 0 else -h / 2)
                    box = (x0, y0, x0 + w, y0 + h)
                    cost = 0.0
                    if box[0] < bounds[0] or box[1] < bounds[1] or box[2] > bounds[2] or box[3] > bounds[3]:
                        cost += 1000.0
                    cost += 100.0 * sum(_overlap(box, b) > 0 for b in placed)
                    cost += 100.0 * sum(_overlap(box, (qx - half, qy - half, qx + half, qy + half)) > 0
                                        for j, (qx, qy) in enumerate(marks) if j != k)
                    if len(dots):
                        cost += float(np.sum((dots[:, 0] >= box[0] - 3) & (dots[:, 0] <= box[2] + 3)
                                             & (dots[:, 1] >= box[1] - 3) & (dots[:, 1] <= box[3] + 3)))
                    cost += gap / 8.0    # a label next to its mark beats one far off that spares a few dots
                    if cost < best_cost:
                        best, best_cost = box, cost
                if best_cost < 1.0 + gap / 8.0:
                    break
            placed.append(best)
            out.append((best[0] - px, best[1] - py))
        return out

    @staticmethod
    def leader(offset, width: float, height: float, near: float = 12.0):
        """For a label placed ``offset`` from its mark (``label_offsets``) with
        this size, the point of its box nearest the mark (offset from the
        mark), when that is farther than ``near`` (a line then ties the label
        to its mark); else None."""
        dx, dy = offset
        nx, ny = min(max(0.0, dx), dx + width), min(max(0.0, dy), dy + height)
        return (nx, ny) if math.hypot(nx, ny) > near else None


def _overlap(a, b) -> float:
    """Area shared by boxes (x0, y0, x1, y1)."""
    return max(0.0, min(a[2], b[2]) - max(a[0], b[0])) * max(0.0, min(a[3], b[3]) - max(a[1], b[1]))


def _orbit_values(rmap, param: str, value: float, z, column):
    """``column`` of every point of the orbit of R^n through the fixed point
    ``z`` of R^n (n = 1: z alone); z itself when the orbit cannot be run."""
    if getattr(rmap, "n", 1) == 1:
        return [column(z)]
    try:
        return [column(row) for row in rmap.with_params(**{param: value}).orbit(z)]
    except Exception:  # the orbit of a point at a range end may fail; it still has its own value
        return [column(z)]


def bifurcation_diagram(results, coord: str | None = None) -> BifurcationDiagram:
    """The :class:`BifurcationDiagram` of one or more :class:`ContinuationResult`:
    ``coord`` of the fixed point (default the first coordinate;
    ``"max_modulus"`` for max |lambda|) against the parameter.  Branches of
    R^n show all n points of their orbits, and so do their special points.

    Parameters
    ----------
    results : ContinuationResult or sequence of them
        The branches.
    coord : str, optional
        The coordinate drawn, or ``"max_modulus"``.

    Returns
    -------
    BifurcationDiagram

    Raises
    ------
    ModelError
        No points to draw, or an unknown ``coord``.
    """
    results = list(results) if isinstance(results, (list, tuple)) else [results]
    results = [r for r in results if r.points]
    if not results:
        raise ModelError("no continuation points to draw")
    first = results[0]
    c = coord or first.coords[0]
    if c != "max_modulus" and c not in first.coords:
        raise ModelError(f"coord = {c!r}; allowed: {', '.join(first.coords)}, max_modulus"
                         + did_you_mean(c, [*first.coords, "max_modulus"]))
    param = first.param
    curves, points, specials, branches = [], [], [], []
    for b, res in enumerate(results):
        colour = BRANCH_COLOURS[b % len(BRANCH_COLOURS)]
        n = res.period
        i_c = None if c == "max_modulus" else res.coords.index(c)

        def column(z):
            return float(z[i_c])

        # max |lambda| is one number per orbit, so a period-n branch has one curve of it
        vals = [[p.max_modulus] if i_c is None else _orbit_values(res.rmap, param, p.param, p.z, column)
                for p in res.points]
        x = res.params
        stable = res.stable
        if res.origin is not None:
            # a switched branch starts at the doubling it was born at (all its orbit points there)
            o = res.origin
            y0 = ([1.0] if i_c is None else _orbit_values(res.rmap, param, o.param, o.z, column))
            vals = [y0] + vals
            x = np.concatenate([[o.param], x])
            stable = np.concatenate([[stable[0]], stable])
        width = max(len(v) for v in vals)
        for j in range(width):
            y = np.array([v[j] if j < len(v) else v[0] for v in vals], float)
            start = 0
            for i in range(1, len(x) + 1):
                if i == len(x) or stable[i] != stable[start]:
                    seg = slice(start, min(i + 1, len(x)))
                    curves.append(DiagramCurve(b, j, x[seg].copy(), y[seg].copy(), bool(stable[start]), colour))
                    start = i
        offset = 1 if res.origin is not None else 0
        for k, p in enumerate(res.points):
            info = (f"period-{n} branch\n{param} = {p.param:.10g}\n"
                    + "\n".join(f"{name} = {v:.10g}" for name, v in zip(res.coords, p.z))
                    + f"\nmax |lambda| = {p.max_modulus:.8g}\nverdict: {p.verdict}\neigenvalues: "
                    + ", ".join(_complex_text(e) for e in p.eigenvalues) + f"\nresidual {p.residual:.2e}")
            row = vals[k + offset]
            for j, yv in enumerate(row):
                where = f"\npoint {j + 1} of the orbit's {len(row)}" if len(row) > 1 else ""
                points.append(DiagramMark(float(p.param), float(yv), b, j, info + where, colour))
        for sp in res.special_points:
            ys = ([float(np.max(np.abs(sp.eigenvalues)))] if i_c is None
                  else _orbit_values(res.rmap, param, sp.param, sp.z, column))
            info = (f"{sp.label}: {sp.kind} (period-{n} branch)\n{param} = {sp.param:.12g}\n"
                    + "\n".join(f"{name} = {v:.10g}" for name, v in zip(res.coords, sp.z))
                    + "\neigenvalues: " + ", ".join(_complex_text(e) for e in sp.eigenvalues)
                    + ("" if sp.located else f"\nnot located: {sp.message}"))
            for j, yv in enumerate(ys):
                where = f"\npoint {j + 1} of the orbit's {len(ys)}" if len(ys) > 1 else ""
                specials.append(DiagramMark(float(sp.param), float(yv), b, j, info + where,
                                            SPECIAL_COLOURS.get(sp.kind, "#000"), sp.label, sp.kind))
        branches.append((f"period {n}" if len(results) > 1 else first.rmap.model.name, colour))
    unit = next((q.unit for q in first.rmap.model.params if q.name == param), "")
    return BifurcationDiagram(
        param, f"{param} [{unit}]" if unit else param, "max |λ|" if c == "max_modulus" else c,
        f"{first.rmap.model.name}, section {first.rmap.section.name}: branch in {param}",
        curves, points, specials, branches)


def _complex_text(e) -> str:
    e = complex(e)
    return f"{e.real:.6g}{e.imag:+.6g}j"


def plot_bifurcation(results, coord: str | None = None, ax=None, labels: bool = True):
    """Bifurcation diagram of one or more :class:`ContinuationResult`: a
    coordinate of the fixed point (default the first; ``"max_modulus"`` for
    max |lambda|) against the parameter, stable parts solid, unstable
    dashed, special points as filled squares, labelled (LP fold, PD period
    doubling, NS Neimark-Sacker, BP branch point, CR complex pair becoming
    real) where the labels do not overlap.  Branches of R^n show all n
    points of their orbits.  Drawn from :func:`bifurcation_diagram`, as the
    report page's diagram is.

    Parameters
    ----------
    results : ContinuationResult or sequence of them
        The branches.
    coord : str, optional
        The coordinate drawn, or ``"max_modulus"``.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    labels : bool, optional
        Label the special points.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    ModelError
        No points to draw, or an unknown ``coord``.
    """
    plt = pyplot()
    diagram = results if isinstance(results, BifurcationDiagram) else bifurcation_diagram(results, coord)
    own = ax is None
    if own:
        _, ax = plt.subplots(figsize=(6.4, 4.2))
    for cv in diagram.curves:
        ax.plot(cv.x, cv.y, color=cv.colour, lw=1.6 if cv.stable else 1.1, ls="-" if cv.stable else "--",
                gid="lm-curve")
    for text, colour in diagram.branches:
        ax.plot([], [], color=colour, lw=1.4, label=text)
    seen = set()
    for m in diagram.specials:
        ax.plot([m.x], [m.y], "s", color=m.colour, ms=7, mec="k", mew=0.6, zorder=5,
                label=f"{m.label}: {m.kind}" if m.kind not in seen else None)
        seen.add(m.kind)
    ax.plot([], [], color="#555", ls="-", label="stable")
    ax.plot([], [], color="#555", ls="--", label="unstable")
    (x0, x1), (y0, y1) = diagram.limits()
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel(diagram.xlabel)
    ax.set_ylabel(diagram.ylabel)
    ax.set_title(diagram.title, fontsize=9)
    ax.legend(fontsize=7, loc="best")
    if labels and diagram.specials:
        fig = ax.figure
        if own:   # labels are placed in the axes' final size; a caller's figure keeps its own layout
            fig.tight_layout()
        pos = ax.get_position()
        w_pt, h_pt = pos.width * fig.get_figwidth() * 72, pos.height * fig.get_figheight() * 72

        def to_points(x, y):
            return ((x - x0) / ((x1 - x0) or 1.0) * w_pt, (y - y0) / ((y1 - y0) or 1.0) * h_pt)

        for m, (dx, dy) in zip(diagram.specials, diagram.label_offsets(to_points, 8.0, (0, 0, w_pt, h_pt))):
            ax.annotate(m.label, (m.x, m.y), textcoords="offset points", xytext=(dx, dy), fontsize=8,
                        color=m.colour, ha="left", va="bottom")
            tie = diagram.leader((dx, dy), 0.62 * 8.0 * len(m.label), 8.0)
            if tie is not None:
                ax.annotate("", (m.x, m.y), textcoords="offset points", xytext=tie,
                            arrowprops=dict(arrowstyle="-", lw=0.5, color=m.colour, shrinkA=0, shrinkB=4))
    return ax


def plot_bifurcation_curve(curves, ax=None):
    """Curves of folds / period doublings (:class:`BifurcationCurve`) in the
    plane of their two parameters.

    Parameters
    ----------
    curves : BifurcationCurve or sequence of them
        The curves (:func:`~locomotor.continue_bifurcation`).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).

    Returns
    -------
    matplotlib.axes.Axes
    """
    plt = pyplot()
    curves = list(curves) if isinstance(curves, (list, tuple)) else [curves]
    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 4.2))
    for cv in curves:
        if not cv.points:
            continue
        P = cv.params
        marker, color = _SPECIAL_STYLE[cv.kind]
        ax.plot(P[:, 0], P[:, 1], color=color, lw=1.5, label=f"{cv.kind} ({cv.as_dict()['label']})")
    if curves:
        ax.set_xlabel(curves[0].names[0])
        ax.set_ylabel(curves[0].names[1])
    ax.legend(fontsize=8)
    return ax


__all__ += ["plot_bifurcation", "plot_bifurcation_curve", "bifurcation_diagram", "BifurcationDiagram"]
_OF_A_FIXED_POINT = {"fixed_point", "eigenvalues", "jacobian", "max_modulus", "abs_det", "period"}
_VERDICT_COLOURS = {0: "#4c9a5b", 1: "#d0603f", 2: "#e8c547", -1: "#9a9a9a"}


def _sweep_variable(ds, var: str):
    """A variable of a sweep dataset; ``name[i]`` or ``name[coordinate]``
    picks along its extra dimension (default: the first entry)."""
    name, _, pick = var.partition("[")
    pick = pick.rstrip("]")
    if name not in ds.data_vars:
        names = [v for v in ds.data_vars if v != "done"]
        raise ModelError(f"--var {var!r}: the store has no variable {name!r}; variables: "
                         f"{', '.join(names)}{did_you_mean(name, names)}")
    da = ds[name]
    grid = [d["name"] for d in json.loads(ds.attrs["sweep_spec"])["grid"]]
    for dim in [d for d in da.dims if d not in grid]:
        if pick:
            names = list(ds.attrs.get("coordinate_names", []))
            if pick in names:
                index = names.index(pick)
            else:
                try:
                    index = int(pick)
                except ValueError:
                    raise ModelError(f"--var {var!r}: {pick!r} is neither an index nor a coordinate "
                                     f"({', '.join(names)})") from None
            if not 0 <= index < da.sizes[dim]:
                raise ModelError(f"--var {var!r}: index {index} is out of range; allowed: 0 to {da.sizes[dim] - 1}")
        else:
            index = 0
        da = da.isel({dim: index})
    return da


def plot_sweep(store, var: str | None = None, *, x: str | None = None, y: str | None = None,
               select: dict | None = None, ax=None, path: str | None = None):
    """Heat map of a sweep variable over two swept dimensions.

    ``store`` is a sweep store (path) or its dataset; ``var`` a result
    variable (default: the stability verdict, drawn in its own colours;
    complex values are drawn by modulus, ``name[i]`` picks an entry of a
    vector variable).  The stable region (verdict stable) is outlined;
    points not yet computed (a sweep still running or interrupted) are
    blank.  ``x``/``y`` choose the dims (default: the last two swept);
    other swept dims are fixed by ``select`` ({name: value}, nearest) or at
    their first value.

    Parameters
    ----------
    store : str, os.PathLike or xarray.Dataset
        A sweep store's folder, or its dataset.
    var : str, optional
        The variable drawn (default: the verdict); ``name[i]`` picks an entry.
    x, y : str, optional
        The swept dims on the axes (default: the last two).
    select : dict, optional
        Values of the other swept dims ({name: value}, nearest).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    path : str, optional
        Write the figure there (and close it).

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    ModelError
        An unknown variable, dim or entry (the message lists the allowed ones).
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap  # matplotlib only when drawing (see pyplot)
    from matplotlib.patches import Patch  # matplotlib (~0.3 s at import) only when a figure is drawn

    ds = store if hasattr(store, "data_vars") else open_sweep(store)
    plane = SweepPlane(ds, x, y, select)
    x, y, units = plane.x, plane.y, plane.units
    has_verdict = "verdict" in ds.data_vars
    var = var or ("verdict" if has_verdict else next(v for v in ds.data_vars if v != "done"))
    cut = plane.cut

    done = cut(ds["done"]).values.astype(bool)
    field = cut(_sweep_variable(ds, var)).values
    if np.iscomplexobj(field):
        field = np.abs(field)
    field = np.where(done, field.astype(float), np.nan)
    if has_verdict and var.partition("[")[0] in _OF_A_FIXED_POINT:
        # where Newton failed these hold its last iterate, no fixed point: blank, as on the page
        field = np.where(cut(ds["verdict"]).values >= 0, field, np.nan)
    plt = pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
    xs = ds[x].values
    if y is None:
        ax.plot(xs, field, ".-", color="k")
        ax.set_ylabel(var)
    else:
        ys = ds[y].values
        if var == "verdict":
            codes = [-1, 0, 1, 2]
            cmap = ListedColormap([_VERDICT_COLOURS[c] for c in codes]).with_extremes(bad=(1, 1, 1, 0))
            mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(field), cmap=cmap, shading="nearest",
                                 norm=BoundaryNorm([-1.5, -0.5, 0.5, 1.5, 2.5], cmap.N))
            names = ["no fixed point", "stable", "unstable", "neutral"]
            ax.legend(handles=[Patch(color=_VERDICT_COLOURS[c], label=n) for c, n in zip(codes, names)],
                      loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
        else:
            from matplotlib.colors import LogNorm  # matplotlib only when drawing (see pyplot)

            base = var.partition("[")[0]
            finite = field[np.isfinite(field) & (field > 0)]
            if base in LOG_CENTRED and finite.size:
                # a ratio to 1: log scale symmetric about 1, so stable and unstable read apart
                decades = max(float(np.max(np.abs(np.log10(finite)))), 0.1)
                norm = LogNorm(10.0 ** -decades, 10.0 ** decades)
                cmap = plt.get_cmap("RdBu_r").with_extremes(bad=(1, 1, 1, 0))
                label = f"{LOG_CENTRED[base]} (no unit; log scale, white at 1)"
            else:
                norm = None
                cmap = plt.get_cmap("viridis").with_extremes(bad=(1, 1, 1, 0))
                attrs = ds[base].attrs
                unit = attrs.get("units", "")
                label = f"{attrs.get('long_name', var)}" + (f" [{unit}]" if unit else "")
            mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(field), cmap=cmap, shading="nearest", norm=norm)
            bar = ax.figure.colorbar(mesh, ax=ax)
            bar.set_label(label)
        if has_verdict and len(xs) > 1 and len(ys) > 1:
            stable = np.where(done, cut(ds["verdict"]).values == 0, False).astype(float)
            if 0 < stable.sum() < stable.size:
                # a ring of unstable half a cell outside closes the outline at the edges of the grid
                def ring(v):
                    return np.concatenate([[v[0] - (v[1] - v[0]) / 2], v, [v[-1] + (v[-1] - v[-2]) / 2]])

                ax.contour(ring(xs), ring(ys), np.pad(stable, 1), levels=[0.5], colors="k", linewidths=1.4)
        ax.set_ylabel(f"{y} [{units[y]}]" if units[y] else y)
    ax.set_xlabel(f"{x} [{units[x]}]" if units[x] else x)
    n_done, n_all = int(np.sum(done)), done.size
    base = var.partition("[")[0]
    words = "stability verdict" if base == "verdict" else (
        TITLES.get(base, "").split(" (")[0].split(":")[0] or str(ds[base].attrs.get("long_name", var)))
    title = f"{ds.attrs.get('model', '')}: {words}" + (f" ({var})" if words != var else "")
    if n_done < n_all:
        title += f" ({n_done} of {n_all} points computed)"
    ax.set_title(title, fontsize=10)
    if path is not None:
        ax.figure.tight_layout()
        save(ax.figure, path)
    return ax


# colours of a basin's labels (analysis.robustness.BASIN_LABELS order)
_BASIN_COLOURS = ("#2c7fb8", "#fdae61", "#bdbdbd", "#f7f7f7")


def plot_basin(result, ax=None, path: str | None = None, *, by: str = "label"):
    """A basin of attraction (:func:`locomotor.analysis.robustness.basin`)
    on its grid: coloured by outcome (``by="label"``: converges, other
    orbit, fails, undecided) or by the returns a converging point took
    (``by="returns"``); the fixed point marked.  One coordinate: a strip over
    the axis; two: the plane; more: not drawn (a ModelError).

    Parameters
    ----------
    result : BasinResult
        A basin (:func:`~locomotor.basin`).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    path : str, optional
        Write the figure there (and close it).
    by : {"label", "returns"}, optional
        Colour by outcome or by returns to converge.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    ModelError
        ``by`` is unknown, or the basin has more than two coordinates.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap  # matplotlib only when drawing (see pyplot)
    from matplotlib.patches import Patch  # matplotlib only when drawing (see pyplot)

    if by not in ("label", "returns"):
        raise ModelError(f"by = {by!r}; allowed: 'label', 'returns'")
    if len(result.axes) > 2:
        raise ModelError(f"a basin over {len(result.axes)} coordinates cannot be drawn; allowed: 1 or 2")
    plt = pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8))
    xs = result.axes[0]
    ys = result.axes[1] if len(result.axes) == 2 else np.array([0.0, 1.0])
    label = result.label if len(result.axes) == 2 else np.repeat(result.label[:, None], 2, axis=1)
    returns = result.returns if len(result.axes) == 2 else np.repeat(result.returns[:, None], 2, axis=1)
    if by == "label":
        cmap = ListedColormap(_BASIN_COLOURS)
        ax.pcolormesh(xs, ys, label.T, cmap=cmap, norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5], cmap.N),
                      shading="nearest")
        counts = result.counts()
        # only the outcomes the grid has: a swatch with a count of 0 claims an outcome the data lacks
        ax.legend(handles=[Patch(color=_BASIN_COLOURS[k], label=f"{name} ({counts[name]})")
                           for k, name in BASIN_LABELS.items() if counts[name]],
                  loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    else:
        field = np.ma.masked_where(label != CONVERGES, returns.astype(float))
        mesh = ax.pcolormesh(xs, ys, field.T, cmap=plt.get_cmap("viridis").with_extremes(bad="#bdbdbd"),
                             shading="nearest")
        ax.figure.colorbar(mesh, ax=ax, label="returns to converge (grey: does not converge)")
    z = result.fixed_point
    ax.plot(z[0], z[1] if len(z) > 1 else 0.5, marker="*", color="k", markersize=12, linestyle="none",
            label="fixed point")
    ax.set_xlabel(result.coords[0])
    if len(result.axes) == 2:
        ax.set_ylabel(result.coords[1])
    else:
        ax.set_yticks([])
    ax.set_title(f"basin of attraction, {result.rmap.model.name}: {100 * result.fraction:.1f} % of the grid "
                 f"converges\n(at most {result.max_returns} returns, tolerance {result.tol:g})", fontsize=9)
    if path:
        save(ax.figure, path, tight=True)
    return ax


def plot_viability(result, ax=None, path: str | None = None):
    """A viability result (:func:`locomotor.analysis.robustness.viability`)
    over one section coordinate: which actions are viable from each state
    (filled), the kernel's states on top, each state's share of viable
    actions beside.

    Parameters
    ----------
    result : ViabilityResult
        A viability result (:func:`~locomotor.viability`) over one coordinate.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default: a new figure).
    path : str, optional
        Write the figure there (and close it).

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    ModelError
        The result has more than one coordinate.
    """
    if len(result.axes) != 1:
        raise ModelError(f"viability over {len(result.axes)} coordinates cannot be drawn here; allowed: 1")
    plt = pyplot()
    if ax is None:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(9.0, 4.2), gridspec_kw={"width_ratios": [3, 1]}, sharey=True)
    else:
        ax2 = None
    from matplotlib.colors import ListedColormap  # matplotlib only when drawing (see pyplot)
    from matplotlib.patches import Patch  # matplotlib only when drawing (see pyplot)

    ys = result.axes[0]
    nxt = result.next_index
    shade = np.select([result.viable, nxt == FAILS_AT_ONCE, nxt == LEAVES_GRID], [3.0, 0.0, 1.0], 2.0)
    names = ("fails at once", "leaves the grid", "leaves the kernel", "viable")
    colours = ("#d7301f", "#9e9ac8", "#fdd49e", "#31a354")
    ax.pcolormesh(result.actions, ys, shade, cmap=ListedColormap(colours), vmin=-0.5, vmax=3.5, shading="nearest")
    ax.set_xlabel(f"action: {result.action}" + (f" [{result.action_unit}]" if result.action_unit else ""))
    ax.set_ylabel(result.coords[0])
    counts = [int(np.count_nonzero(shade == k)) for k in range(4)]
    ax.legend(handles=[Patch(color=c, label=f"{n} ({k})") for c, n, k in zip(colours, names, counts)],
              loc="lower left", fontsize=8)
    ax.set_title(f"viability: {int(result.kernel.sum())} of {result.kernel.size} states in the kernel", fontsize=9)
    if ax2 is not None:
        ax2.plot(result.measure, ys, color="k")
        ax2.set_xlabel("share of viable actions")
        ax2.set_xlim(0, 1)
    if path:
        save(ax.figure, path, tight=True)
    return ax
