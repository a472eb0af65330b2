"""Random-descent eigenvalue optimisation (Steinkamp-hopper sec. 5.2) as a
general tool, tested on the rimless wheel, whose eigenvalue is the closed
form mu^2, mu = (r^2 + l^2 cos 2 alpha) / (r^2 + l^2)."""
import math

import numpy as np
import pytest

from locomotor.analysis import ReturnMap
from locomotor.analysis.descent import eigenvalue_descent
from locomotor.model import ModelError
from locomotor.models.rimless_wheel import closed_form_fixed_point, impact_ratio


@pytest.fixture(scope="module")
def rmap():
    return ReturnMap("rimless-wheel", "impact", {"r": 0.4, "n": 8.0, "gamma": 0.08})


KINK = 0.53


def kinked(eigenvalues):
    """A continuous, non-differentiable objective with its minimum inside
    the box (as max |lambda| is where two modes cross, sec. 5.2)."""
    return abs(float(np.max(np.abs(eigenvalues))) - KINK)


def _run(rmap, seed, trials=40):
    z0 = [closed_form_fixed_point(rmap.params)[0] * 1.05]
    return eigenvalue_descent(rmap, z0, ("r", "l"), bounds={"r": (0.05, 0.6), "l": (0.8, 1.2)},
                              delta_f=-5e-3, refresh=5, max_step=0.1, max_trials=trials,
                              max_rejections=15, seed=seed, objective=kinked)


def test_never_accepts_a_step_that_raises_the_objective(rmap):
    res = _run(rmap, seed=3)
    accepted = [t.objective for t in res.trials if t.accepted]
    assert len(accepted) >= 3
    seq = [res.start_objective] + accepted
    assert all(b < a for a, b in zip(seq[:-1], seq[1:]))
    # some trials were rejected, and every evaluated rejection did not lower the objective
    # from the value current when it was tried
    current = res.start_objective
    rejected_raise = 0
    for t in res.trials:
        if t.accepted:
            current = t.objective
        elif math.isfinite(t.objective):
            assert t.objective >= current
            rejected_raise += 1
    assert rejected_raise >= 1
    assert res.objective < res.start_objective
    # the objective is the closed-form eigenvalue at the final parameters
    assert res.objective == pytest.approx(abs(impact_ratio(res.params) ** 2 - KINK), abs=1e-6)
    assert res.objective < 2e-3
    assert 0.05 <= res.params["r"] <= 0.6 and 0.8 <= res.params["l"] <= 1.2


def test_seeded_runs_are_reproducible_and_seeds_differ(rmap):
    a, b, c = _run(rmap, 7, 12), _run(rmap, 7, 12), _run(rmap, 8, 12)
    pa = [tuple(t.params.values()) for t in a.trials]
    assert pa == [tuple(t.params.values()) for t in b.trials]
    assert pa != [tuple(t.params.values()) for t in c.trials]


def test_bad_input_names_the_argument(rmap):
    with pytest.raises(ModelError, match="names"):
        eigenvalue_descent(rmap, [1.0], ("nope",))
    with pytest.raises(ModelError, match="delta_f"):
        eigenvalue_descent(rmap, [1.0], ("r",), delta_f=0.1)
