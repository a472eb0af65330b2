"""locomotor.reproduce.akh: the Fig. 2 numbers and a small Table 1/2 grid."""
import json

import numpy as np
import pytest

from locomotor.reproduce.akh import akh_fig2, akh_table1, format_fig2, format_table1


def test_akh_fig2_numbers(tmp_path):
    r = akh_fig2(tmp_path, backend="reference", plots=False, zeta_grid=np.linspace(0.83, 0.87, 9))
    assert r["agrees_1e-7"] and r["max_abs_difference"] < 1e-7
    assert r["all_complex"]
    verdicts = {row["k"]: row["verdict"] for row in r["rows"]}
    assert verdicts[1 / 6] == verdicts[0.5] == "asymptotically stable"
    assert verdicts[1.0] == "neutral"
    assert verdicts[2.0] == verdicts[3.3] == "unstable"
    assert all(row["residual"] < 1e-10 for row in r["rows"])
    assert json.loads((tmp_path / "akh_fig2.json").read_text())["rows"][0]["k"] == pytest.approx(1 / 6)
    assert "eq. 17" in format_fig2(r)


def test_akh_table1_small_grid():
    grid = {"t_c": (2.0,), "duty": (0.45,), "phi_s": (0.3, 1.0), "phi_o": (-0.4, -0.1, 0.0, 0.4)}
    r = akh_table1(None, backend="reference", grid=grid, zeta_grid=[0.82, 0.85, 0.875])
    assert r["n_fixed_points"] >= 4
    assert r["disallowed_never_occur"] and r["condition_holds_everywhere"]
    assert r["max_abs_difference"] < 1e-7
    assert {(1, 1), (2, 3), (3, 3)} <= {tuple(p["pair"]) for p in r["points"] if "pair" in p}
    assert "Table 1" in format_table1(r)
