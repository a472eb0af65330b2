"""The code examples of the README and the documentation run as tests.

Every fenced block whose language is ``python`` runs, the blocks of one page
in order in one namespace (a page's later examples build on its earlier
ones), in a fresh folder, so that an example that breaks fails CI.  Blocks
that are not meant to run say so by their fence language (``sh``,
``text``, ``pycon``...).  A traceback names the Markdown file and line.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)


def pages() -> list[Path]:
    """README.md and every hand-written page of the site (docs/models/*.md are
    merged into the generated model pages and hold no examples to run)."""
    docs = ROOT / "docs"
    found = [ROOT / "README.md", *sorted(docs.glob("*.md")), *sorted((docs / "guide").glob("*.md"))]
    return [p for p in found if p.is_file()]


def python_blocks(text: str) -> list[tuple[int, str]]:
    """(line of the block's first code line, 1-based; code) of each ``python`` fence."""
    return [(text.count("\n", 0, m.start(1)) + 1, m.group(1)) for m in FENCE.finditer(text)]


def run_page(path: Path, text: str | None = None) -> int:
    """Run the page's python blocks in order; returns how many ran."""
    text = path.read_text() if text is None else text
    namespace: dict = {"__name__": "__doc_example__"}
    blocks = python_blocks(text)
    for line, code in blocks:
        # padded so that a traceback's line numbers are the Markdown file's
        exec(compile("\n" * (line - 1) + code, str(path), "exec"), namespace)
    return len(blocks)


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("page", [p for p in pages() if python_blocks(p.read_text())],
                         ids=lambda p: os.path.relpath(p, ROOT))
def test_page_examples_run(page, in_tmp):
    assert run_page(page) >= 1


def test_collector_finds_blocks_and_skips_other_languages():
    text = "intro\n```python\nx = 1\n```\n```sh\nexit 1\n```\n```python\ny = x + 1\n```\n"
    blocks = python_blocks(text)
    assert [line for line, _ in blocks] == [3, 9]
    assert [code for _, code in blocks] == ["x = 1\n", "y = x + 1\n"]


def test_a_broken_example_fails_with_its_markdown_line(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# t\n\n```python\nx = 1\n```\n\ntext\n\n```python\nassert x == 2, 'wrong'\n```\n")
    with pytest.raises(AssertionError, match="wrong") as info:
        run_page(page)
    assert info.traceback[-1].lineno + 1 == 10  # pytest's line numbers are 0-based


def test_every_documented_page_is_collected():
    names = {os.path.relpath(p, ROOT) for p in pages()}
    assert "README.md" in names
    assert {"docs/guide/first-gait.md", "docs/guide/writing-a-model.md"} <= names
