"""The comparisons of the hexapod's battery (RHex Fig. 7) and the hopper's
two slot models (Steinkamp-hopper Fig. 8), on reduced runs of the entries:
each row reads the entry's own numbers, and a row's verdict follows them."""
import math

import pytest

from locomotor.reproduce import run_entry
from locomotor.reproduce.comparisons import comparisons_of


def test_the_battery_comparisons_read_the_lifetimes_and_speeds_of_the_run():
    result = run_entry("rhex-fig7", out_dir=None, as_json=True,
                       options={"n_tc": 2, "n_phis": 3, "t_c_range": (0.5, 0.6), "phi_s_range": (0.2, 1.0),
                                "transient": 2.0, "window": 2.0, "check_full_run": False})
    c = {x["name"]: x for x in result["comparisons"]}
    longest = c["longest battery lifetime on the two curves [min]"]
    assert longest["paper"] == 20.0 and longest["computed"] == result["computed_lifetime_range_min"][1]
    assert longest["agrees"] == (abs(longest["computed"] - 20.0) <= 5.0)
    lowest = c["lowest specific resistance on the curves"]
    assert lowest["computed"] == result["computed_specific_resistance_range"][0]
    assert lowest["agrees"] == (2.21 <= lowest["computed"] <= 3.74)
    # the pair named as 'same speed' is two gaits of the run within 2 % in speed
    same = c["same speed, different lifetimes"]
    runs = result["vs_t_c"] + result["vs_phi_s"]
    named = [r for r in runs if f"{r['forward_speed_m_s']:.3f} m/s, {r['lifetime_min']:.2f} min" in same["computed"]]
    if same["agrees"]:
        a, b = named[:2]
        assert abs(a["forward_speed_m_s"] - b["forward_speed_m_s"]) <= 0.02 * max(a["forward_speed_m_s"],
                                                                                b["forward_speed_m_s"])
        assert max(a["lifetime_min"], b["lifetime_min"]) > 1.1 * min(a["lifetime_min"], b["lifetime_min"])


def test_the_slot_model_comparisons_follow_the_measured_slope():
    result = run_entry("steinkamp-fig8", out_dir=None, as_json=True,
                       options={"deltas": [1e-4, 1e-5, 1e-6, 1e-7], "t_end": 2.0})
    c = {x["name"]: x for x in result["comparisons"]}
    linear = c["linear convergence of Delta/delta as delta -> 0"]
    assert f"{result['slope_small_delta']:.4f}" in linear["computed"]
    assert linear["agrees"] and result["slope_small_delta"] == pytest.approx(1.0, abs=0.1)
    # Delta/delta still falls at the smallest delta: no round-off floor inside the range
    floor = c["round-off floor of Delta/delta"]
    assert result["delta_at_min"] == 1e-7 and not floor["agrees"]
    # the same comparisons on a made-up run with a floor inside the range, and a second-order slope
    made_up = {**result, "slope_small_delta": 2.0, "delta_at_min": 1e-5, "min_ratio": 1e-5}
    again = {x.name: x for x in comparisons_of("steinkamp-fig8", made_up)}
    assert not again["linear convergence of Delta/delta as delta -> 0"].ok
    assert again["round-off floor of Delta/delta"].ok and math.isfinite(made_up["min_ratio"])
