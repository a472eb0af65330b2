"""The Python objects a user holds: short reprs that name the thing and its
key numbers (not the whole model with its function addresses), tables by
their natural index, labelled sweep datasets, one continuation API."""
import warnings

import numpy as np
import pytest

import locomotor as lm


@pytest.fixture(scope="module")
def slip_run():
    return lm.simulate("slip", section="apex", crossings=3)


def test_a_trajectory_repr_is_short_and_names_its_numbers(slip_run):
    text = repr(slip_run)
    assert len(text) < 400 and "0x" not in text                      # it was 13,823 characters
    assert text.startswith("<Trajectory slip: completed")
    assert f"{slip_run.t_final:.6g}" in text and f"{len(slip_run.events)} events" in text
    assert f"{len(slip_run.t)} samples" in text and "3 crossings" in text
    assert f"y={slip_run.x_final[1]:.6g}" in text


def test_a_trajectory_as_a_table_and_a_dataset_is_indexed_by_time(slip_run):
    df = slip_run.to_dataframe()
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.values, slip_run.t)
    np.testing.assert_array_equal(df["y"].values, slip_run.state("y"))
    assert list(df["mode"].cat.categories) == list(slip_run.mode_names)
    ds = slip_run.to_xarray()
    np.testing.assert_array_equal(ds.t.values, slip_run.t)
    np.testing.assert_array_equal(ds.vy.values, slip_run.state("vy"))
    assert set(ds["mode"].values.tolist()) == {"flight", "stance"} and ds.attrs["model"] == "slip"
    # a time repeats at each event (before and after it): dropping the duplicates leaves the state after
    after = ds.drop_duplicates("t", keep="last")
    touchdown = slip_run.events_named("touchdown")[0]
    assert str(after.sel(t=touchdown.t)["mode"].values) == "stance"


def test_map_and_fixed_point_reprs_name_the_section_and_the_numbers():
    rm = lm.ReturnMap("slip", params={"k": 21000.0})
    text = repr(rm)
    assert "ReturnMap slip, section apex" in text and "z = (y)" in text
    assert "k = 21000 (others default)" in text and "E = " in text and "0x" not in text
    fp = lm.find_fixed_point(rm, [0.97])
    text = repr(fp)
    assert text.startswith(f"<FixedPointResult converged in {fp.iterations} iterations")
    assert f"y={fp.z[0]:.8g}" in text
    st = lm.stability(rm, fp)
    text = repr(st)
    assert text.startswith(f"<Stability {st.verdict}: max |lambda| = {st.max_modulus:.6g}")
    assert len(text) < 300
    it = rm.iterate(fp.z, 4)
    assert repr(it).startswith("<Iterates: 4 returns") and f"{fp.z[0]:.8g}" in repr(it)


def test_a_failed_fixed_point_repr_says_why():
    fp = lm.find_fixed_point(lm.ReturnMap("slip", params={"k": 25000.0}), [0.97])
    assert not fp.converged and "NOT converged" in repr(fp) and fp.message in repr(fp)


@pytest.fixture(scope="module")
def walker_branch():
    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.012})
    return lm.continuation(rm, "gamma", 0.012, 0.0165, [0.22, -0.22], max_points=60)


def test_continuation_reprs_are_summaries(walker_branch):
    text = repr(walker_branch)
    assert len(text) < 500 and "0x" not in text and "tangent" not in text
    assert text.startswith("<ContinuationResult simplest-walker, section heelstrike: period-1 branch in gamma")
    pd = walker_branch.special("period-doubling")[0]
    assert f"PD at gamma = {pd.param:.8g}" in text and "reached the range end" in text
    assert f"{len(walker_branch.points)} points" in text
    assert repr(pd).startswith(f"<SpecialPoint PD (period-doubling) at {pd.param:.10g}")
    p = walker_branch.points[0]
    assert repr(p).startswith(f"<ContinuationPoint at {p.param:.10g}") and p.verdict in repr(p)


