"""The command line under hostile use: outputs checked before computing and
never lost, integer options in range, exit codes that say the outcome,
strict JSON on stdout with messages on stderr."""
import importlib
import os
from pathlib import Path

import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import EXIT_CODES, main
from strict_json import strict_json


@pytest.fixture(scope="module")
def run():
    runner = CliRunner()

    def invoke(*args):
        return runner.invoke(main, [str(a) for a in args])

    return invoke


@pytest.fixture
def no_compute(monkeypatch):
    """Make computing fail loudly: a check that comes after it is caught."""
    def computed(*args, **kwargs):
        raise AssertionError("computed before checking the output")

    # where the command looks them up (its imports are at the top)
    monkeypatch.setattr(importlib.import_module("locomotor.cli"), "simulate", computed)
    monkeypatch.setattr(importlib.import_module("locomotor.cli"), "run_entry", computed)


def one_error_line(res):
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.output
    return lines[0]


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_unwritable_output_is_refused_before_computing(run, tmp_path, no_compute, option):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    res = run("simulate", "slip", "--crossings", 3, option, blocker / "x.out")
    assert res.exit_code == 2
    line = one_error_line(res)
    assert f"{option} {blocker / 'x.out'}: cannot be written" in line


def test_output_folder_is_refused_before_computing(run, tmp_path, no_compute):
    res = run("simulate", "slip", "--out", tmp_path)
    assert res.exit_code == 2 and "is a directory" in res.stderr


def test_reproduce_out_folder_is_checked_before_computing(run, tmp_path, no_compute):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    res = run("reproduce", "slip-seyfarth", "--out-dir", blocker / "figures")
    assert res.exit_code == 2 and "--out-dir" in one_error_line(res)


def test_a_failing_write_keeps_the_result(run):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    res = run("simulate", "slip", "--crossings", 3, "--out", "/dev/full", "--json")
    assert res.exit_code == 6
    summary = strict_json(res.stdout)
    assert summary["outcome"]["status"] == "completed" and summary["section_crossings"] == 3
    line = one_error_line(res)
    assert "cannot write /dev/full" in line
    kept = Path(line.rsplit(" ", 1)[1])
    rows = kept.read_text().splitlines()
    kept.unlink()
    assert rows[0] == "t,mode,x,y,vx,vy,xf" and len(rows) == summary["samples"] + 1


def test_missing_output_folders_are_created(run, tmp_path):
    csv = tmp_path / "new" / "deeper" / "run.csv"
    res = run("simulate", "slip", "--crossings", 2, "--out", csv, "--json")
    assert res.exit_code == 0, res.output
    assert csv.read_text().startswith("t,mode,")
    assert strict_json(res.stdout)["out"] == str(csv)
    assert res.stderr.strip() == f"wrote {csv}"  # beside JSON, messages go to stderr


@pytest.mark.parametrize("args,needle", [
    (("simulate", "slip", "--crossings", "99999999999999999999"),
     "--crossings = 99999999999999999999 is out of range; allowed: integers in [1, 9223372036854775807]"),
    (("simulate", "slip", "--max-steps", "0"), "--max-steps = 0 is out of range"),
    (("simulate", "slip", "--max-events", "-4"), "--max-events = -4 is out of range"),
    (("fixed-point", "slip", "--max-steps", "99999999999999999999"), "--max-steps = 99999999999999999999 is out"),
    (("simulate", "slip", "--t-end", "-1"), "--t-end = -1.0 is out of range; allowed: (0, inf]"),
    (("simulate", "slip", "--rtol", "0.5"), "--rtol = 0.5 is out of range; allowed: [1e-14, 0.01]"),
    (("simulate", "slip", "--atol", "0"), "--atol = 0.0 is out of range; allowed: (0, inf)"),
    (("simulate", "slip", "--x0", "x=0", "--x0", "y=-1", "--x0", "vx=1", "--x0", "vy=0"),
     "start state (x=0, y=-1, vx=1, vy=0) of mode 'flight' is invalid: it is already past terminal event 'ground'"),
    (("fixed-point", "slip", "--fixed", "E=100"), "section constant E = 100.0 J is out of range; allowed: (727.654"),
])
def test_bad_options_are_one_line_and_status_2(run, args, needle):
    res = run(*args)
    assert res.exit_code == 2
    assert needle in one_error_line(res)


