"""``locomotor reproduce steinkamp-*``: the entries run, print the paper's
numbers beside the computed ones, and agree with the analysis they summarise."""
import math

import numpy as np
import pytest

from locomotor.reproduce import ENTRIES
from locomotor.reproduce.steinkamp import format_fall, format_fig9, steinkamp_fall, steinkamp_fig9


@pytest.fixture(scope="module")
def fig9(tmp_path_factory):
    return steinkamp_fig9(tmp_path_factory.mktemp("fig9"))


def test_fig9_reports_both_jacobians_and_the_paper(fig9):
    assert "steinkamp-fig9" in ENTRIES and "steinkamp-fall" in ENTRIES
    fd = np.sort_complex(np.array([complex(*e) for e in fig9["eigenvalues_fd"]]))
    var = np.sort_complex(np.array([complex(*e) for e in fig9["eigenvalues_variational"]]))
    assert np.max(np.abs(fd - var)) < 1e-4
    assert fig9["max_modulus"] == pytest.approx(max(abs(fd)))
    text = format_fig9(fig9)
    assert "0.985" in text and "0.558" in text and "1.03 (real)" in text
    assert fig9["figure"].endswith(".png")
    # every eigenvalue with the paper's beside it
    assert all(m["paper"] for m in fig9["modes"])
    assert {m["label"] for m in fig9["modes"]} >= {"speed", "totter", "along-flow"}
    g, stored = fig9["gait"], fig9["identification"]["targets"]
    assert g["period_s"] == pytest.approx(stored["period_s"]["computed"], abs=1e-9) and g["retraction_rad_s"] < 0
    speed = next(m for m in fig9["modes"] if m["label"] == "speed")
    assert speed["modulus"] == pytest.approx(stored["speed_eigenvalue"]["computed"], abs=1e-6)
    assert fig9["verdict"] == "unstable" and max(m["modulus"] for m in fig9["modes"]) == speed["modulus"]


def test_fall_happens_near_the_linear_estimate():
    r = steinkamp_fall(None, max_hops=1500)
    assert r["outcome_perturbed"].startswith("fell")
    est = r["linear_estimate_hops"]
    assert math.isfinite(est) and 0.5 * est < r["hops_perturbed"] < 2.0 * est
    assert "700" in format_fall(r) and "1.0e-10" in format_fall(r)
    assert r["paper"]["perturbation_by_its_arithmetic"] == pytest.approx(1.03e-10, rel=0.01)


def test_fig6b_modulation_follows_the_totter_eigenvalue():
    """The nonlinear simulation's foot-height modulation repeats every
    2 pi / arg(lambda_totter) hops (sec. 5.1): simulation against linearisation."""
    from locomotor.reproduce.steinkamp import format_fig6b, steinkamp_fig6b

    r = steinkamp_fig6b(None)
    assert r["hops"] == 84
    assert r["modulation_period_hops"] == pytest.approx(r["totter_period_hops"], rel=0.1)
    assert "11" in format_fig6b(r)
