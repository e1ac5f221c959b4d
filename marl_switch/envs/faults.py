"""Camera faults: seeded processes that make a camera fail and recover during an episode.

Real multi-sensor robots lose sensors for a while: a camera drops out, freezes on its last
frame, or is swamped by noise (glare, a loose cable), and then comes back. Each camera here
has its own fault process, a two-state Markov chain over env steps: a working camera fails
with probability ``1 / mean_steps_between`` per step and a failed one recovers with
probability ``1 / mean_outage``; an episode starts in the chain's stationary distribution
(a camera is already failed at reset with probability ``mean_outage / (mean_steps_between +
mean_outage)``), so faults are no likelier at one step than another. ``mean_outage=inf``
never recovers: the camera is failed from reset on, the degenerate case of a constant
corruption (always-on noise, a dead camera).

A fault shows only in the image the camera delivers, never as an observation entry:

- ``blackout``: a constant black image; the env renders nothing for the camera;
- ``freeze``: the camera's frame at the step the fault began, repeated (nothing rendered
  after that step);
- ``noise``: Gaussian pixel noise of ``noise_level`` gray levels on the true image.

The fault processes draw from their own generators, seeded from the env's reset seed and
independent of the actions and of the env's other draws (the cube's start and motion are the
same with faults on as off), so every controller meets the same faults on the same seeded
episode. This module knows nothing of PyBullet: it works on the images ``sim`` captured.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from marl_switch.choices import check_choice, choices_of
from marl_switch.envs.domain import add_pixel_noise
from marl_switch.sim.cameras import CAMERA_NAMES, CameraName, Capture

FaultKind = Literal["none", "blackout", "freeze", "noise"]
FAULT_KINDS: tuple[FaultKind, ...] = choices_of(FaultKind)
"""Fault kinds in code order: the numeric infos' ``camera_fault_<camera>`` is the index here
(0 for a working camera)."""
NO_FAULT: FaultKind = "none"
BLACKOUT_LEVEL = 0
"""The gray level of every pixel of a blacked-out image."""
MAX_NOISE_LEVEL = 255.0


@dataclass(frozen=True, kw_only=True)
class CameraFaults:
    """One camera's fault process (see the module docstring)."""

    kind: FaultKind = NO_FAULT
    """What a failure does to the image: ``none`` (the camera never fails), ``blackout``,
    ``freeze`` or ``noise``."""
    mean_steps_between: float = 20.0
    """Mean steps a working camera runs before it fails (>= 1): the per-step failure
    probability is its inverse."""
    mean_outage: float = 5.0
    """Mean steps a failed camera stays failed (>= 1; ``inf``: it never recovers, a constant
    corruption from reset on)."""
    noise_level: float = 0.0
    """Standard deviation of a ``noise`` fault's pixel noise in gray levels, in (0, 255];
    only a ``noise`` fault has one (0 for the other kinds)."""

    def __post_init__(self) -> None:
        check_choice("CameraFaults.kind", self.kind, FaultKind)
        if not (isinstance(self.mean_steps_between, int | float) and self.mean_steps_between >= 1):
            raise ValueError(f"CameraFaults.mean_steps_between must be >= 1 step, got {self.mean_steps_between!r}")
        if not (isinstance(self.mean_outage, int | float) and self.mean_outage >= 1):
            raise ValueError(
                f"CameraFaults.mean_outage must be >= 1 step (inf: never recovers), got {self.mean_outage!r}"
            )
        if math.isinf(self.mean_steps_between):
            raise ValueError(
                "CameraFaults.mean_steps_between must be finite; a camera that never fails has kind 'none'"
            )
        if self.kind == "noise":
            if not 0 < self.noise_level <= MAX_NOISE_LEVEL:
                raise ValueError(
                    f"CameraFaults.noise_level must be in (0, {MAX_NOISE_LEVEL:g}] gray levels for a noise fault, "
                    f"got {self.noise_level!r}"
                )
        elif self.noise_level != 0:
            raise ValueError(
                f"CameraFaults.noise_level is only for kind 'noise'; kind {self.kind!r} needs 0, "
                f"got {self.noise_level!r}"
            )

    @property
    def enabled(self) -> bool:
        return self.kind != NO_FAULT

    @property
    def failure_probability(self) -> float:
        """Per-step probability that a working camera fails."""
        return 1.0 / self.mean_steps_between if self.enabled else 0.0

    @property
    def recovery_probability(self) -> float:
        """Per-step probability that a failed camera recovers (0 when it never does)."""
        return 0.0 if math.isinf(self.mean_outage) else 1.0 / self.mean_outage

    @property
    def fault_share(self) -> float:
        """The long-run share of steps on which the camera is failed (the chain's stationary
        probability of the failed state, which is also the chance of a fault at reset)."""
        if not self.enabled:
            return 0.0
        if math.isinf(self.mean_outage):
            return 1.0
        return self.mean_outage / (self.mean_steps_between + self.mean_outage)

    def describe(self) -> str:
        """One phrase, for tables: kind, rates and level."""
        if not self.enabled:
            return "no faults"
        level = f", noise {self.noise_level:g} gray levels" if self.kind == "noise" else ""
        if math.isinf(self.mean_outage):
            return f"{self.kind} always{level}"
        return (
            f"{self.kind} every {self.mean_steps_between:g} steps for {self.mean_outage:g} on average "
            f"({self.fault_share:.0%} of steps){level}"
        )


