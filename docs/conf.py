"""Sphinx configuration: the API reference from the numpydoc docstrings, with the docs/ pages.

Build: ``sphinx-build -W docs docs/_build/html`` (``pip install ".[docs]"``);
``tests/test_docs_build.py`` builds it with warnings as errors.
"""

import os
import sys

# the checkout's casbeam when it is not installed (an installed one is used as it is)
sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..")))
os.environ.setdefault("MPLBACKEND", "Agg")

import casbeam  # noqa: E402

project = "casbeam"
author = "casbeam developers"
copyright = "casbeam developers, BSD-3-Clause"  # noqa: A001 (Sphinx's name)
release = version = casbeam.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "img", "Thumbs.db", ".DS_Store"]

# autodoc: the names each stage lists in its __all__, in source order, signatures unwrapped
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc's Parameters section states the types and units
autodoc_preserve_defaults = True
autodoc_mock_imports = []

# numpydoc: no autosummary tables of class members (those need stub pages)
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

# MyST: the Markdown pages of docs/ (GitHub-flavoured tables, heading anchors for links)
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3

html_theme = "alabaster"
html_static_path = []
html_title = f"casbeam {release}"


# ------------------------------------------------------------------------------ docstrings
# The docstrings are written to read well as plain text (``help()``, Jupyter's ``?``), where
# magnitudes are |S|, |Wp|; reStructuredText reads |x| as a substitution.  Escape the bars
# of a magnitude (outside inline literals and doctest lines) before numpydoc parses them.
import re  # noqa: E402

_MAGNITUDE = re.compile(r"(?<![\\|`\w])\|(?=[^\s|`])([^|`\n]*?[^\s|`\\])\|(?![|`\w])")
_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def _escape_magnitudes(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        if line.lstrip().startswith((">>>", "...")) or "|" not in line:
            continue
        if line.lstrip().startswith("|") and line.rstrip().endswith("|"):
            continue  # a table row or a line block
        parts = _LITERAL.split(line)
        lines[i] = "".join(p if k % 2 else _MAGNITUDE.sub(r"\\|\1\\|", p)
                           for k, p in enumerate(parts))


# A constant that a subpackage re-exports (``casbeam.sensitivity.SENSITIVITY_PARAMETERS``) has
# its ``#:`` doc comment in the module that defines it, where autodoc, documenting the
# subpackage, does not look: find it there, so the constant is documented with its comment.
_STAGES = ("casbeam.errors", "casbeam.beam", "casbeam.elastica", "casbeam.fem", "casbeam.modal",
           "casbeam.sensitivity", "casbeam.lti", "casbeam.hinf", "casbeam.control",
           "casbeam.plotting", "casbeam.io", "casbeam.paper", "casbeam.reproduction",
           "casbeam.report", "casbeam.cli")


def _constant_docs() -> dict:
    import importlib
    import inspect

    from sphinx.pycode import ModuleAnalyzer

    found = {}
    for stage in _STAGES:
        pkg = importlib.import_module(stage)
        for name in getattr(pkg, "__all__", ()):
            obj = getattr(pkg, name)
            if inspect.ismodule(obj) or inspect.isclass(obj) or callable(obj):
                continue
            # a stage's own constants autodoc documents; those of its submodules it misses
            for modname in sorted(m for m in sys.modules if m.startswith(stage + ".")):
                try:
                    docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
                except Exception:  # noqa: BLE001 (a module without source: nothing to read)
                    continue
                if ("", name) in docs:
                    found[f"{stage}.{name}"] = [ln for ln in docs[("", name)]]
                    break
    return found


_CONSTANTS: dict = {}


def _constants_section(app, docname, source):
    """Append the documented constants of every stage to the API page (generated: no list
    to keep up to date by hand)."""
    if docname != "api":
        return
    out = ["", "Constants of the subpackages", "----------------------------", "",
           "The data the subpackages export (SI units), with their definitions.", ""]
    for name in _CONSTANTS:
        out += [f".. autodata:: {name}", "   :no-value:", ""]
    source[0] += "\n".join(out)


def _constant_docstring(app, what, name, obj, options, lines):
    if what in ("data", "attribute") and name in _CONSTANTS:
        lines[:] = list(_CONSTANTS[name])


def setup(app):
    _CONSTANTS.update(_constant_docs())
    app.connect("source-read", _constants_section)
    app.connect("autodoc-process-docstring", _constant_docstring, priority=300)
    app.connect("autodoc-process-docstring", _escape_magnitudes, priority=400)
