"""Sweeps: the batched Newton against find_fixed_point point by point, the
zarr store (resume after SIGKILL and Ctrl-C, refusal of another sweep),
the executors (local processes, Dask LocalCluster) giving the same bits,
the simulation job, and the heat map of a partly computed store."""
import json
import math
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
from locomotor.cli import main
from locomotor.sweep import messages, open_sweep
from locomotor.sweep.compute import OUTCOMES, compute_chunk
from locomotor.sweep.spec import build_spec, chunk_slices, n_chunks, serpentine
from locomotor.sweep.store import prepare, write_chunk

pytest.importorskip("xarray")
pytest.importorskip("zarr")

# Seyfarth's SLIP around its band of stable touchdown angles: stable and
# unstable gaits, and points with no gait (the model falls, or Newton fails)
K = np.linspace(16000.0, 28000.0, 5)
ALPHA = np.linspace(65.0, 71.0, 6)
GUESS = [0.97]  # several Newton iterations from every gait of the grid

# find_fixed_point's messages and the sweep's outcome codes
MESSAGE_PREFIX = {
    "converged to the map's accuracy": 1, "converged": 0, "return map undefined at iterate": 2,
    "return map undefined next to": 3, "no step reduced": 4, "DR - I is singular": 5, "no convergence": 6,
}


def outcome_code(message: str) -> int:
    for prefix, code in MESSAGE_PREFIX.items():
        if message.startswith(prefix):
            return code
    raise AssertionError(message)


@pytest.fixture(scope="module")
def cold():
    return lm.sweep("slip", {"k": K, "alpha": ALPHA}, guess=GUESS, executor="serial", warm_start=False,
                    chunks={"k": 2, "alpha": 3})


def test_serpentine_visits_every_point_once_through_neighbours():
    order = serpentine((3, 4, 2))
    assert len(order) == 24 and len({tuple(r) for r in order}) == 24
    steps = np.abs(np.diff(order, axis=0)).sum(axis=1)
    assert np.all(steps == 1)


def test_batched_newton_is_find_fixed_point_at_every_point(cold):
    """Cold starts: the compiled batch runs find_fixed_point's iteration
    (same outcome, iterations, point, period) and its Jacobian gives
    stability()'s eigenvalues within the error stability() reports."""
    assert cold.done.values.all()
    text = messages(cold)
    n_converged = 0
    for i, k in enumerate(K):
        for j, a in enumerate(ALPHA):
            rm = lm.ReturnMap("slip", params={"k": k, "alpha": a})
            fp = lm.find_fixed_point(rm, GUESS)
            code = int(cold.outcome.values[i, j])
            assert code == outcome_code(fp.message), (k, a, fp.message, text[i, j])
            assert int(cold.iterations.values[i, j]) == fp.iterations
            if not fp.converged:
                assert int(cold.verdict.values[i, j]) == -1
                assert np.all(np.isnan(cold.eigenvalues.values[i, j].real))
                continue
            n_converged += 1
            assert abs(cold.fixed_point.values[i, j, 0] - fp.z[0]) <= 1e-11 * max(1.0, abs(fp.z[0]))
            assert cold.period.values[i, j] == pytest.approx(fp.period, rel=1e-12)
            assert cold.residual.values[i, j] <= 1e-11
            st = lm.stability(rm, fp)
            lam = cold.eigenvalues.values[i, j, 0]
            assert abs(lam - st.eigenvalues[0]) <= 1e-6 * abs(lam) + 2 * st.jacobian_error
            assert cold.max_modulus.values[i, j] == pytest.approx(abs(lam), rel=1e-15)
            assert cold.abs_det.values[i, j] == pytest.approx(abs(lam), rel=1e-12)
            assert {0: "stable", 1: "unstable", 2: "neutral"}[int(cold.verdict.values[i, j])] == st.verdict
    assert 10 <= n_converged < K.size * ALPHA.size  # both kinds of point are on the grid
    assert set(np.unique(cold.verdict.values)) >= {0, 1, -1}


