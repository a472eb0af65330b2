"""The models' own compiled DOP853 stages and threshold scans
(locomotor/engine/specialised.py) against the engine's generic path: the
same arithmetic, so the same bits, on models with integrated and closed-form
flight, a tau- and entry-state-dependent threshold with a condition, a
direction-0 event, and a mode too large to specialise."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.engine import engine_for
from locomotor.engine.specialised import MAX_SPECIALISED_DIM
from locomotor.models import get_model
from locomotor.models.slip import slip


@pytest.fixture
def specialised(monkeypatch):
    monkeypatch.setenv("LOCOMOTOR_SPECIALISE", "1")


def _same_run(model, **kw):
    fast = lm.simulate(model, **kw)
    generic = lm.simulate(model, specialise=False, **kw)
    assert fast.outcome.status == generic.outcome.status
    assert fast.n_steps == generic.n_steps
    np.testing.assert_array_equal(fast.t, generic.t)
    np.testing.assert_array_equal(fast.x, generic.x)
    assert [(e.name, e.t) for e in fast.events] == [(e.name, e.t) for e in generic.events]
    return fast


def test_slip_stride_is_bit_identical(specialised):
    model = slip("integrated")
    assert engine_for(model).tables.own_code.tolist() == [1, 1]
    traj = _same_run(model, section="apex-state", crossings=5)
    assert traj.crossings == 5 and traj.n_steps > 50


def test_closed_form_flight_is_bit_identical(specialised):
    # the flight's closed form is scanned by the model's own code first
    model = slip()
    assert engine_for(model).tables.own_code.tolist() == [1, 1]
    traj = _same_run(model, section="apex", crossings=5)
    assert traj.crossings == 5


def test_slip_return_map_is_bit_identical(specialised):
    model = slip("integrated")
    fast = lm.ReturnMap(model, "apex-state")
    generic = lm.ReturnMap(model, "apex-state", opts=lm.SolverOptions(specialise=False))
    z = np.array([1.0, 5.0])
    np.testing.assert_array_equal(fast.iterate(z, 20).z, generic.iterate(z, 20).z)
    # the variational run uses the model's threshold scan (its stepper
    # integrates Phi too and stays generic)
    np.testing.assert_array_equal(lm.jacobian_variational(fast, z), lm.jacobian_variational(generic, z))


def test_leg_retraction_policy_is_bit_identical(specialised):
    # touchdown threshold of the time since liftoff and the liftoff state,
    # with the foot-ahead condition
    model = get_model("slip-retraction")
    _same_run(model, section="liftoff", crossings=3)


def test_walker_and_direction_zero_event(specialised, oscillator):
    walker = get_model("simplest-walker")
    _same_run(walker, params={"gamma": 0.009}, section="heelstrike", crossings=5)
    assert engine_for(oscillator).tables.own_code.tolist() == [1]
    traj = _same_run(oscillator, t_end=10.0)
    times = np.array([e.t for e in traj.events_named("zero")])
    assert len(times) == 3
    assert np.all(np.abs(times - (math.pi / 2 + math.pi * np.arange(len(times)))) < 1e-9)


def test_large_mode_takes_the_generic_stepper(specialised):
    n = 7
    assert n > MAX_SPECIALISED_DIM

    def chain(t, x, p, dx):
        for i in range(7):
            dx[i] = -(i + 1.0) * x[i]

    def first(x, xe, tau, p):
        return x[0] - 0.5

    model = lm.Model("decay-chain", (), (lm.Mode("m", tuple(f"q{i}" for i in range(n)), chain,
                     events=(lm.Event("half", first, -1, terminal="halved"),)),),
                     initial_mode="m", x0={f"q{i}": 1.0 for i in range(n)})
    assert engine_for(model).tables.own_code.tolist() == [0]
    traj = lm.simulate(model, t_end=5.0)
    assert traj.outcome.status == "fell"
    assert abs(traj.t_final - math.log(2.0)) < 1e-10
    np.testing.assert_allclose(traj.x_final, np.exp(-np.arange(1, n + 1) * math.log(2.0)), rtol=0, atol=1e-9)


# ------------------------------------------------- the crossing rule in the model's own scan
# The model's own scan applies the rule (crossing.suspect) itself; these are
# (model functions may not start with '_': the generated module's names do)
# cases where only that rule, not the signs of the samples, shows a crossing.
def throw(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -1.0


def thrown(tau, xe, p, x):
    x[0] = xe[0] + xe[1] * tau - 0.5 * tau * tau
    x[1] = xe[1] - tau


def throw_spacing(xe, p):
    return 0.7


def above_mark(x, xe, tau, p):
    return x[0] - p[0]


def back_to_ground(x, xe, tau, p):
    return x[0] + 1.0


@pytest.mark.parametrize("closed_form", [False, True])
@pytest.mark.parametrize("direction", [1, -1, 0])
def test_a_grazing_pair_inside_one_sub_interval_is_found_on_both_paths(specialised, closed_form, direction):
    # apex 1/2 at t = 1, the mark 1e-7 (relative) below it: both crossings
    # fall between two samples whose values lie below the mark
    mark = 0.5 * (1 - 1e-7)
    cf = dict(closed_form=thrown, closed_form_step=throw_spacing) if closed_form else {}
    events = (lm.Event("mark", above_mark, direction), lm.Event("ground", back_to_ground, -1, terminal="down"))
    model = lm.Model(f"graze-own-scan-{int(closed_form)}-{direction}", (lm.Param("mark", mark),),
                     (lm.Mode("m", ("q", "v"), throw, events=events, **cf),),
                     initial_mode="m", x0={"q": 0.0, "v": 1.0})
    assert engine_for(model).tables.own_code.tolist() == [1]
    traj = _same_run(model, t_end=3.0)
    half = math.sqrt(1 - 2 * mark)
    exact = {1: [1 - half], -1: [1 + half], 0: [1 - half, 1 + half]}[direction]
    times = [ev.t for ev in traj.events_named("mark")]
    np.testing.assert_allclose(times, exact, atol=1e-9)
    # a sample-sign scan would have seen nothing: no sample lies above the mark
    assert not any(1 - half < t < 1 + half for t in set(traj.t.tolist()) - set(times))


def floor_height(x, xe, tau, p):
    return x[0]


def stay_on_floor(x, p, xn):
    xn[0] = 0.0
    xn[1] = 0.0


def test_a_dead_stop_fires_its_zero_start_guard_on_both_paths(specialised):
    # restitution 0: after the impact the ball rests on the floor with zero
    # speed; gravity takes it out tangentially, so the guard fires at once
    # (the zero-start rule), on the model's own scan as on the engine's
    model = lm.Model("dead-stop-own-scan", (), (lm.Mode("air", ("y", "v"), throw, events=(
        lm.Event("impact", floor_height, -1, target="air", reset=stay_on_floor),)),),
        initial_mode="air", x0={"y": 0.5, "v": 0.0})
    traj = _same_run(model, t_end=2.0)
    assert traj.outcome.status == "zeno"
    assert abs(traj.events[0].t - 1.0) < 1e-12
