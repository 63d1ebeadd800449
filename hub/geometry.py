"""Batched rotation fitting: the shortest-arc (swing) rotation, and analytic two-bone IK."""

from __future__ import annotations

import numpy as np

__all__ = ["swing", "two_bone", "reachable_at_height"]


def swing(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) the smallest rotation taking direction u to direction v (any lengths > 0).

    Rodrigues' form for unit u, v: R = c I + [a]x + a a^T / (1 + c), a = u x v, c = u . v, in numpy
    alone, written out for the few frames Dog Code's online retargeter has at a time (np.cross and
    np.linalg.norm cost more than the arithmetic there); u = -v gets half a turn about an axis
    perpendicular to u."""
    u = u / _norm(u)[..., None]
    v = v / _norm(v)[..., None]
    a = _cross(u, v)
    c = np.einsum("...i,...i->...", u, v)
    opposite = c < -1.0 + 1e-9
    out = a[..., :, None] * a[..., None, :] / np.where(opposite, 1.0, 1.0 + c)[..., None, None]
    out[..., [0, 1, 2], [0, 1, 2]] += c[..., None]
    out[..., 0, 1] -= a[..., 2]
    out[..., 0, 2] += a[..., 1]
    out[..., 1, 2] -= a[..., 0]
    out[..., 1, 0] += a[..., 2]
    out[..., 2, 0] -= a[..., 1]
    out[..., 2, 1] += a[..., 0]
    if np.any(opposite):  # half a turn about a unit axis n perpendicular to u: 2 n n^T - I
        other = np.where(np.abs(u[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
        n = _cross(u, other)
        n /= _norm(n)[..., None]
        half = 2.0 * n[..., :, None] * n[..., None, :] - np.eye(3)
        out = np.where(opposite[..., None, None], half, out)
    return out


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", x, x))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    u, v = np.broadcast_arrays(u, v)
    out = np.empty(u.shape)
    out[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    out[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    out[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return out


def two_bone(
    root: np.ndarray, target: np.ndarray, l1: float, l2: float, pole: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Analytic two-bone IK: (elbow, end) positions (..., 3) of a chain root -> elbow (l1) -> end (l2)
    reaching for ``target``, the elbow bending towards ``pole`` (a direction from the root); the
    reach is kept within 0.3 .. 0.999 of the chain's length, along the root -> target line."""
    reach = target - root
    norm = np.maximum(_norm(reach)[..., None], 1e-9)
    dist = np.clip(norm, 0.3 * (l1 + l2), 0.999 * (l1 + l2))
    axis = reach / norm
    bend = pole - np.einsum("...i,...i->...", pole, axis)[..., None] * axis
    bend /= np.maximum(_norm(bend)[..., None], 1e-9)
    along = (dist**2 + l1**2 - l2**2) / (2 * dist)
    elbow = root + axis * along + bend * np.sqrt(np.maximum(l1**2 - along**2, 0.0))
    return elbow, root + axis * dist


def reachable_at_height(root: np.ndarray, target: np.ndarray, length: float) -> np.ndarray:
    """``target`` (..., 3) pulled horizontally towards ``root`` until within ``length`` of it, its height kept
    (a leg that cannot reach a foothold steps shorter rather than lifting the foot)."""
    flat = np.sqrt(np.maximum(length**2 - (target[..., 2] - root[..., 2]) ** 2, 0.0))
    horizontal = target[..., :2] - root[..., :2]
    out = target.copy()
    out[..., :2] = root[..., :2] + horizontal * np.minimum(1.0, flat / np.maximum(_norm(horizontal), 1e-9))[..., None]
    return out
