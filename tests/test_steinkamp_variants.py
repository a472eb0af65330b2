"""Steinkamp-hopper (Stiesberg, van Oijen & Ruina 2017) variants: the slot
in the leg against the slot in the body (sec. 4.2, Fig. 8), and the hand
launch of sec. 6.1 (eq. 4)."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.reproduce.steinkamp import SOLVER, format_fig8, steinkamp_fig8


def test_slot_variants_agree_to_first_order_in_zero_g_flight():
    """Delta/delta falls linearly with delta: the two models differ at second
    order only (a first-order difference would leave Delta/delta constant,
    identical models would give Delta = 0)."""
    r = steinkamp_fig8(None, deltas=[1e-4, 1e-5, 1e-6], t_end=1.0)
    ratios = [row["ratio"] for row in r["rows"]]
    assert r["slope_small_delta"] == pytest.approx(1.0, abs=0.05)
    assert ratios[0] / ratios[1] == pytest.approx(10.0, rel=0.1)
    assert 1e-7 < ratios[-1] < 1e-3
    assert "slope 1" in format_fig8(r)


def test_slot_in_leg_gait_is_near_the_slot_in_body_gait():
    """Both variants hop the fitted gait's way (period within 1 %) and are both
    slightly unstable (sec. 4.2: both simulations predict |lambda|max > 1)."""
    from locomotor.models.steinkamp_hopper import FIT

    out = {}
    for name in ("steinkamp-hopper", "steinkamp-hopper-slot-leg"):
        rm = lm.ReturnMap(name, "strike", **SOLVER)
        fp = lm.find_fixed_point(rm, FIT["z"])
        assert fp.converged
        out[name] = (fp, lm.stability(rm, fp.z).max_modulus)
    (fb, mb), (fl, ml) = out.values()
    assert fl.iterations >= 2 and fl.period == pytest.approx(fb.period, rel=0.01)
    assert 1.0 < ml < 1.2 and 1.0 < mb < 1.2 and abs(ml - mb) > 1e-3
