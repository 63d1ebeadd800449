"""Dog Code's rule-based retargeter R (paper section 3.1): six VR tracker poses -> the dog's front legs.

R works from what a VR system reports: headset, two controllers, pelvis, two feet (the order of
``hub.human_body.TRACKERS``), as positions (m, world, Z up) and rotation matrices. Its choices
(the paper only names FK of the chain shape, IK for the end effector and a hip-height switch):

- **Human joints from the trackers**: each device's fixed offset from its joint (the mounting of
  ``TRACKERS``) is removed: hips, ankles, head and wrists; the hip joints sit at the canonical
  pelvis offsets, the shoulders 0.14 m below the head joint and 0.18 m to each side of the pelvis
  heading. Everything is expressed in the human's root frame (ground projection of the hips,
  heading of the pelvis tracker).
- **Limb vector -> paw target**: standing, a front paw (the dog's ``*Hand`` joint) goes
  horizontally to the point below the upper arm joint (the middle of the leg's reach; centred on
  the neutral paw, 9 cm behind it, the back of a human stance was out of reach and the planted paw
  slid) plus ``scale`` x (ankle - hip - a standing foot's), and vertically to its neutral height
  plus ``scale`` x the ankle's height above the human's floor (the lowest either ankle has been so
  far in the sequence): a foot on the ground puts the paw on the ground whatever the pelvis does
  (measured from the hip, the pelvis' bob in mid-stance lifted the paw by up to 5 cm). Seated, it
  goes to its neutral position plus ``scale_arm`` x (wrist - shoulder - a resting arm). ``scale`` =
  dog front leg / human leg, so a human step becomes a dog step of the dog's size, and the root
  trajectory is scaled by the same ratio so that the paws do not slide. A paw whose target is
  within the scaled ``plant_clearance_m`` of the ground (its foot down, or its hand at rest) is
  marked planted (``Retargeted.planted``, for the planting stage after the networks).
- **IK**: the dog's scapula (``*Shoulder``) keeps its neutral rotation; humerus and radius meet the
  paw target by analytic two-bone IK, the elbow bending towards a pole 1 m out along its neutral bend
  (dogs' elbows point backwards, unlike a human knee), the paw target no higher than the shoulder
  joint; standing, the paw keeps its neutral orientation in the root frame (flat on the ground; a
  target out of reach shortens the step at the paw's height), raised it keeps its neutral angle to
  the forearm.
- **State switch with hysteresis and a blend** (the paper's stated limitation): sitting when the
  pelvis falls below ``sit_below`` x its standing height, standing again above ``stand_above`` x;
  the two solutions are blended by slerp over ``blend_s`` seconds.
- **Head by IK**: the human head's rotation relative to the pelvis heading, at most ``head_limit``,
  turns the dog's head from its neutral orientation.

The rest of the body is the neutral standing pose (``neutral_pose``, from the dog mocap), which is
also the IK baseline of Table 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from hub.datasets.pose_features import pose_names
from hub.dog import FRONT_LEGS as DOG_FRONT_LEGS
from hub.errors import MotionValueError
from hub.geometry import reachable_at_height, swing, two_bone
from hub.human_body import TRACKERS
from hub.kinematics import forward_kinematics_matrices
from hub.root_frame import yaw_matrix
from hub.rotations import (
    axis_angle_to_matrix,
    matrix_to_axis_angle,
    matrix_to_quat,
    matrix_to_rot6d,
    quat_to_matrix,
    rot6d_to_matrix,
)
from hub.skeleton import Skeleton
from hub.transforms import slerp

__all__ = [
    "RetargeterConfig",
    "Retargeted",
    "Retargeter",
    "OnlineRetargeter",
    "online_terms",
    "human_joints",
    "FRONT_CHAINS",
    "neutral_pose",
]

FRONT_CHAINS = {side: leg[:4] for side, leg in DOG_FRONT_LEGS.items()}  # shoulder, arm, forearm, hand
TRACKER_INDEX = {t.name: k for k, t in enumerate(TRACKERS)}
HUMAN_LEG_M = 0.83  # canonical hip-to-ankle (hub.human_body: thigh 0.42 + shank 0.41)
HUMAN_ARM_M = 0.53  # canonical shoulder-to-wrist (0.28 + 0.25)


@dataclass(frozen=True)
class RetargeterConfig:
    standing_pelvis_m: float = (
        0.95  # pelvis tracker height of the canonical human standing (updated online by the highest seen)
    )
    sit_below: float = 0.72
    stand_above: float = 0.82
    blend_s: float = 0.3
    standing_foot: tuple[float, float] = (0.0, 0.0)  # ankle - hip of a standing human, horizontal, root frame
    resting_arm: tuple[float, float, float] = (
        0.20,
        0.0,
        -0.42,
    )  # wrist - shoulder with the hands on the thighs, seated
    head_limit_deg: float = 60.0
    plant_clearance_m: float = 0.05  # a human foot this close to the floor is down (the contact height of hub.contacts); a hand this little raised rests
    smoothing_s: float = 0.1  # the root frame's smoothing, as hub.root_frame


@dataclass
class Retargeted:
    """R's output at the input rate: full dog poses (T, 129: neutral body, R's front legs, head by IK)."""

    poses: np.ndarray
    sitting: np.ndarray  # (T,) the arm-driven weight in [0, 1] (0 legs, 1 arms), after the blend
    state: np.ndarray  # (T,) 0 standing, 1 sitting (before the blend)
    root_xy: np.ndarray  # (T, 2) the dog's root on the ground (the human's, scaled), world
    heading: np.ndarray  # (T,) radians
    planted: (
        np.ndarray
    )  # (T, 2) bool, left and right front paw: R puts it on the ground (its foot down or, seated, its hand at rest)


def neutral_pose(skeleton: Skeleton, poses: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """The neutral standing pose (129,) from dog-mocap poses: frames slower than 0.1 m/s (or the slowest
    tenth where no frame is that slow) whose hips are
    within 5 cm of the median hips height while moving faster than 0.5 m/s (so neither lying, sitting
    nor begging on the hind legs); rotations are the chordal mean of their 6D, the hips the median."""
    height = poses[:, -1]
    moving = speed > 0.5
    reference = np.median(height[moving]) if moving.any() else np.median(height)
    upright = np.abs(height - reference) < 0.05
    if upright.sum() < 10:
        raise MotionValueError("too few standing frames to take a neutral pose from")
    keep = upright & (
        speed <= max(0.1, float(np.percentile(speed[upright], 10)))
    )  # the slowest, where the data has no idling
    if keep.sum() < 10:
        raise MotionValueError("too few standing frames to take a neutral pose from")
    n = int(skeleton.rotating.sum())
    mats = rot6d_to_matrix(poses[keep, : 6 * n].reshape(-1, n, 6)).mean(axis=0)
    u, _, vt = np.linalg.svd(mats)
    mean = u @ vt
    return np.concatenate([matrix_to_rot6d(mean).reshape(-1), np.median(poses[keep, -3:], axis=0)])


def human_joints(positions: np.ndarray, rotations: np.ndarray) -> dict[str, np.ndarray]:
    """Joint positions (T, 3) from tracker positions (T, 6, 3) and rotations (T, 6, 3, 3) (module docstring)."""

    def joint(name: str) -> np.ndarray:
        k = TRACKER_INDEX[name]
        return positions[:, k] - rotations[:, k] @ np.asarray(TRACKERS[k].offset)

    hips, head = joint("pelvis"), joint("headset")
    pelvis = rotations[:, TRACKER_INDEX["pelvis"]]
    yaw = yaw_matrix(np.arctan2(pelvis[:, 1, 0], pelvis[:, 0, 0]))
    out = {"hips": hips, "head": head}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        out[f"{side}_hip"] = hips + pelvis @ np.array([0.0, sign * 0.09, -0.05])
        out[f"{side}_ankle"] = joint(f"{side}_foot")
        out[f"{side}_shoulder"] = head + yaw @ np.array([0.0, sign * 0.18, -0.14])
        out[f"{side}_wrist"] = joint(f"{side}_controller")
    return out


class Retargeter:
    """R for one dog skeleton and neutral pose."""

    def __init__(self, skeleton: Skeleton, neutral: np.ndarray, config: RetargeterConfig = RetargeterConfig()) -> None:
        self.skeleton, self.config = skeleton, config
        self.names = pose_names(skeleton)
        self.rotating = np.nonzero(skeleton.rotating)[0]
        self.neutral = np.asarray(neutral, dtype=np.float64)
        n = len(self.rotating)
        local = np.tile(np.eye(3), (skeleton.num_joints, 1, 1))
        local[self.rotating] = rot6d_to_matrix(self.neutral[: 6 * n].reshape(n, 6))
        self.local0 = local
        pos, world = forward_kinematics_matrices(skeleton, local[None], self.neutral[None, -3:])
        self.pos0, self.world0 = pos[0], world[0]
        self.pose0 = np.concatenate(
            [matrix_to_rot6d(local[self.rotating]).reshape(-1), self.neutral[-3:]]
        )  # as R writes the neutral joints
        self._side, self._head_columns = self._sides(), self._columns(skeleton.index("Head"))
        i = skeleton.index
        leg = np.linalg.norm(skeleton.offsets[i("LeftForeArm")]) + np.linalg.norm(skeleton.offsets[i("LeftHand")])
        self.scale = float((leg + np.linalg.norm(skeleton.offsets[i("LeftHand_end")])) / HUMAN_LEG_M)
        self.scale_arm = float(leg / HUMAN_ARM_M)

    # -- both front chains at once ----------------------------------------------------------------
    def _sides(self) -> dict[str, np.ndarray]:
        """The two front chains' constants, stacked left, right (2, ...): joint indices, bone lengths, and the pose
        vector's columns of their Arm, ForeArm and Hand."""
        sk = self.skeleton
        shoulder, arm, fore, hand = (
            np.array([sk.index(FRONT_CHAINS[side][k]) for side in ("left", "right")]) for k in range(4)
        )
        l1, l2 = np.linalg.norm(sk.offsets[fore], axis=-1), np.linalg.norm(sk.offsets[hand], axis=-1)
        columns = np.concatenate(
            [self._columns(j) for j in np.stack([arm, fore, hand], axis=1).reshape(-1)]
        )  # left's three, right's
        return {"shoulder": shoulder, "arm": arm, "fore": fore, "hand": hand, "l1": l1, "l2": l2, "columns": columns}

    def _columns(self, joint: int) -> np.ndarray:
        """The pose vector's six 6D columns of a rotating joint."""
        k = int(np.searchsorted(self.rotating, joint))
        return np.arange(6 * k, 6 * k + 6)

    def _chains(self, target: np.ndarray, flat_paw: bool) -> np.ndarray:
        """(T, 2, 3, 3, 3) local rotations of Arm, ForeArm, Hand of both front legs meeting the paw targets (T, 2, 3),
        root frame; the paw keeps its neutral world orientation (``flat_paw``: standing, so the paw's tip is as high
        as the target says) or its neutral angle to the forearm (a raised paw)."""
        c = self._side
        a, e0, h0 = self.pos0[c["arm"]], self.pos0[c["fore"]], self.pos0[c["hand"]]
        l1, l2 = c["l1"], c["l2"]
        target = target.copy()
        target[..., 2] = np.minimum(
            target[..., 2], a[:, 2] - 0.02
        )  # a dog raises its paw up to shoulder height, not above
        target = reachable_at_height(a, target, 0.99 * (l1 + l2))  # clipping the distance instead lifted planted paws
        # The elbow bends towards a pole 1 m out along the neutral bend: exact at the neutral pose, and never
        # degenerate when the paw is pulled in along the upper arm (a bend taken from the elbow itself would flip).
        reach0 = (h0 - a) / np.linalg.norm(h0 - a, axis=-1, keepdims=True)
        neutral_bend = (e0 - a) - np.einsum("si,si->s", e0 - a, reach0)[:, None] * reach0
        pole = e0 + neutral_bend / np.linalg.norm(neutral_bend, axis=-1, keepdims=True) - a
        elbow, wrist = two_bone(a, target, l1[:, None], l2[:, None], pole)
        w_arm = swing(np.broadcast_to(e0 - a, elbow.shape), elbow - a) @ self.world0[c["arm"]]
        w_fore = w_arm @ self.local0[c["fore"]]
        w_fore = swing(np.einsum("tsij,sj->tsi", w_fore, self.skeleton.offsets[c["hand"]]), wrist - elbow) @ w_fore
        w_hand = np.broadcast_to(self.world0[c["hand"]], w_fore.shape) if flat_paw else w_fore @ self.local0[c["hand"]]
        world = np.stack([w_arm, w_fore, w_hand], axis=2)
        parents = np.concatenate(
            [np.broadcast_to(self.world0[c["shoulder"]][:, None], world[:, :, :1].shape), world[:, :, :2]], axis=2
        )
        return np.swapaxes(parents, -1, -2) @ world

    # -- states -----------------------------------------------------------------------------------
    def states(
        self, pelvis_height: np.ndarray, fps: float, carry: tuple[float, bool, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray, tuple]:
        """Sitting state (T,) with hysteresis, the blended arm weight (T,), and the carry (the highest pelvis seen,
        sitting, weight) that continues them on the next frames (``OnlineRetargeter``)."""
        cfg = self.config
        standing, sitting, w = carry if carry is not None else (max(cfg.standing_pelvis_m, 1e-3), False, None)
        state = np.zeros(len(pelvis_height))
        weight = np.zeros(len(pelvis_height))
        step = 1.0 / max(cfg.blend_s * fps, 1.0)
        for t, h in enumerate(pelvis_height):
            standing = max(standing, h)
            if sitting and h > cfg.stand_above * standing:
                sitting = False
            elif not sitting and h < cfg.sit_below * standing:
                sitting = True
            if w is None:  # the first frame starts in its state
                w = float(sitting)
            w = min(w + step, 1.0) if sitting else max(w - step, 0.0)
            state[t], weight[t] = float(sitting), w
        return state, weight, (standing, sitting, w)

    # -- the whole mapping ------------------------------------------------------------------------
    def retarget(self, positions: np.ndarray, rotations: np.ndarray, fps: float) -> Retargeted:
        """R of a tracker sequence: positions (T, 6, 3) m, rotations (T, 6, 3, 3), at ``fps``."""
        _check_trackers(positions, rotations)
        joints = human_joints(positions, rotations)
        sigma = self.config.smoothing_s * fps
        heading, origin = np.unwrap(_pelvis_heading(rotations)), joints["hips"][:, :2]
        if len(heading) > 1 and sigma > 0:
            heading = gaussian_filter1d(heading, sigma, mode="nearest")
            origin = gaussian_filter1d(origin, sigma, axis=0, mode="nearest")
        state, weight, _ = self.states(positions[:, TRACKER_INDEX["pelvis"], 2], fps)
        floor = np.minimum.accumulate(np.minimum(joints["left_ankle"][:, 2], joints["right_ankle"][:, 2]))
        return self.retargeted([_terms(joints, rotations, heading, origin, state, weight, floor)])[0]

    def retargeted(self, terms: list[dict]) -> list[Retargeted]:
        """R's frames from the per-frame terms of one or more sequences (``_terms``), the frame-by-frame work run on
        all their frames together (a batch of live sessions)."""
        poses, planted = self._poses({key: np.concatenate([t[key] for t in terms]) for key in terms[0]})
        out, start = [], 0
        for t in terms:
            n = len(t["weight"])
            out.append(
                Retargeted(
                    poses=poses[start : start + n],
                    sitting=t["weight"],
                    state=t["state"],
                    root_xy=t["origin"] * self.scale,
                    heading=t["heading"],
                    planted=planted[start : start + n],
                )
            )
            start += n
        return out

    def _poses(self, frames: dict) -> tuple[np.ndarray, np.ndarray]:
        """(N, 129) dog poses and (N, 2) planted front paws, frame by frame, from the per-frame terms of
        ``_terms`` (any frames). A paw is planted when its blended target is within the scaled
        ``plant_clearance_m`` of the ground: standing, its foot is down; seated, its hand rests."""
        cfg, to_root, weight = self.config, frames["to_root"], frames["weight"]
        n_frames, c = len(weight), self._side

        def both(name: str) -> np.ndarray:  # (T, 2, 3): left, right
            return np.stack([frames[f"left_{name}"], frames[f"right_{name}"]], axis=1)

        hand0 = self.pos0[c["hand"]]
        stance0 = np.concatenate([self.pos0[c["arm"], :2], hand0[:, 2:]], axis=1)  # the paw below the upper arm joint
        step = np.einsum("tij,tsj->tsi", to_root, both("ankle") - both("hip"))
        step[..., :2] -= cfg.standing_foot
        step[..., 2] = both("ankle")[..., 2] - frames["floor"][:, None]  # the foot's clearance
        legs = stance0 + self.scale * step
        arms = hand0 + self.scale_arm * (
            np.einsum("tij,tsj->tsi", to_root, both("wrist") - both("shoulder")) - np.asarray(cfg.resting_arm)
        )
        w = weight[:, None]
        lift = (1.0 - w) * (legs[..., 2] - hand0[:, 2]) / self.scale + w * (
            arms[..., 2] - hand0[:, 2]
        ) / self.scale_arm  # the human's, m
        chain = np.empty((n_frames, 2, 3, 3, 3))
        by_legs, by_arms = weight < 1.0, weight > 0.0  # each solution only where it has weight
        m_leg = self._chains(legs[by_legs], True) if by_legs.any() else chain[:0]
        m_arm = self._chains(arms[by_arms], False) if by_arms.any() else chain[:0]
        chain[by_legs], chain[by_arms] = m_leg, m_arm
        blending = by_legs & by_arms
        if blending.any():  # slerp where the blend is under way
            q = slerp(
                matrix_to_quat(m_leg[blending[by_legs]]),
                matrix_to_quat(m_arm[blending[by_arms]]),
                weight[blending, None, None, None],
            )
            chain[blending] = quat_to_matrix(q)
        head_rel = to_root @ frames["headset"]
        cos = np.clip((np.trace(head_rel, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
        beyond = np.arccos(cos) > np.radians(cfg.head_limit_deg)
        if beyond.any():  # turned further than the dog's head may: scaled back to the limit
            angle = np.arccos(cos[beyond])[:, None]
            head_rel[beyond] = _scaled_rotation(head_rel[beyond], np.radians(cfg.head_limit_deg) / angle)
        i_head, i_neck = self.skeleton.index("Head"), self.skeleton.index("Neck")
        head = self.world0[i_neck].T @ head_rel @ self.world0[i_head]
        poses = np.tile(self.pose0, (n_frames, 1))  # the neutral pose, then R's joints written over it
        poses[:, c["columns"]] = matrix_to_rot6d(chain).reshape(n_frames, -1)
        poses[:, self._head_columns] = matrix_to_rot6d(head)
        return poses, lift < cfg.plant_clearance_m


class OnlineRetargeter:
    """R frame by frame for a live session: each call's frames are exactly R's last frames of the whole
    sequence so far (``Retargeter.retarget`` of it), at a cost independent of its length: the sitting
    state, the human's floor and the root frame's smoothing carry over from frame to frame. The
    smoothing of a sequence's last frame (a Gaussian with "nearest" edges) reads only the frames
    before it, so it is the same filter, trailing (``_TrailingGaussian``)."""

    def __init__(self, retargeter: Retargeter, fps: float) -> None:
        self.retargeter, self.fps = retargeter, fps
        sigma = retargeter.config.smoothing_s * fps
        self._heading, self._origin = _TrailingGaussian(sigma), _TrailingGaussian(sigma)
        self._unwrapped: float | None = None
        self._carry: tuple | None = None
        self._floor = np.inf

    def step(self, positions: np.ndarray, rotations: np.ndarray) -> Retargeted:
        """R of the next frames: positions (K, 6, 3) m, rotations (K, 6, 3, 3), at ``fps``."""
        return self.retargeter.retargeted([self.terms(positions, rotations)])[0]

    def terms(self, positions: np.ndarray, rotations: np.ndarray) -> dict:
        """The per-frame terms of the next frames (for ``Retargeter.retargeted``), the carry moved on past them."""
        return online_terms([self], positions, rotations, [len(positions)])

    def _carried(
        self, heading: np.ndarray, pelvis_height: np.ndarray, lowest_ankle: np.ndarray, hips_xy: np.ndarray
    ) -> tuple:
        """The terms that continue the sequence so far (the pelvis heading unwrapped and smoothed, the hips' smoothed,
        the sitting state and blend, the floor) of the next frames, and the carry moved on past them."""
        heading = _unwrap_after(self._unwrapped, heading) if self._unwrapped is not None else np.unwrap(heading)
        self._unwrapped = float(heading[-1])
        state, weight, self._carry = self.retargeter.states(pelvis_height, self.fps, self._carry)
        floor = np.minimum.accumulate(np.minimum(lowest_ankle, self._floor))
        self._floor = float(floor[-1])
        return self._heading.push(heading), self._origin.push(hips_xy), state, weight, floor


def online_terms(
    sessions: list[OnlineRetargeter], positions: np.ndarray, rotations: np.ndarray, counts: list[int]
) -> dict:
    """The per-frame terms (for ``Retargeter.retargeted``) of the next frames of several live sessions, stacked in
    order (``counts`` frames each; positions (N, 6, 3), rotations (N, 6, 3, 3)): what reads a frame alone is done
    on all of them at once, what carries over (``OnlineRetargeter._carried``) session by session."""
    _check_trackers(positions, rotations)
    joints = human_joints(positions, rotations)
    heading, height = _pelvis_heading(rotations), positions[:, TRACKER_INDEX["pelvis"], 2]
    lowest = np.minimum(joints["left_ankle"][:, 2], joints["right_ankle"][:, 2])
    ends = np.cumsum(counts)
    carried = [
        s._carried(heading[a:b], height[a:b], lowest[a:b], joints["hips"][a:b, :2])
        for s, a, b in zip(sessions, ends - counts, ends)
    ]
    return _terms(joints, rotations, *(np.concatenate(x) for x in zip(*carried)))


class _TrailingGaussian:
    """Value by value, the last value of scipy's ``gaussian_filter1d(signal so far, sigma, mode="nearest")``
    (radius int(4 sigma + 0.5)): the kernel's half over the past, and its future half's weight on the
    newest value (the "nearest" edge); the first value stands for everything before it."""

    def __init__(self, sigma: float) -> None:
        radius = int(4.0 * sigma + 0.5) if sigma > 0 else 0
        kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / max(sigma, 1e-12)) ** 2)
        kernel /= kernel.sum()
        self.past, self.future = kernel[: radius + 1], kernel[radius + 1 :].sum()
        self.history: np.ndarray | None = None  # the last radius + 1 values

    def push(self, values: np.ndarray) -> np.ndarray:
        out = np.empty_like(values, dtype=np.float64)
        for k, value in enumerate(values):
            if self.history is None:
                self.history = np.repeat(np.asarray(value, dtype=np.float64)[None], len(self.past), axis=0)
            else:
                self.history = np.concatenate([self.history[1:], np.asarray(value)[None]])
            out[k] = self.past @ self.history + self.future * value
        return out


def _terms(
    joints: dict,
    rotations: np.ndarray,
    heading: np.ndarray,
    origin: np.ndarray,
    state: np.ndarray,
    weight: np.ndarray,
    floor: np.ndarray,
) -> dict:
    """What R's frames need beyond each frame's trackers: the human joints, the smoothed root frame, the sitting state
    and blend, the human's floor (all (K, ...))."""
    return {
        **joints,
        "to_root": np.swapaxes(yaw_matrix(heading), -1, -2),
        "heading": heading,
        "origin": origin,
        "state": state,
        "weight": weight,
        "floor": floor,
        "headset": rotations[:, TRACKER_INDEX["headset"]],
    }


def _check_trackers(positions: np.ndarray, rotations: np.ndarray) -> None:
    if positions.ndim != 3 or positions.shape[1:] != (len(TRACKERS), 3) or rotations.shape != (*positions.shape, 3):
        raise MotionValueError(
            f"trackers must be positions (T, 6, 3) and rotations (T, 6, 3, 3), got {positions.shape} and {rotations.shape}"
        )
    if not (np.isfinite(positions).all() and np.isfinite(rotations).all()):
        row, k = np.argwhere(~np.isfinite(positions).all(axis=-1) | ~np.isfinite(rotations).all(axis=(-1, -2)))[0]
        raise MotionValueError(f"tracker {TRACKERS[k].name} is missing (NaN) at frame {row}: R needs all six trackers")


def _pelvis_heading(rotations: np.ndarray) -> np.ndarray:
    """The pelvis tracker's heading (T,) in (-pi, pi]."""
    pelvis = rotations[:, TRACKER_INDEX["pelvis"]]
    return np.arctan2(pelvis[:, 1, 0], pelvis[:, 0, 0])


def _unwrap_after(previous: float, heading: np.ndarray) -> np.ndarray:
    """``np.unwrap(np.concatenate([[previous], heading]))[1:]`` by the same operations, without the generality that
    made it a tenth of a live update's R."""
    step = heading - np.concatenate(([previous], heading[:-1]))
    if (np.abs(step) < np.pi).all():  # nothing to correct (the usual live frame): heading + a cumulative sum of zeros
        return heading
    wrapped = np.mod(step + np.pi, 2 * np.pi) - np.pi
    wrapped[(wrapped == -np.pi) & (step > 0)] = np.pi
    correction = np.where(np.abs(step) < np.pi, 0.0, wrapped - step)
    return heading + np.cumsum(correction)


def _scaled_rotation(m: np.ndarray, factor: np.ndarray) -> np.ndarray:
    return axis_angle_to_matrix(matrix_to_axis_angle(m) * factor)
