"""Progress on stderr: a bar on a pseudo-terminal, plain lines on a pipe
(no carriage returns), never on stdout, so --json output stays one object."""
import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from locomotor.cli import main
from locomotor.progress import Progress
from strict_json import strict_json as strict

ROOT = Path(__file__).resolve().parents[1]
# the bar is tqdm's (without tqdm a terminal gets the plain lines too); pseudo-terminals are POSIX
needs_bar = pytest.mark.skipif(not hasattr(os, "openpty") or not importlib.util.find_spec("tqdm"),
                               reason="needs os.openpty and tqdm")


def read_all(fd) -> bytes:
    chunks = []
    while True:
        try:
            data = os.read(fd, 65536)
        except OSError:   # EIO: every writer of the pseudo-terminal has closed it
            break
        if not data:
            break
        chunks.append(data)
    return b"".join(chunks)


def count_to(stream, n=4, **options):
    with Progress("count", n, unit="pt", stream=stream, tick=0.05, line_every=0.1, **options) as bar:
        for i in range(n):
            time.sleep(0.15)
            bar.update()
            bar.note(f"x = {i}")


@needs_bar
def test_progress_on_a_pseudo_terminal_is_a_bar():
    master, slave = os.openpty()
    with os.fdopen(slave, "w") as terminal:
        count_to(terminal)
    text = read_all(master).decode()
    os.close(master)
    assert "\r" in text and "%|" in text
    assert "0/4" in text and "4/4" in text and "x = 3" in text


def test_progress_on_a_pipe_is_plain_lines():
    read, write = os.pipe()
    with os.fdopen(write, "w") as pipe:
        count_to(pipe)
    with os.fdopen(read) as fh:
        lines = fh.read().splitlines()
    assert all("\r" not in line and line.startswith("count: ") for line in lines)
    assert lines[0].startswith("count: working, 0 of 4 pt (0 %)")
    assert lines[-1].startswith("count: done, 4 of 4 pt (100 %), x = 3")
    assert len(lines) >= 3   # lines while counting, not only the first and the last


@pytest.mark.parametrize("terminal", [True, False])
def test_quick_work_shows_nothing(terminal):
    read, write = os.openpty() if terminal else os.pipe()
    with os.fdopen(write, "w") as stream:
        with Progress("quick", 3, stream=stream, delay=30.0, terminal=terminal) as bar:
            bar.update(3)
        stream.write("end\n")
    text = read_all(read).decode()
    assert text.replace("\r", "").strip() == "end"


def cli(args, terminal: bool, **env):
    """Run the command line in a fresh process, stderr on a pseudo-terminal
    or a pipe; (stdout, stderr, exit status)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "LOCOMOTOR_SPECIALISE": "0", **env}
    command = [sys.executable, "-m", "locomotor.cli", *args]
    if not terminal:
        proc = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
        return proc.stdout, proc.stderr, proc.returncode
    master, slave = os.openpty()
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    err = read_all(master).decode()
    os.close(master)
    out = proc.stdout.read().decode()
    return out, err, proc.wait(timeout=600)


@needs_bar
def test_sweep_shows_progress_from_its_start_on_a_terminal(tmp_path):
    out, err, code = cli(["sweep", "slip", "--grid", "k=15000,16000", "--guess", "y=0.94", "--executor", "serial",
                          "--store", str(tmp_path / "s.zarr"), "--json"], True)
    assert code == 0, err
    assert strict(out)["done"] == 2
    # drawn at 0 of 2 before the first chunk, whose time includes any compile
    assert "\r" in err and "0/2" in err and "2/2" in err


def test_sweep_on_a_pipe_prints_lines(tmp_path):
    res = CliRunner().invoke(main, ["sweep", "slip", "--grid", "k=15000,16000", "--guess", "y=0.94", "--executor",
                                    "serial", "--store", str(tmp_path / "s.zarr"), "--json"])
    assert res.exit_code == 0, res.output
    assert strict(res.stdout)["done"] == 2
    assert "\r" not in res.stderr
    progress = [line for line in res.stderr.splitlines() if line.startswith("sweep slip: ")]
    assert progress[0].startswith("sweep slip: working, 0 of 2 pt (0 %)")
    assert progress[-1].startswith("sweep slip: done, 2 of 2 pt (100 %)")


@needs_bar
def test_continue_on_a_terminal_draws_a_bar_and_keeps_stdout_json():
    out, err, code = cli(["continue", "rimless-wheel", "gamma", "--from", "0.08", "--to", "0.09", "--max-points", "3",
                          "--json"], True, LOCOMOTOR_PROGRESS_DELAY="0")
    assert code == 0, err
    assert len(strict(out)["points"]) >= 2
    assert "\r" in err and "continue rimless-wheel in gamma: 2pt" in err and "gamma = 0.08" in err


def test_report_on_a_pipe_names_its_stages(tmp_path):
    res = CliRunner().invoke(main, ["report", "rimless-wheel", "--returns", "2", "--crossings", "1", "--out",
                                    str(tmp_path / "r.html"), "--json"], env={"LOCOMOTOR_PROGRESS_DELAY": "0"})
    assert res.exit_code == 0, res.output
    assert strict(res.stdout)["converged"]
    stages = [line.split(": ", 1)[1].split(",")[0] for line in res.stderr.splitlines()
              if line.startswith("report rimless-wheel: ")]
    assert stages == ["working", "fixed point", "stability", "cobweb", "simulation", "animation", "done"]
    assert "\r" not in res.stderr


def test_continuation_reports_each_point_it_finds():
    import locomotor as lm

    rm = lm.ReturnMap("rimless-wheel")
    seen = []
    branch = lm.continuation(rm, "gamma", 0.08, 0.09, rm.default_guess(), max_points=4, progress=seen.append)
    assert len(branch.points) == 4
    assert seen == [p.param for p in branch.points[1:]]   # the first point is solved, not continued to
