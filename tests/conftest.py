import os
import sys
from pathlib import Path

# The suite runs on the generic engine path (LOCOMOTOR_SPECIALISE=0: a model
# compiles in 1-2 s), and the physics tests run a second time on the default
# path that users get, each model with its own compiled DOP853 stages
# (2-4 s of first compile per mode, paid once per model per run: the compiled
# modules are cached by content).  test_specialised.py compares the two paths
# bit for bit.
os.environ.setdefault("LOCOMOTOR_SPECIALISE", "0")
# The tests that ask for the default path get the models' own stages, compiled
# in the test's process: with a background compile (the users' tier) they
# would run the generic path while it lasts, and the tests comparing the two
# paths would compare the generic path with itself.  test_compile_tiers.py
# tests the tier in processes of its own.
os.environ.setdefault("LOCOMOTOR_BACKGROUND_COMPILE", "0")
# Compiles announce themselves on stderr (locomotor.engine.notice), which
# the CLI tests read: on a cold cache (CI) that would be noise in their
# output; test_compile_notice.py turns it on where it is tested.
os.environ.setdefault("LOCOMOTOR_COMPILE_NOTICE", "0")

import pytest

PHYSICS_FILES = {"test_models", "test_dilmac_sim", "test_akh_models", "test_events",
                 "test_dilmac_reproduce", "test_akh_reproduce"}
ENGINE_PATHS = ("generic", "default")


def pytest_generate_tests(metafunc):
    # a test marked one_path runs the generic path only: what it tests never
    # reaches the models' own stages (another integrator than DOP853), so a
    # second run would compile its throw-away model's own stages for nothing
    if ("engine_path" in metafunc.fixturenames and Path(str(metafunc.definition.fspath)).stem in PHYSICS_FILES
            and metafunc.definition.get_closest_marker("one_path") is None):
        # session scope: pytest runs every physics test on one path, then on the other
        metafunc.parametrize("engine_path", ENGINE_PATHS, indirect=True, scope="session")


@pytest.fixture(scope="session", autouse=True)
def engine_path(request):
    """Which engine path the test runs on: "generic" (the suite's) or
    "default" (the models' own compiled stages, as users run them)."""
    path = getattr(request, "param", "generic")
    before = os.environ.get("LOCOMOTOR_SPECIALISE")
    os.environ["LOCOMOTOR_SPECIALISE"] = "1" if path == "default" else "0"
    yield path
    if before is None:
        os.environ.pop("LOCOMOTOR_SPECIALISE", None)
    else:
        os.environ["LOCOMOTOR_SPECIALISE"] = before

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))


@pytest.fixture(scope="session")
def ball():
    from bouncing_ball import ball as model

    return model


def oscillator_flow(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -x[0]


def oscillator_position(x, xe, tau, p):
    return x[0]


@pytest.fixture(scope="session")
def oscillator():
    """q'' = -q with an event at every zero of q, either way (direction 0):
    the zeros are at pi/2 + k pi."""
    import locomotor as lm

    return lm.Model("osc", (), (lm.Mode("m", ("q", "v"), oscillator_flow,
                                        events=(lm.Event("zero", oscillator_position, 0, target="m"),)),),
                    initial_mode="m", x0={"q": 1.0, "v": 0.0})


@pytest.fixture
def engine_only_cache(tmp_path):
    """A fresh LOCOMOTOR_CACHE_DIR holding the compiled engine and nothing
    else, so that a process started on it compiles its model cold (seconds)
    and not the engine (minutes): the engine's entry, copied with its
    modification times, which numba's index checks."""
    import shutil

    from click.testing import CliRunner

    import locomotor as lm
    from bouncing_ball import ball
    from locomotor.cli import main
    from locomotor.engine import cache, codegen

    # the entry points the processes on this cache call, compiled here
    # first (a warm cache: a few milliseconds), so that they find them
    lm.simulate(ball, t_end=1.0)
    lm.ReturnMap(ball)([3.0])
    assert CliRunner().invoke(main, ["fixed-point", "rimless-wheel", "--json"]).exit_code == 0
    engine_file = Path(codegen.engine_module().__file__)
    root = tmp_path / "cache"
    folder = root / codegen.cache_dir().name
    (folder / "__pycache__").mkdir(parents=True)
    for f in cache.entry_files(engine_file.parent, engine_file.stem):
        dest = folder / f.name if f.suffix == ".py" else folder / "__pycache__" / f.name
        shutil.copy2(f, dest)
    return root
