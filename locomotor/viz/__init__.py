"""Seeing a gait: model drawings as plain shapes, frames resampled at
uniform times from a run's dense output, an HTML player (no network) and
a matplotlib renderer for .gif/.mp4 files.

A model declares ``Model(drawing=fn)`` with ``fn(mode, x, p) -> [shapes]``
(:mod:`locomotor.drawing`); nothing else is needed to animate it.
"""
from ..drawing import Circle, Ground, Line, Polygon, Spring
from .frames import Frames, StateView, draw_state, frames
from .player import html_page, html_player
from . import notebook as notebook  # attaches the notebook views to the result objects
from .render import Animation, animate, save_animation

__all__ = ["Frames", "StateView", "draw_state", "frames", "html_page", "html_player",
           "Circle", "Ground", "Line", "Polygon", "Spring", "Animation", "animate", "save_animation"]
