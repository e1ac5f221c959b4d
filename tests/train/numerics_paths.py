"""Numerics paths: one CPU made to round like other CPUs, to run the learning claims on each.

A learning claim's outcome is fixed per platform, not across platforms: PyTorch, oneDNN and
numpy choose their SIMD kernels at run time from the CPU's instruction sets, and another kernel
sums in another order. After a few dozen updates that rounding difference flips a greedy action,
the replay data part, and the run becomes another draw of the same random process
(docs/learning.md section 11). A claim that holds on one CPU only is caught where it is written by
running it on several paths here:

- ``native``: this CPU's own kernels (AVX-512 where the CPU has it);
- ``avx2``: PyTorch's and oneDNN's AVX2 kernels and numpy without its AVX-512 dispatch, as an
  AVX2-only CPU runs (on such a CPU, the same as ``native``);
- ``default``: no SIMD in PyTorch's own kernels (``ATEN_CPU_CAPABILITY=default``), oneDNN capped
  at SSE4.1 and numpy at its baseline: a path no common CPU takes natively, different from both;
- ``avx``: as ``avx2``, but oneDNN, which runs the convolutions, capped at AVX (no FMA, no AVX2):
  its products and sums round apart, so the CNN's numbers differ from the AVX2 kernels' from the
  first update, at nearly their speed;
- ``threads2``: the native kernels with two torch threads instead of the claims' one, which
  splits reductions differently.

The suite runs each claim natively and on ``second_path``; the margins script runs any of them.

The variables are read once, when torch and numpy load, so a path runs in a fresh process
(``run_claim``); the child reports the kernels it got, so a row says what it ran on.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

NUMPY_AVX512_DISPATCH = "X86_V4 AVX512_ICL AVX512_SPR"
NUMPY_SIMD_DISPATCH = f"X86_V3 {NUMPY_AVX512_DISPATCH}"
"""numpy 2's dispatch targets beyond its x86-64-v2 baseline (names it does not know are ignored)."""


@dataclass(frozen=True)
class NumericsPath:
    """Environment variables set before torch and numpy load, and learner fields changed."""

    name: str
    environment: dict[str, str] = field(default_factory=dict)
    learner_changes: dict[str, Any] = field(default_factory=dict)


PATHS: dict[str, NumericsPath] = {
    path.name: path
    for path in (
        NumericsPath("native"),
        NumericsPath(
            "avx2",
            {
                "ATEN_CPU_CAPABILITY": "avx2",
                "ONEDNN_MAX_CPU_ISA": "AVX2",
                "NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512_DISPATCH,
            },
        ),
        NumericsPath(
            "default",
            {
                "ATEN_CPU_CAPABILITY": "default",
                "ONEDNN_MAX_CPU_ISA": "SSE41",
                "NPY_DISABLE_CPU_FEATURES": NUMPY_SIMD_DISPATCH,
            },
        ),
        NumericsPath(
            "avx",
            {
                "ATEN_CPU_CAPABILITY": "avx2",
                "ONEDNN_MAX_CPU_ISA": "AVX",
                "NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512_DISPATCH,
            },
        ),
        NumericsPath("threads2", learner_changes={"threads": 2}),
    )
}


def second_path(native_capability: str, *, convolutions: bool = True) -> str:
    """The path the suite runs a learning claim on beside the native one, for a CPU whose torch
    capability is ``native_capability``: one that rounds differently from it, so that a claim that
    held only on the CPU it was written on fails there. For a network with a CNN trunk: ``avx2`` on
    an AVX-512 CPU (as fast as the native kernels: 1.1-1.8 minutes a switching run against 2.7-3.0
    on ``default``, side by side in results/learning/test-margins.csv) and ``avx`` on an AVX2 CPU
    (1.6-2.0 minutes a claim run against native's 1.4-1.6 and ``default``'s 3.0-3.8, side by side
    in results/learning/test-margins-avx2-machine.csv). A network without convolutions (the
    ``state`` variant) computes its products in MKL, whose kernels none of these variables cap:
    its ``avx2`` runs came out the same to the last digit as its native ones, so it takes
    ``default``. ``threads2`` where the native kernels are already torch's ``default`` ones."""
    if native_capability == "DEFAULT":
        return "threads2"
    if convolutions and native_capability.startswith("AVX512"):
        return "avx2"
    if convolutions and native_capability.startswith("AVX2"):
        return "avx"
    return "default"


VARIABLES = ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "NPY_DISABLE_CPU_FEATURES")


def kernels() -> dict[str, str]:
    """What this process computes with: torch's CPU capability and the variables that chose it."""
    import torch

    return {
        "capability": torch.backends.cpu.get_cpu_capability(),
        **{name: os.environ.get(name, "") for name in VARIABLES},
    }


def run_claim(claim: str, seed: int, path: str, folder: Path) -> dict[str, Any]:
    """Train and judge ``claim`` at ``seed`` on numerics ``path`` in a fresh process (in ``folder``):
    {"outcomes": [Outcome fields...], "kernels": kernels()} of the child."""
    chosen = PATHS[path]
    environment = {key: value for key, value in os.environ.items() if key not in VARIABLES}
    environment |= chosen.environment
    root = Path(__file__).resolve().parents[2]
    environment["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), environment.get("PYTHONPATH", "")]))
    command = [sys.executable, "-m", "tests.train.learning_claims", claim, str(seed), path, str(folder)]
    done = subprocess.run(command, env=environment, cwd=root, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"claim {claim} at seed {seed} on path {path} failed:\n{done.stderr[-4000:]}")
    result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return result
