"""``demo`` and ``reproduce`` take the solver options of the other commands
and pass them to the entry's runs as their defaults
(:func:`locomotor.simulate.solver_defaults`)."""
import json

from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import main
from locomotor.reproduce import slip_seyfarth
from locomotor.simulate import solver_defaults

LOOSE = ["--method", "dopri5", "--rtol", "1e-5", "--atol", "1e-5"]


def _json(args):
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_demo_and_reproduce_run_with_the_solver_options_given(tmp_path):
    default = _json(["demo", "--json", "--plot", str(tmp_path / "a.png")])
    loose = _json(["demo", "--json", "--plot", str(tmp_path / "b.png"), *LOOSE])
    with solver_defaults(method="dopri5", rtol=1e-5, atol=1e-5):
        expected = slip_seyfarth()
    # the loose run is the API's loose run, digit for digit, and not the default one
    assert loose["fixed_point"] == expected["fixed_point"] and loose["eigenvalues"] == expected["eigenvalues"]
    assert loose["eigenvalues"] != default["eigenvalues"]
    assert abs(loose["eigenvalues"][0][0] - default["eigenvalues"][0][0]) < 1e-3
    reproduced = _json(["reproduce", "slip-seyfarth", "--json", "--out-dir", str(tmp_path / "out"), *LOOSE])
    assert reproduced["eigenvalues"] == loose["eigenvalues"]
    # the defaults are back after the command
    assert lm.ReturnMap("slip").opts == lm.SolverOptions()


def test_a_bad_solver_option_names_itself():
    res = CliRunner().invoke(main, ["demo", "--rtol", "1", "--plot", "x.png"])
    assert res.exit_code != 0
    assert "--rtol = 1.0 is out of range; allowed: [1e-14, 0.01]" in res.output
    res = CliRunner().invoke(main, ["reproduce", "slip-seyfarth", "--max-steps", "0"])
    assert res.exit_code != 0 and "--max-steps = 0 is out of range" in res.output
