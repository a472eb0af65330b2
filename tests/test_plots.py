"""Figures draw what they say they draw."""
import numpy as np

import locomotor as lm
from locomotor.plots import plot_iterates, pyplot


def test_cobweb_shows_the_return_map_itself():
    rm = lm.ReturnMap("slip", "apex")
    it = rm.iterate([0.97], 6)
    ax = plot_iterates(it, rm.coords, rmap=rm)
    curve = next(line for line in ax.lines if line.get_label() == "return map")
    zs, values = curve.get_xdata(), curve.get_ydata()
    lo, hi = np.min(it.z), np.max(it.z)
    assert zs[0] < lo and zs[-1] > hi and len(zs) >= 100
    # the drawn curve is the map: one point at a time, and through every iterate
    for k in (0, len(zs) // 2, len(zs) - 1):
        assert abs(values[k] - rm.step([zs[k]]).z[0]) < 1e-12
    np.testing.assert_allclose(np.interp(it.z[:-1, 0], zs, values), it.z[1:, 0], atol=1e-4)
    pyplot().close(ax.figure)
