"""States by name in model functions: the generator binds x.name,
x_entry.name, dx.name and x_new.name (the target mode's layout) to x[i]
at no run-time cost, families x.q[i] to x[first + stride * i], Event args
to literal arguments; and no model indexes its states by position."""
import ast
import inspect
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

import locomotor as lm
from locomotor.engine.codegen import generate_source
from locomotor.model import Helper, ModelError, StateVector
from locomotor.models import get_model, model_names

ROOT = Path(__file__).resolve().parents[1]
G = 9.81
RESTITUTION = 0.8


# ------------------------------------------------------------- a bouncing ball
# The same ball twice, written by name and by position, line for line: the
# first bounce moves it from "air" (h, v) to "counting" (h, v, n), whose n
# counts the bounces, so the map's x_new has the target's layout.
def ball_by_name():
    def ball_flow(t, x, p, dx):
        dx.h = x.v
        dx.v = -p.g

    def counting_flow(t, x, p, dx):
        dx.h = x.v
        dx.v = -p.g
        dx.n = 0.0

    def ball_floor(x, x_entry, tau, p):
        return x.h

    def first_bounce(x, p, x_new):
        x_new.h = x.h
        x_new.v = -p.e * x.v
        x_new.n = 1.0

    def next_bounce(x, p, x_new):
        x_new.h = x.h
        x_new.v = -p.e * x.v
        x_new.n = x.n + 1.0

    return _ball(ball_flow, counting_flow, ball_floor, first_bounce, next_bounce)


def ball_by_position():
    def ball_flow(t, x, p, dx):
        dx[0] = x[1]
        dx[1] = -p.g

    def counting_flow(t, x, p, dx):
        dx[0] = x[1]
        dx[1] = -p.g
        dx[2] = 0.0

    def ball_floor(x, x_entry, tau, p):
        return x[0]

    def first_bounce(x, p, x_new):
        x_new[0] = x[0]
        x_new[1] = -p.e * x[1]
        x_new[2] = 1.0

    def next_bounce(x, p, x_new):
        x_new[0] = x[0]
        x_new[1] = -p.e * x[1]
        x_new[2] = x[2] + 1.0

    return _ball(ball_flow, counting_flow, ball_floor, first_bounce, next_bounce)


def _ball(ball_flow, counting_flow, floor, first, then):
    params = (lm.Param("g", G, "m/s^2", 0.0), lm.Param("e", RESTITUTION, "", 0.0, 1.0))
    air = lm.Mode("air", ("h", "v"), ball_flow,
                  events=(lm.Event("bounce", floor, -1, target="counting", reset=first),))
    counting = lm.Mode("counting", ("h", "v", "n"), counting_flow,
                       events=(lm.Event("bounce", floor, -1, target="counting", reset=then),))
    return lm.Model("ball-by-name-test", params, (air, counting), initial_mode="air", x0={"h": 1.0, "v": 0.0})


def test_states_by_name_generate_the_positional_source_byte_for_byte():
    named, positional = ball_by_name(), ball_by_position()
    for specialise in (False, True):
        assert generate_source(named, specialise) == generate_source(positional, specialise)
    source = generate_source(named, False)
    # the transition into "counting" writes its third state, which "air" has not
    assert "x_new[2] = 1.0" in source and "x_new[2] = x[2] + 1.0" in source


def test_a_map_into_a_larger_mode_writes_the_target_layout():
    tr = lm.simulate(ball_by_name(), t_end=2.5)
    bounces = tr.events_named("bounce")
    assert len(bounces) >= 3
    for k, ev in enumerate(bounces, start=1):
        assert ev.to_mode == "counting" and ev.x_after[2] == k
    # dropped from 1 m: first bounce at sqrt(2 / g), then flights of 2 e^k sqrt(2 / g)
    t1 = math.sqrt(2.0 / G)
    expect = t1 + sum(2 * RESTITUTION ** k * t1 for k in range(1, len(bounces)))
    assert bounces[-1].t == pytest.approx(expect, rel=1e-9)


def test_a_state_the_mode_does_not_have_is_a_model_error_naming_it():
    def ball_flow(t, x, p, dx):
        dx.h = x.w
        dx.v = -p.g

    model = lm.Model("ball-typo", (lm.Param("g", G, "m/s^2", 0.0),),
                     (lm.Mode("air", ("h", "v"), ball_flow),), initial_mode="air")
    with pytest.raises(ModelError, match=r"^mode 'air' flow: ball_flow\(\) reads x\.w, but mode 'air' has no "
                                         r"state 'w'; states: h, v$"):
        generate_source(model)


