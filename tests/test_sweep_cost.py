"""What a sweep costs besides its points, and its warm starts: the store
written straight through zarr holds the bytes xarray's region writes give;
a point whose neighbour failed starts from the nearest solved point."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import locomotor as lm
from locomotor.sweep import compute
from locomotor.sweep.compute import compute_chunk, earlier_neighbours
from locomotor.sweep.spec import build_spec, chunk_slices, n_chunks, serpentine
from locomotor.sweep.store import ChunkWriter, prepare, template, variable_layout

xr = pytest.importorskip("xarray")
da = pytest.importorskip("dask.array")

GUESS = [0.97]


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_store_holds_the_bytes_of_xarrays_chunked_template_and_region_writes(tmp_path):
    grid = {"k": np.linspace(15e3, 35e3, 5), "alpha": np.linspace(66, 72, 4)}
    spec, model = build_spec("slip", grid, guess=GUESS, t_max=5.0, chunks=[2, 3])
    results = {i: compute_chunk(spec, "slip", {}, i) for i in range(n_chunks(spec))}
    # the reference: one dask block per zarr chunk, then to_zarr(region=...)
    ds = template(spec, model, lm.__version__)
    for name, var in ds.data_vars.items():
        chunks = var.encoding["chunks"]
        ds[name] = var.copy(data=var.data.rechunk(chunks))
        ds[name].encoding = {}
    ref = tmp_path / "ref.zarr"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds.to_zarr(str(ref), compute=False, mode="w-", consolidated=False, zarr_format=3)
        dims = tuple(d["name"] for d in spec["grid"])
        for index, arrays in results.items():
            sl = chunk_slices(spec, index)
            data, region = {}, dict(zip(dims, sl))
            for name, (trail, dtype, _) in variable_layout(spec).items():
                data[name] = xr.Variable(dims + trail, np.asarray(arrays[name], dtype=dtype))
                region.update({t: slice(None) for t in trail})
            xr.Dataset(data).to_zarr(str(ref), region=region, consolidated=False)
            done = xr.Dataset({"done": xr.Variable(dims, np.ones([s.stop - s.start for s in sl], dtype=bool))})
            done.to_zarr(str(ref), region=dict(zip(dims, sl)), consolidated=False)
    store = tmp_path / "s.zarr"
    prepare(store, spec, model, lm.__version__)
    writer = ChunkWriter(store, spec)
    for index, arrays in results.items():
        writer.write(index, arrays)
    got, want = _files(store), _files(ref)
    assert sorted(got) == sorted(want)
    assert [name for name in want if got[name] != want[name]] == []
    assert any(name.startswith("outcome/c/") for name in got)  # chunks were written, not only metadata


def test_earlier_neighbours_are_visited_before_and_one_grid_step_away():
    shape = (3, 4, 2)
    order = serpentine(shape)
    nb = earlier_neighbours(order, shape)
    assert nb.shape[0] == len(order)
    assert nb[0].tolist() == [-1] * nb.shape[1]
    for r in range(1, len(order)):
        assert nb[r, 0] == r - 1
        listed = [q for q in nb[r] if q >= 0]
        assert listed[1:] == sorted(listed[1:], reverse=True)   # visited last first
        for q in listed:
            assert q < r and np.abs(order[q] - order[r]).sum() == 1
        # and every earlier neighbour is listed
        earlier = [q for q in range(r) if np.abs(order[q] - order[r]).sum() == 1]
        assert sorted(listed) == earlier


# two rows of the SLIP's map, one chunk: the second row (visited backwards)
# fails at alpha index 8 (no step reduced the residual), and the point after
# it, index 7, has the solved point (0, 7) above it
K_ROWS = np.linspace(15e3, 35e3, 100)[35:37]
ALPHA_ROW = np.linspace(64, 74, 100)[::4]


def test_a_point_after_a_failure_starts_from_its_solved_neighbour_not_the_last_solved_one(monkeypatch):
    kw = dict(guess=GUESS, executor="serial", progress=False, t_max=5.0, chunks=[2, 25])
    grid = {"k": K_ROWS, "alpha": ALPHA_ROW}
    ds = lm.sweep("slip", grid, **kw)
    outcome, warm = ds.outcome.values, ds.warm_start.values
    assert outcome[1, 8] == 4 and not warm[1, 8]          # the failure, just before (1, 7) in serpentine order
    assert outcome[0, 7] == 0                              # the neighbour above, solved
    assert outcome[1, 7] == 0 and warm[1, 7]
    z = ds.fixed_point.values[1, 7, 0]
    assert abs(z - ds.fixed_point.values[0, 7, 0]) < 2e-3  # the neighbour's branch (high hops, y ~ 2 m)
    rm = lm.ReturnMap("slip", params={"k": K_ROWS[1], "alpha": ALPHA_ROW[7]}, t_max=5.0)
    assert abs(rm([z])[0] - z) < 1e-10
    # from the last solved point instead (1, 9: two steps back), as before
    # neighbours were passed, the chord fails and Newton from the guess does too
    monkeypatch.setattr(compute, "earlier_neighbours", lambda order, shape: (np.arange(len(order)) - 1)[:, None])
    before = lm.sweep("slip", grid, **kw)
    assert before.outcome.values[1, 7] != 0 and not before.warm_start.values[1, 7]
    # elsewhere the two agree where the previous point was solved
    same = np.ones(outcome.shape, dtype=bool)
    same[1, :8] = False
    assert np.array_equal(before.outcome.values[same], outcome[same])
    assert np.array_equal(before.fixed_point.values[same], ds.fixed_point.values[same], equal_nan=True)
