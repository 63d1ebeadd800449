"""Planting the paws: a stage after the networks (the paper has none; its limitation is our choice).

The networks place the front paws within a few centimetres of R's (the end-effector loss) but not on the ground, so a
paw that should stand hovers, sinks or slides. Where R says a paw is planted (its human foot is on the floor,
``Retargeted.planted``), the paw's tip is moved onto the ground (the neutral pose's tip height) and, offline, held
where it touched down for the whole plant; two-bone IK of the upper arm and forearm carries it there, the elbow
bending as the network bent it and the paw keeping its world orientation. The pull on the height fades (smoothstep) in
over the ``blend_frames`` frames before a plant and out over those after it, so the paw is down exactly while its foot
is; the pull on the horizontal position over as many more frames as keep the paw's way back to the network's within
``fade_speed`` (1 m/s, not tuned): a paw held while the body moved on, 10-22 cm behind when a sitting human's feet
lift, went back in two frames (the four training clips that sit, 14 switches, ``benchmarks/tune_planting.py``:
front-leg jerk peak at most 546 m/s^3 with two-frame fades, 314 with these, 327 with the step lift too; the dog
mocap's 141-472). Offline a swing of up to ``max_swing`` frames between two plants is lifted at least ``swing_lift``
(4 cm, not tuned) above the ground along a half sine: the network's paw sometimes stayed under the 2.4 cm that tell a
step (every 12th training clip: planted synchrony recall 0.950 / 0.966 without it, 0.978 / 0.993 with it). Online (a
single frame at a time, without the world trajectory) the tip is put on the ground where the network placed it
horizontally, its pull fading linearly.

The rear paws have no human foot to say when they are down, and D^Qrear's drag them (13-17 % of their contact
frames slide, the dog mocap's 8 %). Offline they step (``RearStepper``, ours):
- stance: within ``stance_height`` of the ground and slower than ``stance_speed`` (world, horizontal); a swing
  longer than ``max_swing`` frames that stays below the lift is a dragged paw, given a step every ``stride`` m of its
  path (``duty`` of it standing, the two paws half a stride apart); a stance in which the paw drifts more than
  ``max_drift`` from where it began gets a step there while the other rear paw stands; stances shorter than
  ``min_stance`` frames and swings shorter than ``min_swing`` are dropped and filled;
- through a stance the tip is on the ground at the stance's mean position; a swing of up to ``max_swing`` frames
  carries it from one hold to the next, across in the middle 60 % while lifted at least ``lift`` above the ground
  along a half sine (the dog mocap's rear swings: median peak 5.9 cm above the ground, 0.33 s, stride 0.31-0.69 m);
- the leg is first turned as a whole about the hip to point at the target (the knee and hock as the network bent
  them), then two-bone IK of the thigh and shin takes the rest. Two-bone IK alone, keeping the hock's world
  orientation, bent the legs unlike a dog's.
Thresholds from the dog mocap; the choices on every 12th training clip (``benchmarks/tune_planting.py``: 19 clips,
117 s; full-pose GMM score, rear skating left / right): no stepping 28.19, 0.335 / 0.384; stepping 28.83, 0.065 /
0.010; without the turn 29.77, 0.068 / 0.011; ``max_drift`` 0.04: 28.85, 0.089 / 0.051; 0.06 (kept): as stepping;
0.08: 28.93, 0.087 / 0.015.
A frame in which both rear paws swing while no front paw is planted is left in the air (0.2-0.6 % of the frames).
Online the rear paws stay as the network placed them (the next stance is not known yet).
"""

from __future__ import annotations

import math

import numpy as np

from hub.dog import FRONT_LEGS as DOG_FRONT_LEGS
from hub.dog import REAR_LEGS as DOG_REAR_LEGS
from hub.geometry import reachable_at_height, swing, two_bone
from hub.kinematics import pose_fk
from hub.root_frame import yaw_matrix
from hub.rotations import matrix_to_rot6d
from hub.skeleton import Skeleton

__all__ = ["PawPlanter", "RearStepper", "stances"]

FRONT_LEGS = tuple(leg[1:] for leg in DOG_FRONT_LEGS.values())  # left, right: arm, forearm, hand, paw tip
REAR_LEGS = tuple(DOG_REAR_LEGS.values())  # left, right: thigh, shin, hock, paw tip


