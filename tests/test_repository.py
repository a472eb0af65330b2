"""The repository holds sources, its license and the markers it declares."""
from __future__ import annotations

import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_license_is_declared_as_an_spdx_string_and_shipped():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "BSD-3-Clause"
    assert "BSD 3-Clause License" in (ROOT / "LICENSE").read_text()
    assert project["license-files"] == ["LICENSE"]


def test_declared_package_data_exists():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    for name in config["tool"]["setuptools"]["package-data"]["locomotor"]:
        assert (ROOT / "locomotor" / name).is_file(), name


def test_no_package_archives_are_tracked():
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if tracked.returncode != 0:  # not a git checkout (an sdist): nothing to check
        return
    archives = [f for f in tracked.stdout.splitlines() if f.endswith((".whl", ".egg", ".tar.gz", ".tgz", ".zip"))]
    assert archives == []


def _requirement_name(req: str) -> str:
    import re
    return re.split(r"[\s<>=!~;\[(]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def test_every_package_the_tests_import_comes_with_the_test_set_up():
    # `make test` installs the base, test and sweep requirements only: a test
    # importing what only the docs extra brings fails on a clean machine (CI
    # once did, on numpydoc); the check is on the installed distributions and
    # what they require in turn
    import ast
    import importlib.metadata as md
    import sys

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = [*config["dependencies"], *config["optional-dependencies"]["test"],
              *config["optional-dependencies"]["sweep"]]
    closure, todo = set(), [_requirement_name(r) for r in wanted]
    while todo:
        name = todo.pop()
        if name in closure:
            continue
        closure.add(name)
        try:
            requires = md.requires(name) or []
        except md.PackageNotFoundError:
            continue
        todo += [_requirement_name(r) for r in requires if "extra ==" not in r]
    # the repository's own modules (tests, bench, examples, docs' tools) on sys.path
    local = {"locomotor"} | {p.stem for top in ROOT.iterdir() if top.is_dir() and not top.name.startswith(".")
                             for p in top.rglob("*.py") if "_build" not in p.parts}
    providers = md.packages_distributions()
    missing = set()
    for path in sorted((ROOT / "tests").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                tops = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                tops = [node.module.split(".")[0]]
            else:
                continue
            for top in tops:
                if top in sys.stdlib_module_names or top in local or top == "__future__":
                    continue
                dists = {d.lower().replace("_", "-") for d in providers.get(top, [])}
                if not dists & closure:
                    missing.add(f"{path.name}: {top} (from {sorted(dists) or 'nothing installed'})")
    assert not missing, "imported by tests but not installed by `make test`: " + "; ".join(sorted(missing))
