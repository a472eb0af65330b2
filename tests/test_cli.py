"""The command line: outputs, JSON, and errors that name what is wrong."""
import json

import pytest
from click.testing import CliRunner

from locomotor.cli import main


@pytest.fixture(scope="module")
def run():
    runner = CliRunner()

    def invoke(*args):
        return runner.invoke(main, list(args))

    return invoke


def test_models_json_lists_params_modes_sections(run):
    res = run("models", "--json")
    assert res.exit_code == 0
    info = json.loads(res.output)
    slip = info["slip"]
    assert {p["name"] for p in slip["params"]} == {"m", "L0", "k", "alpha", "g"}
    assert [m["name"] for m in slip["modes"]] == ["flight", "stance"]
    assert slip["sections"][0]["coords"] == ["y"]
    assert "simplest-walker" in info and "rimless-wheel" in info
    assert {p["name"] for p in info["slip-recirculation"]["params"]} >= {"k_rec", "l_rec", "alpha_A", "omega"}


def test_fixed_point_json_is_one_object(run):
    res = run("fixed-point", "slip", "--json")
    assert res.exit_code == 0
    out = json.loads(res.stdout)
    assert out["converged"] and out["verdict"] == "stable"
    assert abs(out["fixed_point"]["y"] - 0.9402671443) < 1e-8
    assert len(out["eigenvalues"]) == 1 and len(out["eigenvalues"][0]) == 2
    for key in ("abs_det", "period", "residual"):
        assert key in out


def test_fixed_point_text_with_guess_and_params(run):
    res = run("fixed-point", "simplest-walker", "-p", "gamma=0.009", "--guess", "theta=0.2",
              "--jacobian", "variational")
    assert res.exit_code == 0, res.output
    assert "verdict: stable" in res.output and "theta=0.2003109" in res.output


def test_simulate_writes_csv(run, tmp_path):
    out = tmp_path / "run.csv"
    res = run("simulate", "slip", "--crossings", "3", "--out", str(out))
    assert res.exit_code == 0, res.output
    assert "outcome: completed" in res.output
    header = out.read_text().splitlines()[0]
    assert header == "t,mode,x,y,vx,vy,xf"


@pytest.mark.parametrize("args,needle", [
    (("fixed-point", "slipp"), "unknown model 'slipp'; available:"),
    (("fixed-point", "slip", "-p", "kk=1"), "unknown parameter 'kk' for model 'slip'; valid: m, L0, k, alpha, g"),
    (("fixed-point", "slip", "-p", "k=-5"), "parameter 'k' = -5.0 is out of range; allowed: (0, inf) N/m"),
    (("fixed-point", "slip", "-p", "k=nan"), "parameter 'k' = nan is out of range"),
    (("fixed-point", "slip", "-p", "k=abc"), "'k': 'abc' is not a number"),
    (("fixed-point", "slip", "--guess", "y=0.5"), "apex height y = 0.5 m is out of range; allowed: (0.927184"),
    (("fixed-point", "slip", "--section", "top"), "no section 'top'"),
    (("simulate", "slip", "--x0", "y=1"), "needs a value for state 'x'"),
    (("simulate", "slip", "--crossings", "0"), "--crossings = 0 is out of range; allowed: integers in [1, "),
    (("reproduce", "nothing"), "unknown result 'nothing'"),
])
def test_bad_input_names_the_problem(run, args, needle):
    res = run(*args)
    assert res.exit_code == 2
    assert needle in res.output


def test_help_everywhere(run):
    for cmd in ((), ("models",), ("simulate",), ("fixed-point",), ("reproduce",), ("demo",)):
        res = run(*cmd, "--help")
        assert res.exit_code == 0 and "Usage" in res.output


def test_simulate_from_a_named_initial_condition(run):
    res = run("simulate", "bar-robot", "--preset", "table-5.3", "--initial", "table-5.3", "--t-end", "2")
    assert res.exit_code == 3, res.output  # the exit status of a fall
    assert "outcome: fell" in res.output
    res = run("simulate", "bar-robot", "--initial", "table-9.9")
    assert res.exit_code == 2 and "no initial condition 'table-9.9'; available: table-5.2" in res.output