def test_non_converging_point_is_recorded_with_its_message():
    """A start from which the model falls: the point is stored, done, with
    the outcome and the reason find_fixed_point gives."""
    ds = lm.sweep("slip", {"k": [16000.0], "alpha": [71.0]}, guess=GUESS, executor="serial")
    rm = lm.ReturnMap("slip", params={"k": 16000.0, "alpha": 71.0})
    fp = lm.find_fixed_point(rm, GUESS)
    assert not fp.converged and "fell" in fp.message
    assert bool(ds.done.values[0, 0])
    assert int(ds.outcome.values[0, 0]) == outcome_code(fp.message) == 2
    assert messages(ds)[0, 0] == f"{OUTCOMES[2][1]}: a terminal event fired"
    assert ds.outcome.attrs["flag_meanings"].split()[2] == "map_undefined"


def test_warm_starts_find_the_same_gaits_with_fewer_returns():
    """A fine grid inside the band of gaits: each point but a chunk's first
    is solved from its neighbour (quasi-Newton, one return per iteration),
    to the fixed point Newton finds from the guess."""
    grid = {"k": np.linspace(19000.0, 21000.0, 4), "alpha": np.linspace(67.5, 68.5, 6)}
    kw = dict(guess=GUESS, executor="serial", chunks={"k": 2, "alpha": 3})
    warm = lm.sweep("slip", grid, **kw)
    cold = lm.sweep("slip", grid, warm_start=False, **kw)
    assert (warm.outcome.values == 0).all() and (cold.outcome.values == 0).all()
    assert np.allclose(warm.fixed_point.values, cold.fixed_point.values, rtol=0, atol=1e-10)
    assert np.allclose(warm.eigenvalues.values, cold.eigenvalues.values, rtol=0, atol=1e-6)  # FD noise
    starts = warm.warm_start.values
    spec = json.loads(warm.attrs["sweep_spec"])
    for c in range(n_chunks(spec)):  # serpentine order starts at the chunk's corner, from the guess
        sl = chunk_slices(spec, c)
        assert not starts[sl][0, 0] and starts[sl].sum() == starts[sl].size - 1
    # quasi-Newton: one return per iteration (plus the final stencil), Newton: 1 + 2d per iteration
    returns_warm = np.where(starts, warm.iterations.values + 2, 3 * warm.iterations.values).sum()
    assert returns_warm < 0.6 * (3 * cold.iterations.values).sum()
    for idx in zip(*np.nonzero(starts)):
        z = warm.fixed_point.values[idx]
        rm = lm.ReturnMap("slip", params={"k": grid["k"][idx[0]], "alpha": grid["alpha"][idx[1]]})
        fp = lm.find_fixed_point(rm, z)
        assert fp.converged and fp.iterations == 1 and abs(fp.z[0] - z[0]) < 1e-12


def test_two_dimensional_section_matches_find_fixed_point():
    """The simplest walker (section (theta, theta_dot)) over the slope."""
    gammas = np.linspace(0.005, 0.011, 7)
    guess = [0.19, -0.19]
    ds = lm.sweep("simplest-walker", {"gamma": gammas}, guess=guess, executor="serial", warm_start=False)
    for i, g in enumerate(gammas):
        rm = lm.ReturnMap("simplest-walker", params={"gamma": g})
        fp = lm.find_fixed_point(rm, guess)
        assert fp.converged and fp.iterations >= 3
        assert np.allclose(ds.fixed_point.values[i], fp.z, rtol=0, atol=1e-10)
        st = lm.stability(rm, fp)
        got = np.sort_complex(ds.eigenvalues.values[i])
        assert np.allclose(got, np.sort_complex(st.eigenvalues), atol=1e-6 + 4 * st.jacobian_error)


