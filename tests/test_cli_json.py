"""Every command with --json: stdout is one strict JSON object (no NaN or
Infinity), for a good input and for a bad one, where it is
{"error": ..., "exit_code": ...} beside the same line on stderr."""
from pathlib import Path

import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import EXIT_BAD_INPUT, EXIT_NOT_CONVERGED, main
from strict_json import strict_json as strict


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "s.zarr"
    lm.sweep("slip", {"alpha": [68.0, 70.0], "k": [15000.0, 16000.0]}, guess={"y": 0.94}, executor="serial",
             store=str(path), progress=False)
    return str(path)


def cases(store, tmp):
    """Per command: (arguments that work, their exit status, arguments that are bad input)."""
    walker = ["continue", "rimless-wheel", "gamma", "--from", "0.08", "--to", "0.09", "--max-points", "3"]
    return {
        "models": (["models", "slip"], 0, ["models", "slipp"]),
        "simulate": (["simulate", "slip", "--crossings", "2"], 0, ["simulate", "slip", "--crossings", "0"]),
        "fixed-point": (["fixed-point", "slip"], 0, ["fixed-point", "slip", "-p", "k=-5"]),
        "demo": (["demo", "--plot", str(tmp / "demo.png")], 0, ["demo", "--plot", str(tmp)]),
        "reproduce": (["reproduce", "--list"], 0, ["reproduce", "slip-seyfarht"]),
        "continue": (walker, 0, walker + ["--cascade", "-1"]),
        "sweep": (["sweep", "slip", "--grid", "k=15000,16000", "--guess", "y=0.94", "--executor", "serial",
                   "--store", str(tmp / "new.zarr")], 0,
                  ["sweep", "slip", "--grid", "stiffness=1:2:3", "--store", str(tmp / "bad.zarr")]),
        "plot-sweep": (["plot-sweep", store, "--out", str(tmp / "map.png")], 0,
                       ["plot-sweep", store, "--select", "k", "--out", str(tmp / "bad.png")]),
        "animate": (["animate", "rimless-wheel", "--t-end", "0.2", "--fps", "5", "--out", str(tmp / "a.html")], 0,
                    ["animate", "slip", "--fps", "0", "--out", str(tmp / "bad.gif")]),
        "report": (["report", "rimless-wheel", "--returns", "2", "--crossings", "1", "--out", str(tmp / "r.html")], 0,
                   ["report", "slip", "--returns", "0", "--out", str(tmp / "bad.html")]),
        "basin": (["basin", "rimless-wheel", "--grid", "omega=0.5:2:5", "--returns", "5"], 0,
                  ["basin", "rimless-wheel", "--grid", "omega=0.5:2:5", "--returns", "0"]),
        "viability": (["viability", "slip", "--grid", "y=0.9:1.2:4", "--action", "alpha=66:70:3", "--t-max", "5"], 0,
                      ["viability", "slip", "--grid", "y=0.9:1.2:4", "--action", "alfa=66:70:3"]),
        "report-sweep": (["report-sweep", store, "--out", str(tmp / "map.html")], 0,
                         ["report-sweep", store, "--select", "k", "--out", str(tmp / "bad.html")]),
    }


def test_every_command_has_a_case():
    assert set(cases("STORE", Path("TMP"))) == set(main.commands)


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


@pytest.mark.parametrize("command", sorted(cases("STORE", Path("TMP"))))
def test_json_is_one_strict_object_for_good_and_bad_input(runner, store, tmp_path, command):
    good, status, bad = cases(store, tmp_path)[command]
    res = runner.invoke(main, good + ["--json"])
    assert res.exit_code == status, res.output
    out = strict(res.stdout)
    assert isinstance(out, dict) and "error" not in out
    res = runner.invoke(main, bad + ["--json"])
    assert res.exit_code == EXIT_BAD_INPUT, res.output
    err = strict(res.stdout)
    assert set(err) == {"error", "exit_code"} and err["exit_code"] == EXIT_BAD_INPUT
    assert res.stderr.strip().splitlines()[-1] == f"error: {err['error']}"


@pytest.mark.parametrize("args,needle", [
    (["simulate", "slip", "--bogus"], "No such option '--bogus'"),
    (["fixed-point"], "Missing argument 'MODEL'"),
    (["continue", "slip", "k", "--from", "x", "--to", "1"], "'x' is not a valid float"),
])
def test_click_usage_errors_are_json_too(runner, args, needle):
    res = runner.invoke(main, args + ["--json"])
    assert res.exit_code == 2
    err = strict(res.stdout)
    assert needle in err["error"] and err["exit_code"] == 2
    assert res.stderr.strip() == f"error: {err['error']}"


def test_without_json_stdout_has_no_error_object(runner):
    res = runner.invoke(main, ["fixed-point", "slipp"])
    assert res.exit_code == 2 and res.stdout == ""


def test_models_json_has_no_infinity_and_one_model(runner):
    whole = runner.invoke(main, ["models", "--json"])
    assert whole.exit_code == 0
    assert "Infinity" not in whole.stdout and "NaN" not in whole.stdout
    everything = strict(whole.stdout)
    one = strict(runner.invoke(main, ["models", "slip", "--json"]).stdout)
    assert list(one) == ["slip"] and one["slip"] == everything["slip"]
    text = runner.invoke(main, ["models", "slip"]).stdout.splitlines()
    assert text[0].startswith("slip: ") and sum(not line.startswith(" ") for line in text) == 1


def test_report_exits_5_when_the_page_says_there_is_no_fixed_point(runner, tmp_path):
    # bar-robot has no default gait: the page shows a simulation and says so
    page = tmp_path / "bar.html"
    res = runner.invoke(main, ["report", "bar-robot", "--t-end", "0.5", "--out", str(page), "--json"])
    assert res.exit_code == EXIT_NOT_CONVERGED, res.output
    out = strict(res.stdout)
    assert out["converged"] is False and out["fixed_point"] is None and out["exit_code"] == EXIT_NOT_CONVERGED
    assert "has no default gait" in page.read_text()
