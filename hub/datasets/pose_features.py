"""Per-frame pose features shared by the motion datasets, with flat ``names`` lists.

The pose representation of Dog Code section 5.0.1: the local 6D rotation of every rotating
joint, the root's taken in the root-centric frame, plus the hips position in that frame.
"""

from __future__ import annotations

import numpy as np

from hub.contacts import foot_contacts
from hub.motion import Motion
from hub.root_frame import RootCentricPose
from hub.rotations import quat_to_rot6d
from hub.skeleton import Skeleton

__all__ = [
    "pose_names",
    "position_names",
    "ROOT_TRAJECTORY_NAMES",
    "root_trajectory",
    "pose_vector",
    "contacts",
]

ROOT_TRAJECTORY_NAMES = [
    "root.x",
    "root.y",
    "root.heading",
    "root.velocity.forward",
    "root.velocity.left",
    "root.yaw_rate",
]


def pose_names(skeleton: Skeleton) -> list[str]:
    """``<joint>.rot6d.0..5`` for each rotating joint, then ``<root>.pos.x/y/z``."""
    rotating = [n for n, e in zip(skeleton.names, skeleton.end_sites) if not e]
    return [f"{n}.rot6d.{k}" for n in rotating for k in range(6)] + [f"{skeleton.names[0]}.pos.{a}" for a in "xyz"]


def position_names(skeleton: Skeleton) -> list[str]:
    return [f"{n}.{a}" for n in skeleton.names for a in "xyz"]


def pose_vector(motion: Motion, pose: RootCentricPose) -> np.ndarray:
    """(T, 6 R + 3): local 6D rotations (root in the root-centric frame) and the root-centric hips position."""
    rotations = motion.rotations.copy()
    rotations[:, 0] = pose.root_rotation
    rot6d = quat_to_rot6d(rotations[:, motion.skeleton.rotating])
    return np.concatenate([rot6d.reshape(motion.num_frames, -1), pose.hips_position], axis=1)


def root_trajectory(pose: RootCentricPose, fps: float) -> np.ndarray:
    """(T, 6): ground position x, y (world, m), heading (rad), planar velocity in the root frame
    (forward, left; m/s) and yaw rate (rad/s), by central differences."""
    origin, heading = pose.frame.origin, np.unwrap(pose.frame.heading)
    n = len(heading)
    velocity = np.gradient(origin[:, :2], 1.0 / fps, axis=0) if n > 1 else np.zeros((n, 2))
    yaw_rate = np.gradient(heading, 1.0 / fps) if n > 1 else np.zeros(n)
    c, s = np.cos(heading), np.sin(heading)
    forward = c * velocity[:, 0] + s * velocity[:, 1]
    left = -s * velocity[:, 0] + c * velocity[:, 1]
    return np.stack([origin[:, 0], origin[:, 1], pose.frame.heading, forward, left, yaw_rate], axis=1)


def contacts(motion: Motion, feet: list[str], world_positions: np.ndarray) -> np.ndarray:
    """(T, F) float 0/1 foot contacts of the named points (``hub.contacts.foot_contacts``)."""
    return foot_contacts(world_positions, motion.fps, [motion.skeleton.index(f) for f in feet]).astype(np.float32)
