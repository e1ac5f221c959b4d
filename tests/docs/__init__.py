"""Tests of the documentation. The site's extensions (docs/_ext) are importable from here on:
repo_links is the one parser of links, shared by the site build and the README's link test."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "docs" / "_ext"))
