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


def save(fig, path: str):
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
