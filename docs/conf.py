"""Sphinx configuration of the stinv documentation (built by scripts/docs.sh)."""

from __future__ import annotations

import stinv

project = "stinv"
author = "stinv developers"
copyright = "stinv developers"
release = stinv.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_generated/*.md", "_generated/reproduce/*"]  # generated pieces are included by the pages
myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3
smartquotes = False  # keep --out-dir and quotes as written

# The Python API: numpydoc renders the docstrings; members in source order.
autodoc_member_order = "bysource"
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_title = f"stinv {release}"
html_static_path: list[str] = []
html_theme_options = {
    "description": "stable inversion for non-minimum-phase tracking",
    "fixed_sidebar": True,
    "page_width": "1180px",
    "sidebar_width": "230px",
}
html_show_sourcelink = False
