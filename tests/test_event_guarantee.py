"""The event guarantee (locomotor/engine/crossing.py): no crossing is missed
because it falls between the samples of a step, whatever the step length.

Property tests over the declared parameter ranges, each against a closed
form: bouncing balls (every impact in order at its analytic time, e = 0 a
dead stop), parabolic and sinusoidal observers grazing their thresholds,
two crossings in one step, direction 0, a threshold zero at the start.
"""
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import locomotor as lm

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from bouncing_ball import ball  # noqa: E402

G = 9.81
PROPERTY = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def _impact_times(h, v0, e, count):
    """Analytic impact times of a ball dropped from h with upward speed v0."""
    v = math.sqrt(v0 * v0 + 2 * G * h)
    t = (v0 + v) / G
    times = [t]
    for _ in range(count - 1):
        v *= e
        t += 2 * v / G
        times.append(t)
    return np.array(times)


@PROPERTY
@given(e=st.floats(0.0, 0.95), h=st.floats(0.01, 10.0), v0=st.floats(-5.0, 5.0))
def test_every_bounce_is_found_in_order_at_its_analytic_time(e, h, v0):
    traj = lm.simulate(ball, {"y": h, "v": v0}, params={"e": e}, t_end=60.0)
    times = np.array([ev.t for ev in traj.events_named("impact")])
    exact = _impact_times(h, v0, e, len(times))
    # the ball never goes through the floor: no impact is skipped
    assert np.nanmin(traj.state("y")) > -1e-9
    # a stop only by accumulation (or, for e = 0, a dead stop at once)
    assert traj.outcome.status == "zeno"
    t_inf = exact[0] + (2 * e * math.sqrt(v0 * v0 + 2 * G * h) / (G * (1 - e)))
    assert abs(traj.t_final - t_inf) < 1e-7 * (1 + t_inf)
    np.testing.assert_allclose(times, exact, rtol=0, atol=1e-8 * (1 + exact[-1]))
    if e > 0.05:
        # all bounces down to the Zeno dwell: flights of a billionth of a
        # second are still located, one by one
        assert 2 * e ** (len(times) - 1) * math.sqrt(v0 * v0 + 2 * G * h) / G < 1e-7


def test_restitution_zero_is_a_dead_stop_not_a_fall():
    traj = lm.simulate(ball, {"y": 1.0, "v": 0.0}, params={"e": 0.0}, t_end=10.0)
    assert traj.outcome.status == "zeno"
    assert abs(traj.t_final - math.sqrt(2 / G)) < 1e-12
    assert np.nanmin(traj.state("y")) > -1e-12


def test_elastic_ball_bounces_for_ever_at_its_period():
    traj = lm.simulate(ball, {"y": 1.0, "v": 0.0}, params={"e": 1.0}, t_end=30.0)
    times = np.array([ev.t for ev in traj.events_named("impact")])
    period = 2 * math.sqrt(2 / G)
    assert traj.outcome.status == "completed"
    np.testing.assert_allclose(np.diff(times), period, atol=1e-8)
    assert len(times) == int((30.0 - math.sqrt(2 / G)) / period) + 1


