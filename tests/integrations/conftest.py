"""AgileRL and BenchMARL tests run in their own environments (see requirements.py)."""

from __future__ import annotations

import importlib.util

from tests.integrations.requirements import OWN_ENVIRONMENTS

collect_ignore = [
    name
    for name, modules in OWN_ENVIRONMENTS.items()
    if any(importlib.util.find_spec(module) is None for module in modules)
]
"""Not collected (rather than skipped) where their library is missing: .ci/run runs them elsewhere."""
