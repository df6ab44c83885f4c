"""Sphinx configuration of marse's API reference: ``sphinx-build -W -b html docs/api OUT``."""

project = "marse"
author = "marse contributors"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon"]
# The docstrings are NumPy style (``Parameters``, ``Returns``, ``Attributes`` sections).
napoleon_google_docstring = False
# Types go beside the parameters a docstring describes, not into long signatures.
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
autodoc_member_order = "bysource"
html_theme = "alabaster"
