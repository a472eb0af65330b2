"""The report pages the report tests look at, built once per test session
(the browser tests and the tests without a browser share them)."""
from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

import numpy as np

# a small SLIP map with stable, unstable and failed points (k x alpha)
SWEEP_GRID = {"k": np.linspace(15e3, 35e3, 4), "alpha": np.linspace(64.0, 74.0, 4)}


@functools.lru_cache(maxsize=None)
def folder() -> Path:
    path = tempfile.mkdtemp(prefix="locomotor-report-tests-")
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return Path(path)


@functools.lru_cache(maxsize=None)
def model_page():
    from locomotor.report import model_report, write_page

    rep = model_report("slip")
    return rep, write_page(rep.html, folder() / "model_slip.html")


@functools.lru_cache(maxsize=None)
def walker_page():
    from locomotor.report import model_report, write_page

    rep = model_report("simplest-walker", {"gamma": 0.01}, animation=False)
    return rep, write_page(rep.html, folder() / "model_walker.html")


@functools.lru_cache(maxsize=None)
def walker_default_page():
    """``report simplest-walker``: the defaults, whose stable gait has a small basin."""
    from locomotor.report import model_report, write_page

    rep = model_report("simplest-walker", animation=False)
    return rep, write_page(rep.html, folder() / "model_walker_default.html")


@functools.lru_cache(maxsize=None)
def no_gait_page():
    from locomotor.report import model_report, write_page

    rep = model_report("bar-robot", t_end=6.0)
    return rep, write_page(rep.html, folder() / "model_bar_robot.html")


@functools.lru_cache(maxsize=None)
def sweep_store():
    import locomotor as lm

    store = folder() / "slip_map.zarr"
    ds = lm.sweep("slip", SWEEP_GRID, guess=[0.97], t_max=5.0, store=str(store), workers=1, progress=False,
                  warm_start=False)
    return ds, store


@functools.lru_cache(maxsize=None)
def sweep_page():
    from locomotor.report import sweep_report, write_page

    ds, store = sweep_store()
    return ds, write_page(sweep_report(str(store)), folder() / "sweep.html")


@functools.lru_cache(maxsize=None)
def continuation_branches():
    import locomotor as lm

    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.012})
    res = lm.continuation(rm, "gamma", 0.012, 0.0165, [0.22, -0.22], max_points=60)
    return [res, lm.switch_at_period_doubling(res, max_points=30)]


@functools.lru_cache(maxsize=None)
def continuation_page():
    from locomotor.report import continuation_report, write_page

    branches = continuation_branches()
    return branches, write_page(continuation_report(branches), folder() / "continuation.html")


@functools.lru_cache(maxsize=None)
def cascade_branches():
    """The issue's walker cascade (``continue simplest-walker gamma --from 0.009 --to 0.0185 --guess
    theta=0.2 --guess theta_dot=-0.2 --cascade 2``): branches of period 1, 2 and 4."""
    import locomotor as lm

    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})
    opts = dict(ds=0.02, ds_max=0.1, ds_min=1e-7, max_points=400)
    branches = [lm.continuation(rm, "gamma", 0.009, 0.0185, [0.2, -0.2], **opts)]
    while len(branches) <= 2 and branches[-1].special("period-doubling"):
        branches.append(lm.switch_at_period_doubling(branches[-1], **opts))
    return branches


@functools.lru_cache(maxsize=None)
def cascade_page():
    """The cascade's page and its PNG's axes (the figure kept open to count its curves)."""
    from locomotor.plots import plot_bifurcation
    from locomotor.report import continuation_report, write_page

    branches = cascade_branches()
    ax = plot_bifurcation(branches)
    ax.figure.savefig(folder() / "cascade.png")
    return branches, write_page(continuation_report(branches), folder() / "cascade.html"), ax


@functools.lru_cache(maxsize=None)
def reproduce_page():
    """``locomotor reproduce dilmac-ch2 --html``: its result, the page and the exit status
    (an entry with figures and comparisons that agree and one that does not)."""
    import json

    from click.testing import CliRunner

    from locomotor.cli import main

    path = folder() / "reproduce_dilmac_ch2.html"
    res = CliRunner().invoke(main, ["reproduce", "dilmac-ch2", "--out-dir", str(folder() / "out"),
                                    "--html", str(path), "--json"])
    return json.loads(res.stdout), path, res.exit_code


@functools.lru_cache(maxsize=None)
def simulation_sweep_page():
    """A 1-D sweep of simulations (no fixed points): the page maps its outcome and its time."""
    import locomotor as lm
    from locomotor.report import sweep_report, write_page

    store = folder() / "slip_runs.zarr"
    ds = lm.sweep("slip", {"alpha": np.array([50.0, 68.0, 80.0])}, job="simulate", t_end=1.0, store=str(store),
                  workers=1, progress=False)
    return ds, write_page(sweep_report(str(store)), folder() / "sweep_runs.html")


@functools.lru_cache(maxsize=None)
def basin_page():
    """``locomotor basin simplest-walker --html``: the walker's thin basin at gamma = 0.009 (converging
    and failing points, no other orbit, none undecided)."""
    import locomotor as lm
    from locomotor.report import basin_report, write_page

    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})
    fp = lm.find_fixed_point(rm, [0.2, -0.2])
    b = lm.basin(rm, fp, {"theta": np.linspace(0.17, 0.23, 13), "theta_dot": np.linspace(-0.23, -0.17, 11)},
                 max_returns=30)
    return b, write_page(basin_report(b), folder() / "basin_walker.html")


@functools.lru_cache(maxsize=None)
def viability_page():
    """``locomotor viability slip --html``: apex height x touchdown angle at Seyfarth's parameters."""
    import locomotor as lm
    from locomotor.report import viability_report, write_page

    rm = lm.ReturnMap("slip", "apex", t_max=5.0)
    v = lm.viability(rm, {"y": np.linspace(0.8, 1.3, 14)}, "alpha", np.linspace(60.0, 76.0, 9))
    return v, write_page(viability_report(v), folder() / "viability_slip.html")
