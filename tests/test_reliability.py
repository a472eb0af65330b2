"""Failures a hostile review found (issue 25), one test each: errors that
name what is wrong, pages that say what happened."""
import pytest

import locomotor as lm


def test_unknown_keyword_of_simulate_is_bad_input():
    with pytest.raises(lm.ModelError, match="bogus is not an option of simulate; allowed: .*max_steps"):
        lm.simulate("slip", bogus=1)


def test_report_of_a_degenerate_fixed_point_says_so(monkeypatch):
    from locomotor import analysis
    from locomotor.analysis import ReturnMapError
    from locomotor.report import model_report
    from locomotor.simulate import Outcome

    def undefined_beside(rm, z, *args, **kwargs):
        # what stability meets at a fixed point whose neighbours fall
        raise ReturnMapError(z + 1e-6, Outcome("fell", "terminal event 'fall'", "fall"))

    monkeypatch.setattr(analysis, "stability", undefined_beside)
    rep = model_report("rimless-wheel", returns=2, strides=1, animation=False)
    assert rep.converged and rep.verdict == "degenerate"
    assert "degenerate fixed point" in rep.html and "return map undefined at z" in rep.html
    assert "No fixed point found" not in rep.html
