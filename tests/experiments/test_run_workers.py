"""A compare stopped by a signal takes its run workers with it (experiments/runs.start_run_worker).

The parent is killed with SIGKILL, which no handler sees; a worker started with the watch ends
within its poll, and one started without it (the control) trains on for nobody.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

SCRIPT = textwrap.dedent(
    """
    import multiprocessing, os, sys, time
    from concurrent.futures import ProcessPoolExecutor
    from marl_switch.experiments.runs import start_run_worker

    if __name__ == "__main__":
        watch = sys.argv[1] == "watch"
        executor = ProcessPoolExecutor(
            1,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=start_run_worker if watch else None,
            initargs=(os.getpid(), 0.2) if watch else (),
        )
        print(executor.submit(os.getpid).result(), flush=True)
        executor.submit(time.sleep, 120)
        time.sleep(120)
    """
)


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie left for a parent that never reaps it does not)."""
    status = Path(f"/proc/{pid}/status")
    try:
        state = next(line for line in status.read_text().splitlines() if line.startswith("State:"))
    except (FileNotFoundError, ProcessLookupError):
        return False
    return "Z" not in state.split()[1]


def worker_after_parent_killed(tmp_path: Path, mode: str, wait: float) -> tuple[int, bool]:
    script = tmp_path / "pool.py"
    script.write_text(SCRIPT)
    parent = subprocess.Popen([sys.executable, str(script), mode], stdout=subprocess.PIPE, text=True)
    assert parent.stdout is not None
    worker = int(parent.stdout.readline())
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + wait
    while alive(worker) and time.monotonic() < deadline:
        time.sleep(0.1)
    return worker, alive(worker)


@pytest.mark.skipif(not Path("/proc/self/status").is_file(), reason="reads process states from /proc")
def test_run_workers_end_when_their_parent_is_killed(tmp_path):
    _, survived = worker_after_parent_killed(tmp_path, "watch", wait=10.0)
    assert not survived
    control, control_survived = worker_after_parent_killed(tmp_path, "plain", wait=1.0)
    try:
        assert control_survived, "without the watch the worker should outlive its parent (the test's control)"
    finally:
        if alive(control):
            os.kill(control, signal.SIGKILL)
