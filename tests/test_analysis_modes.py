"""Eigenvalue labels from eigenvector shares (locomotor.analysis.modes) and
a polyline's self-crossings (locomotor.analysis.paths), on cases whose
answer is known by construction."""
import numpy as np
import pytest

from locomotor.analysis.modes import label_eigenvalues
from locomotor.analysis.paths import self_intersections

NAMES = ("speed", "totter", "swing", "bounce")


def test_labels_follow_the_largest_share_not_the_order_or_the_size():
    pitch, swing = 0.9 * np.exp(0.5j), 0.4 * np.exp(1.2j)
    # the swing pair is listed first and the larger real eigenvalue carries no speed
    lam = np.array([swing, np.conj(swing), 1.2, 1.03, pitch, np.conj(pitch), 0.0])
    shares = np.array([
        [0.0, 0.1, 0.8, 0.1], [0.0, 0.1, 0.8, 0.1],     # swing pair
        [0.1, 0.0, 0.0, 0.9],                           # real, mostly bounce
        [0.7, 0.1, 0.1, 0.1],                           # real, mostly speed
        [0.1, 0.6, 0.2, 0.1], [0.1, 0.6, 0.2, 0.1],     # pitch pair
        [0.25, 0.25, 0.25, 0.25],                       # the section's zero
    ])
    out = label_eigenvalues(lam, shares, NAMES, "speed", ("totter", "swing"))
    assert [m["label"] for m in out] == ["bounce", "speed", "totter", "totter", "swing", "swing", "along-flow"]
    assert [m["modulus"] for m in out] == sorted((abs(v) for v in lam), reverse=True)
    assert out[2]["argument"] == out[3]["argument"] == pytest.approx(0.5, abs=1e-15)
    assert out[1]["shares"] == dict(zip(NAMES, shares[3]))


def test_a_second_mode_of_a_taken_motion_is_like_it():
    lam = np.array([1.05, 0.5])
    shares = np.array([[0.9, 0.1, 0.0, 0.0], [0.8, 0.0, 0.2, 0.0]])
    assert [m["label"] for m in label_eigenvalues(lam, shares, NAMES, "speed", ())] == ["speed", "speed-like"]


def test_a_bow_tie_crosses_itself_once_at_its_centre_and_a_spiral_never():
    bow = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]])
    found = self_intersections(bow)
    assert [(i, j) for i, j, _ in found] == [(0, 2)]
    assert np.array_equal(found[0][2], [1.0, 1.0])
    s = np.linspace(0.0, 6 * np.pi, 300)
    assert self_intersections(np.column_stack([s * np.cos(s), s * np.sin(s)])) == []
