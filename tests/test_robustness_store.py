"""Basins and viability kernels on the sweep machinery: computed in chunks
they are the grid computed whole, bit for bit; a store resumed after an
interruption (simulated, then a real SIGKILL of the command) has the bytes
of an uninterrupted one; a rerun on a complete store computes nothing and
prints the same result; a store of another spec is refused.  Then the
report pages: the legend shows only the outcomes the grid has, with their
counts, and a grid where nothing converges says so."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.analysis import robustness as rb
from locomotor.cli import main
from locomotor.report import basin_report, viability_report
from locomotor.sweep import open_sweep
from locomotor.sweep.compute import compute_chunk
from locomotor.sweep import spec as sweep_spec
from locomotor.sweep.spec import basin_spec, chunk_slices, n_chunks
from locomotor.sweep.store import ChunkWriter, prepare

pytest.importorskip("xarray")
pytest.importorskip("zarr")

GAMMA = 0.009
# a grid around the walker's gait at gamma = 0.009 with converging and failing points
THETA = np.linspace(0.17, 0.23, 7)
THETA_DOT = np.linspace(-0.23, -0.17, 6)


@pytest.fixture(scope="module")
def walker():
    rm = lm.ReturnMap("simplest-walker", params={"gamma": GAMMA})
    fp = lm.find_fixed_point(rm, [0.2, -0.2])
    assert fp.converged and fp.iterations >= 2
    return rm, fp


def _tree(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def _same_basin(a, b):
    for name in ("label", "returns", "period", "status"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert getattr(a, name).dtype == getattr(b, name).dtype, name


def test_a_basin_in_chunks_is_the_basin_computed_whole(walker, tmp_path):
    rm, fp = walker
    grid = {"theta": THETA, "theta_dot": THETA_DOT}
    whole = rb.basin(rm, fp, grid, max_returns=30)
    counts = whole.counts()
    assert counts["converges"] >= 2 and counts["fails"] >= 2     # the comparison covers both outcomes
    chunked = lm.basin(rm, fp, grid, max_returns=30, store=tmp_path / "b.zarr", executor="serial", chunks=[3, 4])
    _same_basin(whole, chunked)
    assert chunked.points_computed == whole.label.size and chunked.store == str(tmp_path / "b.zarr")
    assert chunked.area == whole.area and chunked.boundary_distance == whole.boundary_distance
    in_memory = lm.basin(rm, fp, grid, max_returns=30, executor="serial", chunks=[2, 5])
    _same_basin(whole, in_memory)
    ds = open_sweep(tmp_path / "b.zarr")
    spec = json.loads(ds.attrs["sweep_spec"])
    assert spec["job"] == "basin" and spec["algorithm"] == {"basin": rb.BASIN_ALGORITHM}
    assert ds.label.attrs["flag_meanings"].split() == ["converges", "other_orbit", "fails", "undecided"]
    # the failing points' terminal event, from the stored status
    i = tuple(np.argwhere(chunked.label == rb.FAILS)[0])
    assert "fell" in chunked.outcome(i)


def test_a_basin_store_resumed_after_an_interruption_has_the_bytes_of_an_uninterrupted_one(walker, tmp_path):
    """The interruption simulated: some chunks stored, one written but not
    flagged done (a kill between its data and its flags), with other
    numbers than its own; the resumed store is the uninterrupted one."""
    rm, fp = walker
    grid = {"theta": THETA, "theta_dot": THETA_DOT}
    whole = tmp_path / "whole.zarr"
    lm.basin(rm, fp, grid, max_returns=30, store=whole, executor="serial", chunks=[2, 3])
    broken = tmp_path / "broken.zarr"
    axes, _ = rb.grid_axes(rm, grid)
    spec = basin_spec(rm, fp.z, axes, max_returns=30, tol=1e-6, max_period=8, chunks=[2, 3])
    total = n_chunks(spec)
    assert total == 8
    prepare(broken, spec, rm.model, lm.__version__)
    writer = ChunkWriter(broken, spec)
    for index in (0, 3, 5):
        writer.write(index, compute_chunk(spec, "simplest-walker", {}, index))
    half = compute_chunk(spec, "simplest-walker", {}, 6)
    for name, arr in half.items():
        writer.arrays[name][chunk_slices(spec, 6)] = np.full_like(arr, 3)
    stamps = {p: p.stat().st_mtime_ns for p in (broken / "done" / "c").rglob("*") if p.is_file()}
    assert len(stamps) == 3
    resumed = lm.basin(rm, fp, grid, max_returns=30, store=broken, executor="serial", chunks=[2, 3])
    assert resumed.points_computed == THETA.size * THETA_DOT.size - 3 * 6
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())   # stored chunks are not computed again
    assert _tree(broken) == _tree(whole)
    again = lm.basin(rm, fp, grid, max_returns=30, store=broken, executor="serial", chunks=[2, 3])
    assert again.points_computed == 0
    _same_basin(again, resumed)


def test_a_basin_store_of_another_spec_is_refused(walker, tmp_path, monkeypatch):
    rm, fp = walker
    store = tmp_path / "b.zarr"
    grid = {"theta": THETA[:3], "theta_dot": THETA_DOT[:2]}
    lm.basin(rm, fp, grid, max_returns=5, store=store, executor="serial")
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(the values of grid 'theta' differ\)"):
        lm.basin(rm, fp, {"theta": THETA[1:4], "theta_dot": THETA_DOT[:2]}, max_returns=5, store=store,
                 executor="serial")
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(basin.max_returns: stored 5, now 6\)"):
        lm.basin(rm, fp, grid, max_returns=6, store=store, executor="serial")
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(params.gamma"):
        lm.basin(rm.with_params(gamma=0.0091), fp, grid, max_returns=5, store=store, executor="serial")
    # a store written by another version of the rule
    monkeypatch.setattr(sweep_spec, "BASIN_ALGORITHM", rb.BASIN_ALGORITHM + 1)
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(algorithm.basin: stored 1, now 2\)"):
        lm.basin(rm, fp, grid, max_returns=5, store=store, executor="serial")
    monkeypatch.undo()
    # the command line: one line, exit status 2, as the sweep command refuses a store
    args = ["basin", "simplest-walker", "--param", f"gamma={GAMMA}", "--guess", "theta=0.2", "--guess",
            "theta_dot=-0.2", "--grid", "theta=0.1:0.3:3", "--grid", "theta_dot=-0.3:-0.1:2", "--store", str(store)]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2 and res.output.count("\n") == 1 and "holds a different sweep" in res.output
    res = CliRunner().invoke(main, ["basin", "rimless-wheel", "--grid", "omega=1:2:3", "--store", str(store)])
    assert res.exit_code == 2 and "holds a different sweep (model: stored 'simplest-walker', now 'rimless-wheel')" \
        in res.output
    sweep_store = tmp_path / "s.zarr"
    lm.sweep("rimless-wheel", {"gamma": [0.1, 0.12]}, store=sweep_store, executor="serial")
    res = CliRunner().invoke(main, ["basin", "rimless-wheel", "--grid", "omega=1:2:3", "--store", str(sweep_store)])
    assert res.exit_code == 2 and res.output.count("\n") == 1
    assert "holds a different sweep (job: stored 'fixed-point', now 'basin')" in res.output
    res = CliRunner().invoke(main, ["basin", "rimless-wheel", "--grid", "omega=1:2:3", "--chunk", "theta=2"])
    assert res.exit_code == 2 and "--chunk 'theta': allowed: a grid dimension (omega)" in res.output


def test_the_viability_kernel_in_chunks_is_the_kernel_computed_whole(tmp_path):
    rm = lm.ReturnMap("slip", "apex", t_max=5.0)
    ys, alphas = np.linspace(0.8, 1.3, 14), np.linspace(60.0, 76.0, 9)
    whole = rb.viability(rm, {"y": ys}, "alpha", alphas)
    assert 0 < whole.kernel.sum() < ys.size
    stored = lm.viability(rm, {"y": ys}, "alpha", alphas, store=tmp_path / "v.zarr", executor="serial",
                          chunks=[5, 4])
    for name in ("next_index", "viable", "kernel", "measure"):
        assert np.array_equal(getattr(whole, name), getattr(stored, name)), name
    assert stored.sweeps == whole.sweeps and stored.points_computed == ys.size * alphas.size
    again = lm.viability(rm, {"y": ys}, "alpha", alphas, store=tmp_path / "v.zarr", executor="serial",
                         chunks=[5, 4])
    assert again.points_computed == 0 and np.array_equal(again.kernel, whole.kernel)
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(the values of grid 'alpha' differ\)"):
        lm.viability(rm, {"y": ys}, "alpha", alphas[:-1], store=tmp_path / "v.zarr", executor="serial",
                     chunks=[5, 4])


# --- the command, killed and resumed ------------------------------------------

BASIN_ARGS = ["basin", "simplest-walker", "--param", f"gamma={GAMMA}", "--guess", "theta=0.2", "--guess",
              "theta_dot=-0.2", "--grid", "theta=0.17:0.23:12", "--grid", "theta_dot=-0.23:-0.17:5",
              "--returns", "30", "--chunk", "theta=1", "--workers", "1"]


def _cli(*args):
    return subprocess.Popen([sys.executable, "-m", "locomotor.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _wait_for_chunks(store: Path, count: int, proc, timeout=120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        done = store / "done" / "c"
        if done.exists() and sum(1 for p in done.rglob("*") if p.is_file()) >= count:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.005)
    raise AssertionError("the basin stored no chunk in time")


@pytest.mark.kill_resume
def test_a_killed_basin_command_resumes_to_the_uninterrupted_store_and_a_rerun_computes_nothing(tmp_path):
    whole, broken = tmp_path / "whole.zarr", tmp_path / "broken.zarr"
    ref = _cli(*BASIN_ARGS, "--store", str(whole))
    out_whole, err = ref.communicate(timeout=300)
    assert ref.returncode == 0, err
    assert "converges" in out_whole and "60 points computed this run" in err

    proc = _cli(*BASIN_ARGS, "--store", str(broken))
    _wait_for_chunks(broken, 3, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    stored = int(open_sweep(broken).done.values.sum())
    assert 0 < stored < 60
    stamps = {p: p.stat().st_mtime_ns for p in (broken / "done" / "c").rglob("*") if p.is_file()}

    proc = _cli(*BASIN_ARGS, "--store", str(broken))
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert f"{60 - stored} points computed this run" in err
    assert out == out_whole
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())
    assert _tree(broken) == _tree(whole)

    tree = {p: p.stat().st_mtime_ns for p in broken.rglob("*") if p.is_file()}
    proc = _cli(*BASIN_ARGS, "--store", str(broken), "--json")
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "0 points computed this run" in err
    assert {p: p.stat().st_mtime_ns for p in broken.rglob("*") if p.is_file()} == tree   # nothing written
    res = json.loads(out)
    assert res["store"] == str(broken) and sum(res["counts"].values()) == 60


# --- the report pages -----------------------------------------------------------

def _legend(html: str) -> dict[str, int]:
    import re

    return {m.group(1): int(m.group(2))
            for m in re.finditer(r'class="lm-legend" data-label="([^"]+)" data-count="(\d+)"', html)}


def test_the_basin_page_shows_the_outcomes_the_grid_has_with_their_counts(walker):
    rm, fp = walker
    b = rb.basin(rm, fp, {"theta": THETA, "theta_dot": THETA_DOT}, max_returns=30)
    html = basin_report(b)
    present = {k: v for k, v in b.counts().items() if v}
    assert _legend(html) == present and "undecided" not in _legend(html)
    assert html.count('class="lm-cell"') == 2 * b.label.size       # the outcome map and the returns map
    assert html.count('class="lm-fixed-point"') == 2
    assert f"theta = {fp.z[0]:.10g}" in html and "at most 30" in html and "gamma = 0.009" in html
    assert f"{present['converges']} of {b.label.size} grid points" in html


def test_a_basin_where_nothing_is_decided_or_everything_fails_says_so():
    rm = lm.ReturnMap("rimless-wheel", "impact")
    fp = lm.find_fixed_point(rm, [2.5])
    undecided = rb.basin(rm, fp, {"omega": np.linspace(fp.z[0] + 0.3, fp.z[0] + 1.0, 8)}, max_returns=1)
    assert undecided.counts()["undecided"] == 8
    html = basin_report(undecided)
    assert "Every one of the 8 grid points is undecided" in html
    assert _legend(html) == {"undecided": 8}
    assert "Returns to converge" not in html
    assert "the fixed point lies outside this grid" in html and 'class="lm-fixed-point"' not in html
    fails = rb.basin(rm, fp, {"omega": np.linspace(0.05, 0.3, 6)}, max_returns=10)
    assert fails.counts()["fails"] == 6
    html = basin_report(fails)
    assert "Every one of the 6 grid points fails" in html and _legend(html) == {"fails": 6}


def test_the_basin_and_viability_commands_write_their_pages(tmp_path):
    res = CliRunner().invoke(main, ["basin", "rimless-wheel", "--grid", "omega=0.05:3:30", "--returns", "60",
                                    "--html", str(tmp_path / "b.html"), "--json"])
    assert res.exit_code == 0, res.output
    html = (tmp_path / "b.html").read_text()
    counts = {k: v for k, v in json.loads(res.stdout)["counts"].items() if v}
    assert html.startswith("<!DOCTYPE html>") and 'data-report="basin"' in html and _legend(html) == counts
    res = CliRunner().invoke(main, ["viability", "slip", "--grid", "y=0.8:1.3:14", "--action", "alpha=60:76:9",
                                    "--t-max", "5", "--html", str(tmp_path / "v.html"), "--json"])
    assert res.exit_code == 0, res.output
    html = (tmp_path / "v.html").read_text()
    assert 'data-report="viability"' in html
    v = rb.viability(lm.ReturnMap("slip", "apex", t_max=5.0), {"y": np.linspace(0.8, 1.3, 14)}, "alpha",
                     np.linspace(60, 76, 9))
    assert f"{int(v.kernel.sum())} of 14 grid states" in html
    assert html.count('class="lm-cell"') == 14 * 9 + 14
    legend = _legend(html)
    cells = {"viable: leads into the kernel": int(v.viable.sum()),
             "fails at once": int((v.next_index == rb.FAILS_AT_ONCE).sum()),
             "leaves the grid": int((v.next_index == rb.LEAVES_GRID).sum())}
    for words, n in cells.items():
        assert legend.get(words, 0) == n


def test_an_empty_viability_kernel_says_so():
    rm = lm.ReturnMap("slip", "apex", t_max=5.0)
    # flat legs: every state falls, leaves the grid or lands where the next step does
    v = rb.viability(rm, {"y": np.linspace(0.8, 1.3, 6)}, "alpha", [30.0, 35.0])
    assert not v.kernel.any()
    html = viability_report(v)
    assert "The viability kernel is empty" in html and "viable: leads into the kernel" not in html
    landed = int((v.next_index >= 0).sum())
    assert landed > 0 and _legend(html)["leads to a state outside the kernel"] == landed
    assert _legend(html)["outside"] == 6


def test_the_basin_figure_names_only_the_outcomes_the_grid_has(walker):
    from locomotor.plots import plot_basin, pyplot

    rm, fp = walker
    b = rb.basin(rm, fp, {"theta": THETA, "theta_dot": THETA_DOT}, max_returns=30)
    ax = plot_basin(b)
    shown = [t.get_text() for t in ax.get_legend().get_texts()]
    pyplot().close(ax.figure)
    assert shown == [f"{k} ({v})" for k, v in b.counts().items() if v] and len(shown) == 2


@pytest.mark.dask
def test_local_processes_and_dask_store_the_basin_bits_of_this_process(walker, tmp_path):
    pytest.importorskip("distributed")
    rm, fp = walker
    grid = {"theta": THETA, "theta_dot": THETA_DOT}
    for executor in ("serial", "local", "dask"):
        lm.basin(rm, fp, grid, max_returns=30, store=tmp_path / f"{executor}.zarr", executor=executor, workers=2,
                 address="local" if executor == "dask" else None, chunks=[2, 6])
    assert _tree(tmp_path / "local.zarr") == _tree(tmp_path / "serial.zarr") == _tree(tmp_path / "dask.zarr")


def test_the_viability_command_resumes_its_store_and_prints_the_same(tmp_path):
    args = ["viability", "slip", "--grid", "y=0.8:1.3:14", "--action", "alpha=60:76:9", "--t-max", "5",
            "--store", str(tmp_path / "v.zarr"), "--executor", "serial", "--chunk", "y=5"]
    first = CliRunner().invoke(main, args)
    assert first.exit_code == 0, first.output
    assert "126 points computed this run" in first.stderr
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 0 and again.stdout == first.stdout
    assert "0 points computed this run" in again.stderr
    v = rb.viability(lm.ReturnMap("slip", "apex", t_max=5.0), {"y": np.linspace(0.8, 1.3, 14)}, "alpha",
                     np.linspace(60, 76, 9))
    assert f"kernel: {int(v.kernel.sum())} of 14 states" in first.stdout

