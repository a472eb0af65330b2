"""``locomotor reproduce dilmac-ch2 ... dilmac-ch5``: the summaries carry the
thesis's numbers (and ours where they differ)."""
from __future__ import annotations

import json

import pytest

from locomotor.reproduce import dilmac as D


def test_ch2_slope_of_the_thesis_initial_values():
    r = D.ch2()
    assert r["slope_where_theta_star_is_0.1534"] == pytest.approx(0.0040, abs=5e-6)
    assert r["slope_where_theta_dot_star_is_-0.1561"] == pytest.approx(0.0040, abs=5e-6)
    assert r["fixed_point"]["phi_dot"] == pytest.approx(-0.0073, abs=5e-5)
    assert r["verdict"] == "stable" and r["run"]["outcome"] == "completed"
    assert "0.0040" in D.report_ch2(r)


def test_ch3_summary():
    r = D.ch3()
    assert r["touchdown_angle_error_deg"][0] == pytest.approx(0.592, abs=2e-3)
    assert max(abs(v) for v in r["touchdown_angle_error_deg_gains_per_deg"][:4]) < 0.5
    assert r["outcome"].startswith("fell") and 3.0 < r["end_time"] < 4.0
    assert r["apex_fixed_point"]["y"] == pytest.approx(1.04142, abs=1e-4) and r["verdict"] == "unstable"
    # the thesis says "without any overshoot"; the run overshoots in every flight, and says so
    assert len(r["flight_overshoot_deg"]) >= 5 and min(r["flight_overshoot_deg"]) > 0.5
    assert [c["agrees"] for c in r["paper_vs_computed"]] == [False]
    text = D.report_ch3(r)
    assert "without any overshoot" in text and "DISAGREES" in text
    assert f"{r['touchdown_angle_error_deg'][0]:.3f}" in text and "unstable" in text
    assert f"y = {r['apex_fixed_point']['y']:.6f} m" in text


def test_ch4_summary():
    r = D.ch4(t_end=3.0)
    assert r["mode_sequence"][:4] == ["left_stance", "right_flight", "right_stance", "left_flight"]
    assert max(abs(v) for v in r["touchdown_angle_error_deg"]) < 0.5
    assert r["apex_fixed_point"]["y"] == pytest.approx(1.05566, abs=1e-4)
    # the thesis says the robot goes ahead; it turns back at the sixth liftoff, and says so
    longer = r["longer_run"]
    assert longer["first_backward_liftoff_s"] == pytest.approx(4.33, abs=0.01)
    assert longer["liftoff_speed_m_s"][5] == pytest.approx(-2.35, abs=0.01) and longer["outcome"].startswith("fell")
    assert [c["agrees"] for c in r["paper_vs_computed"]] == [False]
    text = D.report_ch4(r)
    assert "goes ahead" in text and "DISAGREES" in text and "-2.35 m/s (backwards)" in text
    assert f"{r['apex_fixed_point']['y']:.6f}" in text


def test_ch5_writes_figures_and_json(tmp_path):
    r = D.ch5(tmp_path, t_end=5.0)
    assert r["runs"]["table-5.3"]["beta_f0_deg"] == pytest.approx(151.97, abs=0.005)
    assert all(run["energy_drift_J"] < 1e-5 for run in r["runs"].values())
    assert len(r["figures"]) == 9 and all((tmp_path / p.split("/")[-1]).exists() for p in r["figures"])
    assert json.loads((tmp_path / "dilmac_ch5.json").read_text())["runs"]["table-5.4"]["mode_sequence"] == [
        "flight", "front_stance"]
    assert "151.97" in D.report_ch5(r)
