import os
import sys
from pathlib import Path

# Models get their own compiled DOP853 stages only in test_specialised.py
# (which compares them with the generic path bit for bit): generating them
# for every model of the suite would add ~3-4 s of first compile per mode.
os.environ.setdefault("LOCOMOTOR_SPECIALISE", "0")

import pytest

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