def test_the_source_layout_is_not_the_target_layout():
    def leave(x, p, x_new):
        x_new.h = x.h
        x_new.v = x.v
        x_new.n = x.n          # "air" has no n: only the target has

    model = ball_by_name()
    air = model.modes[0]
    bad = lm.Model("ball-source", model.params, (lm.Mode("air", air.states, air.flow, events=(
        lm.Event("bounce", air.events[0].threshold, -1, target="counting", reset=leave),)), model.modes[1]))
    with pytest.raises(ModelError, match=r"leave\(\) reads x\.n, but mode 'air' has no state 'n'"):
        generate_source(bad)


def test_named_views_read_and_write_the_buffer():
    model = ball_by_name()
    counting = model.mode("counting")
    buf = np.array([1.0, -2.0, 3.0, 99.0])      # longer than the mode, as the engine's buffers are
    x = counting.named(buf)
    assert isinstance(x, StateVector) and (x.h, x.v, x.n) == (1.0, -2.0, 3.0)
    x.n = 4.0
    assert buf[2] == 4.0
    with pytest.raises(AttributeError, match="no state 'w' in mode 'counting'; states: h, v, n"):
        _ = x.w
    # a state named like an array attribute is the state
    odd = lm.Mode("odd", ("T", "size"), ball_by_name().modes[0].flow).named(np.array([300.0, 2.0]))
    assert (odd.T, odd.size) == (300.0, 2.0)
    odd.T = 301.0
    assert odd[0] == 301.0
    # a model function called from Python with named views
    out = np.full(3, np.nan)
    model.mode("air").events[0].reset(model.mode("air").named(np.array([0.0, -3.0])), model.param_vector(),
                                      counting.named(out))
    np.testing.assert_array_equal(out, [0.0, 3.0 * RESTITUTION, 1.0])


# ------------------------------------------------------------- families
def chain_flow(t, x, p, dx):
    for i in range(3):
        dx.q[i] = x.v[i]
        dx.v[i] = -p.k * x.q[i]


def chain_top(x, x_entry, tau, p):
    return x.v[2]


def interleaved_flow(t, x, p, dx):
    for i in range(2):
        dx.a[i] = x.b[i]
        dx.b[i] = -x.a[i]


def _chain():
    states = ("q0", "q1", "q2", "v0", "v1", "v2")
    mode = lm.Mode("m", states, chain_flow, events=(lm.Event("top", chain_top, -1),))
    return lm.Model("family-test", (lm.Param("k", 4.0, "1/s^2", 0.0),), (mode,), initial_mode="m",
                    x0={"q0": 0.1, "q1": 0.2, "q2": 0.3, "v0": 0.0, "v1": 0.0, "v2": 0.0})


def test_a_family_compiles_to_index_arithmetic_and_runs_as_written():
    model = _chain()
    assert model.modes[0].layout.families == {"q": (0, 1, 3), "v": (3, 1, 3)}
    source = generate_source(model, False)
    assert "dx[i] = x[3 + i]" in source and "dx[3 + i] = -p[0] * x[i]" in source
    assert "return x[5]" in source                          # a literal index is folded
    tr = lm.simulate(model, t_end=3.5)
    w = 2.0                                                  # sqrt(k)
    np.testing.assert_allclose(tr.x_final[:3], np.array([0.1, 0.2, 0.3]) * math.cos(w * 3.5), rtol=1e-7)
    # v2 = -0.3 w sin(w t) falls through zero (a "top" of q2) at w t = 2 pi only (at t = 0 it starts at zero)
    (top,) = tr.events_named("top")
    assert top.t == pytest.approx(2 * math.pi / w, rel=1e-9)


def test_an_interleaved_family_has_its_stride():
    mode = lm.Mode("m", ("a0", "b0", "a1", "b1"), interleaved_flow)
    model = lm.Model("interleaved-test", (), (mode,), initial_mode="m")
    assert mode.layout.families == {"a": (0, 2, 2), "b": (1, 2, 2)}
    source = generate_source(model, False)
    assert "dx[2 * i] = x[1 + 2 * i]" in source and "dx[1 + 2 * i] = -x[2 * i]" in source


def test_family_errors_name_the_family_and_its_range():
    def past_the_end(x, x_entry, tau, p):
        return x.q[3]

    def unindexed(x, x_entry, tau, p):
        return x.q

    base = _chain()
    for fn, message in ((past_the_end, r"reads x\.q: index 3 is out of range; allowed: integers in \[0, 2\]"),
                        (unindexed, r"reads x\.q, a family of 3 states of mode 'm'; index it: x\.q\[i\]")):
        mode = lm.Mode("m", base.modes[0].states, chain_flow, events=(lm.Event("top", fn, -1),))
        with pytest.raises(ModelError, match=message):
            generate_source(lm.Model("family-error", base.params, (mode,)))


