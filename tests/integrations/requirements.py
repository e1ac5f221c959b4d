"""Each integration test module needs its library: skipped without it, except in CI.

``.ci/run`` installs every library (AgileRL and BenchMARL in environments of their own),
so under CI (``CI`` set, as the CI runner does) a missing library is an error, never a
silent skip.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

import pytest

OWN_ENVIRONMENTS = {"test_agilerl.py": ("agilerl", "peft"), "test_benchmarl.py": ("benchmarl",)}
"""Test modules whose library can't be installed beside the main extras: .ci/run runs them
in their own virtual environments (docs/integrations.md)."""


def require(module: str, reason: str) -> ModuleType:
    """``pytest.importorskip(module)``, or a plain import (an error if missing) under CI."""
    if os.environ.get("CI"):
        return importlib.import_module(module)
    found: ModuleType = pytest.importorskip(module, reason=reason)
    return found
