"""The guide's examples with their output: each ``python`` block of a guide
page is run when the site is built, the blocks of a page in order in one
namespace (as ``tests/test_doc_examples.py`` runs them), and what it printed
and the figures it drew or wrote follow it on the page.

A page's run is cached with the model pages (``locomotor_pages._cached``),
keyed by the page's text and the code its examples use (the package modules
they import and those modules' dependencies, ``code_keys``), so a warm build
runs nothing and an edit elsewhere in the package runs nothing either; a page
whose run is not in the cache (code it uses changed) is read again.  An example that raises fails the build (a warning under ``-W``), as
it fails the tests.
"""
from __future__ import annotations

import contextlib
import inspect
import io
import os
import re
from pathlib import Path

import code_keys
import locomotor_pages as pages

DOCS_DIR = Path(__file__).resolve().parent.parent
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*\n", re.S | re.M)
IMAGES = (".png", ".svg", ".gif")
PAGES = "guide/"          # the docnames whose examples run
MAX_OUTPUT_LINES = 40     # a longer output is cut, saying how much


def _run_key(text: str) -> str:
    """The page's text and the code its examples use."""
    code = "\n".join(m.group(1) for m in FENCE.finditer(text))
    try:
        roots = code_keys.roots_of_source(code)
    except SyntaxError:     # the run fails and says so; the text alone keys it
        roots = set()
    return code_keys.key_of(roots, text, _RUN_PAGE_SOURCE)


def _run_page(docname: str, text: str, folder: Path) -> dict:
    """Run the page's python blocks in ``folder``: per block, its printed
    output and the images it made (open figures saved, files written)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    namespace: dict = {"__name__": "__doc_example__"}
    blocks = []
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        for k, match in enumerate(FENCE.finditer(text)):
            before = {p for p in folder.rglob("*") if p.suffix in IMAGES}
            line = text.count("\n", 0, match.start(1))
            # the page's own path, absolute: the examples run in another folder, and
            # locomotor reads a model function's source through it (inspect, linecache)
            code = compile("\n" * line + match.group(1), str(DOCS_DIR / f"{docname}.md"), "exec")
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(code, namespace)
            images = sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                            if p.suffix in IMAGES and p not in before)
            for n in plt.get_fignums():
                name = f"figure-{k}-{n}.png"
                plt.figure(n).savefig(folder / name, dpi=80, bbox_inches="tight")
                images.append(name)
            plt.close("all")
            blocks.append({"output": out.getvalue(), "images": images})
    finally:
        os.chdir(cwd)
    return {"docname": docname, "blocks": blocks}


_RUN_PAGE_SOURCE = inspect.getsource(_run_page)


def _output_markdown(block: dict, image_dir: str) -> str:
    parts = []
    output = block["output"].rstrip()
    if output:
        lines = output.splitlines()
        if len(lines) > MAX_OUTPUT_LINES:
            lines = lines[:MAX_OUTPUT_LINES] + [f"... ({len(lines) - MAX_OUTPUT_LINES} more lines)"]
        parts.append("```{code-block} text\n:class: lm-output\n:caption: Output\n\n" + "\n".join(lines) + "\n```\n")
    for image in block["images"]:
        parts.append(f"![{image}]({image_dir}/{image})\n")
    return "\n".join(parts)


def with_outputs(docname: str, text: str, warn) -> str:
    """The page's Markdown with each python block followed by its output."""
    if not FENCE.search(text):
        return text
    record, folder = pages._cached("guide", docname.replace("/", "-"), _run_key(text),
                                   lambda f: _run_page(docname, text, f))
    if not record.get("ok"):
        warn(f"docs/{docname}.md: an example failed: {record['error']}\n{record.get('traceback', '')}")
        return text
    target = pages.GENERATED / "guide" / docname.replace("/", "-")
    pages._copy_assets(folder, target, [i for b in record["blocks"] for i in b["images"]])
    image_dir = os.path.relpath(target, (pages.DOCS / docname).parent).replace(os.sep, "/")
    blocks = iter(record["blocks"])
    return FENCE.sub(lambda m: m.group(0) + "\n" + _output_markdown(next(blocks), image_dir), text)


def _cached_run_missing(docname: str, srcdir: Path) -> bool:
    path = srcdir / f"{docname}.md"
    if not path.is_file():
        return False
    text = path.read_text()
    folder = pages.CACHE / "guide" / docname.replace("/", "-") / _run_key(text)
    return bool(FENCE.search(text)) and not (folder / "record.json").is_file()


def setup(app):
    from sphinx.util import logging

    logger = logging.getLogger(__name__)

    def on_source_read(app, docname, source):
        if docname.startswith(PAGES) and pages.in_subset(docname):
            source[0] = with_outputs(docname, source[0], logger.warning)

    def on_outdated(app, env, added, changed, removed):
        # the package changed under an unchanged page: its outputs are stale
        return [d for d in env.found_docs if d.startswith(PAGES) and pages.in_subset(d) and d not in added | changed
                and _cached_run_missing(d, Path(app.srcdir))]

    app.connect("source-read", on_source_read)
    app.connect("env-get-outdated", on_outdated)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":      # run one page: python docs/_ext/guide_outputs.py guide/first-gait
    import sys

    sys.path.insert(0, str(pages.ROOT))
    name = sys.argv[1]
    print(with_outputs(name, (pages.DOCS / f"{name}.md").read_text(), print))
