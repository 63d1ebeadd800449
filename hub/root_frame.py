"""The root-centric frame of Dog Code (section 5.0.1).

"The origin is the projection of the smoothed hip position onto the ground plane, the up-axis is
the global up-axis, and the forward axis is aligned with the character's facing direction."

Choices (the paper does not give them):
- Smoothing: a Gaussian filter over time with sigma ``smoothing_s`` = 0.1 s (one stride of a
  trotting dog is about 0.4 s, so the step bob is removed but turns are kept), edges reflected.
- Facing direction: forward = left x up, where "left" is the mean of (left - right) over the
  limb-root pairs (left/right pairs whose parent is not itself sided: the dog's shoulders and
  upper legs, the human's shoulders and hips), projected on the ground and smoothed like the hips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from hub.errors import MotionValueError
from hub.motion import Motion
from hub.rotations import matrix_to_quat, quat_to_matrix
from hub.skeleton import Skeleton

__all__ = ["RootFrame", "limb_root_pairs", "root_frame", "to_root_centric", "yaw_matrix"]

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class RootFrame:
    """Per-frame root-centric frame.

    Attributes:
        origin: (T, 3) metres, world: ground projection of the smoothed hips (z = 0).
        heading: (T,) radians: yaw of the facing direction about world Z (0 = +X).
    """

    origin: np.ndarray
    heading: np.ndarray

    def rotation(self) -> np.ndarray:
        """(T, 3, 3): the frame's axes in world coordinates (columns forward, left, up)."""
        return yaw_matrix(self.heading)


def yaw_matrix(yaw: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations about Z by ``yaw`` radians."""
    c, s = np.cos(yaw), np.sin(yaw)
    m = np.zeros((*np.shape(yaw), 3, 3))
    m[..., 0, 0], m[..., 0, 1], m[..., 1, 0], m[..., 1, 1], m[..., 2, 2] = c, -s, s, c, 1.0
    return m


def limb_root_pairs(skeleton: Skeleton) -> list[tuple[int, int]]:
    """Left/right pairs whose parent is a central joint: where the limbs attach."""
    sided = {n for pair in skeleton.left_right for n in pair}
    pairs = []
    for left, right in skeleton.left_right:
        i, k = skeleton.index(left), skeleton.index(right)
        if skeleton.names[skeleton.parents[i]] not in sided and not skeleton.end_sites[i]:
            pairs.append((i, k))
    if not pairs:
        raise MotionValueError("cannot find the facing direction: the skeleton has no left/right limb roots")
    return pairs


def root_frame(positions: np.ndarray, skeleton: Skeleton, fps: float, *, smoothing_s: float = 0.1) -> RootFrame:
    """Root-centric frame from world joint positions (T, J, 3) metres (joint 0 = hips)."""
    pairs = limb_root_pairs(skeleton)
    sigma = smoothing_s * fps
    smooth = (lambda a: gaussian_filter1d(a, sigma, axis=0, mode="nearest")) if sigma > 0 else (lambda a: a)
    origin = smooth(positions[:, 0, :].copy())
    origin[:, 2] = 0.0
    left = np.mean([positions[:, i] - positions[:, k] for i, k in pairs], axis=0)
    forward = smooth(np.cross(left, UP))
    heading = np.arctan2(forward[:, 1], forward[:, 0])
    return RootFrame(origin=origin, heading=heading)


@dataclass(frozen=True, eq=False)
class RootCentricPose:
    """A motion expressed in its root-centric frame (Dog Code 5.0.1).

    Attributes:
        frame: the per-frame RootFrame.
        positions: (T, J, 3) metres, every joint in the root-centric frame.
        root_rotation: (T, 4) xyzw, the hips' rotation in the root-centric frame.
        hips_position: (T, 3) metres, the hips in the root-centric frame.
    """

    frame: RootFrame
    positions: np.ndarray
    root_rotation: np.ndarray

    @property
    def hips_position(self) -> np.ndarray:
        return self.positions[:, 0]


def to_root_centric(motion: Motion, *, smoothing_s: float = 0.1) -> RootCentricPose:
    """Express ``motion`` in its root-centric frame. Local rotations of non-root joints are unchanged."""
    world = motion.positions()
    frame = root_frame(world, motion.skeleton, motion.fps, smoothing_s=smoothing_s)
    inv = np.swapaxes(frame.rotation(), -1, -2)  # world -> frame
    local = np.einsum("tij,tkj->tki", inv, world - frame.origin[:, None, :])
    root = matrix_to_quat(inv @ quat_to_matrix(motion.rotations[:, 0]))
    return RootCentricPose(frame=frame, positions=local, root_rotation=root)
