"""Parameter identification (locomotor.analysis.identify): it recovers known
parameters from targets computed on a synthetic Steinkamp hopper, reports
what the targets leave undetermined and which targets conflict (on the
rimless wheel, whose eigenvalue has a closed form); and the hopper's
identified default meets the paper's targets to the residuals it states."""
import dataclasses

import numpy as np
import pytest

from locomotor.analysis import ReturnMap, find_fixed_point, stability
from locomotor.analysis.identify import GaitPoint, Target, evaluate_targets, identify
from locomotor.model import ModelError
from locomotor.models.rimless_wheel import closed_form_fixed_point, impact_ratio
from locomotor.models.steinkamp_hopper import IDENTIFIED
from locomotor.reproduce.steinkamp import SOLVER, hopper_targets

pytestmark = pytest.mark.fit


@pytest.fixture(scope="module")
def truth():
    rm = ReturnMap("steinkamp-hopper", "strike", **SOLVER)
    fp = find_fixed_point(rm, rm.default_guess())
    assert fp.converged, fp.message
    return rm, fp, GaitPoint(rm, fp, stability(rm, fp, method="variational"))


def _synthetic(point, names):
    """The hopper's own targets, their values replaced by what the hopper at ``point`` gives."""
    targets = {t.name: t for t in hopper_targets()}
    return [dataclasses.replace(targets[n], value=float(targets[n].function(point))) for n in names]


def test_identification_recovers_a_synthetic_hopper(truth):
    """Targets computed at known parameters; the identification starts a few
    per cent away (the gait found again by Newton there; the gait is
    sensitive: 1 % of r0x, 0.4 mm, moves the speed by 0.03 m/s) and must come back."""
    rm, fp, point = truth
    targets = _synthetic(point, ("period_s", "stance_s", "speed_m_s"))
    true = {n: rm.params[n] for n in ("r0x", "EI", "L")}
    free = {n: (v - 0.2 * abs(v), v + 0.2 * abs(v)) for n, v in true.items()}
    start = {"r0x": true["r0x"] * 1.01, "EI": true["EI"] * 0.99, "L": true["L"] * 1.005}
    res = identify(rm.with_params(**start), fp.z, targets, free)
    assert res.evaluations >= 6 and res.jacobian_evaluations >= 2      # real iterations, not a lucky start
    assert res.rank == 3
    for name, v in true.items():
        assert res.params[name] == pytest.approx(v, rel=1e-5), name
    assert max(abs(t.weighted) for t in res.targets) < 1e-5
    assert np.max(np.abs(res.z - fp.z)) < 1e-6
    # at a zero-residual fit with as many targets as parameters the intervals are those the
    # targets' tolerances imply (s^2 = 1): finite, and the true values inside them
    for p in res.parameters:
        assert 0.0 < p.std_error < np.inf
        assert p.interval95[0] < true[p.name] < p.interval95[1]


WHEEL = {"r": 0.4, "n": 8.0, "gamma": 0.08, "l": 1.0, "g": 9.81}


def _wheel_eigenvalue(pt):
    return float(pt.stability.eigenvalues[0].real)


def test_rank_deficiency_names_the_undetermined_combination():
    """The rimless wheel's eigenvalue mu^2 depends on r / l only (mu = (r^2
    + l^2 cos 2 alpha) / (r^2 + l^2)): identifying r and l from it is rank 1
    of 2, and the undetermined direction is the one that keeps r / l, i.e.
    dr / r = dl / l, in parameters scaled to their bounds."""
    rm = ReturnMap("rimless-wheel", "impact", WHEEL)
    z0 = [closed_form_fixed_point(WHEEL)[0]]
    goal = impact_ratio({**WHEEL, "r": 0.45}) ** 2
    free = {"r": (0.2, 0.7), "l": (0.8, 1.3)}
    res = identify(rm, z0, [Target("eigenvalue", goal, 1e-3, _wheel_eigenvalue)], free)
    assert res.rank == 1 and not res.well_posed
    assert abs(res.targets[0].weighted) < 1e-6
    assert impact_ratio(res.params) ** 2 == pytest.approx(goal, abs=1e-9)
    (sv, comb), = res.undetermined
    assert sv == 0.0
    expected = np.array([res.params["r"] / 0.5, res.params["l"] / 0.5])
    got = np.array([comb["r"], comb["l"]])
    assert abs(abs(got @ expected) / np.linalg.norm(expected) - 1.0) < 1e-5
    assert "NOT identifiable" in res.report()


def test_conflicting_targets_are_named():
    """Two statements of the wheel's eigenvalue 0.1 apart, each within 0.01,
    one free parameter: the fit lands between them, meets neither, and names
    each as the other's conflict; with two targets and one parameter the
    residual variance is RSS / (m - n) = 2 * 5^2."""
    rm = ReturnMap("rimless-wheel", "impact", WHEEL)
    z0 = [closed_form_fixed_point(WHEEL)[0]]
    mid = impact_ratio(WHEEL) ** 2
    targets = [Target("low", mid - 0.05, 0.01, _wheel_eigenvalue), Target("high", mid + 0.05, 0.01, _wheel_eigenvalue)]
    res = identify(rm.with_params(r=0.42), z0, targets, {"r": (0.2, 0.7)})
    assert impact_ratio(res.params) ** 2 == pytest.approx(mid, abs=1e-7)
    assert res.params["r"] == pytest.approx(0.4, abs=1e-6)
    assert [t.met for t in res.targets] == [False, False]
    assert dict(res.conflicts) == {"low": ("high",), "high": ("low",)}
    assert res.residual_variance == pytest.approx(50.0, rel=1e-6)


def test_bad_input_names_the_argument(truth):
    rm, fp, _ = truth
    t = hopper_targets()[0]
    with pytest.raises(ModelError, match=r"free\['l'\].*does not contain"):
        identify(rm, fp.z, [t], {"l": (0.5, 0.6)})
    with pytest.raises(ModelError, match=r"free: 'nope' is not a parameter"):
        identify(rm, fp.z, [t], {"nope": (0.0, 1.0)})
    with pytest.raises(ModelError, match=r"kind = 'about'"):
        Target("x", 1.0, 0.1, lambda pt: 1.0, kind="about")
    with pytest.raises(ModelError, match=r"tolerance"):
        Target("x", 1.0, 0.0, lambda pt: 1.0)


def test_identified_default_meets_its_targets_to_the_stated_residuals(truth):
    """The default parameters are the identified set: every target of
    hopper_targets() evaluated on its gait gives the residual stored with it."""
    rm, fp, point = truth
    for name, v in IDENTIFIED["params"].items():
        assert rm.params[name] == v
    targets = hopper_targets()
    values = evaluate_targets(point, targets)
    stored = IDENTIFIED["targets"]
    assert set(stored) == {t.name for t in targets}
    for t, v in zip(targets, values):
        assert t.residual(v) == pytest.approx(stored[t.name]["residual"], abs=1e-4 * t.tolerance), t.name
        assert t.value == stored[t.name]["stated"]
    met = {t.name for t, v in zip(targets, values) if abs(t.residual(v)) <= t.tolerance}
    assert met == {n for n, s in stored.items() if s["met"]}
