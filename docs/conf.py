"""Sphinx configuration of the marl-switch site (Sphinx, furo and MyST, as PettingZoo and Gymnasium)."""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

project = "marl-switch"
author = "marl-switch developers"
copyright = "2026, marl-switch developers"

extensions = ["myst_parser", "autodoc2", "repo_links", "cli_reference"]
html_theme = "furo"
html_title = "marl-switch"
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 4
exclude_patterns = ["_build", "sensor-value/**"]

autodoc2_packages = [{"path": "../marl_switch", "auto_mode": True}]
autodoc2_docstring_parser_regexes = [(r".*", "myst")]
autodoc2_render_plugin = "myst"
# The reference is for users: public names only, each on the class that defines it.
autodoc2_hidden_objects = ["private", "dunder", "inherited"]
