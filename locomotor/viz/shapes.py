"""The shapes of a model's drawing, for code that draws them.

They are defined at the model layer (:mod:`locomotor.drawing`), so that
models need not import this package; these are the same objects.
"""
from ..drawing import Circle, Ground, Line, Polygon, Shape, Spring, dims_of, point3, shape_points

__all__ = ["Line", "Spring", "Circle", "Polygon", "Ground", "Shape", "shape_points", "point3", "dims_of"]
