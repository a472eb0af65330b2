"""Sweeps under hostile use (issue 25): a metric that raises is a per-point
outcome with its message, messages of a simulate-job store, a script read
from standard input, a second writer on a fresh store, and workers that die
with a sweep killed by SIGKILL."""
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
from locomotor.sweep import SweepWarning, store as sweep_store

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "LOCOMOTOR_SPECIALISE": "0"}


def apex_count(traj):
    return float(len(traj.events_named("apex")))


def needs_two_apexes(traj):
    apexes = traj.events_named("apex")
    if len(apexes) < 2:
        raise ValueError(f"only {len(apexes)} apex in the run")
    return apexes[1].t - apexes[0].t


def not_callable_with_a_trajectory(traj):
    return os.system(traj)  # as --metric m=os:system does: TypeError


GRID = {"alpha": [70.0, 68.0]}  # at 70 degrees the SLIP falls after its first apex


def simulate_sweep(metrics, **kw):
    return lm.sweep("slip", GRID, job="simulate", t_end=2.0, executor="serial", progress=False,
                    metrics=metrics, **kw)


def test_a_metric_that_raises_is_a_per_point_outcome_with_its_message(tmp_path):
    with pytest.warns(SweepWarning) as record:
        ds = simulate_sweep({"n": apex_count, "period": needs_two_apexes, "bad": not_callable_with_a_trajectory},
                            store=str(tmp_path / "s.zarr"))
    codes = {v: k for k, v in zip(ds["period_error"].attrs["flag_values"],
                                  ds["period_error"].attrs["flag_meanings"].split())}
    assert list(ds["n_error"].values) == [codes["none"]] * 2
    assert ds["n"].values[1] >= 2
    assert ds["period_error"].values[0] == codes["value_error"] and np.isnan(ds["period"].values[0])
    assert ds["period_error"].values[1] == codes["none"] and 0.0 < ds["period"].values[1] < 2.0
    assert list(ds["bad_error"].values) == [codes["type_error"]] * 2
    text = [str(w.message) for w in record]
    assert any("'period'" in t and "ValueError: only 1 apex in the run" in t for t in text)
    assert any("'bad'" in t and "TypeError" in t for t in text)
    messages = lm.sweep_messages(ds).values  # a simulate-job store has messages too
    assert "metric period: the metric raised ValueError" in messages[0]
    assert "simulation: a terminal event fired" in messages[0]
    assert "metric bad: the metric raised TypeError" in messages[1] and "period" not in messages[1]


def test_cli_metric_failures_are_counted_not_a_traceback(tmp_path):
    from click.testing import CliRunner

    from locomotor.cli import main

    res = CliRunner().invoke(main, ["sweep", "slip", "--grid", "alpha=70,68", "--job", "simulate", "--t-end", "2",
                                    "--store", str(tmp_path / "c.zarr"), "--workers", "1",
                                    "--metric", "m=os:system"])
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    assert "metric m failed: type_error 2" in res.output
    assert "warning: metric 'm' failed" in res.output and "TypeError" in res.output


def test_second_writer_on_a_fresh_store_says_another_sweep_writes_it(tmp_path, monkeypatch):
    path = tmp_path / "fresh.zarr"
    real_template = sweep_store.template

    def template_while_another_sweep_creates_the_store(spec, model, version):
        ds = real_template(spec, model, version)
        if not path.exists():  # the other writer finishes first
            monkeypatch.setattr(sweep_store, "template", real_template)
            sweep_store.prepare(path, spec, model, version)
            monkeypatch.setattr(sweep_store, "template", template_while_another_sweep_creates_the_store)
        return ds

    monkeypatch.setattr(sweep_store, "template", template_while_another_sweep_creates_the_store)
    with pytest.raises(lm.LocomotorRuntimeError, match="another sweep is writing that store"):
        simulate_sweep({}, store=str(path))
    assert not list(tmp_path.glob(".fresh.zarr.template-*"))