# ---------------------------------------------------------------- grazing observers
def throw_flow(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -1.0


def above_mark(x, xe, tau, p):
    return x[0] - p[0]


def sine_flow(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -x[0]


def _observers(flow, direction, x0, mark):
    ev = lm.Event("mark", above_mark, direction)
    return lm.Model(f"graze-{flow.__name__}-{direction}", (lm.Param("mark", mark),),
                    (lm.Mode("m", ("q", "v"), flow, events=(ev,)),), initial_mode="m", x0=x0)


@pytest.mark.parametrize("direction", [1, -1, 0])
@pytest.mark.parametrize("depth", [1e-2, 1e-4, 1e-6, 1e-8])
def test_a_parabola_grazing_its_mark_is_found(direction, depth):
    # apex 1/2 at t = 1; the mark lies `depth` (relative) below the apex, so
    # both crossings fall inside one step of DOP853, which on a polynomial
    # flow takes steps of any length
    mark = 0.5 * (1 - depth)
    model = _observers(throw_flow, direction, {"q": 0.0, "v": 1.0}, mark)
    traj = lm.simulate(model, params={"mark": mark}, t_end=2.0)
    half = math.sqrt(1 - 2 * mark)
    exact = {1: [1 - half], -1: [1 + half], 0: [1 - half, 1 + half]}[direction]
    times = [ev.t for ev in traj.events_named("mark")]
    # no step ends between the two crossings: the step's ends are both below
    # the mark, and only the turn between them shows the pair
    step_ends = set(traj.t.tolist()) - set(times)
    assert not any(1 - half < t < 1 + half for t in step_ends)
    assert len(times) == len(exact)
    np.testing.assert_allclose(times, exact, atol=1e-11)


def test_a_parabola_that_stays_below_its_mark_fires_nothing():
    model = _observers(throw_flow, 0, {"q": 0.0, "v": 1.0}, 0.5 * (1 + 1e-8))
    assert lm.simulate(model, t_end=2.0).events == []


@PROPERTY
@given(depth=st.floats(1e-8, 1e-2), phase=st.floats(0.0, 1.0))
def test_a_sinusoid_grazing_its_mark_is_found_every_period(depth, phase):
    # q = sin(t + phase) peaks at 1; the mark at 1 - depth is crossed twice a
    # period, the pair 2 sqrt(2 depth) apart
    mark = 1 - depth
    model = _observers(sine_flow, 0, {"q": math.sin(phase), "v": math.cos(phase)}, mark)
    traj = lm.simulate(model, params={"mark": mark}, t_end=20.0)
    times = np.array([ev.t for ev in traj.events_named("mark")])
    a = math.asin(mark)
    exact = sorted(t for k in range(5) for t in (a - phase + 2 * math.pi * k, math.pi - a - phase + 2 * math.pi * k)
                   if 0 < t < 20.0)
    assert len(times) == len(exact)
    # the located time of a grazing crossing is as good as the solution's
    # own accuracy allows: a slope of sqrt(2 depth) turns a 1e-10 error in
    # q into 1e-10 / sqrt(2 depth) in t
    np.testing.assert_allclose(times, exact, atol=3e-10 / math.sqrt(depth))


def test_observer_crossings_come_in_time_order_with_direction_zero():
    model = _observers(sine_flow, 0, {"q": 0.0, "v": 1.0}, 0.999)
    times = [ev.t for ev in lm.simulate(model, t_end=20.0).events]
    assert times == sorted(times) and len(times) == 6


# ---------------------------------------------------------------- zero at the start
def fall_flow(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -9.81


def after_a_while(x, xe, tau, p):
    return tau - 0.01


def onto_the_floor(x, p, xn):
    xn[0] = 0.0
    xn[1] = p[0]


def floor_height(x, xe, tau, p):
    return x[0]


@pytest.mark.parametrize("speed, outcome", [(1.0, "completed"), (-1.0, "completed"), (0.0, "fell")])
def test_a_guard_zero_after_a_transition_fires_only_when_left_tangentially(speed, outcome):
    # a transition puts the state on the floor guard (y = 0) moving up (no
    # crossing), moving down with a nonzero rate (the half-open rule: the
    # guard is zero right after a transition and does not fire), or at rest
    # with gravity pulling it out (the tangent rule: it fires at once)
    model = lm.Model("zero-start", (lm.Param("v_set", 0.0),), (
        lm.Mode("wait", ("y", "v"), fall_flow,
                events=(lm.Event("go", after_a_while, 1, target="air", reset=onto_the_floor),)),
        lm.Mode("air", ("y", "v"), fall_flow, events=(lm.Event("floor", floor_height, -1, terminal="hit"),)),
    ), initial_mode="wait", x0={"y": 1.0, "v": 0.0})
    traj = lm.simulate(model, params={"v_set": speed}, t_end=0.1)
    assert traj.outcome.status == outcome
    if outcome == "fell":
        assert abs(traj.t_final - 0.01) < 1e-12


def test_event_samples_is_a_tuning_knob_not_the_safety_net():
    # one sub-interval per step still finds a grazing pair of the parabola
    model = _observers(throw_flow, 0, {"q": 0.0, "v": 1.0}, 0.5 * (1 - 1e-6))
    for samples in (1, 2, 4, 16):
        assert len(lm.simulate(model, t_end=2.0, event_samples=samples).events) == 2


# ---------------------------------------------------------------- the monotone shortcut
@settings(max_examples=300, deadline=None, derandomize=True)
@given(ga=st.floats(-10.0, 10.0), da=st.floats(-10.0, 10.0), gb=st.floats(-10.0, 10.0),
       db=st.floats(-10.0, 10.0), dt=st.floats(1e-3, 1.0))
def test_the_monotone_shortcut_agrees_with_the_cubic(ga, da, gb, db, dt):
    # crossing.may_hide_crossings answers "no turn" for a cubic whose
    # derivative's Bernstein coefficients share a sign, without the vertex
    # and root computations; such a cubic is monotone on a fine grid, and
    # the full test (turns_may_hide) finds no turn that may hide a crossing
    from locomotor.engine import crossing
    if not crossing.monotone(ga, da, gb, db, dt):
        return
    s = np.linspace(0.0, 1.0, 2001)
    g = np.array([crossing.cubic(ga, da, gb, db, dt, v) for v in s])
    steps = np.diff(g)
    tol = 1e-12 * (abs(ga) + abs(gb) + dt * (abs(da) + abs(db)))
    assert np.all(steps >= -tol) or np.all(steps <= tol)
    assert not crossing.turns_may_hide(ga, da, gb, db, dt)


def test_the_monotone_shortcut_leaves_turns_to_the_full_test():
    from locomotor.engine import crossing
    # a parabola grazing zero from above inside the sub-interval: a turn
    # towards zero, which only the full test examines
    ga, gb, dt = 0.1, 0.1, 1.0
    da, db = -0.5, 0.5
    assert not crossing.monotone(ga, da, gb, db, dt)
    assert crossing.may_hide_crossings(ga, da, gb, db, dt)
    # the same parabola upside down turns away from zero: no examination
    assert not crossing.may_hide_crossings(ga, -da, gb, -db, dt)


# ---------------------------------------------------------------- a turn, decided at the turn
@settings(max_examples=300, deadline=None, derandomize=True)
@given(ga=st.floats(-10.0, 10.0), da=st.floats(-10.0, 10.0), gb=st.floats(-10.0, 10.0),
       db=st.floats(-10.0, 10.0), dt=st.floats(1e-3, 1.0))
def test_a_turn_verdict_points_at_a_minimum_of_the_cubics_magnitude(ga, da, gb, db, dt):
    # crossing.rule says TURN only for ends on one side of zero and a cubic
    # that turns towards zero between them; turn_toward_zero names that turn:
    # a local minimum of |G| inside the sub-interval, which the engine then
    # evaluates on the dense output
    from locomotor.engine import crossing
    if crossing.rule(ga, da, gb, db, dt, 0, False) != crossing.TURN:
        return
    sign = crossing.side(ga, gb)
    assert sign != 0.0
    s = crossing.turn_toward_zero(ga, da, gb, db, dt)
    assert 0.0 < s < 1.0
    def G(v):
        return crossing.cubic(ga, da, gb, db, dt, v)
    scale = abs(ga) + abs(gb) + dt * (abs(da) + abs(db))
    # G' vanishes there (a central difference, exact for a cubic but for
    # round-off) ...
    e = 1e-6 * min(s, 1.0 - s)
    assert abs(G(s + e) - G(s - e)) / (2 * e) <= 1e-6 * scale / min(s, 1.0 - s)
    # ... and |G| is least there: the second difference, exact for a cubic
    e = 0.1 * min(s, 1.0 - s)
    second = G(s + e) + G(s - e) - 2.0 * G(s)
    if abs(second) > 1e-12 * scale:
        assert sign * second > 0.0


def test_a_turn_is_clear_only_beyond_the_margin_of_the_cubics_own_error():
    from locomotor.engine import crossing
    margin = crossing.TURN_MARGIN
    # the dense output at the turn 0.5 above zero, the cubic off by 0.1 there
    assert crossing.turn_is_clear(0.5, 0.6, 1.0)
    # off by more than a quarter of the distance to zero: the true extremum
    # may lie beyond, so the turn is searched
    assert not crossing.turn_is_clear(0.5, 0.5 + 0.5 / margin * 1.01, 1.0)
    # on the other side of zero, or at zero: a crossing, never clear
    assert not crossing.turn_is_clear(-0.5, -0.5, 1.0)
    assert not crossing.turn_is_clear(0.0, 0.0, 1.0)
    # the same below zero
    assert crossing.turn_is_clear(-0.5, -0.6, -1.0)
    assert not crossing.turn_is_clear(0.5, 0.5, -1.0)
