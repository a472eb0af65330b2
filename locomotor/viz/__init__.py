"""Seeing a gait: model drawings as plain shapes, frames resampled at
uniform times from a run's dense output, an HTML player (no network) and
a matplotlib renderer for .gif/.mp4 files.

A model declares ``Model(drawing=fn)`` with ``fn(mode, x, p) -> [shapes]``
(:mod:`locomotor.viz.shapes`); nothing else is needed to animate it.
"""
from .frames import Frames, StateView, draw_state, frames
from .player import html_page, html_player
from .shapes import Circle, Ground, Line, Polygon, Spring

__all__ = ["Frames", "StateView", "draw_state", "frames", "html_page", "html_player",
           "Circle", "Ground", "Line", "Polygon", "Spring", "Animation", "animate", "save_animation"]


def __getattr__(name):
    # matplotlib is imported only by what draws files
    if name in ("Animation", "animate", "save_animation"):
        from . import render
        return getattr(render, name)
    raise AttributeError(name)
