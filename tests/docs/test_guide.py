"""The guide's tables name what the code has: a preset added to the code must reach the guide."""

from __future__ import annotations

import re

from marl_switch.agents.presets import DEFAULT_PRESET, PRESETS
from marl_switch.envs.presets import TASK_PRESETS
from tests.docs.pages import DOCS


def test_the_training_page_lists_every_learner_preset_and_marks_the_default():
    page = (DOCS / "guide" / "training.md").read_text()
    listed = re.findall(r"^\| `([a-z-]+)` \|", page, flags=re.MULTILINE)
    assert listed == list(PRESETS)
    assert f"| `{DEFAULT_PRESET}` | **the default**" in page


def test_the_configuration_page_names_every_task_preset():
    page = (DOCS / "guide" / "configuration.md").read_text()
    missing = [name for name in TASK_PRESETS if f'"{name}"' not in page and f"`{name}`" not in page]
    assert missing == []