class PawPlanter:
    """Paw planting on one dog skeleton; ``rest_height``: the tip height of a paw on the ground; ``legs``: the left
    and right chains it moves (each: the joint below the body, the middle joint, the one above the paw, the tip)."""

    def __init__(
        self,
        skeleton: Skeleton,
        names: list[str],
        rest_height: float,
        blend_frames: int = 2,
        legs: tuple[tuple[str, ...], ...] = FRONT_LEGS,
        fade_speed: float = 1.0,
        fps: float = 20.0,
        swing_lift: float = 0.04,
        max_swing: int = 12,
    ) -> None:
        self.skeleton, self.rest_height, self.blend_frames = skeleton, rest_height, blend_frames
        self.swing_lift, self.max_swing = swing_lift, max_swing  # offline: a step between two plants clears the ground
        self.fade_step = fade_speed / fps  # offline: the most a fade moves a paw per frame, on average (m)
        self.joints = tuple(
            np.array([skeleton.index(leg[k]) for leg in legs]) for k in range(4)
        )  # arm, forearm, hand, tip (rear: thigh, shin, hock, tip): (left, right)
        self.shoulder = np.asarray(skeleton.parents)[self.joints[0]]  # the upper arms' parents
        self.lengths = tuple(
            np.linalg.norm(skeleton.offsets[j], axis=-1)[:, None] for j in self.joints[1:3]
        )  # upper arm, forearm: (2, 1)
        self.columns = [[names.index(f"{j}.rot6d.{k}") for j in leg[:3] for k in range(6)] for leg in legs]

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
        if root_xy is None:
            return self.reach(poses, targets, self.weights(planted), fk)
        world = _to_world(tips, root_xy, heading)
        held, pull = _held(world, planted, self.rest_height, self.blend_frames, self.fade_step)
        held, pull = _lifted(held, pull, planted, self.rest_height, self.swing_lift, self.max_swing)
        return self.reach(poses, _to_root(held, root_xy, heading), pull, fk)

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