def test_declared_families_are_checked():
    spaced = lm.Mode("m", ("slow_a", "x", "slow_b"), chain_flow, families={"slow": ("slow_a", "slow_b")})
    assert spaced.layout.families == {"slow": (0, 2, 2)}
    with pytest.raises(ModelError, match=r"family 'slow' = \('slow_a', 'x', 'slow_b'\): allowed: two or more "
                                         "states evenly spaced"):
        lm.Model("bad-family", (), (lm.Mode("m", ("slow_a", "slow_b", "x"), chain_flow,
                                            families={"slow": ("slow_a", "x", "slow_b")}),))
    with pytest.raises(ModelError, match="family 'slow' names 'fast', not a state"):
        lm.Model("bad-family", (), (lm.Mode("m", ("slow_a", "slow_b"), chain_flow,
                                            families={"slow": ("slow_a", "fast")}),))


# ------------------------------------------------------------- helpers
def drop_height(x):
    return x.h


def drop_flow(t, x, p, dx):
    dx.h = x.v
    dx.v = -p.g


def drop_floor(x, x_entry, tau, p):
    return drop_height(x)


def test_a_helper_reads_the_states_of_the_mode_it_declares():
    mode = lm.Mode("air", ("v", "h"), drop_flow, events=(lm.Event("floor", drop_floor, -1, terminal="landed"),))
    params = (lm.Param("g", G, "m/s^2", 0.0),)
    model = lm.Model("helper-test", params, (mode,), helpers=(Helper(drop_height, x="air"),))
    assert "return x[1]" in generate_source(model, False)      # h is the second state of "air"
    with pytest.raises(ModelError, match=r"drop_height\(\) has no argument 'y' to give the states of mode 'air'; "
                                         "arguments: x"):
        generate_source(lm.Model("helper-test", params, (mode,), helpers=(Helper(drop_height, y="air"),)))
    with pytest.raises(ModelError, match="helper 'drop_height': argument 'x' has the states of mode 'ground', "
                                         "not a mode; modes: air"):
        lm.Model("helper-test", params, (mode,), helpers=(Helper(drop_height, x="ground"),))


def test_one_function_in_two_layouts_that_differ_is_refused():
    params = (lm.Param("g", G, "m/s^2", 0.0),)
    a = lm.Mode("a", ("h", "v"), drop_flow, events=(lm.Event("floor", drop_floor, -1, target="b"),))
    b = lm.Mode("b", ("v", "h"), drop_flow)
    model = lm.Model("two-layouts", params, (a, b), helpers=(Helper(drop_height, x="a"),))
    with pytest.raises(ModelError, match=r"drop_flow\(\) is also the mode 'a' flow, where its state arguments "
                                         "have another mode's layout"):
        generate_source(model)


# ------------------------------------------------------------- Event args
def level(x, x_entry, tau, p, height):
    return x.h - height


def floor(x, x_entry, tau, p):
    return x.h


def test_event_args_are_passed_as_literals():
    heights = (1.5, 1.0, 0.5)
    events = tuple(lm.Event(f"below-{h}", level, -1, args=(h,)) for h in heights)
    events += (lm.Event("floor", floor, -1, terminal="landed"),)
    mode = lm.Mode("air", ("h", "v"), drop_flow, events=events)
    model = lm.Model("args-test", (lm.Param("g", G, "m/s^2", 0.0),), (mode,), initial_mode="air",
                     x0={"h": 2.0, "v": 0.0})
    source = generate_source(model, False)
    assert "return float(level(x, xe, tau, p, 1.5))" in source
    assert "def _threshold_m0_e1(x, xe, tau, p):\n    return level(x, xe, tau, p, 1.0)" in generate_source(model)
    tr = lm.simulate(model, t_end=2.0)
    for h in heights:     # falling from rest at 2 m: h(t) = 2 - g t^2 / 2
        (ev,) = tr.events_named(f"below-{h}")
        assert ev.t == pytest.approx(math.sqrt(2 * (2.0 - h) / G), rel=1e-10)


@pytest.mark.parametrize("args", [("two",), [1], (True,), (math.nan,)])
def test_event_args_must_be_finite_numbers_in_a_tuple(args):
    with pytest.raises(ModelError, match=r"event 'e': args = .*; allowed: a tuple of finite int or float literals"):
        lm.Event("e", level, -1, args=args)


