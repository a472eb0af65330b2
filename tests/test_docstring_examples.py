"""The Examples sections of the public docstrings run as doctests.

Every class and function of the API reference (the docs' own list,
``locomotor_pages.api_names``) whose docstring has ``>>>`` lines is run with
:mod:`doctest`, its output compared as written; the examples are chosen to
take a second or two each on a warm compiled cache (no first compile of the
variational equations), so the whole file stays fast.
"""
from __future__ import annotations

import doctest
import importlib
import importlib.util
import inspect
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs" / "_ext"))     # the extensions import each other
_spec = importlib.util.spec_from_file_location("locomotor_pages", ROOT / "docs" / "_ext" / "locomotor_pages.py")
pages = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("locomotor_pages", pages)
_spec.loader.exec_module(pages)


def documented_with_examples() -> list[tuple[str, object]]:
    found = []
    for _, where, name in pages.api_names():
        obj = getattr(importlib.import_module(where), name)
        if ">>>" in (inspect.getdoc(obj) or ""):
            found.append((f"{where}.{name}", obj))
    return found


EXAMPLES = documented_with_examples()


def test_the_core_functions_have_examples():
    names = {name for name, _ in EXAMPLES}
    assert {"locomotor.find_fixed_point", "locomotor.stability", "locomotor.jacobian_fd",
            "locomotor.get_model", "locomotor.model_names"} <= names


@pytest.mark.parametrize("name, obj", EXAMPLES, ids=[name for name, _ in EXAMPLES])
def test_docstring_example(name, obj):
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(obj, name, globs={})
    assert tests and tests[0].examples
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed (output above)"


def test_a_wrong_example_fails():
    def wrong():
        """>>> 1 + 1
        3
        """
    runner = doctest.DocTestRunner()
    for test in doctest.DocTestFinder(recurse=False).find(wrong, "wrong", globs={}):
        runner.run(test, out=lambda text: None)
    assert runner.summarize(verbose=False).failed == 1