NO_FAULTS = CameraFaults()
"""The process of a camera that never fails."""
FIELD_CAMERA_NAMES: tuple[CameraName, ...] = CAMERA_NAMES
"""The cameras ``FaultConfig`` names by a field of their own (the default two)."""


@dataclass(frozen=True, kw_only=True)
class NamedCameraFaults(CameraFaults):
    """The fault process of the camera named ``camera``: any camera of ``SimConfig.cameras`` other
    than ``head`` and ``hand``, which have ``FaultConfig`` fields of their own."""

    camera: CameraName
    """The camera's name (``SimConfig.cameras``)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.camera, str) or not self.camera:
            raise ValueError(f"NamedCameraFaults.camera must be a camera's name, got {self.camera!r}")


@dataclass(frozen=True, kw_only=True)
class FaultConfig:
    """Each camera's fault process (off by default), by the camera's name: ``head`` and ``hand``
    by a field each, any other camera through ``by_name``; a camera named nowhere never fails."""

    head: CameraFaults = field(default_factory=CameraFaults)
    """The head camera's faults."""
    hand: CameraFaults = field(default_factory=CameraFaults)
    """The wrist (hand) camera's faults."""
    by_name: tuple[NamedCameraFaults, ...] = ()
    """The faults of other cameras (``SimConfig.cameras``' fixed ones), each named by its ``camera``."""

    def __post_init__(self) -> None:
        for name in FIELD_CAMERA_NAMES:
            if not isinstance(getattr(self, name), CameraFaults):
                raise TypeError(f"FaultConfig.{name} must be a CameraFaults, got {getattr(self, name)!r}")
        if not isinstance(self.by_name, tuple) or not all(isinstance(f, NamedCameraFaults) for f in self.by_name):
            raise TypeError(f"FaultConfig.by_name must be a tuple of NamedCameraFaults, got {self.by_name!r}")
        names = [faults.camera for faults in self.by_name]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ValueError(f"FaultConfig.by_name names each camera once; {repeated} appear more than once")
        fielded = sorted(set(names) & set(FIELD_CAMERA_NAMES))
        if fielded:
            raise ValueError(
                f"FaultConfig.by_name names {fielded}, which have fields of their own: give them as "
                + " and ".join(f"FaultConfig.{name}" for name in fielded)
            )

    def of(self, camera: CameraName) -> CameraFaults:
        """The fault process of the camera named ``camera`` (none for a camera without faults)."""
        if camera in FIELD_CAMERA_NAMES:
            faults: CameraFaults = getattr(self, camera)
            return faults
        return next((faults for faults in self.by_name if faults.camera == camera), NO_FAULTS)

    @property
    def faulty_cameras(self) -> tuple[CameraName, ...]:
        """The names of the cameras given faults."""
        named = (*FIELD_CAMERA_NAMES, *(faults.camera for faults in self.by_name))
        return tuple(name for name in named if self.of(name).enabled)

    @property
    def enabled(self) -> bool:
        return bool(self.faulty_cameras)


@dataclass(frozen=True, kw_only=True, eq=False)
class FaultState:
    """The fault processes' complete state (part of the env's saved state)."""

    failed: tuple[bool, ...]
    """Per camera (index order): failed now."""
    frozen: tuple[Capture | None, ...]
    """Per camera: the frame a freeze repeats, with the cube's pixels and centroid in it (None
    unless frozen)."""
    transitions: np.random.Generator
    pixels: np.random.Generator


