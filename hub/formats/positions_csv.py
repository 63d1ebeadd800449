"""Joint positions as CSV: one row per frame, ``frame,time_s,<joint>_x,<joint>_y,<joint>_z,...``,
metres, DESIGN.md world frame (Z up, X forward, Y left)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hub.io import atomic_write_text
from hub.motion import Motion

__all__ = ["write_positions_csv", "read_positions_csv"]


def write_positions_csv(motion: Motion, path: str | Path) -> None:
    """Write FK positions of every joint and End Site, atomically, 6 decimals (micrometres)."""
    pos = motion.positions().reshape(motion.num_frames, -1)
    header = ["frame", "time_s"] + [f"{n}_{a}" for n in motion.skeleton.names for a in "xyz"]
    lines = [",".join(header)]
    lines += [f"{k},{k / motion.fps:.6f}," + ",".join(f"{v:.6f}" for v in row) for k, row in enumerate(pos)]
    atomic_write_text(path, "\n".join(lines) + "\n")


def read_positions_csv(path: str | Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(joint names, times (T,), positions (T, J, 3)) from a file written by ``write_positions_csv``."""
    text = Path(path).read_text().splitlines()
    header = text[0].split(",")
    names = [h[:-2] for h in header[2::3]]
    data = np.array([[float(v) for v in line.split(",")] for line in text[1:]])
    return names, data[:, 1], data[:, 2:].reshape(len(data), -1, 3)
