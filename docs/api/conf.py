"""Sphinx configuration of the hullnav API reference (docs/api/).

Build: ``python3 -m sphinx -W --keep-going -n -b html docs/api build/docs-api`` (tests/test_docs.py
runs it, warnings are errors).  The reference documents ``hullnav.__all__`` from the installed
package, the nanobind classes and functions of ``hullnav._core`` included; the docstrings are
numpydoc (NumPy's and SciPy's convention), read by the ``numpydoc`` extension.
"""

from __future__ import annotations

import inspect

from sphinx.util import inspect as sphinx_inspect

import hullnav

project = "hullnav"
author = "hullnav contributors"
copyright = "hullnav contributors"
release = version = hullnav.__version__

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",
]

# The package is imported as installed (the extension is compiled); nothing is mocked.
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_member_order = "groupwise"
autodoc_typehints = "none"  # numpydoc sections carry the types; nanobind's signatures carry them too
autodoc_docstring_signature = True  # nanobind puts "name(args) -> result" on the docstring's first line
autoclass_content = "both"  # the class docstring, then the constructor's (nanobind: its signature)


# nanobind's static methods are ``nanobind.nb_func`` objects in the class ``__dict__``: neither
# ``inspect.isroutine`` nor ``isinstance(x, staticmethod)`` holds, so autodoc would list
# ``Camera.paper`` as an attribute ``= <nanobind.nb_func object>``. Sphinx already knows
# ``nb_method`` (instance methods); teach it ``nb_func`` too (the workaround nanobind's author and
# sphinx-doc/sphinx#13868 point to).
def _is_nb_func(obj) -> bool:
    return type(obj).__module__ == "nanobind" and type(obj).__name__ == "nb_func"


_isroutine = sphinx_inspect.isroutine
_isstaticmethod = sphinx_inspect.isstaticmethod


def _isroutine_nb(obj):
    return _is_nb_func(obj) or _isroutine(obj)


def _isstaticmethod_nb(obj, cls=None, name=None):
    if cls is not None and name is not None and _is_nb_func(inspect.getattr_static(cls, name, None)):
        return True
    return _isstaticmethod(obj, cls, name)


sphinx_inspect.isroutine = _isroutine_nb
sphinx_inspect.isstaticmethod = _isstaticmethod_nb

numpydoc_show_class_members = False  # autodoc's :members: lists them once
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Nit-picky mode (-n) checks every cross-reference. The build is offline (no intersphinx
# inventories), so references to Python's, NumPy's and the standard library's objects cannot be
# resolved here: they are ignored by name. References into hullnav itself are still checked.
nitpick_ignore_regex = [
    (r"py:.*", r"(builtins\.)?(int|float|bool|str|bytes|object|list|tuple|dict|set|type|None|complex)"),
    (
        r"py:.*",
        r"(numpy|np|numpy\.typing|collections|collections\.abc|typing|os|pathlib|enum|array|"
        r"sqlite3|argparse|warnings|concurrent|datetime)(\..*)?",
    ),
    (r"py:.*", r"(ArrayLike|NDArray|Sequence|Iterable|Mapping|Callable|Any|Optional|Union|Path|PathLike)"),
    (
        r"py:.*",
        r"(ValueError|TypeError|RuntimeError|Exception|UserWarning|Warning|KeyError|OSError|"
        r"NotImplementedError|DeprecationWarning)",
    ),
    # Today's docstring of hullnav.select_from_image (src/hullnav/image/pipeline.py) refers to the
    # module constant MEASURED_HULL_TOL_PX, which is not public; remove this line once it is a
    # literal there (or public).
    ("py:data", "MEASURED_HULL_TOL_PX"),
]

html_theme = "pydata_sphinx_theme"
html_title = f"hullnav {release} API reference"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path: list[str] = []
html_show_sourcelink = False


def _strip_self(app, what, name, obj, options, signature, return_annotation):
    """nanobind writes ``self`` into a constructor's signature; a class signature has none.

    Sphinx passes only the first signature through this event, so an overloaded constructor's
    later signatures keep nanobind's ``self``."""
    if what in ("class", "exception") and signature and signature.startswith("(self"):
        signature = "(" + signature[len("(self") :].lstrip(", ")
    return signature, return_annotation


def _property_type(app, what, name, obj, options, lines):
    """A nanobind property without a docstring has only its getter's signature, ``(self) -> T``."""
    text = [line for line in lines if line.strip()]
    if what == "property" and len(text) == 1 and text[0].startswith("(self) -> "):
        lines[:] = [f"``{text[0][len('(self) -> ') :]}``"]


def setup(app):
    app.connect("autodoc-process-signature", _strip_self)
    app.connect("autodoc-process-docstring", _property_type, priority=400)  # before numpydoc (500)
