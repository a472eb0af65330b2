"""A new parameter set costs a vector write and a validation: the generated
module depends only on the model's structure, so a second map, run or
continuation step of the same model generates no source (issue 30)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import locomotor as lm
from locomotor.engine import codegen, engine_for
from locomotor.models import get_model
from locomotor.models.slip import slip


@pytest.fixture
def generated(monkeypatch):
    """The models whose source the generator writes while the test runs."""
    names = []
    original = codegen.generate_source

    def counting(model, *args, **kwargs):
        names.append(model.name)
        return original(model, *args, **kwargs)

    monkeypatch.setattr(codegen, "generate_source", counting)
    return names


def test_new_parameter_sets_generate_no_source(generated):
    first = lm.ReturnMap("slip", "apex")
    lm.find_fixed_point(first, [0.94])
    generated.clear()
    for k, alpha in [(16000.0, 67.0), (20000.0, 69.0), (24000.0, 69.0)]:
        rm = lm.ReturnMap("slip", "apex", params={"k": k, "alpha": alpha})
        fp = lm.find_fixed_point(rm, [0.97])
        assert fp.converged
        lm.stability(rm, fp.z)
        assert rm.engine is first.engine
    lm.simulate("slip", params={"k": 25000.0}, section="apex", crossings=2)
    first.with_params(k=21000.0)
    assert generated == []


def test_a_model_built_again_shares_its_engine(generated):
    engine = engine_for(get_model("slip"))
    generated.clear()
    again = slip()  # a new Model object from the factory, the same structure
    assert again is not get_model("slip")
    assert engine_for(again) is engine
    assert generated == []


def test_a_different_structure_is_generated_anew(generated):
    base = get_model("slip")
    engine_for(base)
    generated.clear()
    # another flow function: the same name and states, other code
    flight = base.mode("flight")

    def slow_flight(t, x, p, dx):
        dx[0] = x[2]
        dx[1] = x[3]
        dx[2] = 0.0
        dx[3] = -0.5 * p.g

    modes = tuple(dataclasses.replace(m, flow=slow_flight, closed_form=None, closed_form_step=None)
                  if m is flight else m for m in base.modes)
    other = dataclasses.replace(base, modes=modes)
    assert engine_for(other) is not engine_for(base)
    assert generated == ["slip"]
    # and the other engine really runs the other flow: a slower fall
    t_fast = lm.simulate(base, section="flight.touchdown", crossings=1).t[-1]
    t_slow = lm.simulate(other, section="flight.touchdown", crossings=1).t[-1]
    assert t_slow > t_fast * 1.2


def test_results_equal_those_of_a_freshly_generated_module(monkeypatch):
    params = {"k": 16000.0, "alpha": 68.0}
    cached = lm.ReturnMap("slip", "apex", params=params)
    fp_cached = lm.find_fixed_point(cached, [0.97])
    # a process that never built slip: no module, engine or model kept
    monkeypatch.setattr(codegen, "_modules", {})
    monkeypatch.setattr(codegen, "_structure_tokens", {})
    monkeypatch.setattr(lm.engine, "_engines", {})
    fresh = lm.ReturnMap(slip(), "apex", params=params)
    fp_fresh = lm.find_fixed_point(fresh, [0.97])
    assert fp_fresh.iterations > 1
    np.testing.assert_array_equal(fp_cached.z, fp_fresh.z)
    assert lm.stability(cached, fp_cached.z).eigenvalues.tolist() == \
        lm.stability(fresh, fp_fresh.z).eigenvalues.tolist()


def test_maps_with_the_same_settings_share_option_arrays_and_others_do_not():
    """The engine's options arrays are built once per settings object: a
    loop builds none, yet a map with other settings reads its own."""
    a = lm.ReturnMap("slip", "apex", params={"k": 16000.0})
    b = lm.ReturnMap("slip", "apex", params={"k": 24000.0})
    assert a.fopts is b.fopts and a.iopts is b.iopts
    tight = lm.ReturnMap("slip", "apex", rtol=1e-11, atol=1e-13)
    assert tight.fopts is not a.fopts
    from locomotor.engine import layout
    assert tight.fopts[layout.FOPT_RTOL] == 1e-11 and tight.fopts[layout.FOPT_ATOL] == 1e-13
    assert a.fopts[layout.FOPT_RTOL] == a.opts.rtol != 1e-11
    short = lm.ReturnMap("slip", "apex", t_max=0.5)
    assert short.fopts[layout.FOPT_T_MAX] == 0.5 and a.fopts[layout.FOPT_T_MAX] == a.t_max
    # the tight map really integrates tighter: its fixed point moves in the last digits
    fa, ft = lm.find_fixed_point(a, [0.97]), lm.find_fixed_point(lm.ReturnMap("slip", "apex", params={"k": 16000.0},
                                                                          rtol=1e-11, atol=1e-13), [0.97])
    assert fa.converged and ft.converged and fa.z[0] != ft.z[0]


def test_the_engine_switches_follow_the_environment_as_it_changes(monkeypatch):
    """The engine reads LOCOMOTOR_SPECIALISE and LOCOMOTOR_DEBUG through a
    fast path into the environment: a change made by os.environ shows at once."""
    from locomotor.engine import specialised
    monkeypatch.setenv("LOCOMOTOR_SPECIALISE", "0")
    assert not specialised.enabled()
    monkeypatch.setenv("LOCOMOTOR_SPECIALISE", "1")
    assert specialised.enabled()
    monkeypatch.delenv("LOCOMOTOR_SPECIALISE")
    assert specialised.enabled()
    monkeypatch.setenv("LOCOMOTOR_DEBUG", "on")
    assert codegen.debug_enabled()
    monkeypatch.setenv("LOCOMOTOR_DEBUG", "0")
    assert not codegen.debug_enabled()
    assert specialised.environ_value("LOCOMOTOR_NO_SUCH_SWITCH", "x") == "x"


@pytest.mark.parametrize("value, ok", [(0.0, False), (1e-300, True), (90.0, False), (89.999, True),
                                       (float("nan"), False), ("69", True)])
def test_parameter_checks_keep_their_ranges_on_the_fast_path(value, ok):
    """Values strictly inside a range take a shortcut; the ends, NaN and
    non-floats still go through the full check (slip's alpha is in (0, 90) deg)."""
    model = get_model("slip")
    alpha = next(q for q in model.params if q.name == "alpha")
    assert (alpha.low, alpha.high, alpha.closed) == (0.0, 90.0, "")
    if ok:
        assert model.param_vector({"alpha": value}).alpha == float(value)
    else:
        with pytest.raises(lm.ModelError, match="alpha"):
            model.param_vector({"alpha": value})