@pytest.mark.parametrize("args,code,status", [
    (("simulate", "slip", "--crossings", 2), 0, "completed"),
    (("simulate", "slip", "--x0", "x=0", "--x0", "y=0.5", "--x0", "vx=1", "--x0", "vy=0"), 3, "fell"),
    (("simulate", "slip", "--crossings", 100, "--max-steps", 200), 4, "step_limit"),
    (("simulate", "slip", "--crossings", 100, "--max-events", 30), 4, "event_limit"),
])
def test_simulate_exit_status_says_the_outcome(run, args, code, status):
    res = run(*args, "--json")
    assert res.exit_code == code, res.output
    out = strict_json(res.stdout)
    assert out["outcome"]["status"] == status and out["exit_code"] == code


def test_limit_advice_names_the_cli_option(run):
    res = run("simulate", "slip", "--crossings", 100, "--max-events", 30)
    assert res.exit_code == 4
    assert "try increasing --max-events" in res.stdout and "`max_events`" not in res.stdout
    res = run("fixed-point", "slip", "--max-steps", 5)
    assert res.exit_code == 5  # no fixed point found
    assert "try increasing --max-steps" in res.stdout and "`max_steps`" not in res.stdout


def test_limits_reach_the_solver(run):
    short = strict_json(run("simulate", "slip", "--crossings", 100, "--max-steps", 200, "--json").stdout)
    assert short["steps"] == 200
    # events are counted per step of the run: 30 events, not one more
    few = strict_json(run("simulate", "slip", "--crossings", 100, "--max-events", 30, "--json").stdout)
    assert few["events"] == 30


def test_atol_is_its_own_option(run):
    loose = strict_json(run("simulate", "slip", "--crossings", 2, "--rtol", "1e-12", "--atol", "1e-6", "--json").stdout)
    tight = strict_json(run("simulate", "slip", "--crossings", 2, "--rtol", "1e-12", "--atol", "1e-12", "--json").stdout)
    assert loose["steps"] < tight["steps"]
    direct = lm.simulate("slip", section="apex", crossings=2, rtol=1e-12, atol=1e-6)
    assert loose["steps"] == direct.n_steps and loose["t_final"] == direct.t_final


def test_fixed_point_not_found_is_strict_json_and_status_5(run):
    res = run("fixed-point", "slip", "--max-steps", 5, "--json")
    assert res.exit_code == 5
    out = strict_json(res.stdout)
    assert out["converged"] is False and out["residual"] is None and out["period"] is None


def test_runtime_errors_do_not_escape(run, monkeypatch):
    def undefined(rmap, guess, **kw):
        raise lm.ReturnMapError([1.0], lm.Outcome("fell", "terminal event 'ground'"))

    monkeypatch.setattr("locomotor.cli.find_fixed_point", undefined)
    res = run("fixed-point", "slip")
    assert res.exit_code == 1
    assert "return map undefined at z = [1.]" in one_error_line(res)


def test_interrupt_is_one_line_and_status_130(run, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module("locomotor.cli"), "simulate", interrupted)
    res = run("simulate", "slip")
    assert res.exit_code == 130 and res.stderr.strip() == "interrupted"


def test_json_everywhere_is_strict(run):
    listing = strict_json(run("reproduce", "--list", "--json").stdout)
    assert "slip-seyfarth" in listing and "dilmac-ch2" in listing
    sim = run("simulate", "slip", "--crossings", 1, "--json")
    assert strict_json(sim.stdout)["section_crossings"] == 1 and sim.stderr == ""
    for cmd in (("models",), ("simulate", "slip"), ("fixed-point", "slip"), ("reproduce",), ("demo",)):
        assert "--json" in run(*cmd, "--help").stdout, cmd


def test_exit_codes_are_documented():
    assert set(EXIT_CODES) == {0, 1, 2, 3, 4, 5, 6, 130}
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    for code in EXIT_CODES:
        assert f"`{code}`" in readme, code
