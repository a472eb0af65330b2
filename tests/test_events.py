"""Event location: accuracy, crossings inside a step, the half-open rule,
simultaneous events, and the outcomes that are not crashes."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.models.slip import slip


def test_ballistic_touchdown_time_equals_closed_form():
    model = slip("integrated")
    p = model.params_dict(model.param_vector())
    for y0, vy0 in ((1.0, 0.0), (1.2, 0.7), (0.95, -0.3)):
        traj = lm.simulate(model, {"x": 0.0, "y": y0, "vx": 5.0, "vy": vy0}, t_end=0.5)
        td = traj.events_named("touchdown")[0]
        drop = y0 - p["L0"] * math.sin(math.radians(p["alpha"]))
        exact = (vy0 + math.sqrt(vy0 ** 2 + 2 * p["g"] * drop)) / p["g"]
        assert abs(td.t - exact) <= 1e-12 * (1 + exact)


def _thrown(guard_height, direction, events_extra=()):
    def flow(t, x, p, dx):
        dx[0] = x[1]
        dx[1] = -9.81

    def above(x, xe, tau, p):
        return x[0] - p[0]

    ev = lm.Event("cross", above, direction, terminal="crossed")
    return lm.Model("thrown", (lm.Param("h", guard_height, "m"),),
                    (lm.Mode("air", ("y", "v"), flow, events=(ev,) + tuple(events_extra)),),
                    initial_mode="air", x0={"y": 0.0, "v": 10.0})


@pytest.mark.one_path  # rk4: the own stages are DOP853's, the default path runs this same code
def test_two_crossings_inside_one_step_are_found():
    # one fixed RK4 step of 2 s (exact for the parabola, as is its cubic
    # Hermite dense output) spans both crossings of y = 5 (apex 5.097 m):
    # the threshold is below 5 at both ends of the step
    model = _thrown(5.0, +1)
    exact = (10 - math.sqrt(100 - 2 * 9.81 * 5.0)) / 9.81
    traj = lm.simulate(model, t_end=3.0, method="rk4", h=2.0, event_samples=8)
    assert traj.outcome.status == "fell" and traj.n_steps == 1
    assert abs(traj.t_final - exact) < 1e-12
    # with one sub-interval a step's ends show nothing; the turn of the
    # threshold's cubic between them still finds the pair
    one = lm.simulate(model, t_end=3.0, method="rk4", h=2.0, event_samples=1)
    assert one.outcome.status == "fell" and abs(one.t_final - exact) < 1e-12


def test_event_time_accuracy_on_harmonic_oscillator(oscillator):
    model = oscillator
    traj = lm.simulate(model, t_end=30.0)
    times = np.array([e.t for e in traj.events_named("zero")])
    exact = math.pi / 2 + math.pi * np.arange(len(times))
    assert len(times) == 10
    # with the solution's own error made negligible, the located time is
    # within 1e-12 (1 + t) of the exact zero
    tight = lm.simulate(model, t_end=2.0, rtol=1e-13, atol=1e-13).events_named("zero")[0].t
    assert abs(tight - exact[0]) <= 1e-12 * (1 + exact[0])
    # later ones drift with the global error of the solution (rtol 1e-10)
    assert np.all(np.abs(times - exact) <= 1e-9)


def test_threshold_zero_after_transition_does_not_refire():
    # after the heelstrike map, phi - 2 theta is exactly zero: a scipy-style
    # rule (g <= 0 and g_new >= 0) would fire again at once
    traj = lm.simulate("simplest-walker", section="heelstrike", crossings=5)
    times = np.array([e.t for e in traj.events_named("heelstrike")])
    assert len(times) == 5
    assert np.min(np.diff(times)) > 3.0


def test_zero_start_direction_zero_event_does_not_fire(ball):
    # the ball's impact map leaves y = 0 exactly; a direction-0 threshold on y
    # in the target mode must not fire at tau = 0
    def fall(t, x, p, dx):
        dx[0] = x[1]
        dx[1] = -9.81

    def y(x, xe, tau, p):
        return x[0]

    def up(x, p, xn):
        xn[0] = 0.0
        xn[1] = 3.0

    model = lm.Model("launch", (), (
        lm.Mode("ground", ("y", "v"), fall, events=(lm.Event("go", y, 0, target="air", reset=up),)),
        lm.Mode("air", ("y", "v"), fall, events=(lm.Event("land", y, 0, terminal="landed"),)),
    ), initial_mode="ground", x0={"y": 0.1, "v": 0.0})
    traj = lm.simulate(model, t_end=5.0)
    assert [e.name for e in traj.events] == ["go", "land"]
    assert abs(traj.events[1].t - traj.events[0].t - 2 * 3.0 / 9.81) < 1e-11


def test_simultaneous_events_resolve_by_declaration_order():
    def flow(t, x, p, dx):
        dx[0] = 1.0

    def at_one(x, xe, tau, p):
        return x[0] - 1.0

    def at_one_too(x, xe, tau, p):
        return 2.0 * (x[0] - 1.0)

    for order in ((at_one, at_one_too), (at_one_too, at_one)):
        evs = (lm.Event("first", order[0], +1, terminal="first"),
               lm.Event("second", order[1], +1, terminal="second"))
        model = lm.Model("tie", (), (lm.Mode("m", ("s",), flow, events=evs),), initial_mode="m", x0={"s": 0.0})
        results = {lm.simulate(model, t_end=5.0).outcome.reason for _ in range(3)}
        assert results == {"first"}


def test_zeno_is_an_outcome(ball):
    traj = lm.simulate(ball, t_end=10.0)
    assert traj.outcome.status == "zeno"
    # accumulation time of a ball dropped from 1 m: t1 + 2 v1 e / (g (1 - e))
    g, e = 9.81, 0.8
    t1 = math.sqrt(2 / g)
    t_inf = t1 + 2 * math.sqrt(2 * g) * e / (g * (1 - e))
    assert abs(traj.t_final - t_inf) < 1e-6


def test_fall_section_not_reached_and_step_limit():
    fell = lm.simulate("slip", params={"k": 500.0}, t_end=5.0)
    assert fell.outcome.status == "fell" and fell.outcome.reason == "the body reached the ground"
    short = lm.simulate("slip", section="apex", crossings=2, t_end=0.1)
    assert short.outcome.status == "section_not_reached"
    limited = lm.simulate("slip", t_end=5.0, max_steps=5)
    assert limited.outcome.status == "step_limit"
    rm = lm.ReturnMap("slip", "apex-state", params={"k": 500.0})
    res = rm.step([1.0, 5.0])
    assert res.outcome.status == "fell" and math.isnan(res.z[0])
    with pytest.raises(lm.ReturnMapError, match="fell"):
        rm([1.0, 5.0])


def test_methods_agree_on_a_slip_stride():
    ref = lm.ReturnMap("slip", "apex-state")([1.0, 5.0])
    dopri = lm.ReturnMap("slip", "apex-state", method="dopri5")([1.0, 5.0])
    rk4 = lm.ReturnMap("slip", "apex-state", method="rk4", h=1e-3)([1.0, 5.0])
    np.testing.assert_allclose(dopri, ref, rtol=1e-8)
    np.testing.assert_allclose(rk4, ref, rtol=1e-7)


def test_transition_exactly_at_t_end_ends_the_run_there():
    # a clock whose tick (tau = 0.25 after each entry) falls exactly on t_end:
    # the run stops at t_end in the entered mode, with no first step to size
    def flow(t, x, p, dx):
        dx[0] = 1.0

    def tick(x, xe, tau, p):
        return tau - 0.25

    def keep(x, p, xn):
        xn[0] = x[0]

    model = lm.Model("clock", (), (lm.Mode("m", ("s",), flow, events=(
        lm.Event("tick", tick, +1, target="m", reset=keep),)),), initial_mode="m", x0={"s": 0.0})
    traj = lm.simulate(model, t_end=0.5)
    assert traj.outcome.status == "completed"
    assert [e.t for e in traj.events] == [0.25, 0.5]
    assert traj.t_final == 0.5 and traj.x_final[0] == pytest.approx(0.5, abs=1e-12)
