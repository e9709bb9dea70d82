"""Sphinx configuration of shearopt's documentation.

Build (from the repository root, after ``pip install -e ".[docs]"``)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Sphinx with numpydoc: the docstrings are written in the numpydoc style (the scientific
Python convention, as in numpy, scipy and python-control), autosummary writes one page per
public name, and sphinx-gallery runs every example in docs/examples/ at each build, so an
example that no longer runs fails the build.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import shearopt  # noqa: E402

# the examples draw with the non-interactive backend, one process, no progress bars
os.environ.setdefault("MPLBACKEND", "agg")

project = "shearopt"
author = "shearopt developers"
copyright = "shearopt developers"  # noqa: A001
version = release = shearopt.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "shearopt_docs",
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "**/README.rst"]
root_doc = "index"

# one page per public name (autosummary), docstrings in numpydoc style
# the pages with autosummary tables (explicit: api/public.rst is written by this file)
autosummary_generate = ["api/index.rst", "api/public.rst"]
autosummary_imported_members = True
autosummary_ignore_module_all = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types and units
numpydoc_show_class_members = False  # the class template lists the members itself
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

# the gallery: every example runs at each build; its figures are embedded in its page
sphinx_gallery_conf = {
    "examples_dirs": ["examples"],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "matplotlib_animations": False,
    "reference_url": {},
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "min_reported_time": 1,
}

# w''' is a third derivative, not a curly quote
smartquotes = False

html_theme = "furo"
html_title = f"shearopt {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

# the CLI pages and the page of shearopt.__all__, from the code (docs/_ext/shearopt_docs.py)
import shearopt_docs  # noqa: E402

shearopt_docs.generate(HERE)
# the class template writes these without an index entry (duplicate canonical names)
autosummary_context = {
    "no_index": shearopt_docs.aliased_classes(shearopt_docs.stage_modules(HERE)),
}
