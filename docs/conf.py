"""Sphinx configuration: MyST Markdown pages, the API reference from the docstrings (NumPy
convention, through napoleon), and examples that run while the docs build (_ext/run_python.py).
Build: sphinx-build -W -b html docs docs/_build/html (warnings are errors; no network)."""
import inspect
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")  # no display while building

import granpack  # noqa: E402

project = "granpack"
author = "granpack contributors"
copyright = "granpack contributors, MIT licence"
version = release = granpack.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "run_python",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}  # autosummary writes .rst stubs
exclude_patterns = ["_build"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links

autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "member-order": "bysource", "show-inheritance": False}
autodoc_typehints = "none"  # the signatures and the Parameters sections say it
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_ivar = True  # dataclass fields are listed once, under Attributes

html_theme = "alabaster"
html_static_path = ["_static"]
html_theme_options = {"description": "random disk packings by sequential deposition",
                      "fixed_sidebar": True}
html_title = f"granpack {release}"


def _drop_inherited_docstrings(app, what, name, obj, options, lines):
    """A module constant has no docstring of its own: autodoc would show its type's (int's,
    tuple's); show only its value then (or its ``#:`` comment, which autodoc finds first)."""
    own = type(obj).__doc__
    if what in ("data", "attribute") and own and "\n".join(lines).strip() == inspect.cleandoc(own).strip():
        lines.clear()


def setup(app):
    app.connect("autodoc-process-docstring", _drop_inherited_docstrings)
