"""The variants, one record each: what the env shows them, which networks act, how they are drawn.

``marl-switch train --variant NAME`` picks one; the comparison runs them in this table's
order, which is also the order of every figure's legend and table.

A variant says how its networks follow the cameras (``NetworkModes``), not which cameras there
are: the modes come from the task's camera names when a run is built (``VariantSpec.network_modes``),
so ``switching`` on three cameras has three networks. Besides the table, every camera of a task is
a single-camera variant of its own name (``variant_spec``): ``head`` and ``hand`` are in the table
with the paper's labels; a fixed camera ``front`` is the variant ``front``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, cast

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
NetworkModes = Literal["per-camera", "shared", "both", "blind", "state", "none"]
"""How a variant's learner modes follow the cameras the env reports (``info["camera"]``):
``per-camera``, one mode (network, target, buffer) per camera, named after it (Algorithm 1);
``shared``, one mode for every camera; ``both``, the one mode of the stacked images; ``blind`` and
``state``, one mode that reads no image; ``none``, no learner."""

SINGLE_CAMERA_COLORS = ("tab:olive", "navy", "teal", "goldenrod", "crimson", "indigo", "darkkhaki", "slategray")
"""Colours of the single-camera variants of cameras beyond the table's (``variant_color``)."""


@dataclass(frozen=True, kw_only=True)
class VariantSpec:
    """One variant."""

    name: str
    """A ``Variant``, or the name of the one camera a single-camera variant observes."""
    cameras: CameraSetup | None
    """The env's camera setup for this variant: ``switch``, ``both`` or a camera's name; None for a
    variant that reads no image (the env then renders its first camera, never read: ``camera_setup``)."""
    networks: NetworkModes
    """How its learner modes follow the cameras (``network_modes``)."""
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
    the joint angles): one network and replay buffer for every camera, against Algorithm 1's one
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

    def camera_setup(self, camera_names: tuple[str, ...]) -> CameraSetup:
        """The env's ``cameras`` for this variant in a world with ``camera_names``."""
        return camera_names[0] if self.cameras is None else self.cameras

    def reported_cameras(self, camera_names: tuple[str, ...]) -> tuple[str, ...]:
        """The values ``info["camera"]`` takes in this variant's env: every camera when it switches,
        ``both`` when it stacks them, else its one camera."""
        setup = self.camera_setup(camera_names)
        if setup == "switch":
            return camera_names
        return (setup,)

    def network_modes(self, camera_names: tuple[str, ...]) -> dict[str, str]:
        """Learner mode (one Q-network, target and replay buffer) of each camera the env reports,
        in the learner's mode order; empty for a variant that does not learn."""
        reported = self.reported_cameras(camera_names)
        if self.networks == "none":
            return {}
        if self.networks == "per-camera":
            return {camera: camera for camera in reported}
        return dict.fromkeys(reported, self.networks)  # one mode, named after the rule: shared, both, blind, state

    def modes(self, camera_names: tuple[str, ...]) -> tuple[str, ...]:
        """The learner's modes, in order (each gets its own network and buffer)."""
        return tuple(dict.fromkeys(self.network_modes(camera_names).values()))

    @property
    def learns(self) -> bool:
        return self.networks != "none"


VARIANT_SPECS: dict[str, VariantSpec] = {
    spec.name: spec
    for spec in (
        VariantSpec(
            name="switching",
            cameras="switch",
            networks="per-camera",
            image_input=True,
            label="state switching",
            color="C1",
        ),
        VariantSpec(
            name="random-switch",
            cameras="switch",
            networks="per-camera",
            image_input=True,
            camera_choice="random",
            label="random switching",
            color="C6",
        ),
        VariantSpec(
            name="rule-switch",
            cameras="switch",
            networks="per-camera",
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
            networks="shared",
            image_input=True,
            camera_input=True,
            in_default_comparison=False,
            label="switching, one network for every camera",
            color="C3",
        ),
        VariantSpec(
            name="extrinsic-switch",
            cameras="switch",
            networks="per-camera",
            image_input=True,
            switcher_reward="extrinsic",
            label="switching on r_ext",
            color="C8",
        ),
        VariantSpec(
            name="head",
            cameras="head",
            networks="per-camera",
            image_input=True,
            label="head camera only",
            color="C0",
        ),
        VariantSpec(
            name="hand",
            cameras="hand",
            networks="per-camera",
            image_input=True,
            label="hand camera only",
            color="C2",
        ),
        VariantSpec(
            name="both",
            cameras="both",
            networks="both",
            image_input=True,
            label="both cameras",
            color="C4",
        ),
        VariantSpec(
            name="blind",
            cameras=None,  # the env still renders its first camera; the network does not read it
            networks="blind",
            image_input=False,
            label="blind (joint angles only)",
            color="C5",
        ),
        VariantSpec(
            name="state",
            cameras=None,  # rendered but never read, as for blind
            networks="state",
            image_input=False,
            cube_state=True,
            label="privileged: cube position (upper bound)",
            color="C9",
        ),
        VariantSpec(
            name="random",
            cameras="switch",  # the random policy switches at random
            networks="none",
            image_input=False,
            label="random policy",
            color="0.5",
        ),
    )
}
"""Every variant, in display order."""

