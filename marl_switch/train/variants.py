"""The variants, one record each: what the env shows them, which networks act, how they are drawn.

``marl-switch train --variant NAME`` picks one; the comparison runs them in this table's
order, which is also the order of every figure's legend and table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from marl_switch.agents.config import SwitcherReward
from marl_switch.envs.config import CameraSetup

Variant = Literal[
    "switching",
    "random-switch",
    "rule-switch",
    "shared-switch",
    "extrinsic-switch",
    "head",
    "hand",
    "both",
    "blind",
    "state",
    "random",
]
CameraChoice = Literal["learned", "random", "rule"]


@dataclass(frozen=True, kw_only=True)
class VariantSpec:
    """One variant."""

    name: Variant
    cameras: CameraSetup
    """The env's camera setup for this variant."""
    network_modes: dict[str, str]
    """Learner mode (one Q-network, target and replay buffer) of each camera the env reports
    (``info["camera"]``: ``head``, ``hand`` or ``both``), in the learner's mode order; empty for
    a variant that does not learn."""
    image_input: bool
    """Whether its networks read the image (all learning variants but ``blind`` and ``state``)."""
    cube_state: bool = False
    """Whether its networks read the true cube position (x, y) beside the joint angles: the
    privileged ``state`` variant, an upper bound for the RL machinery, never a baseline."""
    camera_choice: CameraChoice = "learned"
    """Who picks the camera of a switching variant: ``learned``, the switcher head's (epsilon-)greedy
    choice; ``random``, uniform at random every step from the policy's own seeded generator (the
    switcher head is still trained, on the random switches, so that the shared trunk gets the
    same gradients as in ``switching``, but its choice is never used); ``rule``, diagnose's
    switching-perception rule (``control.controllers``: keep a camera while it sees the cube,
    else look where the estimate lies), which reads the observed camera's segmentation mask, so
    the variant is a diagnostic (the switcher head is trained on the rule's switches)."""
    diagnostic: bool = False
    """Reads more than the agents' observations (``rule``): never a result."""
    camera_input: bool = False
    """Its one network reads which camera the image came from (a one-hot over the cameras beside
    the joint angles): one network and replay buffer for both cameras, against Algorithm 1's one
    per mode."""
    in_default_comparison: bool = True
    """Whether ``compare`` runs it when no ``--variants`` are named (the learner-design cells of
    docs/learning.md are run by name)."""
    switcher_reward: SwitcherReward = "intrinsic"
    """What the switcher head learns from (``LearnerConfig.switcher_reward``, which a run of this
    variant holds)."""
    label: str
    """Name in figures and tables."""
    color: str
    """Matplotlib colour of its curves and bars."""

    @property
    def modes(self) -> tuple[str, ...]:
        """The learner's modes, in order (each gets its own network and buffer)."""
        return tuple(dict.fromkeys(self.network_modes.values()))

    @property
    def learns(self) -> bool:
        return bool(self.network_modes)


VARIANT_SPECS: dict[Variant, VariantSpec] = {
    spec.name: spec
    for spec in (
        VariantSpec(
            name="switching",
            cameras="switch",
            network_modes={"head": "head", "hand": "hand"},
            image_input=True,
            label="state switching",
            color="C1",
        ),
        VariantSpec(
            name="random-switch",
            cameras="switch",
            network_modes={"head": "head", "hand": "hand"},
            image_input=True,
            camera_choice="random",
            label="random switching",
            color="C6",
        ),
        VariantSpec(
            name="rule-switch",
            cameras="switch",
            network_modes={"head": "head", "hand": "hand"},
            image_input=True,
            camera_choice="rule",
            diagnostic=True,
            in_default_comparison=False,
            label="rule switching (diagnostic: the camera from the segmentation mask)",
            color="C7",
        ),
        VariantSpec(
            name="shared-switch",
            cameras="switch",
            network_modes={"head": "shared", "hand": "shared"},
            image_input=True,
            camera_input=True,
            in_default_comparison=False,
            label="switching, one network for both cameras",
            color="C3",
        ),
        VariantSpec(
            name="extrinsic-switch",
            cameras="switch",
            network_modes={"head": "head", "hand": "hand"},
            image_input=True,
            switcher_reward="extrinsic",
            label="switching on r_ext",
            color="C8",
        ),
        VariantSpec(
            name="head",
            cameras="head",
            network_modes={"head": "head"},
            image_input=True,
            label="head camera only",
            color="C0",
        ),
        VariantSpec(
            name="hand",
            cameras="hand",
            network_modes={"hand": "hand"},
            image_input=True,
            label="hand camera only",
            color="C2",
        ),
        VariantSpec(
            name="both",
            cameras="both",
            network_modes={"both": "both"},
            image_input=True,
            label="both cameras",
            color="C4",
        ),
        VariantSpec(
            name="blind",
            cameras="head",  # the env still renders the head camera; the network does not read it
            network_modes={"head": "blind"},
            image_input=False,
            label="blind (joint angles only)",
            color="C5",
        ),
        VariantSpec(
            name="state",
            cameras="head",  # rendered but never read, as for blind
            network_modes={"head": "state"},
            image_input=False,
            cube_state=True,
            label="privileged: cube position (upper bound)",
            color="C9",
        ),
        VariantSpec(
            name="random",
            cameras="switch",  # the random policy switches at random
            network_modes={},
            image_input=False,
            label="random policy",
            color="0.5",
        ),
    )
}
"""Every variant, in display order."""

VARIANTS: tuple[Variant, ...] = tuple(VARIANT_SPECS)
"""The variants in display order (a test checks it is ``Variant``'s)."""

COMPARED_VARIANTS: tuple[Variant, ...] = tuple(
    name for name, spec in VARIANT_SPECS.items() if spec.in_default_comparison
)
"""What a comparison runs unless told (``--variants``): every variant but the learner-design cells."""
