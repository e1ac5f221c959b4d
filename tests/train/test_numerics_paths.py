"""The numerics paths of the learning claims really change the kernels a run computes with."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.train.numerics_paths import PATHS, VARIABLES, kernels, second_path


def capability_on(path: str) -> str:
    """torch's CPU capability in a fresh process with ``path``'s variables."""
    environment = {key: value for key, value in os.environ.items() if key not in VARIABLES}
    environment |= PATHS[path].environment
    code = "import json, torch; print(json.dumps(torch.backends.cpu.get_cpu_capability()))"
    done = subprocess.run([sys.executable, "-c", code], env=environment, capture_output=True, text=True, check=True)
    capability: str = json.loads(done.stdout)
    return capability


def test_the_default_path_runs_torch_without_simd_and_the_native_one_as_this_process_does():
    assert capability_on("default") == "DEFAULT"
    assert capability_on("native") == kernels()["capability"]


def test_the_avx2_path_caps_torch_at_avx2_where_the_cpu_has_more():
    native = kernels()["capability"]
    if not native.startswith(("AVX2", "AVX512")):
        pytest.skip(f"this CPU's torch capability is {native}: no AVX2 kernels to cap at")
    assert capability_on("avx2") == "AVX2"


def test_the_second_path_of_the_suite_is_never_the_native_one():
    assert second_path("AVX512") == "avx2"
    assert second_path("AVX512", convolutions=False) == "default"  # MKL's products are not capped at AVX2
    assert second_path("AVX2") == "avx"  # oneDNN's convolutions capped below the CPU's AVX2
    assert second_path("AVX2", convolutions=False) == "default"
    assert second_path("DEFAULT") == "threads2"
    assert PATHS["threads2"].learner_changes == {"threads": 2}


CONVOLUTION = """
import hashlib, torch
torch.manual_seed(0)
torch.set_num_threads(1)
net = torch.nn.Sequential(torch.nn.Conv2d(1, 8, 8, 4), torch.nn.ReLU(), torch.nn.Conv2d(8, 16, 4, 2))
x = torch.rand(4, 1, 80, 80)
y = net(x)
y.sum().backward()
parts = [y.detach().numpy().tobytes()] + [p.grad.numpy().tobytes() for p in net.parameters()]
print(hashlib.sha256(b"".join(parts)).hexdigest())
"""


def convolution_digest(path: str) -> str:
    """The digest of a small CNN's output and gradients in a fresh process on ``path``."""
    environment = {key: value for key, value in os.environ.items() if key not in VARIABLES}
    environment |= PATHS[path].environment
    done = subprocess.run(
        [sys.executable, "-c", CONVOLUTION], env=environment, capture_output=True, text=True, check=True
    )
    return done.stdout.strip()


def test_the_avx_path_rounds_convolutions_apart_from_the_avx2_kernels():
    """oneDNN capped at AVX (no FMA) sums the convolutions' products in another order and rounding
    than its AVX2 kernels: the same seeded forward and backward pass differs, so ``avx`` is a second
    numerics path for an AVX2 CPU (and a third for an AVX-512 one)."""
    native = kernels()["capability"]
    if not native.startswith(("AVX2", "AVX512")):
        pytest.skip(f"this CPU's torch capability is {native}: no AVX2 kernels to cap below")
    assert convolution_digest("avx") != convolution_digest("avx2")
    assert convolution_digest("avx2") == convolution_digest("avx2")  # the digest itself is repeatable
