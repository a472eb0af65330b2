"""The stride benchmark's C baselines (bench/c/slip_dop853.c) against the engine.

Built with locomotor's crossing rule the C is the benchmark's "same
algorithm": it must take the engine's path, to the same next apex up to the
last bits (1e-15 here; a C whose step control left out the foot position,
the fifth state of locomotor's stance, was 1.8e-10 off).  Against the
sign-test build it takes the same steps to the same bits (both built
without fused multiply-adds) and examines one step more on the dense output
(3 more stages): the step holding the body height's minimum at mid-stance,
a turn of the cubic towards zero that the dense output clears.
"""
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import baselines  # noqa: E402

import locomotor as lm  # noqa: E402
from locomotor.models.slip import slip  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="the C baselines need a C compiler (cc)")


@pytest.fixture(scope="module")
def c_strides(tmp_path_factory):
    folder = tmp_path_factory.mktemp("c_baselines")
    # unfused multiply-adds: where GCC fuses depends on the code around, so
    # that only unfused builds compare bit for bit
    unfused = ("-ffp-contract=off",)
    return {rule: baselines.run_c(baselines.build_c(folder, extra_flags=unfused, crossing_rule=rule), 10)
            for rule in (True, False)}


def test_the_same_algorithm_in_c_reaches_the_engines_next_apex(c_strides):
    start = np.array([baselines.APEX_START["y"], baselines.APEX_START["vx"]])
    apex = lm.ReturnMap(slip("integrated"), "apex-state")(start)
    c_apex = np.array(c_strides[True]["apex_state"])
    np.testing.assert_allclose(apex, c_apex[[1, 2]], rtol=0, atol=1e-13)
    # the orbit's own check: the next apex is an apex (vertical speed zero)
    assert abs(c_apex[3]) < 1e-12


def test_the_crossing_rule_examines_the_midstance_turn_and_changes_no_step(c_strides):
    rule, sign = c_strides[True], c_strides[False]
    assert rule["apex_state"] == sign["apex_state"]
    assert rule["stride_time"] == sign["stride_time"]
    assert (rule["steps"], rule["rejected_steps"]) == (sign["steps"], sign["rejected_steps"])
    assert rule["rhs_evaluations"] == sign["rhs_evaluations"] + 3
