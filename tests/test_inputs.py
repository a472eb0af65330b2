"""Bad input at the API's boundary: the package's own ModelError, one line
naming the argument and what is allowed, before compiled code sees it; and
runtime failures as their own error type."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.analysis import jacobian_fd


@pytest.fixture(scope="module")
def rm():
    return lm.ReturnMap("slip")


def _flow(t, x, p, dx):
    dx[0] = 0.0


CASES = {
    "x0 not numbers (by name)": (lambda rm: lm.simulate("slip", {"x": "a", "y": 1, "vx": 1, "vy": 0}),
                                 "state 'x' = 'a' is not a number"),
    "x0 not numbers (sequence)": (lambda rm: lm.simulate("slip", [0.0, "high", 1.0, 0.0]),
                                  "state 'y' = 'high' is not a number"),
    "x0 of the wrong length": (lambda rm: lm.simulate("slip", [1.0, 2.0, 3.0]),
                               "mode 'flight' has 4 states (x, y, vx, vy), got 3 values"),
    "x0 a string": (lambda rm: lm.simulate("slip", "1 2 3 4"), "must be 4 numbers (x, y, vx, vy)"),
    "t_end not a number": (lambda rm: lm.simulate("slip", t_end="abc"),
                           "t_end = 'abc' is not a number; allowed: (0, inf]"),
    "t_end negative": (lambda rm: lm.simulate("slip", t_end=-1.0), "t_end = -1.0 is out of range; allowed: (0, inf]"),
    "params of the wrong length": (lambda rm: lm.simulate("slip", params=[1, 2]),
                                   "params: model 'slip' has 5 parameters (m, L0, k, alpha, g), got 2 values"),
    "params a string": (lambda rm: lm.simulate("slip", params="k=5"), "params = 'k=5' must be a mapping"),
    "params sequence out of range": (lambda rm: lm.simulate("slip", params=[80, 1, -5, 68, 9.81]),
                                     "parameter 'k' = -5 is out of range; allowed: (0, inf) N/m"),
    "crossings beyond int64": (lambda rm: lm.simulate("slip", crossings=10 ** 20),
                               "crossings = 100000000000000000000 is out of range; allowed: integers in [1, 9223372036854775807]"),
    "crossings a bool": (lambda rm: lm.simulate("slip", crossings=True), "crossings = True is not an integer"),
    "crossings a float": (lambda rm: lm.simulate("slip", crossings=2.5), "crossings = 2.5 is not an integer"),
    "mode not a name": (lambda rm: lm.simulate("slip", mode=3), "mode = 3 must be a mode name; modes: flight, stance"),
    "jacobian_fd no steps": (lambda rm: jacobian_fd(rm, [0.94], steps=[]),
                             "steps = []: allowed: at least 2 relative steps in (0, 1)"),
    "jacobian_fd zero step": (lambda rm: jacobian_fd(rm, [0.94], steps=[1e-3, 0.0]),
                              "steps entry = 0.0 is out of range; allowed: (0, 1)"),
    "model without modes": (lambda rm: lm.Model("empty", (), ()), "model 'empty' has no modes"),
    "mode without states": (lambda rm: lm.Model("m", (), (lm.Mode("still", (), _flow),)),
                            "mode 'still' of model 'm' has no states"),
    "fixed point tol": (lambda rm: lm.find_fixed_point(rm, [0.94], tol=-1), "tol = -1 is out of range; allowed: (0, 1)"),
    "fixed point max_iter": (lambda rm: lm.find_fixed_point(rm, [0.94], max_iter=-3),
                             "max_iter = -3 is out of range; allowed: integers in [1,"),
    "fixed point fd_step": (lambda rm: lm.find_fixed_point(rm, [0.94], fd_step=0),
                            "fd_step = 0 is out of range; allowed: (0, 1)"),
    "stability tol nan": (lambda rm: lm.stability(rm, [0.94], tol=math.nan), "tol = nan is out of range; allowed: [0, 1)"),
    "rtol too loose": (lambda rm: lm.SolverOptions(rtol=0.5), "rtol = 0.5 is out of range; allowed: [1e-14, 0.01]"),
    "rtol a bool": (lambda rm: lm.SolverOptions(rtol=True), "rtol = True is not a number; allowed: [1e-14, 0.01]"),
    "rtol through simulate": (lambda rm: lm.simulate("slip", rtol=1e-16), "rtol = 1e-16 is out of range"),
    "atol zero": (lambda rm: lm.SolverOptions(atol=0.0), "atol = 0.0 is out of range; allowed: (0, inf)"),
    "max_steps beyond int64": (lambda rm: lm.SolverOptions(max_steps=10 ** 30),
                               "max_steps = 1000000000000000000000000000000 is out of range; allowed: integers in [1,"),
    "event_samples too many": (lambda rm: lm.SolverOptions(event_samples=10 ** 9),
                               "event_samples = 1000000000 is out of range; allowed: integers in [1, 16]"),
    "max_events zero": (lambda rm: lm.SolverOptions(max_events=0), "max_events = 0 is out of range"),
    "max_events a float": (lambda rm: lm.SolverOptions(max_events=1e5), "max_events = 100000.0 is not an integer"),
    "energy below the section's": (lambda rm: lm.ReturnMap("slip", fixed={"E": 100.0}),
                                   "section constant E = 100.0 J is out of range; allowed: (727.654, inf) J"),
    "batch with a wrong number of columns": (lambda rm: rm.batch(np.ones((3, 2))),
                                             "Z has shape (3, 2); allowed: (n, 1)"),
    "batch of one row as a vector": (lambda rm: rm.batch(np.ones(3)), "Z has shape (3,); allowed: (n, 1)"),
    "point not numbers": (lambda rm: rm.point({"y": "up"}), "coordinate 'y' = 'up' is not a number"),
    "iterate count": (lambda rm: rm.iterate([0.94], -1), "n = -1 is out of range; allowed: integers in [0,"),
    "start below the ground": (lambda rm: lm.simulate("slip", {"x": 0, "y": -1.0, "vx": 1.0, "vy": 0.0}),
                               "start state (x=0, y=-1, vx=1, vy=0) of mode 'flight' is invalid: it is already "
                               "past terminal event 'ground'"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line_naming_the_argument(rm, case):
    call, needle = CASES[case]
    with pytest.raises(lm.ModelError) as info:
        call(rm)
    msg = str(info.value)
    assert needle in msg
    assert "\n" not in msg


def test_good_inputs_still_pass(rm):
    # the boundary checks accept what they should: a parameter sequence in
    # declaration order equals the mapping, a numpy integer count, inf t_end
    by_name = lm.simulate("slip", params={"k": 21000.0}, crossings=np.int64(2))
    by_seq = lm.simulate("slip", params=[80.0, 1.0, 21000.0, 68.0, 9.81], crossings=2, t_end=math.inf)
    assert by_name.crossings == 2 and np.array_equal(by_name.x_final, by_seq.x_final)
    out, periods, statuses = rm.batch(np.array([[0.94], [0.95]]))
    assert out.shape == (2, 1) and np.all(statuses == statuses[0])
    assert abs(out[0, 0] - rm(np.array([0.94]))[0]) == 0.0


def test_start_exactly_on_a_terminal_threshold_is_allowed():
    # the half-open rule: a threshold exactly zero at the start is not a crossing
    traj = lm.simulate("slip", {"x": 0.0, "y": 0.0, "vx": 1.0, "vy": 1.0}, t_end=0.05)
    assert traj.t_final > 0


def test_runtime_failures_are_not_model_errors(rm):
    assert issubclass(lm.ReturnMapError, lm.LocomotorRuntimeError)
    assert not issubclass(lm.ReturnMapError, lm.ModelError)
    assert not issubclass(lm.ModelError, lm.LocomotorRuntimeError)
    # an apex from which the runner falls (far too fast a drop): the map is
    # undefined there, a runtime failure of a valid point
    steep = lm.ReturnMap("slip", params={"alpha": 30.0})
    with pytest.raises(lm.ReturnMapError) as info:
        steep([1.2])
    assert isinstance(info.value, lm.LocomotorRuntimeError) and "fell" in str(info.value)
