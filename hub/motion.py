"""Motion: a skeleton moving over time, in the DESIGN.md frame (Z up, X forward, Y left, metres)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hub.errors import MotionValueError
from hub.skeleton import Skeleton

__all__ = ["Motion", "normalize_fps"]


def normalize_fps(fps: float) -> int | float:
    """An integer rate when ``fps`` is within 0.1 % of one (BVH's ``Frame Time: 0.0166667`` is 60)."""
    fps = float(fps)
    if not np.isfinite(fps) or fps <= 0:
        raise MotionValueError(f"frame rate must be a positive number, got {fps}")
    nearest = round(fps)
    return int(nearest) if nearest > 0 and abs(fps - nearest) <= 1e-3 * nearest else fps


@dataclass(eq=False)
class Motion:
    """Joint rotations and a root trajectory on a skeleton.

    Attributes:
        skeleton: the kinematic tree.
        fps: frames per second (int where the source rate is an integer, else float).
        root_positions: (T, 3) float64, metres, world frame: the root joint's position.
        rotations: (T, J, 4) float64 unit quaternions xyzw: each joint's rotation relative to
            its parent (the root's is its world rotation). End Sites hold the identity.
        local_translations: (T, J, 3) float64 metres or None: per-frame translation of each
            joint from its parent, for sources with position channels on every joint (Bandai
            Namco BVH). None means the skeleton's rest offsets.
        meta: where the motion came from (``source_format``, ``source_path``, ``units``,
            ``rotation_orders`` for BVH writing, ...). Free-form, JSON-serialisable.
    """

    skeleton: Skeleton
    fps: int | float
    root_positions: np.ndarray
    rotations: np.ndarray
    local_translations: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.fps = normalize_fps(self.fps)
        self.root_positions = np.asarray(self.root_positions, dtype=np.float64)
        self.rotations = np.asarray(self.rotations, dtype=np.float64)
        T, J = self.rotations.shape[0] if self.rotations.ndim else 0, self.skeleton.num_joints
        if self.rotations.shape != (T, J, 4) or self.root_positions.shape != (T, 3):
            raise MotionValueError(
                f"rotations must be (T, {J}, 4) and root_positions (T, 3); got {self.rotations.shape} "
                f"and {self.root_positions.shape}"
            )
        if self.local_translations is not None:
            self.local_translations = np.asarray(self.local_translations, dtype=np.float64)
            if self.local_translations.shape != (T, J, 3):
                raise MotionValueError(f"local_translations must be ({T}, {J}, 3), got {self.local_translations.shape}")
        for name in ("root_positions", "rotations", "local_translations"):
            value = getattr(self, name)
            if value is not None and not np.isfinite(value).all():
                frame = int(np.argwhere(~np.isfinite(value))[0][0])
                raise MotionValueError(f"{name} has NaN or infinite values (first at frame {frame})")
        norms = np.linalg.norm(self.rotations, axis=-1)
        if T and np.abs(norms - 1).max() > 1e-3:
            raise MotionValueError(
                f"rotations must be unit quaternions; norms range {norms.min():.4f}..{norms.max():.4f}"
            )

    @property
    def num_frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return max(self.num_frames - 1, 0) / self.fps

    def translations(self) -> np.ndarray:
        """(T, J, 3) metres: per-frame translation of each joint from its parent (rest offsets if none given)."""
        if self.local_translations is not None:
            return self.local_translations
        return np.broadcast_to(self.skeleton.offsets, (self.num_frames, self.skeleton.num_joints, 3))

    def positions(self) -> np.ndarray:
        """(T, J, 3) metres, world frame: forward kinematics of every joint and End Site."""
        from hub.kinematics import forward_kinematics

        return forward_kinematics(self.skeleton, self.rotations, self.root_positions, self.local_translations)[0]

    def depth_first(self) -> Motion:
        """The same motion with joints in depth-first order (a no-op when already so)."""
        order = self.skeleton.depth_first_order()
        if order == list(range(self.skeleton.num_joints)):
            return self
        lt = None if self.local_translations is None else self.local_translations[:, order]
        return replace(
            self, skeleton=self.skeleton.reordered(order), rotations=self.rotations[:, order], local_translations=lt
        )

    def slice(self, start: int, stop: int) -> Motion:
        """Frames [start, stop) as a new Motion."""
        lt = None if self.local_translations is None else self.local_translations[start:stop].copy()
        return replace(
            self,
            root_positions=self.root_positions[start:stop].copy(),
            rotations=self.rotations[start:stop].copy(),
            local_translations=lt,
            meta=dict(self.meta),
        )