def _stream(seed: int | None, index: int) -> np.random.Generator:
    """Generator ``index`` of the fault streams of ``seed``: children of the seed's
    ``SeedSequence``, so they never overlap the env's own ``default_rng(seed)`` stream."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(index + 1)[index])


class CameraFaultProcesses:
    """Every camera's fault process: which camera is failed now, and what that does to its image.

    Each step draws one uniform number per camera (in index order) from the transitions stream,
    faulty or not, so the faults of step k depend on the seed and k alone; the noise a noise
    fault adds comes from a second stream, so how often a noisy camera is looked through does
    not move later faults.
    """

    def __init__(self, config: FaultConfig, cameras: tuple[CameraName, ...] = CAMERA_NAMES) -> None:
        self.config = config
        self.cameras = cameras
        """The cameras' names, in index order."""
        self._index = {name: index for index, name in enumerate(cameras)}
        self._failed = [False] * len(cameras)
        self._frozen: list[Capture | None] = [None] * len(cameras)
        self._onset = [False] * len(cameras)
        self._transitions = _stream(None, 0)
        self._pixels = _stream(None, 1)

    def reset(self, seed: int | None) -> None:
        """Start an episode: reseed when ``seed`` is given (else go on with the same streams)
        and draw each camera's state from the stationary distribution."""
        if seed is not None:
            self._transitions, self._pixels = _stream(seed, 0), _stream(seed, 1)
        draws = self._transitions.random(len(self.cameras))
        for index, name in enumerate(self.cameras):
            self._failed[index] = bool(draws[index] < self.config.of(name).fault_share)
            self._onset[index] = self._failed[index]
            self._frozen[index] = None

    def step(self) -> None:
        """Advance every camera's chain by one step (nothing to draw when no camera can fail)."""
        if not self.config.enabled:
            return
        draws = self._transitions.random(len(self.cameras))
        for index, name in enumerate(self.cameras):
            faults = self.config.of(name)
            was_failed = self._failed[index]
            if was_failed:
                self._failed[index] = not draws[index] < faults.recovery_probability
            else:
                self._failed[index] = bool(draws[index] < faults.failure_probability)
            self._onset[index] = self._failed[index] and not was_failed
            if not self._failed[index]:
                self._frozen[index] = None

    def kind_now(self, camera: CameraName) -> FaultKind:
        """The camera's fault now (``none`` while it works)."""
        return self.config.of(camera).kind if self._failed[self._index[camera]] else NO_FAULT

    def kinds_now(self) -> dict[CameraName, FaultKind]:
        return {name: self.kind_now(name) for name in self.cameras}

    def needs_render(self, camera: CameraName) -> bool:
        """Whether the camera's true image is needed to make its image this step: not while it
        is blacked out, nor while it is frozen, except on the step the freeze began (the
        frame it then repeats)."""
        kind = self.kind_now(camera)
        if kind == "blackout":
            return False
        if kind == "freeze":
            return self._onset[self._index[camera]]
        return True

    def freeze_onset(self, camera: CameraName) -> bool:
        """Whether the camera froze this step (its frame now is the one it will repeat)."""
        return self.kind_now(camera) == "freeze" and self._onset[self._index[camera]]

    def hold(self, camera: CameraName, frame: Capture) -> None:
        """Keep ``frame`` (its image, and the cube's pixels and centroid in it) as what the
        frozen ``camera`` repeats."""
        image = np.array(frame.gray, copy=True)
        image.flags.writeable = False  # a saved state holds it: it must not change afterwards
        self._frozen[self._index[camera]] = dataclasses.replace(frame, gray=image)

    def frozen(self, camera: CameraName) -> Capture:
        frame = self._frozen[self._index[camera]]
        if frame is None:
            raise RuntimeError(f"the {camera} camera is not frozen on a frame")
        return frame

    @property
    def pixel_stream(self) -> np.random.Generator:
        """The generator of the faults' pixel noise (also the sensor noise of a frame that
        froze while no one looked through it, so that it never moves the env's own draws)."""
        return self._pixels

    def corrupt(self, camera: CameraName, image: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The image a noisy ``camera`` delivers instead of ``image``."""
        return add_pixel_noise(image, self.config.of(camera).noise_level, self._pixels)

    # -- saved state ----------------------------------------------------------------------------
    def save(self) -> FaultState:
        return FaultState(
            failed=tuple(self._failed),
            frozen=tuple(self._frozen),
            transitions=copy.deepcopy(self._transitions),
            pixels=copy.deepcopy(self._pixels),
        )

    def restore(self, state: FaultState) -> None:
        """Put back a state from ``save`` (saved between steps, when no onset is pending)."""
        if len(state.failed) != len(self.cameras) or len(state.frozen) != len(self.cameras):
            raise ValueError(f"a fault state holds one entry per camera {self.cameras}, got {state!r}")
        self._failed = list(state.failed)
        self._frozen = list(state.frozen)
        self._onset = [False] * len(self.cameras)
        self._transitions = copy.deepcopy(state.transitions)
        self._pixels = copy.deepcopy(state.pixels)


def blackout_image(shape: tuple[int, ...]) -> NDArray[np.uint8]:
    """What a blacked-out camera delivers."""
    return np.full(shape, BLACKOUT_LEVEL, dtype=np.uint8)


def fault_schedule(
    config: FaultConfig, seed: int, steps: int, cameras: tuple[CameraName, ...] = CAMERA_NAMES
) -> dict[CameraName, list[FaultKind]]:
    """Each camera's fault at the observations of the episode reset with ``seed``: entry k is the
    fault of the observation after k steps (0: the reset's), for k = 0 .. ``steps``.

    The faults depend on the seed alone, never on the actions, so this is what any env built
    with ``config`` meets on that episode, whatever it does: a learned run's logged cameras
    can be scored against it afterwards, without replaying the episode.
    """
    process = CameraFaultProcesses(config, cameras)
    process.reset(seed)
    schedule: dict[CameraName, list[FaultKind]] = {name: [process.kind_now(name)] for name in cameras}
    for _ in range(steps):
        process.step()
        for name in cameras:
            schedule[name].append(process.kind_now(name))
    return schedule
