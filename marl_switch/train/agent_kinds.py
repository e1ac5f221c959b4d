"""The agent kinds, one record each: what the env shows them, which networks act, how they are drawn.

``marl-switch train --agent KIND`` picks one; the comparison runs them in this table's
order, which is also the order of every figure's legend and table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from marl_switch.envs.config import SensorMode

AgentKind = Literal["switching", "head", "hand", "both", "blind", "random"]


@dataclass(frozen=True, kw_only=True)
class AgentKindSpec:
    """One agent kind."""

    name: AgentKind
    sensor_mode: SensorMode
    """The env's sensor mode for this kind."""
    network_modes: dict[str, str]
    """Learner mode (one Q-network, target and replay buffer) of each camera the env reports
    (``info["camera"]``: ``head``, ``hand`` or ``both``), in the learner's mode order; empty for
    a kind that does not learn."""
    image_input: bool
    """Whether its networks read the image (all learning kinds but ``blind``)."""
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


AGENT_KIND_SPECS: dict[AgentKind, AgentKindSpec] = {
    spec.name: spec
    for spec in (
        AgentKindSpec(
            name="switching",
            sensor_mode="switch",
            network_modes={"head": "head", "hand": "hand"},
            image_input=True,
            label="state switching",
            color="C1",
        ),
        AgentKindSpec(
            name="head",
            sensor_mode="head",
            network_modes={"head": "head"},
            image_input=True,
            label="head camera only",
            color="C0",
        ),
        AgentKindSpec(
            name="hand",
            sensor_mode="hand",
            network_modes={"hand": "hand"},
            image_input=True,
            label="hand camera only",
            color="C2",
        ),
        AgentKindSpec(
            name="both",
            sensor_mode="both",
            network_modes={"both": "both"},
            image_input=True,
            label="both cameras",
            color="C4",
        ),
        AgentKindSpec(
            name="blind",
            sensor_mode="head",  # the env still renders the head camera; the network does not read it
            network_modes={"head": "blind"},
            image_input=False,
            label="blind (joint angles only)",
            color="C5",
        ),
        AgentKindSpec(
            name="random",
            sensor_mode="switch",  # the random policy switches at random
            network_modes={},
            image_input=False,
            label="random policy",
            color="0.5",
        ),
    )
}
"""Every agent kind, in display order."""

AGENT_KINDS: tuple[AgentKind, ...] = tuple(AGENT_KIND_SPECS)
"""The kinds in display order (a test checks it is ``AgentKind``'s)."""
