"""locomotor reproduce rhex-fig6 on a small grid: every run recorded, the
specific resistance from the run's own energy and distance."""
import json
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.reproduce import ENTRIES
from locomotor.reproduce.rhex import format_fig6, rhex_fig6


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
