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


def _signature_names(obj) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):     # an exception class of the builtins' kind
        return []
    names = []
    for p in signature.parameters.values():
        if p.name in ("self", "cls"):
            continue
        names.append({p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name)
    return names


def _own_raises(fn) -> bool:
    """Whether the function's own body (not a nested function's) raises an exception it names."""
    import ast
    import textwrap

    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    except (OSError, TypeError):
        return False
    body = tree.body[0]
    todo, found = list(body.body), False
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            continue
        if isinstance(node, ast.Raise) and node.exc is not None:
            found = True
        todo += list(ast.iter_child_nodes(node))
    return found


def _section_problems(where: str, name: str, obj) -> list[str]:
    from numpydoc.docscrape import NumpyDocString

    doc = NumpyDocString(inspect.getdoc(obj) or "")
    documented = [n.strip() for p in doc["Parameters"] for n in p.name.split(",")]
    attributes = [n.strip() for p in doc["Attributes"] for n in p.name.split(",")]
    signature = _signature_names(obj)
    problems = []
    if inspect.isclass(obj):
        missing = [n for n in signature if n not in documented + attributes]
        extra = [n for n in documented if n not in signature]
    else:
        missing = [n for n in signature if n not in documented]
        extra = [n for n in documented if n not in signature]
    if missing:
        problems.append(f"{where}.{name}: no Parameters{'/Attributes' * inspect.isclass(obj)} entry for "
                        f"{', '.join(missing)}")
    if extra:
        problems.append(f"{where}.{name}: Parameters names {', '.join(extra)}, not in the signature {signature}")
    if inspect.isfunction(obj):
        returns = inspect.signature(obj).return_annotation
        if returns not in (None, "None", inspect.Signature.empty) and not (doc["Returns"] or doc["Yields"]):
            problems.append(f"{where}.{name}: no Returns section")
        if _own_raises(obj) and not doc["Raises"]:
            problems.append(f"{where}.{name}: raises, but has no Raises section")
    return problems


def _api_objects():
    for _, where, name in pages.api_names():
        yield where, name, getattr(importlib.import_module(where), name)


def test_every_public_callable_documents_its_parameters_returns_and_raises():
    problems = []
    for where, name, obj in _api_objects():
        problems += _section_problems(where, name, obj)
    assert not problems, f"{len(problems)} numpydoc sections missing or wrong:\n" + "\n".join(problems)


def test_the_section_rule_catches_a_missing_a_misnamed_and_an_unraised_entry():
    def good(a, b=1, **solver):
        """Add.

        Parameters
        ----------
        a, b : float
            The terms.
        **solver
            Passed on.

        Returns
        -------
        float
        """
        return a + b

    def misnamed(a, c) -> float:
        """Add.

        Parameters
        ----------
        a : float
        b : float
        """
        if a < 0:
            raise ValueError("a")
        return a + c

    assert _section_problems("m", "good", good) == []
    assert _section_problems("m", "misnamed", misnamed) == [
        "m.misnamed: no Parameters entry for c", "m.misnamed: Parameters names b, not in the signature ['a', 'c']",
        "m.misnamed: no Returns section", "m.misnamed: raises, but has no Raises section"]
