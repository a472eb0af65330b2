"""Sphinx's math (``:math:``, ``.. math::``, MyST's ``$...$`` and ``$$...$$``)
rendered at build time to SVG by matplotlib's mathtext, as ``sphinx.ext.imgmath``
does with LaTeX.

Why not MathJax or KaTeX: the pages must work offline and CI has no network
after the install, so a JavaScript renderer would have to be bundled (MathJax
is on no registry the project installs from as a Python package without a
server framework around it), and it would typeset every equation in every
reader's browser on every visit.  LaTeX (``imgmath``) is a system install of
hundreds of MB.  matplotlib is already a dependency of the package; mathtext
takes about 0.1 s an equation on the project's loaded 2-core machine, once:
each SVG is named by the hash of its source and kept in
``docs/_build/cache/math/``, so a warm build renders nothing.  The glyphs are
paths (no font needed to view them); the LaTeX source is the image's ``alt``
text.  mathtext knows TeX's math mode without environments: a display block
is split into lines at ``\\\\`` (alignment marks ``&`` dropped), and matrices
are written by their entries.
"""
from __future__ import annotations

import hashlib
import html
import os
import re
import shutil
from pathlib import Path

from docutils import nodes

FONT_SIZE = 13.0   # pt: a little over the theme's 16 px body text, as TeX's math sits
FONTSET = "cm"     # Computer Modern, as LaTeX sets it
_RENDER_VERSION = "1"


def _cache_dir() -> Path:
    docs = Path(__file__).resolve().parent.parent
    base = Path(os.environ.get("LOCOMOTOR_DOCS_CACHE", docs / "_build" / "cache"))
    return base / "math"


def render_svg(latex: str, folder: Path) -> tuple[str, float, float, float]:
    """(file name, width, height, depth in pt) of ``latex`` (math mode, no
    dollars) as an SVG in ``folder``, rendered once per source."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties

    key = hashlib.sha256(f"{_RENDER_VERSION}|{FONTSET}|{FONT_SIZE}|{latex}".encode()).hexdigest()[:20]
    name = f"{key}.svg"
    path, meta = folder / name, folder / f"{key}.depth"
    if not (path.is_file() and meta.is_file()):
        folder.mkdir(parents=True, exist_ok=True)
        with matplotlib.rc_context({"mathtext.fontset": FONTSET, "svg.hashsalt": key, "svg.fonttype": "path"}):
            tmp = folder / f".{key}.{os.getpid()}.svg"
            depth = mathtext.math_to_image(f"${latex}$", tmp, prop=FontProperties(size=FONT_SIZE), format="svg")
            # the date in the metadata would make every build's files differ
            text = re.sub(r"\s*<metadata>.*?</metadata>", "", tmp.read_text(), flags=re.S)
            tmp.write_text(text)
            tmp.replace(path)
        meta.write_text(f"{float(depth):.3f}")
    head = path.read_text()[:1000]
    width = float(re.search(r'width="([\d.]+)pt"', head).group(1))
    height = float(re.search(r'height="([\d.]+)pt"', head).group(1))
    return name, width, height, float(meta.read_text())


def _img(self, latex: str, css: str) -> str:
    name, width, height, depth = render_svg(latex, _cache_dir())
    out = Path(self.builder.outdir) / self.builder.imagedir / "math"
    out.mkdir(parents=True, exist_ok=True)
    if not (out / name).is_file():
        shutil.copyfile(_cache_dir() / name, out / name)
    src = f"{self.builder.imgpath}/math/{name}"
    style = f"width: {width:g}pt; height: {height:g}pt"
    if css == "lm-math":
        style += f"; vertical-align: {-depth:g}pt"
    return (f'<img class="{css}" src="{src}" alt="{html.escape(latex, quote=True)}" '
            f'style="{style}"/>')


def display_lines(source: str) -> list[list[str]]:
    """A display block's equations (separated by blank lines, as Sphinx's
    ``.. math::`` takes them), each as its lines (split at ``\\\\``, the
    ``aligned`` environment and ``&`` removed: mathtext sets one line)."""
    equations = []
    for block in re.split(r"\n\s*\n", source.strip()):
        block = re.sub(r"\\(begin|end)\{(aligned|align\*?|split|gathered)\}", "", block)
        lines = [" ".join(line.replace("&", " ").split()) for line in re.split(r"\\\\", block)]
        # display style, as LaTeX sets a display: full-size fractions
        lines = [re.sub(r"\\frac(?![a-z])", r"\\dfrac", line) for line in lines if line]
        if lines:
            equations.append(lines)
    return equations


def visit_math(self, node):
    self.body.append(_img(self, node.astext(), "lm-math"))
    raise nodes.SkipNode


def visit_displaymath(self, node):
    from sphinx.util.math import get_node_equation_number

    self.body.append(self.starttag(node, "div", CLASS="lm-math-display"))
    if node.get("number"):
        number = get_node_equation_number(self, node)
        self.body.append(f'<span class="eqno">({number})')
        self.add_permalink_ref(node, "Link to this equation")
        self.body.append("</span>")
    for lines in display_lines(node.astext()):
        self.body.append('<p class="lm-math-equation">')
        self.body.append("".join(_img(self, line, "lm-math-line") for line in lines))
        self.body.append("</p>")
    self.body.append("</div>\n")
    raise nodes.SkipNode


def setup(app):
    app.add_html_math_renderer("mathtext", (visit_math, None), (visit_displaymath, None))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
