"""Failures a hostile review found (issue 25), one test each: errors that
name what is wrong, pages that say what happened."""
import pytest

import locomotor as lm


def test_unknown_keyword_of_simulate_is_bad_input():
    with pytest.raises(lm.ModelError, match="bogus is not an option of simulate; allowed: .*max_steps"):
        lm.simulate("slip", bogus=1)


def test_report_of_a_degenerate_fixed_point_says_so(monkeypatch):
    from locomotor.report import model_page
    from locomotor.analysis import ReturnMapError
    from locomotor.report import model_report
    from locomotor.simulate import Outcome

    def undefined_beside(rm, z, *args, **kwargs):
        # what stability meets at a fixed point whose neighbours fall
        raise ReturnMapError(z + 1e-6, Outcome("fell", "terminal event 'fall'", "fall"))

    monkeypatch.setattr(model_page, "stability", undefined_beside)
    rep = model_report("rimless-wheel", returns=2, crossings=1, animation=False)
    assert rep.converged and rep.verdict == "degenerate"
    assert "degenerate fixed point" in rep.html and "return map undefined at z" in rep.html
    assert "No fixed point found" not in rep.html


def test_report_of_a_degenerate_fixed_point_exits_1_as_fixed_point_does(monkeypatch, tmp_path):
    """The page is written and says so; the exit status is the one
    `fixed-point` gives when the return map is undefined beside its point."""
    import json

    from click.testing import CliRunner

    from locomotor.report import model_page

    from locomotor.analysis import ReturnMapError
    from locomotor.cli import EXIT_RUNTIME, main
    from locomotor.simulate import Outcome

    def undefined_beside(rm, z, *args, **kwargs):
        raise ReturnMapError(z + 1e-6, Outcome("fell", "terminal event 'fall'", "fall"))

    monkeypatch.setattr(model_page, "stability", undefined_beside)
    page = tmp_path / "r.html"
    res = CliRunner().invoke(main, ["report", "rimless-wheel", "--returns", "2", "--crossings", "1",
                                    "--out", str(page), "--json"])
    assert res.exit_code == EXIT_RUNTIME, res.output
    out = json.loads(res.stdout)
    assert out["verdict"] == "degenerate" and out["exit_code"] == EXIT_RUNTIME and out["written"]
    assert "degenerate fixed point" in page.read_text()


# -- long runs: memory, Ctrl-C, long steps -----------------------------------
import math  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import textwrap  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "LOCOMOTOR_SPECIALISE": "0"}


def run_script(body, timeout=600):
    res = subprocess.run([sys.executable, "-c", textwrap.dedent(body)], capture_output=True, text=True, env=ENV,
                         timeout=timeout)
    assert res.returncode == 0, res.stderr[-3000:]
    return res.stdout.strip().splitlines()[-1]


def test_a_million_strides_with_record_every_0_stay_under_200_mb():
    # the run's own memory: the peak RSS above that of the process with the
    # engine loaded and a short run made (numba and LLVM alone hold ~220 MB)
    out = run_script("""
        import resource
        import locomotor as lm
        lm.simulate("slip", section="apex", crossings=3, record_every=0)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        traj = lm.simulate("slip", section="apex", crossings=10**6, record_every=0,
                           max_steps=10**9, max_events=10**7)
        peak_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
        print(traj.outcome.status, traj.crossings, traj.n_events, len(traj.events), len(traj.t), peak_mb)
        """)
    status, crossings, n_events, logged, samples, peak_mb = out.split()
    assert status == "completed" and int(crossings) == 10**6
    assert int(n_events) >= 3 * 10**6 and int(logged) == 100_000  # every event counted, the first 10^5 logged
    assert int(samples) < 3 * 10**5
    assert float(peak_mb) < 200.0, f"the run added {peak_mb} MB to the peak RSS"


def test_events_past_record_events_are_counted_and_the_run_ends_on_its_last_state():
    full = lm.simulate("slip", section="apex", crossings=20)
    capped = lm.simulate("slip", section="apex", crossings=20, record_events=7, record_every=0)
    assert capped.n_events == full.n_events == len(full.events) > 20
    assert len(capped.events) == 7 and [e.t for e in capped.events] == [e.t for e in full.events[:7]]
    assert capped.t_final == full.t_final and np.array_equal(capped.x_final, full.x_final)
    assert len(capped.t) < 20


