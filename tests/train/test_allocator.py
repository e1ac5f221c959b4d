"""The allocator tuning: applied on glibc Linux, only in processes marl-switch owns."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

from marl_switch.cli import main

GLIBC = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"


@pytest.mark.skipif(not GLIBC, reason="mallopt is glibc's")
def test_keep_freed_memory_sets_both_thresholds_on_glibc() -> None:
    code = "from marl_switch.train.allocator import keep_freed_memory; print(keep_freed_memory())"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "True"


def test_cli_called_with_argv_leaves_the_callers_allocator_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[str] = []
    monkeypatch.setattr("marl_switch.cli.keep_freed_memory", lambda: calls.append("called"))
    with pytest.raises(SystemExit):
        main(["--help"])
    assert calls == []
    monkeypatch.setattr(sys, "argv", ["marl-switch", "plot", "/nonexistent/results"])
    main()  # the console script's call: this process is the command's
    assert calls == ["called"]