def test_continue_fixed_points_is_deprecated_with_a_pointer_and_its_branch_tabulates():
    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})
    with pytest.warns(DeprecationWarning, match="use locomotor.continuation"):
        branch = lm.continue_fixed_points(rm, "gamma", [0.009, 0.010, 0.011], [0.2, -0.2])
    text = repr(branch)
    assert text.startswith("<Branch in gamma: 3 fixed points from 0.009 to 0.011 (3 stable)>")
    df = branch.to_dataframe()
    assert df.index.name == "gamma" and list(df.index) == [0.009, 0.010, 0.011]
    np.testing.assert_allclose(df["theta"].values, [z[0] for z in branch.points])
    np.testing.assert_allclose(df["max_modulus"].values, [s.max_modulus for s in branch.stabilities])
    # Garcia et al. (1998): theta* = 0.20031 at gamma = 0.009
    assert abs(df.loc[0.009, "theta"] - 0.20031) < 1e-5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lm.continuation(rm, "gamma", 0.009, 0.0095, [0.2, -0.2], max_points=3)   # the one API: no warning


def test_sweep_dims_are_labelled_and_messages_are_a_data_array(tmp_path):
    grid = {"k": [18000.0, 20000.0], "alpha": [67.0, 68.0]}
    store = tmp_path / "s.zarr"
    lm.sweep("slip", grid, guess=[0.97], t_max=5.0, executor="serial", progress=False, store=str(store))
    for ds in (lm.open_sweep(str(store)),
               lm.sweep("slip", grid, guess=[0.97], t_max=5.0, executor="serial", progress=False)):
        assert list(ds.coordinate.values) == ["y"] and list(ds.eig.values) == [0]
        y = ds.fixed_point.sel(coordinate="y")
        assert y.dims == ("k", "alpha")
        rm = lm.ReturnMap("slip", params={"k": 20000.0, "alpha": 68.0})
        assert abs(float(y.sel(k=20000.0, alpha=68.0)) - lm.find_fixed_point(rm, [0.97]).z[0]) < 1e-9
        assert ds.jacobian.sel(coordinate="y", coordinate_in="y").shape == (2, 2)
        msg = lm.sweep_messages(ds)
        assert msg.dims == ds.done.dims and msg.name == "message"
        assert str(msg.sel(k=20000.0, alpha=68.0).values) == "converged"


class _NoisyAffineMap:
    """R(z) = z* + A (z - z*) + noise: a return map whose own error (up to
    ``noise``, drawn afresh at every evaluation from a seeded generator, as
    an integration's error changes with every step pattern) lies above
    Newton's tol."""
    dim, coords = 2, ("a", "b")
    centre = np.array([0.3, -0.7])
    A = np.array([[0.5, 0.2], [0.0, -0.3]])

    def __init__(self, noise, seed=1):
        self.noise = noise
        self.rng = np.random.default_rng(seed)

    def point(self, z):
        return np.asarray(z, dtype=float)

    def batch(self, Z):
        out = self.centre + (Z - self.centre) @ self.A.T + self.noise * self.rng.uniform(-1.0, 1.0, Z.shape)
        n = len(Z)
        return out, np.ones(n), np.full(n, lm.engine.status.SECTION)


def test_newton_stops_at_the_accuracy_of_a_noisy_map():
    from locomotor.engine.batch import STALLED_ITERATIONS

    for seed in range(6):
        fp = lm.find_fixed_point(_NoisyAffineMap(1e-10, seed), [1.0, 1.0])
        assert fp.converged and fp.message.startswith("converged to the map's accuracy"), (seed, fp.message)
        # not 22-40 iterations of wandering at 1e-10 (measured without the rule; one of the six ran out)
        assert fp.iterations <= 3 + 2 * STALLED_ITERATIONS, (seed, fp.iterations)
        assert np.max(np.abs(fp.z - _NoisyAffineMap.centre)) < 1e-9 and fp.residual < 1e-9
    exact = lm.find_fixed_point(_NoisyAffineMap(0.0), [1.0, 1.0])
    assert exact.message == "converged" and np.max(np.abs(exact.z - _NoisyAffineMap.centre)) < 1e-12