def test_memory_exhaustion_is_an_outcome_that_keeps_what_was_recorded():
    out = run_script("""
        import resource
        import locomotor as lm
        lm.simulate("slip", section="apex", crossings=3)        # compiled and loaded before the limit
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        with open("/proc/self/statm") as fh:
            used = int(fh.read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (used + 400 * 2**20, hard))
        traj = lm.simulate("slip", section="apex", crossings=10**7, max_steps=10**10, max_events=10**9,
                           record_events=10**9)
        print(traj.outcome.status, len(traj.t) > 10**5, len(traj.events) > 10**4, traj.t[-1] == traj.t_final)
        """)
    assert out == "out_of_memory True True True"


def test_ctrl_c_acts_at_once_on_a_run_that_logs_many_events():
    out = run_script("""
        import signal, threading, time, os
        signal.signal(signal.SIGINT, signal.default_int_handler)
        import locomotor as lm
        lm.simulate("slip", section="apex", crossings=3)
        def interrupt():
            time.sleep(4.0)
            global sent
            sent = time.perf_counter()
            os.kill(os.getpid(), signal.SIGINT)
        threading.Thread(target=interrupt, daemon=True).start()
        try:
            lm.simulate("slip", section="apex", crossings=10**8, max_steps=10**12, max_events=10**12,
                        record_events=10**12)
        except lm.Interrupted as exc:
            print(time.perf_counter() - sent, exc.partial.outcome.status, exc.partial.n_events > 10**4)
        """)
    lag, status, many = out.split()
    assert status == "interrupted" and many == "True"
    # without the check between slices the run would go on for hours; the bound is
    # human "at once", loose enough for a loaded machine (a buffer growth of the
    # event log, copied while no slice returns, took 0.56 s here once)
    assert float(lag) < 2.0, f"acted {lag} s after Ctrl-C"


def clock_flow(t, x, p, dx):
    dx[0] = 1.0


def narrow_bump(x, xe, tau, p):
    # up-crossings at s = pi/2 + k pi - 0.26: a threshold no polynomial in s follows over a long step
    return math.sin(x[0]) ** 20 - 0.5


def clock(max_step=None):
    return lm.Model("clock", (), (lm.Mode("tick", ("s",), clock_flow, max_step=max_step,
                                          events=(lm.Event("bump", narrow_bump, +1, target="tick"),)),),
                    initial_mode="tick", x0={"s": 0.0})


def test_max_step_finds_the_crossings_that_long_steps_hide():
    expected = sum(1 for k in range(400) if 0 < math.pi / 2 + k * math.pi - 0.2576 < 1000.0)
    free = lm.simulate(clock(), t_end=1000.0, record_every=0)
    capped = lm.simulate(clock(), t_end=1000.0, record_every=0, max_step=0.1)
    declared = lm.simulate(clock(max_step=0.1), t_end=1000.0, record_every=0)
    assert free.n_events < expected / 2          # the clock's steps grow to the whole interval
    assert capped.n_events == declared.n_events == expected == 318
    assert [e.t for e in capped.events] == [e.t for e in declared.events]
    with pytest.raises(lm.ModelError, match="max_step"):
        lm.simulate(clock(), max_step=0.0)
    with pytest.raises(lm.ModelError, match="max_step"):
        clock(max_step=-1.0)


def test_cli_max_step_and_record_events(tmp_path):
    from click.testing import CliRunner

    from locomotor.cli import main

    res = CliRunner().invoke(main, ["simulate", "slip", "--crossings", "5", "--record-events", "3",
                                    "--max-step", "0.01", "--json"])
    assert res.exit_code == 0, res.output
    import json

    out = json.loads(res.output)
    assert out["events"] > 3 and out["events_logged"] == 3
    res = CliRunner().invoke(main, ["simulate", "slip", "--max-step", "-1"])
    assert res.exit_code == 2 and "--max-step" in res.output
