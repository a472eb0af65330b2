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


def test_sweep_maps_of_a_ratio_to_one_are_log_scaled_about_one_and_blank_where_newton_failed():
    """max |lambda| from 0.06 to 12.5: a log scale symmetric about 1 (a linear one from the minimum
    painted a single unstable cell and left the rest one colour); a fixed point is drawn only where
    one was found, not Newton's last iterate where it failed."""
    import report_pages as pages
    from matplotlib.colors import LogNorm

    from locomotor.plots import plot_sweep

    ds, store = pages.sweep_store()
    ax = plot_sweep(str(store), "max_modulus")
    mesh = ax.collections[0]
    assert isinstance(mesh.norm, LogNorm)
    assert abs(np.log10(mesh.norm.vmin) + np.log10(mesh.norm.vmax)) < 1e-12    # 1 in the middle
    finite = ds.max_modulus.values[np.isfinite(ds.max_modulus.values) & (ds.verdict.values >= 0)]
    assert finite.min() < 0.5 and finite.max() > 2
    assert abs(mesh.norm.vmax - max(finite.max(), 1 / finite.min())) < 1e-9 * mesh.norm.vmax
    bar = ax.figure.axes[-1]
    assert "log scale, white at 1" in bar.get_ylabel() and "Largest eigenvalue modulus" in ax.get_title()
    pyplot().close(ax.figure)
    ax = plot_sweep(str(store), "fixed_point[y]")
    drawn = ax.collections[0].get_array()
    shown = ~np.ma.getmaskarray(drawn).reshape(ds.verdict.shape)
    np.testing.assert_array_equal(shown, ds.verdict.values >= 0)
    pyplot().close(ax.figure)
