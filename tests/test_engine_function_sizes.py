"""No function in locomotor/engine longer than 100 lines or with more than
12 parameters (issue 28: a room a reader can hold in mind, a call a reader
can check).  The functions below are over a limit today; each is named with
its measure so that the list only shrinks: a new function over a limit
fails, and so does one listed here that has come within them."""
from __future__ import annotations

import ast
from pathlib import Path

ENGINE = Path(__file__).resolve().parents[1] / "locomotor" / "engine"
MAX_LINES = 100
MAX_PARAMETERS = 12

# kernel.py is the engine's compiled template: splitting its loop changes the
# engine's text, and every process then compiles the engine again (minutes);
# the Engine methods pass the engine's arguments through
OVER_THE_LIMITS = {
    ("__init__.py", "run"): (34, 13),
    ("__init__.py", "fixed_point_batch"): (17, 14),
    ("kernel.py", "initial_step"): (30, 15),
    ("kernel.py", "_state_at"): (5, 14),
    ("kernel.py", "_threshold_at"): (10, 15),
    ("kernel.py", "_sample_thresholds"): (37, 14),
    ("kernel.py", "_rates_at"): (15, 13),
    ("kernel.py", "_step_suspect"): (32, 17),
    ("kernel.py", "_locate"): (64, 18),
    ("kernel.py", "_refine_turn"): (32, 17),
    ("kernel.py", "_add_candidate"): (19, 15),
    ("kernel.py", "_crossings_in"): (58, 16),
    ("kernel.py", "_enter_mode"): (22, 13),
    ("kernel.py", "_advance"): (56, 16),
    ("kernel.py", "_scan_step"): (117, 24),
    ("kernel.py", "_run_core"): (182, 12),
    ("kernel.py", "simulate"): (9, 14),
}


def function_measures(text: str) -> dict[str, tuple[int, int]]:
    """function -> (lines, parameters but self) of every function in ``text``."""
    out = {}
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
            names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
            out[node.name] = (node.end_lineno - node.lineno + 1, len([n for n in names if n != "self"]))
    return out


def measures() -> dict[tuple[str, str], tuple[int, int]]:
    """(file, function) -> (lines, parameters) over the engine folder."""
    return {(path.name, name): m for path in sorted(ENGINE.glob("*.py"))
            for name, m in function_measures(path.read_text()).items()}


def over(lines: int, parameters: int) -> bool:
    return lines > MAX_LINES or parameters > MAX_PARAMETERS


def test_no_engine_function_is_over_the_limits_but_those_listed():
    found = {key: m for key, m in measures().items() if over(*m)}
    assert set(found) <= set(OVER_THE_LIMITS), f"new functions over the limits: {set(found) - set(OVER_THE_LIMITS)}"


def test_the_listed_ones_only_shrink():
    now = measures()
    for key, (lines, parameters) in OVER_THE_LIMITS.items():
        assert key in now, f"{key} is gone: take it off the list"
        assert over(*now[key]), f"{key} is within the limits now {now[key]}: take it off the list"
        assert now[key][0] <= lines and now[key][1] <= parameters, f"{key} grew: {now[key]}"


def test_the_measure_sees_what_it_is_for():
    args = ", ".join(f"a{i}" for i in range(12))
    src = (f"class C:\n    def m(self, {args}):\n" + "        x = 1\n" * 99
           + f"def g({args}, *rest):\n    def inner():\n        return 1\n    return inner\n")
    found = function_measures(src)
    assert found == {"m": (100, 12), "g": (4, 13), "inner": (2, 0)}
    assert not over(*found["m"]) and over(*found["g"]) and over(101, 0)
