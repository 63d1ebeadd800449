"""Batched, differentiable forward kinematics in torch (same algorithm as ``hub.kinematics``)."""

from __future__ import annotations

import torch

from hub.rotations_torch import quat_to_matrix, rot6d_to_matrix
from hub.skeleton import Skeleton

__all__ = ["forward_kinematics", "forward_kinematics_rot6d"]


def _fk(skeleton: Skeleton, local: torch.Tensor, root: torch.Tensor, translations: torch.Tensor | None):
    offsets = translations
    if offsets is None:
        offsets = torch.as_tensor(skeleton.offsets, dtype=local.dtype, device=local.device)
    world = [local[..., 0, :, :]]
    pos = [root]
    for j in range(1, skeleton.num_joints):
        p = skeleton.parents[j]
        world.append(world[p] @ local[..., j, :, :])
        pos.append(pos[p] + (world[p] @ offsets[..., j, :, None])[..., 0])
    return torch.stack(pos, dim=-2), torch.stack(world, dim=-3)


def forward_kinematics(
    skeleton: Skeleton,
    rotations: torch.Tensor,
    root_positions: torch.Tensor,
    local_translations: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """FK from local quaternions (..., J, 4) xyzw and root positions (..., 3) metres.

    Returns positions (..., J, 3) and world rotation matrices (..., J, 3, 3).
    """
    return _fk(skeleton, quat_to_matrix(rotations), root_positions, local_translations)


def forward_kinematics_rot6d(
    skeleton: Skeleton,
    rot6d: torch.Tensor,
    root_positions: torch.Tensor,
    local_translations: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """FK from local 6D rotations (..., J, 6), the representation the models predict."""
    return _fk(skeleton, rot6d_to_matrix(rot6d), root_positions, local_translations)
