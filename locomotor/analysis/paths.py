"""Plane paths read off a run: where a polyline (a foot's path, a body's)
crosses itself."""
from __future__ import annotations

import numpy as np

__all__ = ["self_intersections"]


def self_intersections(path: np.ndarray) -> list[tuple[int, int, np.ndarray]]:
    """(i, j, point) for every crossing of segment i with a later,
    non-adjacent segment j of a polyline."""
    a, b = path[:-1], path[1:]
    out = []
    for i in range(len(a) - 2):
        p0, r = a[i], b[i] - a[i]
        q0, s = a[i + 2:], b[i + 2:] - a[i + 2:]
        den = r[0] * s[:, 1] - r[1] * s[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((q0[:, 0] - p0[0]) * s[:, 1] - (q0[:, 1] - p0[1]) * s[:, 0]) / den
            u = ((q0[:, 0] - p0[0]) * r[1] - (q0[:, 1] - p0[1]) * r[0]) / den
        for k in np.flatnonzero((den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)):
            out.append((i, i + 2 + int(k), p0 + t[k] * r))
    return out
