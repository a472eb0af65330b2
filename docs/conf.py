"""Sphinx configuration: Markdown pages (MyST), numpydoc docstrings, the
pydata theme (numpy's, scipy's, xarray's), and the pages generated from the
package (``_ext/locomotor_pages.py``)."""
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))

import locomotor  # noqa: E402

project = "locomotor"
copyright = "the locomotor authors"
release = version = locomotor.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx_click",
    "locomotor_pages",
    "mathtext_math",
    "guide_outputs",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
# docs/models/*.md are merged into the generated model pages, not pages themselves
exclude_patterns = ["_build", "models/*.md", "Thumbs.db", ".DS_Store"]
suppress_warnings = ["myst.header"]

# $...$ and $$...$$ are Sphinx math, which mathtext_math renders to SVG at build time
myst_enable_extensions = ["colon_fence", "deflist", "attrs_inline", "dollarmath"]
html_math_renderer = "mathtext"
myst_heading_anchors = 3

autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "pydata_sphinx_theme"
html_title = f"locomotor {release}"
html_static_path = ["_static"]
html_css_files = ["locomotor.css"]
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_end": ["theme-switcher"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
# without a default the theme's script logs "invalid theme mode" on a first visit
html_context = {"default_mode": "auto"}
html_show_sourcelink = False
html_copy_source = False