VARIANTS: tuple[Variant, ...] = cast(tuple[Variant, ...], tuple(VARIANT_SPECS))
"""The variants in display order (a test checks it is ``Variant``'s)."""

COMPARED_VARIANTS: tuple[Variant, ...] = tuple(name for name in VARIANTS if VARIANT_SPECS[name].in_default_comparison)
"""What a comparison runs unless told (``--variants``): every variant but the learner-design cells."""

SINGLE_CAMERA_VARIANTS: tuple[Variant, ...] = tuple(
    name for name in VARIANTS if VARIANT_SPECS[name].cameras == name and VARIANT_SPECS[name].networks == "per-camera"
)
"""The table's single-camera variants (``head``, ``hand``): each named after the camera it observes."""


def variant_spec(name: str, camera_names: tuple[str, ...]) -> VariantSpec:
    """The variant ``name`` in a world with ``camera_names``: the table's, or the single-camera
    variant of the camera called ``name``. Refuses a name that is neither, and a table
    single-camera variant whose camera the world lacks, naming both lists."""
    if name in SINGLE_CAMERA_VARIANTS and name not in camera_names:
        raise ValueError(
            f"variant {name!r} observes the camera {name!r}, which this task lacks (its cameras are "
            f"{list(camera_names)}); a single-camera variant is named after one of them"
        )
    if name in VARIANT_SPECS:
        return VARIANT_SPECS[name]
    if name in camera_names:
        return single_camera_spec(name)
    raise ValueError(
        f"unknown variant {name!r}; choose one of {list(VARIANTS)} or a camera of the task for that camera "
        f"alone ({list(camera_names)})"
    )


def compared_variants(camera_names: tuple[str, ...]) -> tuple[str, ...]:
    """What a comparison on a task with ``camera_names`` runs unless told: ``COMPARED_VARIANTS``
    without a table single-camera variant whose camera the task lacks, and with the single-camera
    variant of each of its other cameras after the table's (``head, hand, front``)."""
    kept = [name for name in COMPARED_VARIANTS if name not in SINGLE_CAMERA_VARIANTS or name in camera_names]
    others = [name for name in camera_names if name not in SINGLE_CAMERA_VARIANTS]
    last_single = max((kept.index(name) for name in SINGLE_CAMERA_VARIANTS if name in kept), default=len(kept) - 1)
    return (*kept[: last_single + 1], *others, *kept[last_single + 1 :])


def clashing_cameras(camera_names: tuple[str, ...]) -> list[str]:
    """The cameras named like a table variant of another kind (a camera ``blind``): their own
    single-camera variant could not be named, so a run refuses them."""
    return [name for name in camera_names if name in VARIANT_SPECS and name not in SINGLE_CAMERA_VARIANTS]


def single_camera_spec(camera: str) -> VariantSpec:
    """The variant that observes ``camera`` alone, with one network."""
    return VariantSpec(
        name=camera,
        cameras=camera,
        networks="per-camera",
        image_input=True,
        label=f"{camera} camera only",
        color=variant_color(camera),
    )


def variant_label(name: str) -> str:
    """A variant's name in figures and tables: the table's label, else that of a single-camera variant."""
    spec = VARIANT_SPECS.get(name)
    return spec.label if spec is not None else f"{name} camera only"


def variant_color(name: str) -> str:
    """A variant's colour: the table's, else one of ``SINGLE_CAMERA_COLORS`` fixed by the name (the same in
    every figure, whatever the camera's position in its task)."""
    spec = VARIANT_SPECS.get(name)
    if spec is not None:
        return spec.color
    return SINGLE_CAMERA_COLORS[sum(name.encode()) % len(SINGLE_CAMERA_COLORS)]


def is_single_camera(name: str) -> bool:
    """Whether the variant ``name`` observes one camera alone (``head``, ``hand``, or a camera's own name)."""
    return name in SINGLE_CAMERA_VARIANTS or name not in VARIANT_SPECS
