"""Every registered model's default `fixed-point` and `simulate`: a gait, or
one line saying why the defaults have none."""
import json

import pytest
from click.testing import CliRunner

from locomotor.cli import EXIT_NOT_CONVERGED, main
from locomotor.models import get_model, model_names


@pytest.fixture(scope="module")
def run():
    runner = CliRunner()
    return lambda *args: runner.invoke(main, list(args))


@pytest.mark.parametrize("name", model_names())
def test_default_fixed_point_converges_or_says_why_not(run, name):
    model = get_model(name)
    res = run("fixed-point", name, "--json")
    assert res.exit_code == (EXIT_NOT_CONVERGED if model.no_gait_reason else 0), res.output
    out = json.loads(res.stdout)
    if model.no_gait_reason:
        assert out == {"model": model.name, "converged": False, "no_gait_reason": model.no_gait_reason}
        text = run("fixed-point", name)
        assert text.exit_code == EXIT_NOT_CONVERGED   # as `report` exits for the same model
        assert text.output.strip().splitlines() == [f"{model.name} has no default gait: {model.no_gait_reason}"]
    else:
        assert out["converged"], out["message"]
        assert out["residual"] < 1e-8
        assert out["verdict"] in ("stable", "unstable", "neutral")


@pytest.mark.parametrize("name", model_names())
def test_default_simulation_completes_or_says_why_not(run, name):
    model = get_model(name)
    res = run("simulate", name)
    lines = res.output.strip().splitlines()
    if model.no_gait_reason:
        # the exit status still says how the run ended (3: it fell)
        assert res.exit_code in (0, 3), res.output
        assert lines[-1] == f"{model.name} has no default gait: {model.no_gait_reason}"
    else:
        assert res.exit_code == 0, res.output
        assert lines[0] == "outcome: completed: reached the requested end time", res.output


def test_models_descriptions_are_whole_sentences(run):
    res = run("models")
    assert res.exit_code == 0
    heads = {line.split(": ", 1)[0]: line.split(": ", 1)[1] for line in res.output.splitlines()
             if not line.startswith(" ")}
    assert sorted(heads) == model_names()
    for name, text in heads.items():
        assert text.endswith("."), (name, text)
        first = get_model(name).doc.strip().split("\n\n")[0]
        assert text == " ".join(first.split())
    assert "fixed touchdown angle" not in heads["slip-retraction"] + heads["slip-recirculation"]
