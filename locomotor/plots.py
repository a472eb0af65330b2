"""Figures: trajectories with their modes and events, return-map iterates.

matplotlib is imported here only, with the Agg backend unless one is
already chosen, so that the CLI and batch jobs run without a display.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .analysis.returnmap import Iterates
from .simulate import Trajectory

__all__ = ["pyplot", "plot_trajectory", "plot_iterates", "map_curve", "flagship_figure", "save"]


def pyplot():
    """matplotlib.pyplot on the Agg backend, unless a notebook's inline
    backend is active (then that one, so figures still show)."""
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - backend already fixed
            pass
    import matplotlib.pyplot as plt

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
    steps are long where the flow is smooth)."""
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
    axes[-1].set_xlabel("t")
    axes[0].set_title(f"{traj.model.name}: {traj.outcome.status}, modes {' > '.join(traj.mode_sequence()[:6])}"
                      + (" ..." if len(traj.mode_sequence()) > 6 else ""), fontsize=9)
    return axes


def map_curve(rmap, lo: float, hi: float, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """A 1-D return map evaluated at ``n`` points of [lo, hi] (one compiled
    batch); NaN where the map is undefined (the model fell, ...)."""
    from .engine import status as st

    zs = np.linspace(lo, hi, n)
    images, _, statuses = rmap.batch(zs[:, None])
    values = np.where(statuses == st.SECTION, images[:, 0], np.nan)
    return zs, values


def plot_iterates(it: Iterates, coords: Sequence[str], ax=None, fixed_point=None, rmap=None):
    """A cobweb (1-D maps) or the iterates in the plane of the first two
    coordinates.  With ``rmap`` (the map that made the iterates), a 1-D
    cobweb also shows the map itself over the plotted range."""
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
    """Body path, states over time and the return-map iterates in one PNG."""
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
    rule of :mod:`locomotor.outputs`) and close it; ``tight``: lay it out first."""
    from .outputs import save_figure

    if tight:
        fig.tight_layout()
    try:
        save_figure(fig, path, dpi=dpi)
    finally:
        pyplot().close(fig)
    return str(path)


# ---------------------------------------------------------------- continuation
_SPECIAL_STYLE = {"fold": ("s", "#c33"), "period-doubling": ("o", "#36c"), "neimark-sacker": ("D", "#393"),
                  "branch-point": ("^", "#939"), "complex-real": ("x", "#777")}


def _branch_values(result, coord):
    """Per point, the plotted values: the coordinate ``coord`` of every point
    of the orbit (one for a fixed point of R, n for one of R^n), or max |lambda|."""
    if coord == "max_modulus":
        return [[p.max_modulus] for p in result.points]
    if coord not in result.coords:
        from .model import ModelError

        raise ModelError(f"coord = {coord!r}; allowed: {', '.join(result.coords)}, max_modulus")
    i = result.coords.index(coord)
    rmap = result.rmap
    if getattr(rmap, "n", 1) > 1:
        out = []
        for p in result.points:
            try:
                out.append(list(rmap.with_params(**{result.param: p.param}).orbit(p.z)[:, i]))
            except Exception:  # the orbit of a point at a range end may fail; plot its own value
                out.append([p.z[i]])
        return out
    return [[p.z[i]] for p in result.points]


def plot_bifurcation(results, coord: str | None = None, ax=None, labels: bool = True):
    """Bifurcation diagram of one or more :class:`ContinuationResult`: a
    coordinate of the fixed point (default the first; ``"max_modulus"`` for
    max |lambda|) against the parameter, stable parts solid, unstable
    dashed, special points marked and labelled (LP fold, PD period doubling,
    NS Neimark-Sacker, BP branch point, CR complex pair becoming real).
    Branches of R^n show all n points of their orbits."""
    plt = pyplot()
    results = list(results) if isinstance(results, (list, tuple)) else [results]
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.2))
    colors = ["k", "#36c", "#c63", "#393", "#939"]
    seen_kinds = set()
    for b, res in enumerate(results):
        if not res.points:
            continue
        c = coord or res.coords[0]
        vals = _branch_values(res, c)
        x = res.params
        stable = res.stable
        if res.origin is not None:
            # a switched branch starts at the doubling it was born at (all its orbit points there)
            o = res.origin
            if c == "max_modulus":
                y0 = [1.0]
            else:
                try:
                    y0 = list(res.rmap.with_params(**{res.param: o.param}).orbit(o.z)[:, res.coords.index(c)])
                except Exception:  # pragma: no cover - the orbit existed when the doubling was located
                    y0 = [o.z[res.coords.index(c)]]
            vals = [y0] + vals
            x = np.concatenate([[o.param], x])
            stable = np.concatenate([[stable[0]], stable])
        color = colors[b % len(colors)]
        n_orbit = max(len(v) for v in vals)
        for j in range(n_orbit):
            y = np.array([v[j] if j < len(v) else v[0] for v in vals])
            start = 0
            for i in range(1, len(x) + 1):
                if i == len(x) or stable[i] != stable[start]:
                    seg = slice(start, min(i + 1, len(x)))
                    ax.plot(x[seg], y[seg], color=color, lw=1.6 if stable[start] else 1.1,
                            ls="-" if stable[start] else "--")
                    start = i
        ax.plot([], [], color=color, lw=1.4,
                label=f"period {res.period}" if len(results) > 1 else f"{res.rmap.model.name}")
        for sp in res.special_points:
            marker, mcolor = _SPECIAL_STYLE[sp.kind]
            if c == "max_modulus":
                yv = [float(np.max(np.abs(sp.eigenvalues)))]
            else:
                yv = [sp.z[res.coords.index(c)]]
            ax.plot([sp.param] * len(yv), yv, marker, color=mcolor, ms=7, mfc="none" if marker != "x" else mcolor,
                    mew=1.6, label=f"{sp.label}: {sp.kind}" if sp.kind not in seen_kinds else None, zorder=5)
            seen_kinds.add(sp.kind)
            if labels:
                for yy in yv:
                    ax.annotate(sp.label, (sp.param, yy), textcoords="offset points", xytext=(5, 5),
                                fontsize=8, color=mcolor)
    ax.plot([], [], color="#555", ls="-", label="stable")
    ax.plot([], [], color="#555", ls="--", label="unstable")
    first = results[0]
    unit = next((q.unit for q in first.rmap.model.params if q.name == first.param), "")
    ax.set_xlabel(f"{first.param}" + (f" [{unit}]" if unit else ""))
    ax.set_ylabel("max |lambda|" if (coord == "max_modulus") else (coord or first.coords[0]))
    ax.set_title(f"{first.rmap.model.name}, section {first.rmap.section.name}: branch in {first.param}", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    return ax


def plot_bifurcation_curve(curves, ax=None):
    """Curves of folds / period doublings (:class:`BifurcationCurve`) in the
    plane of their two parameters."""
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


__all__ += ["plot_bifurcation", "plot_bifurcation_curve"]
_VERDICT_COLOURS = {0: "#4c9a5b", 1: "#d0603f", 2: "#e8c547", -1: "#9a9a9a"}


def _sweep_variable(ds, var: str):
    """A variable of a sweep dataset; ``name[i]`` or ``name[coordinate]``
    picks along its extra dimension (default: the first entry)."""
    import json

    from .model import ModelError

    name, _, pick = var.partition("[")
    pick = pick.rstrip("]")
    if name not in ds.data_vars:
        raise ModelError(f"--var {var!r}: the store has no variable {name!r}; variables: "
                         f"{', '.join(v for v in ds.data_vars if v != 'done')}")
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
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    from .sweep import open_sweep
    from .sweep.store import SweepPlane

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
            cmap = plt.get_cmap("viridis").with_extremes(bad=(1, 1, 1, 0))
            mesh = ax.pcolormesh(xs, ys, np.ma.masked_invalid(field), cmap=cmap, shading="nearest")
            bar = ax.figure.colorbar(mesh, ax=ax)
            bar.set_label(var)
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
    title = f"{ds.attrs.get('model', '')}: {var}"
    if n_done < n_all:
        title += f" ({n_done} of {n_all} points computed)"
    ax.set_title(title, fontsize=10)
    if path is not None:
        ax.figure.tight_layout()
        save(ax.figure, path)
    return ax
