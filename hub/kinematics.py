"""Batched forward kinematics in numpy.

For joint j with parent p:  R_world[j] = R_world[p] @ R_local[j],
                             x[j] = x[p] + R_world[p] @ t[j],
where t[j] is the joint's translation from its parent (the rest offset, or per-frame position
channels). The root's position is the motion's root trajectory. ``hub.kinematics_torch`` is the
same algorithm in torch (differentiable; equal to 1e-6 m, tested).
"""

from __future__ import annotations

import numpy as np

from hub.errors import MotionValueError
from hub.rotations import quat_to_matrix, rot6d_to_matrix
from hub.skeleton import Skeleton

__all__ = ["forward_kinematics", "forward_kinematics_matrices", "pose_fk"]


def forward_kinematics_matrices(
    skeleton: Skeleton,
    local_matrices: np.ndarray,
    root_positions: np.ndarray,
    local_translations: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """FK from local rotation matrices.

    Args:
        skeleton: J joints.
        local_matrices: (..., J, 3, 3) local rotations (root: world rotation).
        root_positions: (..., 3) metres, world frame.
        local_translations: (..., J, 3) metres or None for the skeleton's rest offsets.

    Returns:
        positions (..., J, 3) metres and world rotations (..., J, 3, 3).
    """
    J = skeleton.num_joints
    if local_matrices.shape[-3:] != (J, 3, 3) or root_positions.shape[-1] != 3:
        raise MotionValueError(
            f"FK expects local rotations (..., {J}, 3, 3) and root positions (..., 3); got "
            f"{local_matrices.shape} and {root_positions.shape}"
        )
    lead = local_matrices.shape[:-3]
    offsets = skeleton.offsets if local_translations is None else local_translations
    world = np.empty((*lead, J, 3, 3))
    pos = np.empty((*lead, J, 3))
    world[..., 0, :, :] = local_matrices[..., 0, :, :]
    pos[..., 0, :] = root_positions
    for j in range(1, J):
        p = skeleton.parents[j]
        world[..., j, :, :] = world[..., p, :, :] @ local_matrices[..., j, :, :]
        pos[..., j, :] = pos[..., p, :] + np.einsum("...ik,...k->...i", world[..., p, :, :], offsets[..., j, :])
    return pos, world


def forward_kinematics(
    skeleton: Skeleton,
    rotations: np.ndarray,
    root_positions: np.ndarray,
    local_translations: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """FK from local quaternions (..., J, 4) xyzw; returns positions (..., J, 3) and world matrices."""
    return forward_kinematics_matrices(
        skeleton, quat_to_matrix(rotations), np.asarray(root_positions, float), local_translations
    )


def pose_fk(skeleton: Skeleton, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """FK of pose vectors (the layout of ``hub.datasets.pose_features``: 6D local rotations of the rotating joints, then
    the root position in metres).

    Args:
        skeleton: J joints; its non-rotating joints (end sites) keep the identity.
        state: (N, 6 * rotating + 3) pose vectors.

    Returns:
        positions (N, J, 3) metres and world rotations (N, J, 3, 3).
    """
    rotating = np.nonzero(skeleton.rotating)[0]
    state = np.asarray(state, dtype=np.float64)
    n = state.shape[0]
    mats = np.tile(np.eye(3), (n, skeleton.num_joints, 1, 1))
    mats[:, rotating] = rot6d_to_matrix(state[:, : 6 * len(rotating)].reshape(n, len(rotating), 6))
    return forward_kinematics_matrices(skeleton, mats, state[:, -3:])
