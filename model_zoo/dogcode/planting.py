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

from hub.dog import FRONT_LEGS as DOG_FRONT_LEGS
from hub.geometry import reachable_at_height, swing, two_bone
from hub.kinematics import pose_fk
from hub.root_frame import yaw_matrix
from hub.rotations import matrix_to_rot6d
from hub.skeleton import Skeleton

__all__ = ["PawPlanter"]

FRONT_LEGS = tuple(leg[1:] for leg in DOG_FRONT_LEGS.values())  # left, right: arm, forearm, hand, paw tip


class PawPlanter:
    """Front-paw planting on one dog skeleton; ``rest_height``: the tip height of a paw on the ground."""

    def __init__(self, skeleton: Skeleton, names: list[str], rest_height: float, blend_frames: int = 2) -> None:
        self.skeleton, self.rest_height, self.blend_frames = skeleton, rest_height, blend_frames
        self.joints = tuple(
            np.array([skeleton.index(leg[k]) for leg in FRONT_LEGS]) for k in range(4)
        )  # arm, forearm, hand, tip: (left, right)
        self.shoulder = np.asarray(skeleton.parents)[self.joints[0]]  # the upper arms' parents
        self.lengths = tuple(
            np.linalg.norm(skeleton.offsets[j], axis=-1)[:, None] for j in self.joints[1:3]
        )  # upper arm, forearm: (2, 1)
        self.columns = [[names.index(f"{j}.rot6d.{k}") for j in leg[:3] for k in range(6)] for leg in FRONT_LEGS]

    def weights(self, planted: np.ndarray) -> np.ndarray:
        """(T, 2) pull towards the ground: 1 through a plant, fading over ``blend_frames`` frames before and after it
        (outside it, so that the paw is down for exactly the frames its human foot is)."""
        distance = _nearest(planted)[1]
        return np.clip(1.0 - distance / (self.blend_frames + 1), 0.0, 1.0)

    def last_weights(self, planted: np.ndarray) -> np.ndarray:
        """(B, 2) ``weights`` of the last frame of each of B windows (B, T, 2): it has no frames after it, so only
        how long ago its paw was last planted counts (online, one frame per update)."""
        since = np.argmax(planted[:, ::-1], axis=1).astype(np.float64)
        since[~planted.any(axis=1)] = np.inf
        return np.clip(1.0 - since / (self.blend_frames + 1), 0.0, 1.0)

    def plant(
        self,
        poses: np.ndarray,
        planted: np.ndarray,
        root_xy: np.ndarray | None = None,
        heading: np.ndarray | None = None,
        fk: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """Poses (T, 129, root-centric) with the planted paws on the ground; with the root trajectory (offline) each
        paw also stays where it touched down until it lifts. ``fk``: the poses' FK (positions, world rotations),
        where the caller has it."""
        fk = fk if fk is not None else pose_fk(self.skeleton, poses)
        tips, targets = self.ground_targets(poses, fk)
        if root_xy is not None:
            targets[..., :2] = _held(tips, planted, root_xy, heading)
        return self.reach(poses, targets, self.weights(planted), fk)

    def ground_targets(
        self, poses: np.ndarray, fk: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The front paw tips (T, 2, 3) of root-centric poses, and the same on the ground."""
        positions = (fk if fk is not None else pose_fk(self.skeleton, poses))[0]
        tips = positions[:, self.joints[3]]
        targets = tips.copy()
        targets[..., 2] = self.rest_height
        return tips, targets

    def reach(
        self,
        poses: np.ndarray,
        targets: np.ndarray,
        weights: np.ndarray,
        fk: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """Two-bone IK of each front leg towards tip + weight x (target - tip), root frame; weight 0 leaves a leg as it
        is. Both legs at once: each array below is (frames, leg, ...)."""
        out = poses.copy()
        rows = np.nonzero((weights > 0).any(axis=1))[0]
        if not len(rows):
            return out
        positions, world = fk if fk is not None else pose_fk(self.skeleton, poses)
        arm, fore, hand, tip = self.joints
        p, w = positions[rows], world[rows]
        goal = p[:, tip] + weights[rows, :, None] * (targets[rows] - p[:, tip])
        l1, l2 = self.lengths
        wrist_goal = reachable_at_height(p[:, arm], goal - (p[:, tip] - p[:, hand]), 0.99 * (l1 + l2)[:, 0])
        elbow, wrist = two_bone(p[:, arm], wrist_goal, l1, l2, p[:, fore] - p[:, arm])
        w_arm = swing(p[:, fore] - p[:, arm], elbow - p[:, arm]) @ w[:, arm]
        w_fore = w_arm @ (np.swapaxes(w[:, arm], -1, -2) @ w[:, fore])
        w_fore = swing(np.einsum("tlij,lj->tli", w_fore, self.skeleton.offsets[hand]), wrist - elbow) @ w_fore
        local = np.stack(
            [
                np.swapaxes(w[:, self.shoulder], -1, -2) @ w_arm,
                np.swapaxes(w_arm, -1, -2) @ w_fore,
                np.swapaxes(w_fore, -1, -2) @ w[:, hand],
            ],
            axis=2,
        )
        rot6d = matrix_to_rot6d(local).reshape(len(rows), 2, 18)
        for side in range(2):
            moved = weights[rows, side] > 0
            out[np.ix_(rows[moved], self.columns[side])] = rot6d[moved, side]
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
