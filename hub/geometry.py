"""Batched rotation fitting: the shortest-arc (swing) rotation."""

from __future__ import annotations

import numpy as np

from hub.rotations import quat_to_matrix

__all__ = ["swing"]


def swing(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) the smallest rotation taking direction u to direction v (any lengths > 0)."""
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    axis = np.cross(u, v)
    w = 1.0 + np.sum(u * v, axis=-1, keepdims=True)
    opposite = w[..., 0] < 1e-9
    if np.any(opposite):  # u = -v: half a turn about any axis perpendicular to u
        other = np.where(np.abs(u[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
        perp = np.cross(u, other)
        axis = np.where(opposite[..., None], perp / np.linalg.norm(perp, axis=-1, keepdims=True), axis)
        w = np.where(opposite[..., None], 0.0, w)
    return quat_to_matrix(np.concatenate([axis, w], axis=-1))
