"""Sphinx configuration for the cvxupdate documentation.

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html``
(after ``pip install -e ".[docs]"``). The pages are MyST markdown; their
``>>>`` examples also run as doctests under ``python -m pytest``.
"""

from __future__ import annotations

import sphinx.ext.autosummary

import cvxupdate

project = "cvxupdate"
author = "cvxupdate developers"
copyright = "cvxupdate developers"
release = cvxupdate.__version__
version = release

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
# Quotes and ellipses only: "--out", "--huge-pages" in the text stay two hyphens.
smartquotes_action = "qe"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]

# MyST: ``{include}`` of benchmarks/RESULTS.md, ```{toctree}`` etc.; heading anchors for links.
myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3

# API reference: one generated page per public object, named by its public path.
autosummary_generate = True
autosummary_imported_members = True
# The summaries in the tables are the docstrings' first sentences; the docstrings cite the
# paper as "(Eq. 7-11)", "(Fig. 2)", "Ref. 15": not the end of a sentence.
sphinx.ext.autosummary.WELL_KNOWN_ABBREVIATIONS = (
    *sphinx.ext.autosummary.WELL_KNOWN_ABBREVIATIONS,
    "Eq.",
    "Eqs.",
    "Fig.",
    "Ref.",
)
autodoc_typehints = "none"  # numpydoc's Parameters sections already give the types
add_module_names = True

# numpydoc: the class pages list their members through autosummary tables in the
# template, not numpydoc's own; no style validation of docstrings (not this build's job).
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_title = f"cvxupdate {release}"
html_theme_options = {
    "description": "Stiffness-matrix correction from modal test data",
    "fixed_sidebar": True,
    "page_width": "min(1400px, 96%)",
    "sidebar_width": "240px",
}
html_static_path = ["_static"]


def _skip_namedtuple_fields(app, what, name, obj, skip, options):
    """Leave out the NamedTuple field accessors ("Alias for field number N"); the
    class docstring's Attributes section already describes every field."""
    if (getattr(obj, "__doc__", None) or "").startswith("Alias for field number"):
        return True
    return None


def setup(app):
    app.connect("autodoc-skip-member", _skip_namedtuple_fields)
