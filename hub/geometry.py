"""Batched rotation fitting: the shortest-arc (swing) rotation, and analytic two-bone IK."""

from __future__ import annotations

import numpy as np

__all__ = ["swing", "two_bone", "reachable_at_height"]


def swing(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) the smallest rotation taking direction u to direction v (any lengths > 0).

    Rodrigues' form R = I + [a]x + [a]x^2 / (1 + c), a = u x v, c = u . v (unit u, v), in numpy
    alone (it runs per frame in Dog Code's online retargeter); u = -v gets half a turn about an
    axis perpendicular to u."""
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    a = np.cross(u, v)
    c = np.sum(u * v, axis=-1)
    opposite = c < -1.0 + 1e-9
    k = np.zeros((*a.shape[:-1], 3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -a[..., 2], a[..., 1], -a[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = a[..., 2], -a[..., 1], a[..., 0]
    out = np.eye(3) + k + (k @ k) / np.where(opposite, 1.0, 1.0 + c)[..., None, None]
    if np.any(opposite):  # half a turn about a unit axis n perpendicular to u: 2 n n^T - I
        other = np.where(np.abs(u[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
        n = np.cross(u, other)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        half = 2.0 * n[..., :, None] * n[..., None, :] - np.eye(3)
        out = np.where(opposite[..., None, None], half, out)
    return out


def two_bone(root: np.ndarray, target: np.ndarray, l1: float, l2: float, pole: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Analytic two-bone IK: (elbow, end) positions (..., 3) of a chain root -> elbow (l1) -> end (l2)
    reaching for ``target``, the elbow bending towards ``pole`` (a direction from the root); the
    reach is kept within 0.3 .. 0.999 of the chain's length, along the root -> target line."""
    reach = target - root
    norm = np.maximum(np.linalg.norm(reach, axis=-1, keepdims=True), 1e-9)
    dist = np.clip(norm, 0.3 * (l1 + l2), 0.999 * (l1 + l2))
    axis = reach / norm
    bend = pole - np.sum(pole * axis, axis=-1, keepdims=True) * axis
    bend /= np.maximum(np.linalg.norm(bend, axis=-1, keepdims=True), 1e-9)
    along = (dist**2 + l1**2 - l2**2) / (2 * dist)
    elbow = root + axis * along + bend * np.sqrt(np.maximum(l1**2 - along**2, 0.0))
    return elbow, root + axis * dist


def reachable_at_height(root: np.ndarray, target: np.ndarray, length: float) -> np.ndarray:
    """``target`` (..., 3) pulled horizontally towards ``root`` until within ``length`` of it, its height kept
    (a leg that cannot reach a foothold steps shorter rather than lifting the foot)."""
    flat = np.sqrt(np.maximum(length**2 - (target[..., 2] - root[..., 2]) ** 2, 0.0))
    horizontal = target[..., :2] - root[..., :2]
    out = target.copy()
    out[..., :2] = root[..., :2] + horizontal * np.minimum(1.0, flat / np.maximum(np.linalg.norm(horizontal, axis=-1), 1e-9))[..., None]
    return out
