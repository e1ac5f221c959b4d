"""Plain value types shared by the simulator and the pure modules above it (no pybullet here).

The task, domain, action and cube-motion functions and every config speak these types;
keeping them out of ``bullet.py`` lets a config be built, and the env package imported,
without loading the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
"""Positions, angles and increments: float64 numpy arrays."""


@dataclass(frozen=True, kw_only=True)
class Light:
    """TinyRenderer lighting: the direction light comes from, and its mix of terms."""

    direction: tuple[float, float, float] = (0.4, -0.3, 1.0)
    """Direction (x, y, z, world frame) the light comes from."""
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """RGB colour of the light, each in [0, 1]."""
    ambient: float = 0.6
    """Weight of the ambient term (light reaching every surface)."""
    diffuse: float = 0.35
    """Weight of the diffuse term (surfaces facing the light are brighter)."""
    specular: float = 0.05
    """Weight of the specular term (highlights)."""
