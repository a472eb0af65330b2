"""Return-map analysis: maps, fixed points, Jacobians, stability, continuation."""
from .continuation import Branch, continue_fixed_points, locate_crossing
from .returnmap import Iterates, MapResult, ReturnMap, ReturnMapError
from .stability import (
    FixedPointResult, Stability, find_fixed_point, jacobian_fd, jacobian_variational, stability,
)

__all__ = [
    "ReturnMap", "ReturnMapError", "MapResult", "Iterates", "FixedPointResult", "Stability",
    "find_fixed_point", "jacobian_fd", "jacobian_variational", "stability",
    "Branch", "continue_fixed_points", "locate_crossing",
]
