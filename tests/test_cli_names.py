"""One name per thing: the same option has the same name, keyword and type
in every command (read from click's own command objects); the old names
still work and warn; mistyped names get "did you mean ..."."""
import json
import warnings
from collections import defaultdict

import click
import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import DEPRECATED_OPTIONS, main
from locomotor.simulate import deprecated_keyword

INTEGRATING = ("simulate", "fixed-point", "continue", "sweep", "animate", "report", "demo", "reproduce")
SOLVER_OPTIONS = ("--method", "--rtol", "--atol", "--max-steps", "--max-events", "--max-step")


def options(command: str) -> dict[str, click.Option]:
    return {flag: p for p in main.commands[command].params if isinstance(p, click.Option) for flag in p.opts}


def described(option: click.Option) -> dict:
    info = option.to_info_dict()
    return {k: info[k] for k in ("name", "type", "multiple", "is_flag")}


def test_a_flag_means_one_thing_in_every_command():
    seen = defaultdict(dict)
    for command in main.commands:
        for flag, option in options(command).items():
            seen[flag][command] = described(option)
    for flag, by_command in seen.items():
        kinds = {json.dumps(d, sort_keys=True, default=str) for d in by_command.values()}
        assert len(kinds) == 1, (flag, by_command)


def test_every_command_that_integrates_takes_the_solver_options():
    reference = {flag: options("simulate")[flag].to_info_dict() for flag in SOLVER_OPTIONS}
    for command in INTEGRATING:
        have = options(command)
        for flag in SOLVER_OPTIONS:
            assert flag in have, (command, flag)
            assert have[flag].to_info_dict() == reference[flag], (command, flag)


def test_every_command_takes_json():
    helps = {options(command)["--json"].help for command in main.commands}
    assert len(helps) == 1 and "null" in helps.pop()


def test_run_length_and_outputs_have_one_name():
    old_names = {"--strides", "--time", "--steps", "--duration", "--t-final", "--n-crossings", "--output", "-o"}
    for command in main.commands:
        have = options(command)
        assert not old_names & set(have), command
        for flag in ("--out", "--plot", "--html"):
            if flag in have:   # a file, never a folder
                assert isinstance(have[flag].type, click.Path) and not have[flag].type.dir_okay, (command, flag)
        if "--out-dir" in have:
            assert not have["--out-dir"].type.file_okay
    for command in ("simulate", "animate", "report", "sweep"):
        assert {"--crossings", "--t-end"} <= set(options(command)), command


def test_deprecated_options_are_the_new_ones_with_a_warning():
    runner = CliRunner()
    for command, renames in DEPRECATED_OPTIONS.items():
        for new in renames.values():
            assert new in options(command), (command, new)
    old = runner.invoke(main, ["simulate", "slip", "--strides", "2", "--time=5", "--json"])
    new = runner.invoke(main, ["simulate", "slip", "--crossings", "2", "--t-end=5", "--json"])
    assert old.exit_code == new.exit_code == 0
    assert json.loads(old.stdout) == json.loads(new.stdout)
    assert json.loads(old.stdout)["section_crossings"] == 2
    assert old.stderr.splitlines() == ["warning: --strides is deprecated; use --crossings",
                                       "warning: --time is deprecated; use --t-end"]
    assert new.stderr == ""
    both = runner.invoke(main, ["simulate", "slip", "--crossings", "2", "--strides", "3", "--json"])
    assert both.exit_code == 2
    assert json.loads(both.stdout)["error"] == "give --crossings or its deprecated name --strides, not both"


def test_reproduce_out_is_now_out_dir(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    res = CliRunner().invoke(main, ["reproduce", "slip-seyfarth", "--out", str(blocker / "figures")])
    assert res.exit_code == 2
    assert res.stderr.splitlines()[0] == "warning: --out is deprecated; use --out-dir"
    assert res.stderr.splitlines()[1].startswith("error: --out-dir ")


def test_rtol_leaves_atol_alone():
    # a loose atol changes the run only if it is used: with --rtol alone atol keeps its default
    runner = CliRunner()
    base = ["continue", "rimless-wheel", "gamma", "--from", "0.08", "--to", "0.09", "--max-points", "3", "--json"]
    default = json.loads(runner.invoke(main, base + ["--rtol", "1e-12"]).stdout)
    loose = json.loads(runner.invoke(main, base + ["--rtol", "1e-12", "--atol", "1e-3"]).stdout)
    same = json.loads(runner.invoke(main, base + ["--rtol", "1e-12", "--atol", "1e-10"]).stdout)
    assert default["points"] == same["points"]
    assert default["points"] != loose["points"]


def test_python_keyword_aliases_warn():
    from locomotor.report import model_report

    with pytest.warns(DeprecationWarning, match=r"strides= is deprecated; use crossings="):
        with pytest.raises(lm.ModelError, match="not both"):
            model_report("slip", strides=2, crossings=4)
    with pytest.warns(DeprecationWarning, match=r"time= is deprecated; use t_end="):
        assert deprecated_keyword("f", "time", 6.0, "t_end", None, None) == 6.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert deprecated_keyword("f", "strides", None, "crossings", 5, 3) == 5


@pytest.mark.parametrize("args,needle", [
    (["fixed-point", "slipp"], "did you mean 'slip'"),
    (["fixed-point", "slip", "-p", "kk=1"], "did you mean 'k'?"),
    (["fixed-point", "slip", "--section", "apx"], "did you mean 'apex'?"),
    (["fixed-point", "slip", "--guess", "yy=0.95"], "did you mean 'y'?"),
    (["continue", "slip", "alpah", "--from", "60", "--to", "70"], "did you mean 'alpha'?"),
    (["reproduce", "slip-seyfart"], "did you mean 'slip-seyfarth'?"),
    (["sweep", "slip", "--grid", "alpah=60:70:2", "--store", "unused.zarr"], "did you mean 'alpha'"),
    (["simulate", "slip", "--x0", "yy=1"], "did you mean 'y'"),
    (["fixed-point", "slip", "--fixed", "EE=2000"], "did you mean 'E'?"),
])
def test_mistyped_names_get_a_suggestion(args, needle):
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2
    assert len(res.stderr.strip().splitlines()) == 1 and needle in res.stderr


def test_far_names_get_no_suggestion_and_python_errors_have_them():
    res = CliRunner().invoke(main, ["fixed-point", "zzzzzz"])
    assert res.exit_code == 2 and "did you mean" not in res.stderr
    with pytest.raises(lm.ModelError, match=r"did you mean 'slip'"):
        lm.get_model("slipp")
    with pytest.raises(lm.ModelError, match=r"did you mean 'apex'\?"):
        lm.ReturnMap("slip", "apx")
    with pytest.raises(lm.ModelError, match=r"did you mean 'k'\?"):
        lm.get_model("slip").param_vector({"kk": 1.0})


def test_store_errors_advise_what_the_command_takes(tmp_path):
    folder = tmp_path / "not-a-store"
    folder.mkdir()
    for command in ("report-sweep", "plot-sweep"):
        res = CliRunner().invoke(main, [command, str(folder), "--out", str(tmp_path / "x.html")])
        assert res.exit_code == 2, res.output
        assert "not a locomotor sweep store" in res.stderr and "--store" not in res.stderr
