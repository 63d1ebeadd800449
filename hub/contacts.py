"""Foot-contact detection from joint positions."""

from __future__ import annotations

import numpy as np

from hub.errors import MotionValueError

__all__ = ["foot_contacts", "planar_speed"]


def planar_speed(positions: np.ndarray, fps: float) -> np.ndarray:
    """(T, ...) horizontal speed in m/s of positions (T, ..., 3), by central differences."""
    if positions.shape[0] < 2:
        return np.zeros(positions.shape[:-1])
    velocity = np.gradient(positions[..., :2], 1.0 / fps, axis=0)
    return np.linalg.norm(velocity, axis=-1)


def foot_contacts(
    positions: np.ndarray,
    fps: float,
    feet: list[int],
    *,
    height_threshold: float = 0.05,
    speed_threshold: float = 0.4,
    ground: float = 0.0,
) -> np.ndarray:
    """(T, F) bool: a foot is in contact when it is below ``height_threshold`` m above the ground
    AND moves slower than ``speed_threshold`` m/s horizontally.

    Args:
        positions: (T, J, 3) metres, world frame (Z up).
        fps: frame rate of ``positions``.
        feet: joint indices of the contact points (for the dog: the four toe End Sites).

    Choice: 5 cm and 0.4 m/s; the dog's toe End Sites lie within -0.6..+1.2 cm of the ground at
    their lowest (SOURCES.md) and a planted paw slides far below 0.4 m/s.
    """
    if positions.ndim != 3 or positions.shape[-1] != 3:
        raise MotionValueError(f"positions must be (T, J, 3), got {positions.shape}")
    foot = positions[:, feet]
    low = (foot[..., 2] - ground) < height_threshold
    slow = planar_speed(foot, fps) < speed_threshold
    return low & slow