def test_sweep_from_standard_input_says_so_and_runs():
    script = textwrap.dedent("""
        import warnings
        import locomotor as lm
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = lm.sweep("slip", {"alpha": [70.0, 72.0]}, job="simulate", t_end=1.0, workers=2, progress=False)
        print("done", int(ds["done"].values.sum()))
        print("warned", [str(w.message) for w in caught])
        """)
    res = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, env=ENV, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "done 2" in res.stdout
    assert "standard input" in res.stdout and "executor='serial'" in res.stdout
    assert "FileNotFoundError" not in res.stderr and "Traceback" not in res.stderr


def descendants(pid):
    children = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def alive(pid):
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.kill_resume
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc to find the workers")
def test_workers_die_with_a_sweep_killed_by_sigkill(tmp_path):
    script = tmp_path / "long_sweep.py"
    script.write_text(textwrap.dedent(f"""
        import locomotor as lm
        if __name__ == "__main__":
            lm.sweep("slip", {{"alpha": [60 + 0.5 * i for i in range(40)]}}, job="simulate", t_end=3e4, workers=2,
                     store={str(tmp_path / "k.zarr")!r}, chunks={{"alpha": 1}}, progress=False,
                     max_steps=10**9, max_events=10**6)
        """))
    proc = subprocess.Popen([sys.executable, str(script)], env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        workers = []
        while time.monotonic() < deadline and len(workers) < 3:  # the forkserver and two workers
            time.sleep(0.5)
            workers = descendants(proc.pid)
        assert len(workers) >= 3, "the sweep did not start its workers"
        time.sleep(1.0)
        workers = descendants(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(alive(w) for w in workers):
            time.sleep(0.2)
        left = [w for w in workers if alive(w)]
        assert not left, f"workers {left} outlived their sweep"
    finally:
        for w in descendants(proc.pid) if proc.poll() is None else []:
            os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()


def test_ctrl_c_stops_a_local_sweep_at_once(tmp_path):
    script = tmp_path / "interrupted_sweep.py"
    script.write_text(textwrap.dedent(f"""
        import signal, sys, time
        signal.signal(signal.SIGINT, signal.default_int_handler)
        import locomotor as lm
        if __name__ == "__main__":
            try:
                lm.sweep("slip", {{"alpha": [66.0 + 0.25 * i for i in range(8)]}}, job="simulate", t_end=1e5, workers=2,
                         store={str(tmp_path / "i.zarr")!r}, chunks={{"alpha": 1}}, progress=False,
                         max_steps=10**12, max_events=10**12)
            except lm.SweepInterrupted as exc:
                print("stopped", time.time(), exc.done, flush=True)
        """))
    proc = subprocess.Popen([sys.executable, str(script)], env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None and len(descendants(proc.pid)) < 3:
            time.sleep(0.5)
        assert proc.poll() is None, proc.communicate()[1][-2000:]
        time.sleep(3.0)  # the workers are inside their first, long chunks
        sent = time.time()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "stopped" in out, err[-2000:]
    stopped_at = float(out.split()[1])
    assert stopped_at - sent < 2.0, f"the sweep took {stopped_at - sent:.1f} s to stop"


def test_a_pickled_model_leaves_its_process_numbering_behind():
    # a worker numbers its own models: the parent's engine token travelling in
    # the pickle made the first model a worker built itself (a metric's
    # template) share the parent's first model's compiled code
    import pickle

    from locomotor.engine import engine_for
    from locomotor.engine.codegen import structure_key

    walker, slip = lm.get_model("simplest-walker"), lm.get_model("slip")
    assert structure_key(walker) != structure_key(slip)
    foreign = pickle.loads(pickle.dumps(walker))
    object.__setattr__(foreign, "_structure_key", structure_key(slip))   # as another process numbered it
    arrived = pickle.loads(pickle.dumps(foreign))
    assert "_structure_key" not in arrived.__dict__
    assert structure_key(arrived) == structure_key(walker)
    assert engine_for(arrived).model.name == "simplest-walker"
