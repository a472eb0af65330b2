"""The engine's interface: named parameters, runs in slices that Ctrl-C
can stop, bounded recording, and the generated-name guard."""
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import locomotor as lm
from locomotor.engine import engine_for

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------- named parameters
def spring_by_index(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0] / p[1] * x[0] - p[2]


def spring_by_name(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -p.k / p.m * x[0] - p.g


def spring_by_derived(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -p.omega2 * x[0] - p.g


def spring_top(x, xe, tau, p):
    return x[1]


def _spring(flow, name, derived=None):
    params = (lm.Param("k", 40.0, "N/m", 0.0), lm.Param("m", 2.0, "kg", 0.0), lm.Param("g", 9.81, "m/s^2"))
    mode = lm.Mode("m", ("q", "v"), flow, events=(lm.Event("top", spring_top, -1),))
    return lm.Model(name, params, (mode,), initial_mode="m", x0={"q": 0.3, "v": 0.0},
                    derived=derived or {})


def test_parameters_by_name_give_the_same_bits_as_by_index():
    by_index = lm.simulate(_spring(spring_by_index, "spring-index"), t_end=3.0)
    by_name = lm.simulate(_spring(spring_by_name, "spring-name"), t_end=3.0)
    derived = lm.simulate(_spring(spring_by_derived, "spring-derived",
                                  {"omega2": lambda q: q["k"] / q["m"]}), t_end=3.0)
    assert np.array_equal(by_index.x, by_name.x) and np.array_equal(by_index.t, by_name.t)
    # k/m once per parameter set instead of at every call: the same to rounding
    np.testing.assert_allclose(derived.x, by_index.x, rtol=0, atol=1e-12)
    # back at the top q = 0.3, at rest, once a period 2 pi sqrt(m / k)
    tops = by_name.events_named("top")
    period = 2 * math.pi * math.sqrt(2.0 / 40.0)
    assert len(tops) == int(3.0 / period)
    for n, ev in enumerate(tops, start=1):
        assert abs(ev.t - n * period) < 1e-9 and abs(ev.x_before[0] - 0.3) < 1e-9


def test_a_parameter_vector_reads_by_name_in_python_too():
    model = _spring(spring_by_derived, "spring-derived-py", {"omega2": lambda q: q["k"] / q["m"]})
    p = model.param_vector({"k": 50.0})
    dx = np.empty(2)
    spring_by_derived(0.0, np.array([1.0, 0.0]), p, dx)
    assert dx[1] == -25.0 - 9.81
    assert model.params_dict(p) == {"k": 50.0, "m": 2.0, "g": 9.81}


def spring_by_typo(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -p.stiffness * x[0]


NP = 9.81


def spring_reads_generated_name(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -NP


def test_an_unknown_parameter_name_is_an_error_naming_it():
    with pytest.raises(lm.ModelError, match=r"p\.stiffness.*parameters: k, m, g"):
        engine_for(_spring(spring_by_typo, "spring-typo"))


def test_a_global_of_a_generated_name_is_rejected_not_shadowed():
    # the generated module has its own NP (the parameter count): the model's
    # 9.81 would silently become 3
    with pytest.raises(lm.ModelError, match="'NP', a name the generated module uses"):
        engine_for(_spring(spring_reads_generated_name, "spring-np"))


# ---------------------------------------------------------------- slices and recording
def test_a_run_in_slices_gives_the_same_bits_as_one_call():
    model = lm.get_model("slip")
    eng = engine_for(model)
    p = model.param_vector()
    x0 = model.state_vector("flight", model.x0)
    whole, _ = eng.run(x0, 0, p, t_end=3.0, step_budget=0)
    sliced, _ = eng.run(x0, 0, p, t_end=3.0, step_budget=7)
    assert whole.n_steps > 70 and whole.status == sliced.status
    r1, r2 = whole.records, sliced.records
    assert whole.n_rec == sliced.n_rec and whole.n_ev == sliced.n_ev
    assert np.array_equal(r1.x[:whole.n_rec], r2.x[:sliced.n_rec], equal_nan=True)
    assert np.array_equal(r1.ev_t[:whole.n_ev], r2.ev_t[:sliced.n_ev])


def test_record_every_bounds_the_samples_and_keeps_every_event():
    full = lm.simulate("slip", section="apex", crossings=20)
    sparse = lm.simulate("slip", section="apex", crossings=20, record_every=0)
    every_other = lm.simulate("slip", section="apex", crossings=20, record_every=2)
    assert [e.t for e in sparse.events] == [e.t for e in full.events]
    assert np.array_equal(sparse.x_final, full.x_final) and sparse.t_final == full.t_final
    # events only: a sample before and after each transition, one at each
    # observer, the start
    assert len(sparse.t) < len(full.t) / 3
    assert len(sparse.t) < len(every_other.t) < len(full.t)
    with pytest.raises(lm.ModelError, match="record_every"):
        lm.simulate("slip", record_every=-1)


def test_ctrl_c_stops_a_long_run_within_a_second_and_keeps_what_it_did():
    script = textwrap.dedent(f"""
        import signal, sys, time
        # as in a terminal (a child of a background job starts with SIGINT ignored)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.path.insert(0, {str(ROOT / 'examples')!r})
        import locomotor as lm
        from bouncing_ball import ball
        lm.simulate(ball, params={{"e": 1.0}}, t_end=1.0)   # compile or load before the clock starts
        print("ready", flush=True)
        t0 = time.perf_counter()
        try:
            lm.simulate(ball, params={{"e": 1.0}}, t_end=1e9, max_events=10**9, max_steps=10**12)
        except lm.Interrupted as exc:
            traj = exc.partial
            print("interrupted", traj.outcome.status, len(traj.events), traj.t_final, flush=True)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        waited = time.perf_counter() - sent
    finally:
        proc.kill()
    words = out.split()
    assert words[:2] == ["interrupted", "interrupted"], (out, err)
    # a second of bouncing, every bounce of it kept: 2 sqrt(2 / g) apart
    assert int(words[2]) > 100 and float(words[3]) > 100 * 2 * math.sqrt(2 / 9.81)
    assert waited < 5.0


# ---------------------------------------------------------------- debug mode
def forgetful_flow(t, x, p, dx):
    dx[0] = x[1]


def flow_reading_past_its_parameters(t, x, p, dx):
    dx[0] = x[1]
    dx[1] = -p[5]


@pytest.mark.parametrize("flow", [forgetful_flow, flow_reading_past_its_parameters])
def test_debug_mode_shows_an_unwritten_output_or_a_read_past_the_parameters(monkeypatch, flow):
    model = lm.Model(f"debug-{flow.__name__}", (lm.Param("g", 9.81), lm.Param("c", 1.0)),
                     (lm.Mode("m", ("q", "v"), flow),), initial_mode="m", x0={"q": 0.0, "v": 1.0})
    monkeypatch.setenv("LOCOMOTOR_DEBUG", "1")
    traj = lm.simulate(model, t_end=1.0)
    assert traj.outcome.status == "nonfinite" and traj.n_steps <= 2


def test_the_command_line_keeps_only_event_samples_when_asked(tmp_path):
    from click.testing import CliRunner

    from locomotor.cli import main

    runner = CliRunner()
    full = runner.invoke(main, ["simulate", "slip", "--crossings", "20", "--json"])
    sparse = runner.invoke(main, ["simulate", "slip", "--crossings", "20", "--record-every", "0", "--json"])
    bad = runner.invoke(main, ["simulate", "slip", "--record-every", "-1"])
    import json as _json

    a, b = _json.loads(full.stdout), _json.loads(sparse.stdout)
    assert full.exit_code == sparse.exit_code == 0
    assert a["x_final"] == b["x_final"] and a["events"] == b["events"]
    assert b["samples"] < a["samples"] / 3
    assert bad.exit_code == 2 and "--record-every = -1 is out of range" in bad.stderr


def NP_flow_named_like_the_module(t, x, p, dx):
    dx[0] = 1.0


def test_a_model_function_named_like_a_generated_name_is_refused():
    def rename(fn, name):
        fn.__name__ = name
        return fn

    flow = rename(NP_flow_named_like_the_module, "NP")
    model = lm.Model("clash-np", (), (lm.Mode("m", ("q",), flow),), initial_mode="m", x0={"q": 0.0})
    with pytest.raises(lm.ModelError, match="function name 'NP' is reserved"):
        engine_for(model)