class RearStepper:
    """The rear paws' stance and swing, offline (module docstring): thresholds in metres and m/s, durations in
    frames."""

    def __init__(
        self,
        skeleton: Skeleton,
        names: list[str],
        rest_height: float,
        *,
        stance_height: float = 0.03,
        stance_speed: float = 0.4,
        lift: float = 0.06,
        min_stance: int = 2,
        min_swing: int = 3,
        max_swing: int = 12,
        stride: float = 0.3,
        duty: float = 0.6,
        max_drift: float = 0.06,
    ) -> None:
        self.planter = PawPlanter(skeleton, names, rest_height, legs=REAR_LEGS)
        self.stance_height, self.stance_speed, self.lift = stance_height, stance_speed, lift
        self.min_stance, self.min_swing, self.max_swing = min_stance, min_swing, max_swing
        self.stride, self.duty, self.max_drift = stride, duty, max_drift

    def stance(self, tips: np.ndarray, world: np.ndarray, fps: float) -> np.ndarray:
        """(T, 2) the rear paws in stance, from their root-frame tips (T, 2, 3) and world positions (T, 2, 2)."""
        speed = np.linalg.norm(np.gradient(world, 1.0 / fps, axis=0), axis=-1)
        height = tips[..., 2] - self.planter.rest_height
        down = stances((height < self.stance_height) & (speed < self.stance_speed), self.min_stance, self.min_swing)
        down = dragged_steps(down, height < self.lift, world, self.max_swing, self.stride, self.duty)
        down = drifting_steps(down, world, self.max_drift, self.min_swing)
        return stances(down, self.min_stance, self.min_swing)

    def step(
        self,
        poses: np.ndarray,
        root_xy: np.ndarray,
        heading: np.ndarray,
        fps: float,
        fk: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """Poses (T, 129, root-centric, grounded) with the rear paws held through their stances and lifted through
        their swings; ``fk``: the rear legs' FK of the poses, where the caller has it."""
        planter = self.planter
        fk = fk if fk is not None else pose_fk(planter.skeleton, poses)
        tips = fk[0][:, planter.joints[3]]
        world = _to_world(tips, root_xy, heading)
        world[..., :2], lift = _stepped(
            world[..., :2], self.stance(tips, world[..., :2], fps), self.lift, self.max_swing
        )
        world[..., 2] = np.where(lift < 0, planter.rest_height, np.maximum(tips[..., 2], planter.rest_height + lift))
        targets = _to_root(world, root_xy, heading)
        swept, fk = self.sweep(poses, targets, fk)
        return planter.reach(swept, targets, np.ones(tips.shape[:2]), fk)

    def sweep(
        self, poses: np.ndarray, targets: np.ndarray, fk: tuple[np.ndarray, np.ndarray]
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The poses with each rear leg turned about its hip, as a whole, to point its tip at the target (T, 2, 3),
        and their FK: a leg in stance sweeps under the moving body with the knee and hock as the network bent them."""
        planter, (positions, world) = self.planter, fk
        hip, leg = planter.joints[0], np.stack(planter.joints, axis=-1)  # leg: (2, 4) hip, knee, hock, tip
        turn = swing(positions[:, planter.joints[3]] - positions[:, hip], targets - positions[:, hip])  # (T, 2, 3, 3)
        local = matrix_to_rot6d(np.swapaxes(world[:, planter.shoulder], -1, -2) @ turn @ world[:, hip])  # (T, 2, 6)
        out, positions, world = poses.copy(), positions.copy(), world.copy()
        pivot = positions[:, hip][:, :, None]
        positions[:, leg] = pivot + np.einsum("tsij,tskj->tski", turn, positions[:, leg] - pivot)
        world[:, leg] = turn[:, :, None] @ world[:, leg]
        for side in range(2):
            out[:, planter.columns[side][:6]] = local[:, side]
        return out, (positions, world)


def stances(candidate: np.ndarray, min_stance: int, min_swing: int) -> np.ndarray:
    """(T, S) bool: ``candidate`` stance frames with the swings between two stances shorter than ``min_swing``
    frames filled, then the stances shorter than ``min_stance`` dropped."""
    out = np.array(candidate, dtype=bool)
    for side in range(out.shape[1]):
        for a, b, down in _runs(out[:, side]):
            if not down and a > 0 and b < len(out) and b - a < min_swing:
                out[a:b, side] = True
        for a, b, down in _runs(out[:, side]):
            if down and b - a < min_stance:
                out[a:b, side] = False
    return out


def dragged_steps(
    down: np.ndarray, low: np.ndarray, world: np.ndarray, max_swing: int, stride: float, duty: float
) -> np.ndarray:
    """Stances (T, S) with steps put into each swing longer than ``max_swing`` frames in which the paw stays mostly
    ``low`` (T, S; below a swing's lift): dragged, not swung. Along each paw's path (world, T, S, 2), each ``stride``
    metres is a swing then a stance (``duty`` of the distance), the paws' phases half a stride apart: they take
    turns."""
    out = down.copy()
    path = np.concatenate([np.zeros((1, down.shape[1])), np.cumsum(np.linalg.norm(np.diff(world, axis=0), axis=-1), 0)])
    for side in range(down.shape[1]):
        phase = (path[:, side] / stride + side / down.shape[1]) % 1.0
        for a, b, d in _runs(down[:, side]):
            if not d and b - a > max_swing and low[a:b, side].mean() > 0.5:
                out[a:b, side] = phase[a:b] >= 1.0 - duty
    return out


def drifting_steps(down: np.ndarray, world: np.ndarray, max_drift: float, swing_frames: int) -> np.ndarray:
    """Stances (T, S) with a step of ``swing_frames`` frames put in wherever the paw (world, T, S, 2) has drifted
    more than ``max_drift`` metres from where its stance began, while the other paws stand: a stance holds a paw near
    the network's, and the paws take turns."""
    out, xy = down.tolist(), world.tolist()  # a frame loop: plain lists are ten times faster than numpy scalars
    start = [0] * down.shape[1]
    for t, row in enumerate(out):
        for side, standing in enumerate(row):
            if not standing or (t > 0 and not out[t - 1][side]):
                start[side] = t
            elif all(row) and math.dist(xy[t][side], xy[start[side]][side]) > max_drift:
                for k in range(t, min(t + swing_frames, len(out))):
                    out[k][side] = False
    return np.array(out, dtype=bool).reshape(down.shape)


def _runs(values: np.ndarray) -> list[tuple[int, int, bool]]:
    """The runs of equal values of a 1-D bool array: (start, end, value), end exclusive."""
    edges = [0, *(np.flatnonzero(np.diff(values.astype(np.int8))) + 1), len(values)]
    return [(int(a), int(b), bool(values[a])) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def _stepped(world: np.ndarray, down: np.ndarray, lift: float, max_swing: int) -> tuple[np.ndarray, np.ndarray]:
    """World paw positions (T, S, 2) and stances (T, S) -> the stepped horizontal positions (T, S, 2) and the least
    height above the ground (T, S; -1 in stance): each stance at its mean position; a swing of up to ``max_swing``
    frames a step from the hold before it (the paw's own position at a clip's start) to the hold after it (at its
    end), across while lifted along a half sine; a longer one (a raised paw) on the network's path with the offsets
    of the holds around it faded out and in."""
    xy, least = world.copy(), np.zeros(down.shape)
    for side in range(down.shape[1]):
        runs = _runs(down[:, side])
        holds = [world[a:b, side].mean(axis=0) if d else None for a, b, d in runs]
        for k, (a, b, d) in enumerate(runs):  # stances and swings alternate
            if d:
                xy[a:b, side], least[a:b, side] = holds[k], -1.0
                continue
            u = (np.arange(a, b) - a + 1) / (b - a + 1)
            fade = _smoothstep((u - 0.2) / 0.6)[:, None]  # across in the middle 60 % of the swing
            start = holds[k - 1] if k > 0 else world[a, side]
            end = holds[k + 1] if k + 1 < len(runs) else world[b - 1, side]
            if b - a <= max_swing:
                xy[a:b, side] = start + fade * (end - start)
                least[a:b, side] = lift * _arc(b - a)
            else:
                xy[a:b, side] += (1 - fade) * (start - world[a, side]) + fade * (end - world[b - 1, side])
    return xy, least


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


def _held(
    world: np.ndarray, planted: np.ndarray, rest_height: float, blend_frames: int, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """World tips (T, 2, 3) -> their targets (T, 2, 3) and pulls (T, 2; 1 or 0): through each plant the paw is on the
    ground where it touched down. Before and after it the offsets to there fade (smoothstep): the height over
    ``blend_frames`` frames (the paw is down while its foot is), the horizontal over as many more as keep the paw's
    move within ``step`` m a frame on average (a paw held while the body moved on goes back without a jump); where
    fades of two plants meet, their offsets are averaged by their weights."""
    offset, total = np.zeros(world.shape), np.zeros((*planted.shape, 2))  # total: horizontal, height
    for side in range(planted.shape[1]):
        for a, b, down in _runs(planted[:, side]):
            if not down:
                continue
            hold = np.array([*world[a, side, :2], rest_height])
            gaps = [np.linalg.norm(hold[:2] - world[k, side, :2]) for k in (a, b - 1)]
            for axes, (before, after) in (
                (slice(0, 2), [max(blend_frames, int(np.ceil(g / step))) for g in gaps]),
                (slice(2, 3), (blend_frames, blend_frames)),
            ):
                frames = np.arange(max(a - before, 0), min(b + after, len(world)))
                w = _smoothstep(
                    np.minimum((frames - a + before + 1) / (before + 1), (b + after - frames) / (after + 1))
                )
                offset[frames, side, axes] += w[:, None] * (hold[axes] - world[frames, side, axes])
                total[frames, side, 0 if axes.start == 0 else 1] += w
    scale = np.maximum(np.repeat(total, [2, 1], axis=-1), 1.0)
    return world + offset / scale, (total.max(axis=-1) > 0).astype(float)


def _lifted(
    held: np.ndarray, pull: np.ndarray, planted: np.ndarray, rest_height: float, lift: float, max_swing: int
) -> tuple[np.ndarray, np.ndarray]:
    """Targets (T, 2, 3) and pulls (T, 2) with each swing of up to ``max_swing`` frames between two plants at least
    ``lift`` above the ground along a half sine: the paw is up while its foot is."""
    held, pull = held.copy(), pull.copy()
    for side in range(planted.shape[1]):
        runs = _runs(planted[:, side])
        for k, (a, b, down) in enumerate(runs):
            if down or k == 0 or k == len(runs) - 1 or b - a > max_swing:
                continue
            held[a:b, side, 2] = np.maximum(held[a:b, side, 2], rest_height + lift * _arc(b - a))
            pull[a:b, side] = 1.0
    return held, pull


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _arc(frames: int) -> np.ndarray:
    """A half sine over the ``frames`` frames of a swing (0 at the frames just outside it)."""
    return np.sin(np.pi * np.arange(1, frames + 1) / (frames + 1))


def _to_world(tips: np.ndarray, root_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Root-frame points (T, P, 3) -> world (the root's heading and ground position)."""
    root = np.concatenate([root_xy, np.zeros((len(tips), 1))], axis=1)[:, None]
    return (yaw_matrix(heading)[:, None] @ tips[..., None])[..., 0] + root


def _to_root(world: np.ndarray, root_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """World points (T, P, 3) -> the root frame (``_to_world`` undone)."""
    root = np.concatenate([root_xy, np.zeros((len(world), 1))], axis=1)[:, None]
    return (np.swapaxes(yaw_matrix(heading)[:, None], -1, -2) @ (world - root)[..., None])[..., 0]