def test_rhex_legs_share_one_touchdown_and_one_liftoff_function():
    run = get_model("rhex").mode("run")
    touch = [ev for ev in run.events if ev.name.startswith(("touchdown-", "liftoff-"))]
    assert len(touch) == 12 and {ev.threshold.__name__ for ev in touch} == {"rhex_touchdown_height",
                                                                          "rhex_liftoff_threshold"}
    assert [ev.args for ev in touch] == [(i,) for i in range(6)] * 2
    source = generate_source(get_model("rhex"), False)
    assert "return float(rhex_touchdown_height(x, xe, tau, p, 4))" in source
    assert "rhex_release(x, p, xn, 5)" in source
    # the toes' family as hand-indexed code had it
    assert "xn[19 + 2 * i] = x[0] + R[0] * bx" in source


# ------------------------------------------------------------- no positional states left
RECORDED_STATES = {"x_before", "x_after", "x_final"}     # an event's or a run's state


def _int_subscripts(fdef, names):
    for node in ast.walk(fdef):
        if not (isinstance(node, ast.Subscript)
                and any(isinstance(k, ast.Constant) and type(k.value) is int for k in ast.walk(node.slice))):
            continue
        base = node.value
        if ((isinstance(base, ast.Name) and base.id in names)
                or (isinstance(base, ast.Attribute) and base.attr in RECORDED_STATES)):
            yield ast.unparse(node)


def _state_arguments(model):
    """(function, the names of its arguments that hold states) of every model function."""
    out = []
    for h in model.helpers:
        if isinstance(h, Helper):
            out.append((h.fn, set(h.states)))
    roles = []
    for m in model.modes:
        roles.append((m.flow, (1, 3)))
        for ev in m.events:
            roles += [(ev.threshold, (0, 1)), (ev.when, (0, 1)), (ev.reset, (0, 2))]
        roles += [(m.closed_form, (1, 3)), (m.closed_form_step, (0,))]
    for sec in model.sections:
        roles += [(sec.lift, (3,)), (sec.reduce, (0,))]
    for fn, places in roles:
        if fn is not None:
            args = inspect.getfullargspec(fn).args
            out.append((fn, {args[i] for i in places if i < len(args)}))
    return out


@pytest.mark.parametrize("name", model_names())
def test_no_model_function_indexes_its_states_by_position(name):
    found = []
    for fn, states in _state_arguments(get_model(name)):
        fdef = ast.parse(textwrap.dedent(inspect.getsource(fn))).body[0]
        found += [f"{fn.__name__}: {s}" for s in _int_subscripts(fdef, states)]
    assert not found, f"{name}: positional state subscripts: {found}"


def test_no_model_file_indexes_states_by_position():
    """Python-side code of the model files too (energies, drawings), by the
    names states go by there."""
    names = {"x", "xe", "x_entry", "dx", "xn", "x_new", "q", "entry"}
    found = []
    for path in sorted((ROOT / "locomotor" / "models").glob("*.py")):
        found += [f"{path.name}: {s}" for s in _int_subscripts(ast.parse(path.read_text()), names)]
    assert not found, found
    # the check itself finds what it is for
    probe = "def f(x, dx, e):\n    dx[0] = x[19 + 2 * i] + e.x_before[1] + x[i]\n"
    assert sorted(_int_subscripts(ast.parse(probe), names)) == ["dx[0]", "e.x_before[1]", "x[19 + 2 * i]"]


def test_the_hoppers_python_side_views_have_its_modes_layouts():
    """The hopper's Python-side physics (energies, body positions, the
    reproduction's foot path) reads states through flight_view and
    stance_view: their layouts are the modes' own, and a held hopper's
    modes only append the hand's two states to them."""
    from locomotor.models.steinkamp_hopper import FLIGHT_LAYOUT, STANCE_LAYOUT, flight_view, stance_view

    for name, layout in (("flight", FLIGHT_LAYOUT), ("stance", STANCE_LAYOUT)):
        assert get_model("steinkamp-hopper").mode(name).layout == layout
        held = get_model("steinkamp-hopper-held").mode(name).layout
        assert held.names == (*layout.names, "hand", "impulse") and held.families == layout.families
    assert FLIGHT_LAYOUT.families == {"q": (0, 1, 5), "qdot": (5, 1, 5)}
    held_flight = np.arange(12.0)
    x = flight_view(held_flight)
    assert (x.phi, x.thetadot) == (2.0, 9.0)
    np.testing.assert_array_equal(x.qdot, [5.0, 6.0, 7.0, 8.0, 9.0])
    s = stance_view(np.zeros(7))
    s.xc = 0.25
    s.qdot[1] = -1.0
    np.testing.assert_array_equal(np.asarray(s), [0, 0, 0, 0, -1.0, 0, 0.25])
    source = generate_source(get_model("steinkamp-hopper"), False)
    # the families compile to the index arithmetic the positional code had
    assert "dx[i] = x[5 + i]" in source and "dx[5 + i] = qdd[i]" in source and "dx[3 + i] = qdd[i]" in source
