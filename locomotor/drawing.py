"""What a model's drawing is made of: plain shapes in world coordinates.

They live at the model layer, beside :mod:`locomotor.model`, so that a model
describes how it looks without importing the viz layer that renders it.

A model's ``drawing(mode, x, p)`` returns a list of these, in the model's
own length unit (metres for the dimensional models, leg lengths for the
dimensionless ones).  A point is ``(x, z)`` (horizontal, vertical) or
``(x, y, z)`` (forward, lateral, vertical); a 2-point is the 3-point
``(x, 0, z)``.  Shapes are data: one renderer (:mod:`locomotor.viz.render`
for files, the page script of :mod:`locomotor.viz.player`) draws them all,
from ``to_json()``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .model import ModelError

__all__ = ["Line", "Spring", "Circle", "Polygon", "Ground", "Shape", "shape_points", "point3", "dims_of"]


def _point(value, what: str) -> tuple[float, ...]:
    try:
        pt = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ModelError(f"{what} = {value!r} must be a point (x, z) or (x, y, z) of numbers") from None
    if len(pt) not in (2, 3):
        raise ModelError(f"{what} = {value!r} has {len(pt)} coordinates; allowed: 2 (x, z) or 3 (x, y, z)")
    if not all(math.isfinite(v) for v in pt):
        raise ModelError(f"{what} = {value!r} must be finite")
    return pt


def _points(values, what: str, least: int) -> tuple[tuple[float, ...], ...]:
    pts = tuple(_point(v, f"{what}[{i}]") for i, v in enumerate(values))
    if len(pts) < least:
        raise ModelError(f"{what} has {len(pts)} points; allowed: at least {least}")
    return pts


def _positive(value, what: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ModelError(f"{what} = {value!r} is out of range; allowed: (0, inf)")
    return v


def point3(pt) -> tuple[float, float, float]:
    """A point as (x, y, z): a 2-point (x, z) lies in the plane y = 0.

    Parameters
    ----------
    pt : tuple of float
        (x, z) or (x, y, z).

    Returns
    -------
    tuple of float
        (x, y, z).

    Examples
    --------
    >>> from locomotor.drawing import point3
    >>> point3((1.0, 2.0))
    (1.0, 0.0, 2.0)
    """
    return (pt[0], 0.0, pt[1]) if len(pt) == 2 else tuple(pt)


@dataclass(frozen=True)
class Line:
    """A polyline through ``points``.

    Parameters
    ----------
    points : sequence of (x, z) or (x, y, z)
        The vertices (at least two).
    color : str, optional
        A CSS colour.
    width : float, optional
        The line width in pixels (> 0).

    Raises
    ------
    ModelError
        A point is not numbers, there are fewer than two, or the width is not positive.
    """

    points: tuple
    color: str = "black"
    width: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "points", _points(self.points, "Line.points", 2))
        object.__setattr__(self, "width", _positive(self.width, "Line.width"))

    def to_json(self) -> dict:
        return {"kind": "line", "points": [list(p) for p in self.points], "color": self.color,
                "width": self.width}


@dataclass(frozen=True)
class Spring:
    """A spring from ``start`` to ``end``, drawn as a zigzag of ``coils``
    coils of half-width ``radius`` between two short straight ends.

    Parameters
    ----------
    start, end : (x, z) or (x, y, z)
        The ends.
    coils : int, optional
        The number of coils (>= 1).
    radius : float, optional
        The zigzag's half-width (> 0).
    color : str, optional
        A CSS colour.
    width : float, optional
        The line width in pixels (> 0).

    Raises
    ------
    ModelError
        An end is not a point, or coils, radius or width is out of range.
    """

    start: tuple
    end: tuple
    coils: int = 6
    radius: float = 0.04
    color: str = "black"
    width: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "start", _point(self.start, "Spring.start"))
        object.__setattr__(self, "end", _point(self.end, "Spring.end"))
        if not (isinstance(self.coils, int) and self.coils >= 1):
            raise ModelError(f"Spring.coils = {self.coils!r} is out of range; allowed: an integer >= 1")
        object.__setattr__(self, "radius", _positive(self.radius, "Spring.radius"))
        object.__setattr__(self, "width", _positive(self.width, "Spring.width"))

    @property
    def length(self) -> float:
        return math.dist(point3(self.start), point3(self.end))

    def to_json(self) -> dict:
        return {"kind": "spring", "start": list(self.start), "end": list(self.end), "coils": self.coils,
                "radius": self.radius, "color": self.color, "width": self.width}


@dataclass(frozen=True)
class Circle:
    """A circle (a disc with ``fill``) of ``radius`` about ``center``.

    Parameters
    ----------
    center : (x, z) or (x, y, z)
        The centre.
    radius : float
        The radius (> 0).
    color : str, optional
        A CSS colour of the outline.
    fill : str, optional
        A CSS colour inside (None: not filled).
    width : float, optional
        The line width in pixels (> 0).

    Raises
    ------
    ModelError
        The centre is not a point, or radius or width is not positive.
    """

    center: tuple
    radius: float
    color: str = "black"
    fill: str | None = None
    width: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "center", _point(self.center, "Circle.center"))
        object.__setattr__(self, "radius", _positive(self.radius, "Circle.radius"))
        object.__setattr__(self, "width", _positive(self.width, "Circle.width"))

    def to_json(self) -> dict:
        return {"kind": "circle", "center": list(self.center), "radius": self.radius, "color": self.color,
                "fill": self.fill, "width": self.width}


@dataclass(frozen=True)
class Polygon:
    """A closed polygon through ``points`` (filled with ``fill``).

    Parameters
    ----------
    points : sequence of (x, z) or (x, y, z)
        The vertices (at least three).
    color : str, optional
        A CSS colour of the outline.
    fill : str, optional
        A CSS colour inside (None: not filled).
    width : float, optional
        The line width in pixels (> 0).

    Raises
    ------
    ModelError
        A point is not numbers, there are too few, or the width is not positive.
    """

    points: tuple
    color: str = "black"
    fill: str | None = None
    width: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "points", _points(self.points, "Polygon.points", 3))
        object.__setattr__(self, "width", _positive(self.width, "Polygon.width"))

    def to_json(self) -> dict:
        return {"kind": "polygon", "points": [list(p) for p in self.points], "color": self.color,
                "fill": self.fill, "width": self.width}


@dataclass(frozen=True)
class Ground:
    """The ground line z = offset + x tan(slope) (slope in radians,
    positive uphill in +x), drawn across the whole view; in a top view it
    is not drawn.

    Parameters
    ----------
    slope : float, optional
        The slope in radians, in (-pi/2, pi/2).
    offset : float, optional
        The height at x = 0.
    color : str, optional
        A CSS colour.

    Raises
    ------
    ModelError
        The slope is out of range or the offset not finite.
    """

    slope: float = 0.0
    offset: float = 0.0
    color: str = "#7a6a58"

    def __post_init__(self):
        slope, offset = float(self.slope), float(self.offset)
        if not (math.isfinite(slope) and abs(slope) < math.pi / 2):
            raise ModelError(f"Ground.slope = {self.slope!r} rad is out of range; allowed: (-pi/2, pi/2)")
        if not math.isfinite(offset):
            raise ModelError(f"Ground.offset = {self.offset!r} must be finite")
        object.__setattr__(self, "slope", slope)
        object.__setattr__(self, "offset", offset)

    def height(self, x: float) -> float:
        return self.offset + x * math.tan(self.slope)

    def to_json(self) -> dict:
        return {"kind": "ground", "slope": self.slope, "offset": self.offset, "color": self.color}


Shape = Line | Spring | Circle | Polygon | Ground


def shape_points(shape) -> list[tuple[float, float, float]]:
    """The 3-points a shape reaches (a circle's extremes along each axis);
    none for the ground, which spans any view.

    Parameters
    ----------
    shape : Line, Spring, Circle, Polygon or Ground
        The shape.

    Returns
    -------
    list of (float, float, float)

    Examples
    --------
    >>> from locomotor.drawing import Circle, shape_points
    >>> shape_points(Circle((0.0, 1.0), 0.5))
    [(-0.5, 0.0, 1.0), (0.5, 0.0, 1.0), (0.0, -0.5, 1.0), (0.0, 0.5, 1.0), (0.0, 0.0, 0.5), (0.0, 0.0, 1.5)]
    """
    if isinstance(shape, (Line, Polygon)):
        return [point3(p) for p in shape.points]
    if isinstance(shape, Spring):
        return [tuple(v + s * shape.radius * (i == k) for k, v in enumerate(point3(end)))
                for end in (shape.start, shape.end) for i in range(3) for s in (-1, 1)]
    if isinstance(shape, Circle):
        c, r = point3(shape.center), shape.radius
        return [tuple(v + s * r * (i == k) for k, v in enumerate(c)) for i in range(3) for s in (-1, 1)]
    return []


def dims_of(shape) -> int:
    """2 when every point of the shape is an (x, z) pair, else 3.

    Parameters
    ----------
    shape : Line, Spring, Circle, Polygon or Ground
        The shape.

    Returns
    -------
    int
    """
    if isinstance(shape, (Line, Polygon)):
        return max(len(p) for p in shape.points)
    if isinstance(shape, Spring):
        return max(len(shape.start), len(shape.end))
    if isinstance(shape, Circle):
        return len(shape.center)
    return 2
