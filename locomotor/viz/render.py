"""The file renderer: frames drawn with matplotlib into .gif (pillow),
.mp4 (ffmpeg) or .html (the page player), or all of them overlaid in one
still .png (a stride at a glance, earlier frames fainter), and the
notebook object that :meth:`Trajectory.animate` returns.

Every model is drawn by the same code from its shapes.  Playback is time
accurate: frame k is the state at t0 + k * speed / fps and the file shows
``fps`` frames a second (a GIF stores delays in hundredths of a second,
so an fps that divides 100 — 20, 25, 50 — plays exactly; others to the
nearest hundredth).
"""
from __future__ import annotations

import math
import os
import shutil

import numpy as np

from ..drawing import Circle, Ground, Line, Polygon, Spring, point3
from ..model import ModelError
from ..plots import pyplot
from ..simulate import Trajectory
from .frames import Frames, VIEWS, frames as make_frames
from .player import html_page, html_player

__all__ = ["Animation", "animate", "save_animation", "save_snapshots", "snapshot_figure", "draw_scene", "zigzag", "FORMATS", "check_animation_path"]

FORMATS = (".gif", ".mp4", ".html", ".png")
GROUND_FILL = "#e8e2d8"


def zigzag(a, b, coils: int, radius: float) -> np.ndarray:
    """The polyline of a spring from a to b (2-D points): straight ends of
    15 % of its length, then 2 * coils strokes of half-width radius."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length = float(np.hypot(*d))
    if length < 1e-12:
        return np.array([a, b])
    u = d / length
    n = np.array([-u[1], u[0]])
    lead, m = 0.15 * length, 2 * coils
    body = length - 2 * lead
    pts = [a, a + u * lead]
    for i in range(m):
        s = lead + body * (i + 0.5) / m
        pts.append(a + u * s + n * radius * (1 if i % 2 == 0 else -1))
    pts += [b - u * lead, b]
    return np.array(pts)


def hatch_step(width: float) -> float:
    """A round spacing (1, 2 or 5 times a power of ten) of about a tenth of
    ``width``: the ground's hatch marks, fixed in the world, show the motion
    when the camera follows the model."""
    raw = max(width, 1e-12) / 10.0
    base = 10.0 ** math.floor(math.log10(raw))
    return base * min((1.0, 2.0, 5.0, 10.0), key=lambda m: abs(m * base - raw))


def _project(pt, view: str) -> tuple[float, float]:
    h, v = VIEWS[view]
    q = point3(pt)
    return q[h], q[v]


def draw_scene(ax, shapes, view: str = "side", x_range=None) -> list:
    """Draw ``shapes`` projected on ``view`` into ``ax``; returns the artists
    (so an animation can remove them).  ``x_range``: the horizontal extent
    the ground is drawn across (default: the axes' limits)."""
    from matplotlib.lines import Line2D  # matplotlib (~0.3 s at import) only when a figure is drawn
    # matplotlib (~0.3 s at import) only when a figure is drawn
    from matplotlib.patches import Circle as CirclePatch, Polygon as PolygonPatch

    artists = []
    lo, hi = x_range if x_range is not None else ax.get_xlim()
    for s in shapes:
        if isinstance(s, Ground):
            if view != "side":
                continue
            t = math.tan(s.slope)
            z_lo, z_hi = s.offset + lo * t, s.offset + hi * t
            bottom = min(z_lo, z_hi) - (hi - lo)
            artists.append(ax.add_patch(PolygonPatch([(lo, z_lo), (hi, z_hi), (hi, bottom), (lo, bottom)],
                                                     closed=True, facecolor=GROUND_FILL, edgecolor="none",
                                                     zorder=1)))
            artists.append(ax.add_line(Line2D([lo, hi], [z_lo, z_hi], color=s.color, lw=2, zorder=2)))
            step = hatch_step((hi - lo) / 3.0)
            for k in range(math.ceil(lo / step), math.floor(hi / step) + 1):
                x0 = k * step
                z0 = s.offset + x0 * t
                artists.append(ax.add_line(Line2D([x0, x0 - 0.4 * step], [z0, z0 - 0.4 * step], color=s.color,
                                                  lw=1, zorder=2)))
        elif isinstance(s, Line):
            xy = np.array([_project(p, view) for p in s.points])
            artists.append(ax.add_line(Line2D(xy[:, 0], xy[:, 1], color=s.color, lw=s.width, zorder=3,
                                              solid_capstyle="round", solid_joinstyle="round")))
        elif isinstance(s, Spring):
            xy = zigzag(_project(s.start, view), _project(s.end, view), s.coils, s.radius)
            artists.append(ax.add_line(Line2D(xy[:, 0], xy[:, 1], color=s.color, lw=s.width, zorder=3,
                                              solid_joinstyle="round")))
        elif isinstance(s, Polygon):
            artists.append(ax.add_patch(PolygonPatch([_project(p, view) for p in s.points], closed=True,
                                                     facecolor=s.fill or "none", edgecolor=s.color,
                                                     lw=s.width, zorder=3)))
        elif isinstance(s, Circle):
            artists.append(ax.add_patch(CirclePatch(_project(s.center, view), s.radius,
                                                    facecolor=s.fill or "none", edgecolor=s.color,
                                                    lw=s.width, zorder=4)))
    return artists


def overlay_text(fr: Frames, k: int) -> str:
    t = float(fr.times[k])
    last = fr.event_before(t)
    event = f"{last[1]} (t = {last[0]:.3f})" if last else "none"
    return f"t = {t:.3f}   mode: {fr.modes[k]}   last event: {event}"


def _view_limits(fr: Frames, view: str, k: int):
    h, v = VIEWS[view]
    axis = "xyz"
    hr = fr.window[k] if (fr.window and axis[h] == "x") else fr.bounds[axis[h]]
    return hr, fr.bounds[axis[v]]


def figure_for(fr: Frames, width_in: float = 6.4, dpi: int = 80):
    """A figure with one axes per view, sized to the views' aspect."""
    plt = pyplot()
    ratios = []
    for view in fr.views:
        hr, vr = _view_limits(fr, view, 0)
        ratios.append(min(0.7, max(0.18, (vr[1] - vr[0]) / (hr[1] - hr[0]))))
    fig = plt.figure(figsize=(width_in, width_in * sum(ratios) + 0.35), dpi=dpi)
    grid = fig.add_gridspec(len(fr.views), 1, height_ratios=ratios, left=0.03, right=0.97, bottom=0.02,
                            top=1 - 0.3 / (width_in * sum(ratios) + 0.35), hspace=0.08)
    axes = [fig.add_subplot(grid[i]) for i in range(len(fr.views))]
    for ax, view in zip(axes, fr.views):
        ax.set_aspect("equal", adjustable="box")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.text(0.005, 0.98, view, transform=ax.transAxes, va="top", fontsize=7, color="#888888")
    text = fig.text(0.03, 1 - 0.05 / (width_in * sum(ratios) + 0.35), "", va="top", ha="left",
                    family="monospace", fontsize=8)
    return fig, axes, text


def render_frame(fr: Frames, k: int, axes, text, artists: list | None = None) -> list:
    """Draw frame k into ``axes`` (removing ``artists`` of the last one)."""
    for a in artists or ():
        a.remove()
    new = []
    for ax, view in zip(axes, fr.views):
        hr, vr = _view_limits(fr, view, k)
        ax.set_xlim(*hr)
        ax.set_ylim(*vr)
        new += draw_scene(ax, fr.scenes[k], view, x_range=(hr[0] - (hr[1] - hr[0]), hr[1] + (hr[1] - hr[0])))
    text.set_text(overlay_text(fr, k))
    return new


def check_animation_path(path: str) -> str:
    """The format of ``path`` from its suffix; a ModelError for an unknown
    suffix or an .mp4 without ffmpeg on PATH (checked before any work)."""
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in FORMATS:
        raise ModelError(f"--out {path}: unknown animation format {ext or '(none)'!r}; "
                         f"allowed: {', '.join(FORMATS)}")
    if ext == ".mp4" and shutil.which("ffmpeg") is None:
        raise ModelError(f"--out {path}: writing .mp4 needs ffmpeg on PATH, which was not found; "
                         "allowed here: .gif, .html, .png")
    return ext


def save_animation(fr: Frames, path: str, dpi: int = 80, title: str | None = None) -> str:
    """Write ``fr`` to ``path`` (.gif, .mp4, .html or the overlaid still
    .png, from its suffix).

    Parameters
    ----------
    fr : Frames
        The animation.
    path : str
        The file; .gif, .mp4, .html or .png.
    dpi : int, optional
        Resolution of the drawn frames.
    title : str, optional
        The page title of an .html file.

    Returns
    -------
    str
        The path written.

    Raises
    ------
    ModelError
        An unknown suffix, or .mp4 without ffmpeg.
    """
    ext = check_animation_path(path)
    if ext == ".html":
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(html_page(fr, title or f"{fr.model}: animation"))
        return path
    if ext == ".png":
        return save_snapshots(fr, path, dpi=max(dpi, 120))
    # matplotlib (~0.3 s at import) only when a figure is drawn
    from matplotlib.animation import FFMpegWriter, PillowWriter


    fig, axes, text = figure_for(fr, dpi=dpi)
    writer = PillowWriter(fps=fr.fps) if ext == ".gif" else FFMpegWriter(fps=fr.fps, codec="libx264",
                                                                         extra_args=["-pix_fmt", "yuv420p"])
    artists: list = []
    try:
        with writer.saving(fig, path, dpi):
            for k in range(len(fr)):
                artists = render_frame(fr, k, axes, text, artists)
                writer.grab_frame()
    finally:
        pyplot().close(fig)
    return path


def snapshot_figure(fr: Frames, dpi: int = 120):
    """Every frame of ``fr`` overlaid in one figure, in each view over the
    whole run's extent; the ground once, earlier frames fainter (alpha
    from 0.2 to 1), so the motion over a stride reads at a glance."""
    fig, axes, text = figure_for(fr, dpi=dpi)
    n = len(fr)
    for ax, view in zip(axes, fr.views):
        h, v = VIEWS[view]
        hr, vr = fr.bounds["xyz"[h]], fr.bounds["xyz"[v]]
        pad = 0.05 * max(hr[1] - hr[0], vr[1] - vr[0])
        ax.set_xlim(hr[0] - pad, hr[1] + pad)
        ax.set_ylim(vr[0] - pad, vr[1] + pad)
        span = (hr[0] - pad, hr[1] + pad)
        for k in range(n):
            shapes = [s for s in fr.scenes[k] if k == 0 or not isinstance(s, Ground)]
            alpha = 1.0 if n == 1 else min(1.0, 0.2 + 0.8 * k / (n - 1))
            for artist in draw_scene(ax, shapes, view, x_range=span):
                if artist.get_zorder() > 2:      # the ground (zorder 1-2) stays opaque
                    artist.set_alpha(alpha)
    step = (fr.times[1] - fr.times[0]) if n > 1 else 0.0
    text.set_text(f"{fr.model}: {n} frames, t = {fr.times[0]:.3f} .. {fr.times[-1]:.3f}"
                  + (f", every {step:.3g}" if n > 1 else ""))
    return fig


def save_snapshots(fr: Frames, path: str, dpi: int = 120) -> str:
    """:func:`snapshot_figure` written to ``path`` (a .png)."""
    fig = snapshot_figure(fr, dpi)
    try:
        fig.savefig(path, dpi=dpi)
    finally:
        pyplot().close(fig)
    return path


class Animation:
    """A trajectory's animation: plays inline in a Jupyter notebook
    (``_repr_html_``: the HTML player), ``save(path)`` writes a file.

    Parameters
    ----------
    frames : Frames
        The animation's frames.
    """

    def __init__(self, frames: Frames):
        self.frames = frames

    def _repr_html_(self) -> str:
        return html_player(self.frames)

    def to_html(self, element_id: str | None = None) -> str:
        return html_player(self.frames, element_id)

    def save(self, path: str, dpi: int = 80) -> str:
        return save_animation(self.frames, path, dpi)

    def __len__(self) -> int:
        return len(self.frames)

    def __repr__(self) -> str:
        f = self.frames
        return (f"Animation({f.model}: {len(f)} frames at {f.fps:g} fps, {f.speed:g} model time units per second, "
                f"t = {f.times[0]:.4g}..{f.times[-1]:.4g})")


def animate(traj, fps: float = 30, speed: float | None = None, views=None) -> Animation:
    """The :class:`Animation` of ``traj`` (see :func:`locomotor.viz.frames`).

    Parameters
    ----------
    traj : Trajectory
        A run of a model with a drawing.
    fps : float, optional
        Frames per second of playback.
    speed : float, optional
        Model time units per second of playback.
    views : str or sequence of str, optional
        "side", "top" and/or "front".

    Returns
    -------
    Animation

    Raises
    ------
    ModelError
        As :func:`locomotor.viz.frames`.
    """
    return Animation(make_frames(traj, fps=fps, speed=speed, views=views))


def _trajectory_animate(self, fps: float = 30, speed: float | None = None, views=None) -> Animation:
    """The run as an animation (frames at uniform times from the dense
    output, drawn by the model's ``drawing``; by default slowed to play
    in about four seconds): a Jupyter notebook plays it inline;
    ``.save("run.gif")`` writes a file (.gif, .mp4, .html)."""
    return animate(self, fps=fps, speed=speed, views=views)


# the executor layer does not import viz: its Trajectory gets the method here
_trajectory_animate.__name__, _trajectory_animate.__qualname__ = "animate", "Trajectory.animate"
Trajectory.animate = _trajectory_animate
