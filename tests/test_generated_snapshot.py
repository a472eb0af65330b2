"""A snapshot of one small model's generated module: every change of the
generators (codegen.py, specialised.py) shows in review as a diff of
tests/snapshots/rimless_wheel_module.py.txt.  After a deliberate change,
rewrite it with LOCOMOTOR_UPDATE_SNAPSHOTS=1 and review the diff."""
from __future__ import annotations

import difflib
import os
from pathlib import Path

from locomotor.engine import codegen
from locomotor.models import get_model

SNAPSHOT = Path(__file__).resolve().parent / "snapshots" / "rimless_wheel_module.py.txt"


def test_generated_module_of_the_rimless_wheel_matches_its_snapshot():
    source = codegen.generate_source(get_model("rimless-wheel"), specialise=True, debug=False)
    if os.environ.get("LOCOMOTOR_UPDATE_SNAPSHOTS") == "1":
        SNAPSHOT.write_text(source)
    expected = SNAPSHOT.read_text()
    if source != expected:
        diff = "".join(difflib.unified_diff(expected.splitlines(True), source.splitlines(True),
                                            "snapshot", "generated", n=2))
        raise AssertionError("the generated module changed (LOCOMOTOR_UPDATE_SNAPSHOTS=1 rewrites the "
                             "snapshot after a deliberate change):\n" + diff[:4000])
