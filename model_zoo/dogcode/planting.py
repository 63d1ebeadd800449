"""Planting the front paws: a stage after the networks (the paper has none; its limitation is our choice).

The networks place the front paws within a few centimetres of R's (the end-effector loss) but not
on the ground, so a paw that should stand hovers, sinks or slides. Where R says a paw is planted
(its human foot is on the floor, ``Retargeted.planted``), the paw's tip is moved onto the ground
(the neutral pose's tip height) and, offline, held where it touched down for the whole plant; two-
bone IK of the upper arm and forearm carries it there, the elbow bending as the network bent it
and the paw keeping its world orientation. The pull fades in over the ``blend_frames`` frames
before a plant and out over those after it, so the paw is down exactly while its foot is. Online
(a single frame at a time, without the world trajectory) the tip is put on the ground where the
network placed it horizontally.
"""

from __future__ import annotations

import numpy as np

from hub.datasets.validate import pose_fk
from hub.geometry import reachable_at_height, swing, two_bone
from hub.root_frame import yaw_matrix
from hub.rotations import matrix_to_rot6d
from hub.skeleton import Skeleton

__all__ = ["PawPlanter"]

FRONT_LEGS = (("LeftArm", "LeftForeArm", "LeftHand", "LeftHand_end"), ("RightArm", "RightForeArm", "RightHand", "RightHand_end"))


class PawPlanter:
    """Front-paw planting on one dog skeleton; ``rest_height``: the tip height of a paw on the ground."""

    def __init__(self, skeleton: Skeleton, names: list[str], rest_height: float, blend_frames: int = 2) -> None:
        self.skeleton, self.rest_height, self.blend_frames = skeleton, rest_height, blend_frames
        self.legs = [tuple(skeleton.index(j) for j in leg) for leg in FRONT_LEGS]
        self.columns = [[names.index(f"{j}.rot6d.{k}") for j in leg[:3] for k in range(6)] for leg in FRONT_LEGS]

    def weights(self, planted: np.ndarray) -> np.ndarray:
        """(T, 2) pull towards the ground: 1 through a plant, fading over ``blend_frames`` frames before and after it
        (outside it, so that the paw is down for exactly the frames its human foot is)."""
        distance = _nearest(planted)[1]
        return np.clip(1.0 - distance / (self.blend_frames + 1), 0.0, 1.0)

    def plant(self, poses: np.ndarray, planted: np.ndarray, root_xy: np.ndarray | None = None, heading: np.ndarray | None = None) -> np.ndarray:
        """Poses (T, 129, root-centric) with the planted paws on the ground; with the root trajectory (offline) each
        paw also stays where it touched down until it lifts."""
        tips, targets = self.ground_targets(poses)
        if root_xy is not None:
            targets[..., :2] = _held(tips, planted, root_xy, heading)
        return self.reach(poses, targets, self.weights(planted))

    def ground_targets(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The front paw tips (T, 2, 3) of root-centric poses, and the same on the ground."""
        tips = pose_fk(self.skeleton, poses)[0][:, [leg[3] for leg in self.legs]]
        targets = tips.copy()
        targets[..., 2] = self.rest_height
        return tips, targets

    def reach(self, poses: np.ndarray, targets: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Two-bone IK of each front leg towards tip + weight x (target - tip), root frame; weight 0 leaves a frame as it is."""
        out = poses.copy()
        positions, world = pose_fk(self.skeleton, poses)
        parents = self.skeleton.parents
        for side, (arm, fore, hand, tip) in enumerate(self.legs):
            rows = np.nonzero(weights[:, side] > 0)[0]
            if not len(rows):
                continue
            p, w = positions[rows], world[rows]
            goal = p[:, tip] + weights[rows, side, None] * (targets[rows, side] - p[:, tip])
            l1, l2 = np.linalg.norm(self.skeleton.offsets[fore]), np.linalg.norm(self.skeleton.offsets[hand])
            wrist_goal = reachable_at_height(p[:, arm], goal - (p[:, tip] - p[:, hand]), 0.99 * (l1 + l2))
            elbow, wrist = two_bone(p[:, arm], wrist_goal, l1, l2, p[:, fore] - p[:, arm])
            w_arm = swing(p[:, fore] - p[:, arm], elbow - p[:, arm]) @ w[:, arm]
            w_fore = w_arm @ (np.swapaxes(w[:, arm], -1, -2) @ w[:, fore])
            w_fore = swing(np.einsum("tij,j->ti", w_fore, self.skeleton.offsets[hand]), wrist - elbow) @ w_fore
            local = np.stack([np.swapaxes(w[:, parents[arm]], -1, -2) @ w_arm, np.swapaxes(w_arm, -1, -2) @ w_fore,
                              np.swapaxes(w_fore, -1, -2) @ w[:, hand]], axis=1)  # fmt: skip
            out[np.ix_(rows, self.columns[side])] = matrix_to_rot6d(local).reshape(len(rows), 18)
        return out


def _nearest(planted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2) the nearest planted frame of each paw, and how many frames away it is (inf when never planted)."""
    index, distance = np.zeros(planted.shape, dtype=int), np.full(planted.shape, np.inf)
    frames = np.arange(len(planted))
    for side in range(planted.shape[1]):
        down = np.flatnonzero(planted[:, side])
        if not len(down):
            continue
        k = np.clip(np.searchsorted(down, frames), 1, max(len(down) - 1, 1))
        before, after = down[k - 1], down[np.minimum(k, len(down) - 1)]
        index[:, side] = np.where(np.abs(frames - before) <= np.abs(after - frames), before, after)
        distance[:, side] = np.abs(frames - index[:, side])
    return index, distance


def _held(tips: np.ndarray, planted: np.ndarray, root_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(T, 2, 2) root-frame horizontal positions of each paw's touch-down point through its plant and the fades
    around it (the nearest plant's), the tip itself elsewhere."""
    yaw = yaw_matrix(heading)[:, None, :2, :2]
    world = (yaw @ tips[..., :2, None])[..., 0] + root_xy[:, None]
    landed = world.copy()
    for side in range(tips.shape[1]):
        for t in range(1, len(tips)):
            if planted[t, side] and planted[t - 1, side]:
                landed[t, side] = landed[t - 1, side]
    index, distance = _nearest(planted)
    held = np.where(np.isfinite(distance)[..., None], landed[index, np.arange(tips.shape[1])], world)
    return (np.swapaxes(yaw, -1, -2) @ (held - root_xy[:, None])[..., None])[..., 0]