def _tree(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


SWEEP_ARGS = ["slip", "--grid", "k=16000:28000:16", "--grid", "alpha=65:71:18", "--guess", "y=0.97",
              "--chunk", "k=1", "--chunk", "alpha=3", "--workers", "1"]


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "locomotor.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)


def _wait_for_chunks(store: Path, count: int, proc, timeout=120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        done = store / "done" / "c"
        if done.exists() and sum(1 for p in done.rglob("*") if p.is_file()) >= count:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.005)
    raise AssertionError("the sweep stored no chunk in time")


@pytest.mark.kill_resume
def test_killed_and_interrupted_sweep_resumes_to_the_uninterrupted_store(tmp_path):
    """SIGKILL mid-sweep, then Ctrl-C mid-sweep, then the same command to the
    end: the store is byte for byte the one of an uninterrupted run, and
    chunks stored before a restart are not written again."""
    whole, broken = tmp_path / "whole.zarr", tmp_path / "broken.zarr"
    ref = _cli("sweep", *SWEEP_ARGS, "--store", str(whole), "--json")
    out, err = ref.communicate(timeout=300)
    assert ref.returncode == 0, err
    assert json.loads(out)["done"] == 16 * 18

    proc = _cli("sweep", *SWEEP_ARGS, "--store", str(broken))
    _wait_for_chunks(broken, 5, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = open_sweep(broken)
    n_after_kill = int(partial.done.values.sum())
    assert 0 < n_after_kill < 16 * 18
    stamps = {p: p.stat().st_mtime_ns for p in (broken / "done" / "c").rglob("*") if p.is_file()}

    proc = _cli("sweep", *SWEEP_ARGS, "--store", str(broken))
    _wait_for_chunks(broken, len(stamps) + 5, proc)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "run the same sweep again to resume" in err and "sweep interrupted" in err
    n_after_interrupt = int(open_sweep(broken).done.values.sum())
    assert n_after_kill < n_after_interrupt < 16 * 18

    proc = _cli("sweep", *SWEEP_ARGS, "--store", str(broken), "--json")
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert json.loads(out)["done"] == 16 * 18
    assert all(p.stat().st_mtime_ns == t for p, t in stamps.items())  # nothing stored was recomputed
    assert _tree(broken) == _tree(whole)
    assert open_sweep(broken).load().identical(open_sweep(whole).load())


def test_another_sweep_on_a_store_is_refused(tmp_path):
    store = tmp_path / "s.zarr"
    grid = {"k": K[:2], "alpha": ALPHA[:2]}
    lm.sweep("slip", grid, guess=GUESS, store=store, executor="serial")
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(the values of grid 'alpha' differ\)"):
        lm.sweep("slip", {"k": K[:2], "alpha": ALPHA[1:3]}, guess=GUESS, store=store, executor="serial")
    with pytest.raises(lm.ModelError, match=r"holds a different sweep \(guess"):
        lm.sweep("slip", grid, guess=[0.96], store=store, executor="serial")
    res = CliRunner().invoke(main, ["sweep", "slip", "--grid", "k=1e4:2e4:3", "--store", str(store)])
    assert res.exit_code == 2 and res.output.count("\n") == 1 and "holds a different sweep" in res.output
    res = CliRunner().invoke(main, ["sweep", "slip", "--grid", "stiffness=1:2:3", "--store", str(tmp_path / "x")])
    assert res.exit_code == 2 and "grid name 'stiffness' is not a parameter" in res.output
    res = CliRunner().invoke(main, ["sweep", "slip", "--grid", "alpha=80:95:3", "--store", str(tmp_path / "y")])
    assert res.exit_code == 2 and "'alpha' = 95.0 is out of range" in res.output


@pytest.mark.dask
def test_dask_local_cluster_and_local_processes_store_the_same_bits(tmp_path):
    pytest.importorskip("distributed")
    grid = {"k": K, "alpha": ALPHA}
    lm.sweep("slip", grid, guess=GUESS, store=tmp_path / "local.zarr", executor="local", workers=2,
             chunks={"k": 1})
    lm.sweep("slip", grid, guess=GUESS, store=tmp_path / "dask.zarr", executor="dask", address="local",
             workers=2, chunks={"k": 1})
    assert _tree(tmp_path / "dask.zarr") == _tree(tmp_path / "local.zarr")
    ds = open_sweep(tmp_path / "dask.zarr")
    assert ds.done.values.all() and ds.eigenvalues.dtype == np.complex128
    # the store round-trips what was computed (complex eigenvalues included), bit for bit
    mem = lm.sweep("slip", grid, guess=GUESS, executor="serial", chunks={"k": 1})
    for name in mem.data_vars:
        assert np.array_equal(ds[name].values, mem[name].values, equal_nan=name not in ("done", "warm_start")), name
    assert ds.k.attrs["units"] == "N/m" and ds.attrs["model"] == "slip"
    assert ds.attrs["parameter_defaults"]["k"] == 20000.0 and ds.attrs["locomotor_version"] == lm.__version__


def speed_but_kill_the_worker_once(marker, traj):
    """A metric whose first call, in all the run, takes its worker process down."""
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return mean_forward_speed(traj)
    os.close(fd)
    os._exit(1)


@pytest.mark.parametrize("executor", ["local", pytest.param("dask", marks=pytest.mark.dask)])
def test_a_lost_worker_is_replaced_and_its_chunk_run_again(tmp_path, executor):
    if executor == "dask":
        pytest.importorskip("distributed")
    import functools

    grid = {"k": K[1:3], "alpha": ALPHA[2:4]}
    kw = dict(job="both", guess=GUESS, crossings=2, chunks={"k": 1})
    metric = functools.partial(speed_but_kill_the_worker_once, str(tmp_path / "killed"))
    ds = lm.sweep("slip", grid, store=tmp_path / "s.zarr", executor=executor, workers=2,
                  address="local", metrics={"speed": metric}, **kw)
    assert (tmp_path / "killed").exists()  # a worker did die
    ref = lm.sweep("slip", grid, executor="serial", metrics={"speed": mean_forward_speed}, **kw)
    assert ds.done.values.all()
    assert np.array_equal(ds.speed.values, ref.speed.values)
    assert np.array_equal(ds.fixed_point.values, ref.fixed_point.values)


def mean_forward_speed(traj):
    return float((traj.x[-1, 0] - traj.x[0, 0]) / (traj.t[-1] - traj.t[0]))


def test_both_job_simulates_the_gait_from_its_fixed_point():
    """Three strides from each fixed point: back at the same apex, and the
    metric as computed from lm.simulate directly."""
    grid = {"k": K[1:3], "alpha": ALPHA[2:4]}
    ds = lm.sweep("slip", grid, job="both", guess=GUESS, executor="serial", crossings=3,
                  metrics={"speed": mean_forward_speed})
    assert ds.speed.attrs["function"].endswith("mean_forward_speed")
    for i, k in enumerate(grid["k"]):
        for j, a in enumerate(grid["alpha"]):
            assert int(ds.outcome.values[i, j]) == 0 and int(ds.sim_outcome.values[i, j]) == 0
            y = ds.fixed_point.values[i, j, 0]
            rm = lm.ReturnMap("slip", params={"k": k, "alpha": a})
            traj = lm.simulate("slip", dict(zip(("x", "y", "vx", "vy"), rm.lift([y])[1])), "flight",
                               {"k": k, "alpha": a}, crossings=3, section="apex")
            assert traj.x_final[1] == pytest.approx(y, abs=1e-8)
            assert ds.speed.values[i, j] == mean_forward_speed(traj)
            assert ds.sim_time.values[i, j] == pytest.approx(3 * ds.period.values[i, j], rel=1e-8)


def test_simulate_job_over_initial_states():
    ds = lm.sweep("slip", {"y": [0.95, 1.0, 1.05], "k": [18000.0, 22000.0]}, job="simulate",
                  executor="serial", t_end=2.0, metrics={"speed": mean_forward_speed})
    for i, y in enumerate([0.95, 1.0, 1.05]):
        for j, k in enumerate([18000.0, 22000.0]):
            traj = lm.simulate("slip", {"x": 0.0, "y": y, "vx": 5.0, "vy": 0.0}, params={"k": k}, t_end=2.0)
            assert ds.speed.values[i, j] == mean_forward_speed(traj)
            assert ds.sim_time.values[i, j] == traj.t_final


def test_cli_simulate_job_with_a_metric(tmp_path):
    store = tmp_path / "sim.zarr"
    args = ["sweep", "slip", "--job", "simulate", "--grid", "k=18000,22000", "--grid", "y=0.95:1.05:3",
            "--t-end", "2", "--metric", "speed=test_sweep:mean_forward_speed", "--store", str(store), "--json"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    ds = open_sweep(store)
    expected = {}
    for k in (18000.0, 22000.0):
        for y in (0.95, 1.0, 1.05):
            traj = lm.simulate("slip", {"x": 0.0, "y": y, "vx": 5.0, "vy": 0.0}, params={"k": k}, t_end=2.0)
            expected[traj.outcome.status] = expected.get(traj.outcome.status, 0) + 1
            assert float(ds.speed.sel(k=k, y=y).values) == mean_forward_speed(traj)
    assert info["done"] == 6 and info["simulation_outcomes"] == expected
    res = CliRunner().invoke(main, args[:-5] + ["--metric", "speed=nosuchmodule:f", "--store", str(store)])
    assert res.exit_code == 2 and "cannot load 'nosuchmodule:f'" in res.output


def test_plot_of_a_partly_computed_store_leaves_missing_points_blank(tmp_path):
    store = tmp_path / "part.zarr"
    spec, model = build_spec("slip", {"k": K, "alpha": ALPHA}, guess=GUESS, chunks={"k": 2, "alpha": 3})
    prepare(store, spec, model, lm.__version__)
    for index in (0, 3):
        write_chunk(store, spec, index, compute_chunk(spec, "slip", {}, index))
    ax = lm.plot_sweep(store, path=str(tmp_path / "verdict.png"))
    shown = ax.collections[0].get_array()
    assert int(np.ma.count_masked(shown)) == K.size * ALPHA.size - 12
    assert "12 of 30 points computed" in ax.get_title()
    assert (tmp_path / "verdict.png").stat().st_size > 5000
    res = CliRunner().invoke(main, ["plot-sweep", str(store), "--var", "fixed_point[y]", "--out",
                                    str(tmp_path / "y.png")])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["plot-sweep", str(store), "--var", "speed", "--out", str(tmp_path / "z.png")])
    assert res.exit_code == 2 and "has no variable 'speed'" in res.output
    # resuming the partial store with the same sweep completes it
    ds = lm.sweep("slip", {"k": K, "alpha": ALPHA}, guess=GUESS, chunks={"k": 2, "alpha": 3}, store=store,
                  executor="serial")
    assert ds.done.values.all()
    assert math.isfinite(float(ds.max_modulus.max()))


@pytest.mark.kill_resume
def test_a_resumed_store_drops_what_a_killed_write_left(tmp_path):
    # zarr writes each chunk file as NAME.<id>.partial and renames it; a kill
    # between the two leaves the .partial, which a resume must not keep
    store = tmp_path / "s.zarr"
    grid = {"k": K[:2], "alpha": ALPHA[:2]}
    lm.sweep("slip", grid, guess=GUESS, store=store, executor="serial")
    stale = store / "done" / "c" / "0" / "0.f96216d4403b4b8da3f0da24ff116260.partial"
    stale.parent.mkdir(parents=True, exist_ok=True)
    stale.write_bytes(b"")
    lm.sweep("slip", grid, guess=GUESS, store=store, executor="serial")
    assert not list(store.rglob("*.partial"))


def test_a_map_at_its_accuracy_stops_both_newtons_at_the_same_iterate():
    """With tol 1e-300 no residual is small enough: Newton goes on at the map's
    round-off (1e-16) until the residual stops falling, and the compiled
    batch stops where find_fixed_point does, at the same iterate, with the
    same message (before the stall rule: only after 12 halvings in a row)."""
    settings = {"tol": 1e-300}
    ks = [16000.0, 19000.0, 22000.0]
    ds = lm.sweep("slip", {"k": ks}, params={"alpha": 67.4}, guess=GUESS, executor="serial", warm_start=False,
                  **settings)
    for i, k in enumerate(ks):
        rm = lm.ReturnMap("slip", params={"k": k, "alpha": 67.4})
        fp = lm.find_fixed_point(rm, GUESS, **settings)
        assert fp.converged and fp.message.startswith("converged to the map's accuracy"), fp.message
        assert fp.residual < 1e-13
        assert int(ds.outcome.values[i]) == 1 and int(ds.iterations.values[i]) == fp.iterations
        assert ds.fixed_point.values[i, 0] == fp.z[0] and ds.residual.values[i] == fp.residual
        assert np.all(np.isfinite(ds.jacobian.values[i]))
