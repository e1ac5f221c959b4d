"""Learning happens: short runs do what a user needs of the learner, on held-out episodes.

Each test trains one claim of ``learning_claims.py`` at seed 0 (the setting and why it is
simpler than the default are there) and asserts every outcome of it, on this CPU's kernels and,
in a process of its own, on a second numerics path (``numerics_paths.py``), so that a claim that
held only on the CPU it was written on fails on any CPU. Each docstring gives the claim's figures
over seeds and numerics paths and its worst margin, measured with
``python -m benchmarks.learning_test_margins --seeds 0 1 2 3 4 5 6 7 8 9 --paths native avx2 default``
on a 2-core AMD EPYC with AVX-512 (rows in results/learning/test-margins.csv; the trials that
chose each budget, and the CPUs and paths, in results/learning/test-margins.md; margin = (figure -
threshold) / |threshold|). The random reference returns -0.235 m on the 10 held-out episodes on
every path. Rerun the script after changing a claim.
"""

from __future__ import annotations

import pytest

from tests.train.learning_claims import (
    CLAIMS,
    HEAD_REWARD,
    STATE_CLOSED_LOOP,
    SWITCHING_REWARD,
    Claim,
    Outcome,
    outcomes,
)
from tests.train.numerics_paths import kernels, run_claim, second_path


def assert_holds(found: list[Outcome], where: str) -> None:
    assert all(outcome.holds for outcome in found), f"{where}: " + "; ".join(outcome.describe() for outcome in found)


def assert_claim(claim: Claim, folder) -> None:
    assert_holds(outcomes(claim, 0, folder), "native kernels")


def test_single_camera_dqn_earns_clearly_more_reward_than_random(tmp_path):
    """Head-only, 200 episodes, 8 updates per trigger (the ``replay`` preset's ratio): greedy return
    above the random policy's by more than 0.25 m, i.e. the flange ends clearly closer to the cube.

    With the averaged policy, seeds 0-9 native (AVX-512) and 0-4 each on the AVX2 and the no-SIMD
    path: 0.50 to 0.66 m above random, worst margin +99 % (avx2, seed 2); the final online weights
    held on all 20 too. Before the average, at 150 episodes seed 9 collapsed (-0.33 m on an AVX2
    machine), and with the paper's one update per trigger 3 of 10 seeds failed.
    """
    assert_claim(HEAD_REWARD, tmp_path)


def test_switching_dqn_earns_clearly_more_reward_than_random(tmp_path):
    """Switching, 300 episodes, 4 updates per trigger: greedy return above the random policy's by
    more than 0.25 m. (It replaces a claim on the eq. 15 tracking error, which a policy that moved
    away from the cube, return -1.08 m, could pass.)

    With the averaged policy (``policy_average`` 0.01), seeds 0-9 on the native AVX-512, the AVX2
    and the no-SIMD path: 30 of 30 hold, 0.53 to 0.68 m above random but one 0.28 m (path
    ``default``, seed 4): worst margin +14 %, under the 20 % aim (the next worst is +111 %). It
    is not made a majority of 3 seeds: that would add two runs on each path, about 3 minutes to
    the suite. At the final online weights the same runs failed on 5 of 30, 4 of them on the
    native AVX-512 path (docs/learning.md section 11).
    """
    assert_claim(SWITCHING_REWARD, tmp_path)


def test_a_privileged_learner_closes_the_loop_which_an_open_loop_policy_cannot(tmp_path):
    """The privileged ``state`` variant (the cube's position beside the joint angles), 4 updates
    per trigger, 150 episodes: the closed-loop verdict (each held-out episode beside a twin with
    another cube: actions that differ, a final flange that follows the cube), which an open-loop
    policy cannot get, and a return above 0.1 m.

    With the averaged policy, seeds 0-9 native (AVX-512) and 0-4 each on the AVX2 and the no-SIMD
    path, all closed-loop: follow gain 0.31 to 1.16 against the verdict's 0.25, worst margin +23 %
    (seed 0, the claim's thinnest part; its AVX2 runs equal its native ones to the last digit, so
    the second path here is the no-SIMD one); action divergence 0.78 to 0.94 against 0.05; return
    0.35 to 0.44 m against 0.1.
    """
    assert_claim(STATE_CLOSED_LOOP, tmp_path)


@pytest.mark.parametrize("name", sorted(CLAIMS))
def test_every_claim_holds_on_a_second_numerics_path(name, tmp_path):
    """The same claim at seed 0 on a numerics path other than this CPU's own (``second_path``: for a
    CNN the AVX2 kernels on an AVX-512 CPU and oneDNN capped at AVX on an AVX2 one, no SIMD
    otherwise; tests/train/numerics_paths.py), in a process of its own: a claim whose outcome held
    only on the CPU it was written on fails here, on any CPU. The margins over seeds and paths are
    in results/learning/test-margins.md."""
    native = kernels()
    path = second_path(native["capability"], convolutions=CLAIMS[name].config.variant_spec.image_input)
    result = run_claim(name, 0, path, tmp_path)
    assert result["kernels"] != native or path == "threads2", result["kernels"]  # the path's variables took
    assert_holds([Outcome(**fields) for fields in result["outcomes"]], f"numerics path {path}")
