"""Training curves of one run, from its metric rows.

Figures are drawn on matplotlib ``Figure`` objects and written through the Agg canvas
(``savefig`` to a PNG), never through pyplot: importing this module, or the trainer,
leaves the user's matplotlib backend (their own plots, ``render_mode="human"``) alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure


def moving_average(values: Sequence[float], window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (shorter at the start), nan-aware."""
    array = np.asarray(values, dtype=np.float64)
    out = np.empty_like(array)
    for index in range(len(array)):
        chunk = array[max(0, index - window + 1) : index + 1]
        out[index] = np.nanmean(chunk) if np.isfinite(chunk).any() else np.nan
    return out


def plot_training(rows: Sequence[dict[str, Any]], path: Path, *, title: str, window: int = 10) -> Path:
    """Return, tracking error, success and camera use over episodes; saved as PNG."""
    rows = sorted(rows, key=lambda row: row["episode"])  # a run with several envs logs them as they end
    episodes = [row["episode"] for row in rows]
    fractions = [column for column in rows[0] if column.endswith("_fraction")] if rows else ["hand_fraction"]
    default_cameras = fractions == ["hand_fraction"]  # the paper's pair: one line, as before K cameras
    panels = (
        ("return_ext", "cumulative extrinsic reward (m)"),
        ("tracking_error", "tracking error (eq. 15)"),
        ("success", "success rate"),
        (
            "camera use",
            "fraction of steps on the hand camera" if fractions == ["hand_fraction"] else "fraction of steps",
        ),
    )
    figure = Figure(figsize=(10, 6.5))
    axes = figure.subplots(2, 2, sharex=True)
    for axis, (column, label) in zip(axes.flat, panels, strict=True):
        if column == "camera use" and not default_cameras:  # a line per camera but the first
            for index, fraction in enumerate(fractions):
                values = [row[fraction] for row in rows]
                camera = fraction.removesuffix("_fraction")
                axis.plot(episodes, moving_average(values, window), color=f"C{index + 1}", label=f"{camera} camera")
            axis.legend(loc="best", fontsize=8)
        else:
            values = [row[fractions[0] if column == "camera use" else column] for row in rows]
            if column != "success":
                axis.plot(episodes, values, color="0.75", linewidth=0.8, label="per episode")
            axis.plot(episodes, moving_average(values, window), color="C1", linewidth=1.8, label=f"mean of {window}")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel("episode")
    axes[0, 0].legend(loc="best", fontsize=8)
    figure.suptitle(title)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    return path
