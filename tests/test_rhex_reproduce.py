"""locomotor reproduce rhex-fig6 on a small grid: every run recorded, the
specific resistance from the run's own energy and distance."""
import json

import numpy as np
import pytest

import locomotor as lm
from locomotor.reproduce import ENTRIES
from locomotor.reproduce.rhex import format_fig6, format_fig7, rhex_fig6, rhex_fig7


def test_fig6_small_grid_records_every_run(tmp_path):
    r = rhex_fig6(tmp_path, n_tc=2, n_phis=2, t_c_range=(0.4, 0.5), phi_s_range=(0.8, 1.0), duration=1.0)
    assert "rhex-fig6" in ENTRIES
    assert len(r["runs"]) == 4
    saved = json.loads((tmp_path / "rhex_fig6.json").read_text())
    assert len(saved["runs"]) == 4 and (tmp_path / "rhex_fig6.png").stat().st_size > 10_000
    speeds = np.asarray(r["forward_speed_m_s"], dtype=float)
    for run in r["runs"]:
        assert run["t_s"] == pytest.approx(run["t_c"] / 2) and run["phi_o"] == 0.0
        for kind in ("running", "turning"):
            assert run[kind]["outcome"] in ("completed", "fell", "degenerate-leg")
    ok = [run for run in r["runs"] if run["running"]["outcome"] == "completed"]
    assert ok and np.isfinite(speeds).sum() == len(ok)
    for run in ok:
        i = int(np.argmin(np.abs(np.asarray(r["t_c"]) - run["t_c"])))
        j = int(np.argmin(np.abs(np.asarray(r["phi_s"]) - run["phi_s"])))
        v = run["running"]["forward_speed_m_s"]
        assert v > 0.1
        assert r["specific_resistance"][i][j] == pytest.approx(run["running"]["mean_power_W"] / (7.0 * 9.81 * v))
    # turning in place turns: a yaw rate far above the running's own drift
    turns = [abs(run["turning"]["yaw_rate_rad_s"]) for run in r["runs"] if run["turning"]["outcome"] == "completed"]
    assert turns and min(turns) > 0.1
    text = format_fig6(r)
    assert "0.45-0.55 m/s" in text and "specific resistance" in text


def test_fig6_bad_grid_is_a_model_error():
    with pytest.raises(lm.ModelError, match="n_tc"):
        rhex_fig6(None, n_tc=1)


def test_lifetime_from_a_steady_window_equals_the_run_to_an_empty_battery():
    # a 0.03 Ah battery empties in about 23 s at this gait (a stable fixed
    # point of the strobe map), so the full run to C = 0 is short
    from locomotor.models.rhex import rhex
    from locomotor.reproduce.rhex import battery_lifetime, full_run_lifetime

    model = rhex()
    gait = {"t_c": 0.5, "t_s": 0.25, "phi_s": 0.8, "phi_o": 0.0, "battery_ah": 0.03}
    window = battery_lifetime(model, gait, transient=12.0, window=3.0)
    full = full_run_lifetime(model, gait)
    assert full["reason"] == "the battery is empty" and 15.0 < full["lifetime_s"] < 40.0
    assert window["window_strobe_residual"] < 1e-7
    # to the window's distance from the periodic orbit (measured 1.3e-7)
    assert window["lifetime_s"] == pytest.approx(full["lifetime_s"], rel=1e-6)


def test_fig7_small_grid(tmp_path):
    r = rhex_fig7(tmp_path, n_tc=2, n_phis=2, t_c_range=(0.5, 0.6), phi_s_range=(0.6, 0.8),
                  transient=3.0, window=2.0, check_full_run=False)
    assert "rhex-fig7" in ENTRIES
    saved = json.loads((tmp_path / "rhex_fig7.json").read_text())
    assert len(saved["vs_t_c"]) == 2 and len(saved["vs_phi_s"]) == 2
    assert (tmp_path / "rhex_fig7.png").stat().st_size > 10_000
    for run in r["vs_t_c"] + r["vs_phi_s"]:
        assert run["t_s"] == pytest.approx(run["t_c"] / 2)
        assert run["lifetime_s"] > run["transient_s"] + run["window_s"]
        assert run["specific_resistance"] == pytest.approx(run["mean_power_W"] / (7.0 * 9.81 * run["forward_speed_m_s"]))
    assert all(run["phi_s"] == 0.15 for run in r["vs_t_c"]) and all(run["t_c"] == 0.6 for run in r["vs_phi_s"])
    assert "about 20 min" in format_fig7(r)
