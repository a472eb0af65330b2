"""Frames of an animation: a trajectory resampled at uniform times from its
dense output and drawn by its model's ``drawing``.

Frame k shows the state at t0 + k * speed / fps, so a player that shows
``fps`` frames a second plays the run ``speed`` times as fast as it
happened.  The states come from :meth:`Trajectory.sample` (a re-run of
the engine from the sample before each frame time), never from the step
points: a run's steps are long in flight and short at impacts, and
showing them would play flight fast and impacts slowly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..drawing import Circle, Ground, Line, Polygon, Spring, dims_of, point3, shape_points
from ..model import ModelError, check_number
from ..simulate import _entry_times

__all__ = ["Frames", "frames", "StateView", "draw_state", "VIEWS", "MAX_FRAMES", "playback_speed"]
PLAYBACK_SECONDS = 4.0

SHAPE_TYPES = (Line, Spring, Circle, Polygon, Ground)
# side: x right, z up; top: x right, y up (looking down); front: y right, z up
VIEWS = {"side": (0, 2), "top": (0, 1), "front": (1, 2)}
MAX_FRAMES = 20000


class StateView:
    """The state of one mode with its entries as attributes by name
    (``x.y``); also ``x[i]``, ``x.time`` (the run's time),
    ``x.time_in_mode`` (time since the mode was entered) and ``x.entry``
    (a StateView of the state at mode entry) and ``x.events`` (the run's
    :class:`~locomotor.simulate.EventRecord` s up to ``x.time``), for
    drawings that depend on them: a leg swung by a clock since liftoff, a
    walker whose contact point advances by a step at each heelstrike
    though its state does not hold it.

    Parameters
    ----------
    names : sequence of str
        The mode's state names.
    values : sequence of float
        The state.
    time : float, optional
        The run's time.
    time_in_mode : float, optional
        The time since the mode was entered.
    entry : StateView, optional
        The state at mode entry.
    events : sequence of EventRecord, optional
        The run's events up to ``time``.
    """

    __slots__ = ("_names", "_values", "time", "time_in_mode", "entry", "events")

    def __init__(self, names, values, time: float = 0.0, time_in_mode: float = 0.0, entry=None,
                 events=()):
        object.__setattr__(self, "_names", tuple(names))
        object.__setattr__(self, "_values", np.asarray(values, dtype=float)[: len(names)].copy())
        object.__setattr__(self, "time", float(time))
        object.__setattr__(self, "time_in_mode", float(time_in_mode))
        object.__setattr__(self, "entry", entry)
        object.__setattr__(self, "events", tuple(events))

    def __getattr__(self, name):
        try:
            return float(self._values[self._names.index(name)])
        except ValueError:
            raise AttributeError(f"no state {name!r}; states: {', '.join(self._names)}") from None

    def __setattr__(self, name, value):
        raise AttributeError("a StateView is read-only")

    def __getitem__(self, i):
        return self._values[i]

    def __len__(self):
        return len(self._names)

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self._names, map(float, self._values)))

    def __repr__(self):
        return "StateView(" + ", ".join(f"{k}={v:.6g}" for k, v in self.as_dict().items()) + ")"


def draw_state(model, mode: str, x, p, *, time: float = 0.0, time_in_mode: float = 0.0, entry=None,
               events=()) -> list:
    """``model.drawing`` of ``x`` (a sequence or mapping of the states of
    ``mode``) with parameters ``p``, checked to be a list of shapes.

    Parameters
    ----------
    model : Model
        A model with a ``drawing``.
    mode : str
        The mode of the state.
    x : sequence or mapping of float
        The state, in order or by name.
    p : mapping or ParamVector
        The parameters.
    time, time_in_mode : float, optional
        The run's time and the time since the mode was entered.
    entry : sequence or mapping of float, optional
        The state at mode entry (default: ``x``).
    events : sequence of EventRecord, optional
        The run's events up to ``time``.

    Returns
    -------
    list of shapes
        :mod:`locomotor.drawing` shapes.

    Raises
    ------
    ModelError
        The model declares no drawing, or its drawing returned something that is not a shape.
    """
    if model.drawing is None:
        raise ModelError(f"model {model.name!r} declares no drawing (Model(drawing=...)); "
                         "it cannot be animated")
    names = model.mode(mode).states
    if isinstance(x, dict):
        x = [x[n] for n in names]
    if entry is not None and not isinstance(entry, StateView):
        entry = StateView(names, entry)
    view = x if isinstance(x, StateView) else StateView(names, x, time, time_in_mode, entry, events)
    shapes = list(model.drawing(mode, view, model.as_param_vector(p)))
    for s in shapes:
        if not isinstance(s, SHAPE_TYPES):
            raise ModelError(f"the drawing of model {model.name!r} returned {type(s).__name__}; "
                             "allowed: Line, Spring, Circle, Polygon, Ground")
    return shapes


@dataclass
class Frames:
    """An animation: ``times`` (uniform), ``modes`` (names), ``scenes``
    (one list of shapes per frame), ``events`` ((t, name) of the run),
    ``bounds`` ({"x": [lo, hi], "y": ..., "z": ...} over all frames),
    ``dims`` (2 or 3), ``views`` (what a renderer shows: "side" x-z,
    "top" x-y, "front" y-z), ``window`` (per frame, the x-range a
    following camera shows; all equal to bounds["x"] when the whole run
    fits), ``states`` (per frame, the StateView drawn) and the run's
    ``outcome``.

    Attributes
    ----------
    times : numpy.ndarray
        The frame times (uniform).
    modes : list of str
        The mode of each frame.
    scenes : list of list
        The shapes of each frame.
    events : list of (float, str)
        The run's events.
    bounds : dict of str to [float, float]
        The box holding every frame.
    dims : {2, 3}
        Whether the shapes are planar.
    fps : float
        Frames per second of playback.
    speed : float
        Model time units per second of playback.
    views : tuple of str
        The projections shown ("side", "top", "front").
    window : list of [float, float]
        Per frame, the x-range a following camera shows.
    states : list of StateView
        Per frame, the state drawn.
    model : str
        The model's name.
    outcome : str
        How the run ended.
    """

    times: np.ndarray
    modes: list[str]
    scenes: list[list]
    events: list[tuple[float, str]]
    bounds: dict[str, list[float]]
    dims: int
    fps: float = 30.0
    speed: float = 1.0
    views: tuple[str, ...] = ("side",)
    window: list[list[float]] = field(default_factory=list)
    states: list[StateView] = field(default_factory=list)
    model: str = ""
    outcome: str = ""

    def __len__(self) -> int:
        return len(self.times)

    def event_before(self, t: float) -> tuple[float, str] | None:
        """The last event at or before ``t``."""
        last = None
        for e in self.events:
            if e[0] <= t:
                last = e
            else:
                break
        return last

    def to_json(self) -> dict:
        """Plain data for a page script (coordinates rounded to 1e-5 of the
        scene's size, which no screen resolves)."""
        extent = max(hi - lo for lo, hi in self.bounds.values()) or 1.0
        digits = max(0, 5 - int(math.floor(math.log10(extent))))
        return {
            "fps": self.fps,
            "speed": self.speed,
            "times": [round(float(t), 9) for t in self.times],
            "modes": list(self.modes),
            "events": [[round(float(t), 9), name] for t, name in self.events],
            "dims": self.dims,
            "bounds": {k: [float(v) for v in b] for k, b in self.bounds.items()},
            "frames": [[_rounded(s.to_json(), digits) for s in scene] for scene in self.scenes],
            "views": list(self.views),
            "window": [[round(a, digits), round(b, digits)] for a, b in self.window],
            "model": self.model,
            "outcome": self.outcome,
        }


def _rounded(obj, digits: int):
    if isinstance(obj, float):
        return round(obj, digits)
    if isinstance(obj, list):
        return [_rounded(v, digits) for v in obj]
    if isinstance(obj, dict):
        return {k: _rounded(v, digits) for k, v in obj.items()}
    return obj


def playback_speed(duration: float, seconds: float = PLAYBACK_SECONDS) -> float:
    """The default speed (model time units per second of playback) for a
    run lasting ``duration``: it plays in about ``seconds``, slowed down
    (a SLIP stride lasts a quarter of a second), never sped up past real
    time, and never slower than 1/50 of it."""
    if not (math.isfinite(duration) and duration > 0):
        return 1.0
    return min(1.0, max(duration / seconds, 0.02))


def frame_times(t0: float, t1: float, fps: float, speed: float) -> np.ndarray:
    dt = speed / fps
    n = int(math.floor((t1 - t0) / dt * (1 + 1e-12))) + 1
    if n > MAX_FRAMES:
        raise ModelError(f"the run ({t1 - t0:.6g} time units) needs {n} frames at fps = {fps:g}, "
                         f"speed = {speed:g}; allowed: at most {MAX_FRAMES} (raise speed or lower fps)")
    # the (1 + 1e-12) keeps a last frame that lands on t1 up to rounding; it must not pass t1
    return np.minimum(t0 + dt * np.arange(n), t1)


def frames(traj, fps: float = 30, speed: float | None = None, views=None) -> Frames:
    """The frames of ``traj`` at ``fps`` frames per second of playback,
    playing ``speed`` model time units per second (see the module
    docstring; default :func:`playback_speed` of the run's duration, about
    four seconds of playback).  ``views``: which projections a renderer
    shows (default "side" for a planar model, ("side", "top") for a 3D one).

    Parameters
    ----------
    traj : Trajectory
        A run of a model with a drawing.
    fps : float, optional
        Frames per second of playback.
    speed : float, optional
        Model time units per second of playback (default: about four seconds of playback).
    views : str or sequence of str, optional
        "side", "top" and/or "front".

    Returns
    -------
    Frames

    Raises
    ------
    ModelError
        The model declares no drawing, a view is unknown, the run has no finite
        state, or it would need too many frames.

    Examples
    --------
    >>> import locomotor as lm
    >>> from locomotor.viz import frames
    >>> fr = frames(lm.simulate("slip", section="apex", crossings=1), fps=25)
    >>> len(fr.times), fr.views, fr.dims, round(fr.speed, 4)
    (101, ('side',), 2, 0.0955)
    """
    fps = check_number("fps", fps, 0.0, 240.0, "high")
    if speed is None:
        speed = playback_speed(float(traj.t[-1]) - float(traj.t[0]))
    speed = check_number("speed", speed, 0.0, math.inf)
    model = traj.model
    if model.drawing is None:
        raise ModelError(f"model {model.name!r} declares no drawing (Model(drawing=...)); "
                         "it cannot be animated")
    times = frame_times(float(traj.t[0]), float(traj.t[-1]), fps, speed)
    xs, mode_ids = traj.sample(times)
    # a run that ended non-finite is shown up to its last finite state
    dims_at = np.array([model.modes[int(m)].dim for m in mode_ids])
    finite = np.array([np.all(np.isfinite(xs[j, :n])) for j, n in enumerate(dims_at)], dtype=bool)
    if not finite.all():
        keep = int(np.argmin(finite))
        if keep == 0:
            raise ModelError(f"the run of model {model.name!r} has no finite state to draw")
        times, xs, mode_ids = times[:keep], xs[:keep], mode_ids[:keep]
    entries = _entry_times(traj)
    p = model.as_param_vector(traj.params)
    event_times = np.array([e.t for e in traj.events])
    scenes, states, modes = [], [], []
    for j, tq in enumerate(times):
        i = int(np.searchsorted(traj.t, tq, side="right") - 1)
        mode = model.modes[int(mode_ids[j])]
        t_e, x_e = entries[i]
        past = traj.events[: int(np.searchsorted(event_times, tq, side="right"))]
        view = StateView(mode.states, xs[j], tq, tq - t_e, StateView(mode.states, x_e, t_e, 0.0), past)
        scenes.append(draw_state(model, mode.name, view, p))
        states.append(view)
        modes.append(mode.name)
    dims = max((dims_of(s) for scene in scenes for s in scene), default=2)
    if views is None:
        # a model drawn in the horizontal plane (z = 0 throughout, no ground) is seen from the top only
        flat = not any(isinstance(s, Ground) or any(point3(q)[2] != 0.0 for q in _anchors(s))
                       for scene in scenes for s in scene)
        views = ("side",) if dims == 2 else (("top",) if flat else ("side", "top"))
    views = tuple([views] if isinstance(views, str) else views)
    bad = [v for v in views if v not in VIEWS]
    if bad or not views:
        raise ModelError(f"views = {views!r}; allowed: one or more of {', '.join(VIEWS)}")
    bounds = scene_bounds(scenes)
    window = follow_window(scenes, bounds, fps)
    return Frames(times=times, modes=modes, scenes=scenes,
                  events=[(float(e.t), e.name) for e in traj.events], bounds=bounds, dims=dims,
                  fps=float(fps), speed=float(speed), views=views, window=window, states=states,
                  model=model.name, outcome=str(traj.outcome))


def _anchors(shape):
    """The points that place a shape (a circle's centre, a spring's ends)."""
    if isinstance(shape, (Line, Polygon)):
        return shape.points
    if isinstance(shape, Spring):
        return (shape.start, shape.end)
    if isinstance(shape, Circle):
        return (shape.center,)
    return ()


def scene_bounds(scenes) -> dict[str, list[float]]:
    """The box that holds every shape of every scene (and the ground under
    it), with a margin of 8 % of its height or width seen from the top, whichever is larger."""
    pts = np.array([q for scene in scenes for s in scene for q in shape_points(s)] or [(0.0, 0.0, 0.0)])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    grounds = [s for scene in scenes for s in scene if isinstance(s, Ground)]
    for g in grounds[:1]:
        z = [g.height(lo[0]), g.height(hi[0])]
        lo[2], hi[2] = min(lo[2], *z), max(hi[2], *z)
    margin = 0.08 * max(float(hi[2] - lo[2]), float(hi[1] - lo[1]), 1e-9)
    return {axis: [float(lo[k] - margin), float(hi[k] + margin)] for k, axis in enumerate("xyz")}


def follow_window(scenes, bounds, fps: float) -> list[list[float]]:
    """Per frame, the x-range a camera following the model shows: the
    whole run when it is at most three times as long as it is high (or as
    wide, seen from the top), else a window of that width centred on the
    scene, smoothed over a second of playback."""
    x_lo, x_hi = bounds["x"]
    span = max(bounds["z"][1] - bounds["z"][0], bounds["y"][1] - bounds["y"][0])
    own = []
    for scene in scenes:
        xs = [q[0] for s in scene for q in shape_points(s)]
        own.append((min(xs), max(xs)) if xs else (x_lo, x_hi))
    width = max(3.0 * span, 1.2 * max(b - a for a, b in own))
    if x_hi - x_lo <= width:
        return [[x_lo, x_hi] for _ in scenes]
    centre = np.array([(a + b) / 2 for a, b in own])
    k = min(max(1, int(fps)), len(centre) - 1)
    # point-reflected ends keep a steady advance steady up to the last frame
    padded = np.concatenate([2 * centre[0] - centre[k:0:-1], centre, 2 * centre[-1] - centre[-2:-k - 2:-1]])
    smooth = np.convolve(padded, np.ones(2 * k + 1) / (2 * k + 1), mode="valid")
    smooth = np.clip(smooth, x_lo + width / 2, x_hi - width / 2)
    return [[float(c - width / 2), float(c + width / 2)] for c in smooth]
