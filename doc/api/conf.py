"""Sphinx configuration of compacta's Python API reference (scripts/build_api_docs.sh builds it).

The pages document the modules as they import: the package from py/ and the compiled engine _compacta from
the build's python/ folder, both on PYTHONPATH (the script sets it as ctest and build/bin/compacta do)."""
project = "compacta"
author = "the compacta developers"

extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary"]

# One page per module, generated at build time from _templates/autosummary/module.rst (autosummary's template
# for a module, found there first), so a module that is
# added, moved or removed needs no edit here.
autosummary_generate = True
templates_path = ["_templates"]
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
# A module's __all__ lists what it re-exports; documenting those again would describe one object twice.
autodoc_ignore_module_all = True
# autosummary imports every submodule to list it; compacta.__main__ would run the command line. Mocked, it is
# left out of the pages.
autodoc_mock_imports = ["compacta.__main__"]

# The docstrings are plain text read with help() as well: `single backquotes` mark code or a formula there
# (`compacta compact`, `|r|_inf / f_mean <= tol`), so they are shown as code.
default_role = "literal"
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_theme_options = {"page_width": "1100px", "sidebar_width": "260px"}
html_static_path = []
