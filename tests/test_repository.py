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
