"""A cold start and a warm start give the same bits, on both tiers.

codegen's tiers: a model whose own DOP853 stages are not cached yet runs on
the generic path while they compile in a background process; later runs
take the own stages.  The two paths do the same arithmetic, so every run
here, cold or warm, generic or own stages, in-process or background
compile, must print the same hex floats.  Each run is a new process on a
cache of its own that holds only the compiled engine (conftest's
engine_only_cache), so the model really compiles cold.
"""
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

RUN = """
import json, sys
sys.path.insert(0, {examples!r})
import numpy as np
import locomotor as lm
from locomotor.engine import engine_for
from bouncing_ball import ball



def result():
    own_code = engine_for(ball).tables.own_code.tolist()  # the engine this result starts on
    traj = lm.simulate(ball, t_end=3.0)
    image = lm.ReturnMap(ball)([3.0])
    return {{
        "own_code": own_code,
        "events": [float(e.t).hex() for e in traj.events],
        "final": [float(v).hex() for v in np.ravel(traj.x[-1])],
        "image": [float(v).hex() for v in np.ravel(image)],
    }}


out = {{"first": result()}}
if {switch}:
    # this process goes on once the background compile is done: its next
    # engine takes the own stages
    import time
    from locomotor.engine import codegen
    pending = codegen.pending(ball)
    while pending is not None and pending.with_suffix(".compiling").exists():
        time.sleep(0.2)
    time.sleep(1.1)
    out["after"] = result()
print(json.dumps(out))
"""


def _run(cache_root: Path, specialise: bool, background: bool, switch: bool = False) -> tuple[dict, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "LOCOMOTOR_CACHE_DIR": str(cache_root),
           "LOCOMOTOR_SPECIALISE": "1" if specialise else "0",
           "LOCOMOTOR_BACKGROUND_COMPILE": "1" if background else "0", "LOCOMOTOR_COMPILE_NOTICE": "1"}
    res = subprocess.run([sys.executable, "-c", RUN.format(examples=str(ROOT / "examples"), switch=switch)], env=env,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    return (out if switch else out["first"]), res.stderr


def _wait_for_background(cache_root: Path, limit_s: float = 600.0) -> None:
    folder = next(cache_root.glob("numba-*"))
    t0 = time.monotonic()
    while any(folder.glob("*.compiling")):
        assert time.monotonic() - t0 < limit_s, "the background compile did not finish"
        time.sleep(0.2)


def _bits(result: dict) -> tuple:
    return result["events"], result["final"], result["image"]


@pytest.mark.cold_compile
def test_cold_and_warm_give_the_same_bits_on_both_tiers(engine_only_cache, tmp_path):
    cold_here = tmp_path / "second-cache"
    shutil.copytree(engine_only_cache, cold_here, copy_function=shutil.copy2)
    # tier 1: the own stages are not cached, so the first run is generic and
    # starts their background compile
    runs, err = _run(engine_only_cache, specialise=True, background=True, switch=True)
    first, switched = runs["first"], runs["after"]
    assert first["own_code"] == [0] and switched["own_code"] == [1]
    assert "in a background process" in err
    _wait_for_background(engine_only_cache)
    folder = next(engine_only_cache.glob("numba-*"))
    assert not list(folder.glob("*.failed"))
    # tier 2: the next process takes the own stages from the cache, compiling nothing
    second, err = _run(engine_only_cache, specialise=True, background=True)
    assert second["own_code"] == [1]
    assert "compiling" not in err
    # the generic path warm, and the own stages compiled cold in the process itself
    generic_warm, err = _run(engine_only_cache, specialise=False, background=True)
    assert generic_warm["own_code"] == [0] and "compiling" not in err
    own_cold, err = _run(cold_here, specialise=True, background=False)
    assert own_cold["own_code"] == [1] and "own DOP853 stages" in err
    assert len(first["events"]) >= 3
    assert _bits(first) == _bits(switched) == _bits(second) == _bits(generic_warm) == _bits(own_cold)
