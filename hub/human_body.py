"""The canonical human body of ``motionhub/human-vr-tracks`` and retargeting onto it.

**Canonical skeleton**: 21 joints + 5 End Sites (26 points) (Hips, Spine, Chest, Neck, Head; Left/Right
Shoulder (clavicle), Arm, ForeArm, Hand; UpLeg, Leg, Foot, Toe), 1.75 m tall, in a T-pose rest
whose joint frames are aligned with the world (X forward, Y left, Z up).

**Retargeting** (choice; the papers do not prescribe one): each canonical point is mapped to a
point of the source skeleton (a joint, a point between two joints, or a joint extended along its
bone). Per frame, a canonical joint with several children (Hips, Chest) takes the rotation that
best aligns its rest child offsets with the source's: Hips and Chest take the frame of their up direction
(towards Chest, Neck) and their side axis (between the hips, the shoulders); a joint with one
child takes the source joint's world rotation times a constant calibration (the mean over the
clip of the rotation between the source joint and the twist-free canonical solution), then is
swung by the smallest rotation that points its bone exactly along the source's. So bone directions follow the source,
the twist of heads, hands and feet comes from the source, and bone lengths are the canonical
ones. The root trajectory is scaled by canonical / source leg length (so feet do not slide) and
the floor (1st percentile of the toe tips) is put at z = 0.

**Trackers** (what a VR system with 6 devices reports): each is a fixed rigid offset from one
joint, in that joint's frame (T-pose: X forward, Y left, Z up), with the joint's orientation.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hub.errors import MotionValueError
from hub.geometry import swing
from hub.kinematics import forward_kinematics
from hub.motion import Motion
from hub.rotations import matrix_to_quat, quat_identity
from hub.skeleton import Skeleton

__all__ = [
    "canonical_human",
    "source_map_for",
    "to_canonical",
    "TRACKERS",
    "Tracker",
    "tracker_poses",
    "retarget_to_canonical",
    "SOURCE_MAPS",
    "PointSpec",
]


def canonical_human() -> Skeleton:
    """The canonical human: T-pose, facing +X, 1.75 m (head top), metres."""
    spec = [
        ("Hips", None, (0, 0, 0), False),
        ("Spine", "Hips", (0, 0, 0.1), False),
        ("Chest", "Spine", (0, 0, 0.2), False),
        ("Neck", "Chest", (0, 0, 0.22), False),
        ("Head", "Neck", (0, 0, 0.1), False),
        ("Head_end", "Head", (0, 0, 0.18), True),
    ]
    for side, s in (("Left", 1), ("Right", -1)):
        spec += [
            (f"{side}Shoulder", "Chest", (0, s * 0.04, 0.18), False),
            (f"{side}Arm", f"{side}Shoulder", (0, s * 0.14, 0), False),
            (f"{side}ForeArm", f"{side}Arm", (0, s * 0.28, 0), False),
            (f"{side}Hand", f"{side}ForeArm", (0, s * 0.25, 0), False),
            (f"{side}Hand_end", f"{side}Hand", (0, s * 0.08, 0), True),
        ]
    for side, s in (("Left", 1), ("Right", -1)):
        spec += [
            (f"{side}UpLeg", "Hips", (0, s * 0.09, -0.05), False),
            (f"{side}Leg", f"{side}UpLeg", (0, 0, -0.42), False),
            (f"{side}Foot", f"{side}Leg", (0, 0, -0.41), False),
            (f"{side}Toe", f"{side}Foot", (0.13, 0, -0.06), False),
            (f"{side}Toe_end", f"{side}Toe", (0.05, 0, 0), True),
        ]
    return Skeleton.from_spec(spec)


# -- trackers ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Tracker:
    name: str
    joint: str
    offset: tuple[float, float, float]  # metres, in the joint's frame
    note: str


TRACKERS: tuple[Tracker, ...] = (
    Tracker(
        "headset", "Head", (0.10, 0.0, 0.08), "in front of the eyes: 10 cm forward, 8 cm up from the base of the skull"
    ),
    Tracker(
        "left_controller",
        "LeftHand",
        (0.0, 0.07, -0.02),
        "in the grip: 7 cm from the wrist along the hand, 2 cm palm-side",
    ),
    Tracker(
        "right_controller",
        "RightHand",
        (0.0, -0.07, -0.02),
        "in the grip: 7 cm from the wrist along the hand, 2 cm palm-side",
    ),
    Tracker("pelvis", "Hips", (-0.12, 0.0, 0.02), "on a belt at the back of the pelvis"),
    Tracker("left_foot", "LeftFoot", (0.08, 0.0, 0.0), "on the top of the foot, 8 cm in front of the ankle"),
    Tracker("right_foot", "RightFoot", (0.08, 0.0, 0.0), "on the top of the foot, 8 cm in front of the ankle"),
)


def tracker_poses(skeleton: Skeleton, positions: np.ndarray, world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tracker positions (T, 6, 3) and orientations (T, 6, 3, 3) from canonical FK (positions, world rotations)."""
    idx = [skeleton.index(t.joint) for t in TRACKERS]
    offsets = np.array([t.offset for t in TRACKERS])
    rot = world[:, idx]
    return positions[:, idx] + np.einsum("tkij,kj->tki", rot, offsets), rot


# -- source maps -------------------------------------------------------------------------------------
PointSpec = str | tuple  # "Joint" | ("between", a, b, t) | ("extend", a, b, metres) | ("offset", joint, (x, y, z))


def _limbs(
    l_arm: list[PointSpec], r_arm: list[PointSpec], l_leg: list[PointSpec], r_leg: list[PointSpec]
) -> dict[str, PointSpec]:
    names = ["Shoulder", "Arm", "ForeArm", "Hand", "Hand_end"]
    legs = ["UpLeg", "Leg", "Foot", "Toe", "Toe_end"]
    out = {}
    for side, arm, leg in (("Left", l_arm, l_leg), ("Right", r_arm, r_leg)):
        out.update({f"{side}{n}": p for n, p in zip(names, arm)})
        out.update({f"{side}{n}": p for n, p in zip(legs, leg)})
    return out


SOURCE_MAPS: dict[str, dict[str, PointSpec]] = {
    "bandai": {
        "Hips": "Hips",
        "Spine": "Spine",
        "Chest": "Chest",
        "Neck": "Neck",
        "Head": "Head",
        "Head_end": ("extend", "Neck", "Head", 0.18),
        **_limbs(
            ["Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L", ("extend", "LowerArm_L", "Hand_L", 0.08)],
            ["Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R", ("extend", "LowerArm_R", "Hand_R", 0.08)],
            ["UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", ("extend", "Foot_L", "Toes_L", 0.05)],
            ["UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R", ("extend", "Foot_R", "Toes_R", 0.05)],
        ),
    },
    "cmu-bvh": {
        "Hips": "Hips",
        "Spine": "lowerback",
        "Chest": "Chest2",
        "Neck": "Neck",
        "Head": "Head",
        "Head_end": "Head_end",
        **_limbs(
            ["LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist", "LFingers_end"],
            ["RightCollar", "RightShoulder", "RightElbow", "RightWrist", "RFingers_end"],
            ["LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "LeftToe_end"],
            ["RightHip", "RightKnee", "RightAnkle", "RightToe", "RightToe_end"],
        ),
    },
    "cmu-asf": {
        "Hips": "root",
        "Spine": "upperback",
        "Chest": "thorax",
        "Neck": "lowerneck",
        "Head": "head",
        "Head_end": "head_end",
        **_limbs(
            ["lclavicle", "lhumerus", "lradius", "lwrist", "lfingers_end"],
            ["rclavicle", "rhumerus", "rradius", "rwrist", "rfingers_end"],
            ["lfemur", "ltibia", "lfoot", "ltoes", "ltoes_end"],
            ["rfemur", "rtibia", "rfoot", "rtoes", "rtoes_end"],
        ),
    },
    "h36m": {
        "Hips": "Hips",
        "Spine": "Spine",
        "Chest": "Spine1",
        "Neck": "Neck",
        "Head": "Head",
        "Head_end": "Head_end",
        **_limbs(
            ["LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftWrist"],
            ["RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightWrist"],
            ["LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "LeftToeBase_end"],
            ["RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "RightToeBase_end"],
        ),
    },
    # an Xsens MVN export (Ponton's takes): four chest segments, Chest3 at the canonical chest's height; the end sites
    # are extended from their bones (one take has them at zero offset)
    "xsens": {
        "Hips": "Hips",
        "Spine": "Chest",
        "Chest": "Chest3",
        "Neck": "Neck",
        "Head": "Head",
        "Head_end": ("extend", "Neck", "Head", 0.18),
        **_limbs(
            ["LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist", ("extend", "LeftElbow", "LeftWrist", 0.08)],
            ["RightCollar", "RightShoulder", "RightElbow", "RightWrist", ("extend", "RightElbow", "RightWrist", 0.08)],
            ["LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", ("extend", "LeftAnkle", "LeftToe", 0.05)],
            ["RightHip", "RightKnee", "RightAnkle", "RightToe", ("extend", "RightAnkle", "RightToe", 0.05)],
        ),
    },
    "reactidle": {
        "Hips": "pelvis",
        "Spine": "spine",
        "Chest": "spine.001",
        "Neck": "neck",
        "Head": "face",
        "Head_end": ("extend", "neck", "face", 0.18),
        **_limbs(
            ["shoulder.L", "upper_arm.L", "forearm.L", "forearm.L_end", ("extend", "forearm.L", "forearm.L_end", 0.08)],
            ["shoulder.R", "upper_arm.R", "forearm.R", "forearm.R_end", ("extend", "forearm.R", "forearm.R_end", 0.08)],
            ["thigh.L", "shin.L", "foot.L", "foot.L_end", ("extend", "foot.L", "foot.L_end", 0.05)],
            ["thigh.R", "shin.R", "foot.R", "foot.R_end", ("extend", "foot.R", "foot.R_end", 0.05)],
        ),
    },
    "deepmimic": {
        "Hips": "root",
        "Spine": ("between", "root", "chest", 0.4),
        "Chest": "chest",
        "Neck": "neck",
        "Head": ("between", "neck", "neck_end", 0.5),
        "Head_end": ("extend", "neck", "neck_end", 0.1),
        **_limbs(
            [
                ("between", "neck", "left_shoulder", 0.35),
                "left_shoulder",
                "left_elbow",
                "left_wrist",
                ("extend", "left_elbow", "left_wrist", 0.08),
            ],
            [
                ("between", "neck", "right_shoulder", 0.35),
                "right_shoulder",
                "right_elbow",
                "right_wrist",
                ("extend", "right_elbow", "right_wrist", 0.08),
            ],
            [
                "left_hip",
                "left_knee",
                "left_ankle",
                ("offset", "left_ankle", (0.13, 0.0, -0.06)),
                ("offset", "left_ankle", (0.18, 0.0, -0.06)),
            ],
            [
                "right_hip",
                "right_knee",
                "right_ankle",
                ("offset", "right_ankle", (0.13, 0.0, -0.06)),
                ("offset", "right_ankle", (0.18, 0.0, -0.06)),
            ],
        ),
    },
}


def _point(spec: PointSpec, sk: Skeleton, pos: np.ndarray, world: np.ndarray) -> np.ndarray:
    if isinstance(spec, str):
        return pos[:, sk.index(spec)]
    kind = spec[0]
    if kind == "between":
        a, b = pos[:, sk.index(spec[1])], pos[:, sk.index(spec[2])]
        return a + spec[3] * (b - a)
    if kind == "extend":
        a, b = pos[:, sk.index(spec[1])], pos[:, sk.index(spec[2])]
        d = b - a
        return b + spec[3] * d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
    if kind == "offset":
        j = sk.index(spec[1])
        return pos[:, j] + world[:, j] @ np.asarray(spec[2], dtype=np.float64)
    raise MotionValueError(f"unknown point spec {spec!r}")


def _frame_joint(spec: PointSpec) -> str:
    """The source joint whose rotation carries a mapped point's segment."""
    return spec if isinstance(spec, str) else spec[1]


def _targets(
    mapping: dict[str, PointSpec], canon: Skeleton, source: Skeleton, pos: np.ndarray, world: np.ndarray
) -> np.ndarray:
    missing = [n for n in canon.names if n not in mapping]
    if missing:
        raise MotionValueError(f"source map lacks canonical points {missing}")
    return np.stack([_point(mapping[n], source, pos, world) for n in canon.names], axis=1)


# Joints whose frame comes from two directions (up, then the side axis), as in the canonical rest:
# (up from, up to, left point, right point, primary axis).
_FRAME_JOINTS = {
    "Hips": ("Hips", "Chest", "LeftUpLeg", "RightUpLeg", "side"),  # the hip axis is rigid to the pelvis
    "Chest": ("Chest", "Neck", "LeftArm", "RightArm", "up"),  # shrugs move the shoulders, not the neck
}


def _frame(up: np.ndarray, side: np.ndarray, primary: str) -> np.ndarray:
    """(T, 3, 3) columns forward, left, up from an up and a left-pointing direction."""
    if primary == "up":
        z = up / np.linalg.norm(up, axis=-1, keepdims=True)
        y = side - np.sum(side * z, axis=-1, keepdims=True) * z
        y /= np.linalg.norm(y, axis=-1, keepdims=True)
    else:
        y = side / np.linalg.norm(side, axis=-1, keepdims=True)
        z = up - np.sum(up * y, axis=-1, keepdims=True) * y
        z /= np.linalg.norm(z, axis=-1, keepdims=True)
    return np.stack([np.cross(y, z), y, z], axis=-1)


def _solve(canon: Skeleton, targets: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
    """World rotations (T, J, 3, 3) of the canonical joints that point its bones at ``targets``.

    ``reference`` (T, J, 3, 3): the calibrated source rotation per canonical joint, which gives
    single-child joints their twist; None means no twist relative to the parent.
    """
    T, J = targets.shape[:2]
    world = np.tile(np.eye(3), (T, J, 1, 1))
    at = {
        n: targets[:, canon.index(n)]
        for n in ("Hips", "Chest", "Neck", "LeftUpLeg", "RightUpLeg", "LeftArm", "RightArm")
    }
    for j in range(J):
        kids = canon.children(j)
        parent = world[:, canon.parents[j]] if j else np.tile(np.eye(3), (T, 1, 1))
        name = canon.names[j]
        if name in _FRAME_JOINTS:
            lo, hi, left, right, primary = _FRAME_JOINTS[name]
            world[:, j] = _frame(at[hi] - at[lo], at[left] - at[right], primary)
        elif len(kids) == 1:
            base = parent if reference is None else reference[:, j]
            current = np.einsum("tij,j->ti", base, canon.offsets[kids[0]])
            world[:, j] = swing(current, targets[:, kids[0]] - targets[:, j]) @ base
        else:
            world[:, j] = parent
    return world


def _mean_rotation(mats: np.ndarray) -> np.ndarray:
    """(..., 3, 3) chordal L2 mean of rotations over axis 0."""
    u, _, vt = np.linalg.svd(mats.sum(axis=0))
    d = np.sign(np.linalg.det(u @ vt))
    fix = np.ones(u.shape[:-1])
    fix[..., -1] = d
    return (u * fix[..., None, :]) @ vt


def retarget_to_canonical(motion: Motion, mapping: dict[str, PointSpec]) -> Motion:
    """The motion of ``motion`` on the canonical human (see the module docstring)."""
    canon = canonical_human()
    src = motion.skeleton
    needed = {
        name
        for spec in mapping.values()
        for name in ([spec] if isinstance(spec, str) else [x for x in spec[1:] if isinstance(x, str)])
    }
    missing = sorted(needed - set(src.names))
    if missing:
        raise MotionValueError(f"the skeleton cannot be mapped onto the canonical human: it lacks the joints {missing}")
    pos, world = forward_kinematics(src, motion.rotations, motion.root_positions, motion.local_translations)
    targets = _targets(mapping, canon, src, pos, world)
    frame_idx = [src.index(_frame_joint(mapping[n])) for n in canon.names]
    # Calibration: the constant rotation between each source joint's frame and the twist-free
    # canonical solution, averaged over the clip (so the head and hands are neutral on average).
    twist_free = _solve(canon, targets, None)
    calib = _mean_rotation(np.swapaxes(world[:, frame_idx], -1, -2) @ twist_free)
    solved = _solve(canon, targets, world[:, frame_idx] @ calib)
    parents = [max(p, 0) for p in canon.parents]
    local = np.swapaxes(solved[:, parents], -1, -2) @ solved
    local[:, 0] = solved[:, 0]
    rotations = matrix_to_quat(local)
    rotations[:, list(np.nonzero(canon.end_sites)[0])] = quat_identity()

    # Leg length = thigh + shank (pose-independent, unlike hip-to-ankle distance), median over frames.
    def segment(a: str, b: str) -> np.ndarray:
        return np.linalg.norm(targets[:, canon.index(a)] - targets[:, canon.index(b)], axis=-1)

    source_leg = float(
        np.median([segment(f"{s}UpLeg", f"{s}Leg") + segment(f"{s}Leg", f"{s}Foot") for s in ("Left", "Right")])
    )
    canon_leg = float(
        np.linalg.norm(canon.offsets[canon.index("LeftLeg")]) + np.linalg.norm(canon.offsets[canon.index("LeftFoot")])
    )
    scale = canon_leg / source_leg
    root = targets[:, 0] * scale
    out = Motion(canon, motion.fps, root, rotations, meta={**motion.meta, "retarget_scale": scale})
    toes = [canon.index("LeftToe_end"), canon.index("RightToe_end")]
    floor = float(np.percentile(out.positions()[:, toes, 2].min(axis=1), 1))
    out.root_positions[:, 2] -= floor
    return out


def source_map_for(motion: Motion) -> str:
    """The name of the ``SOURCE_MAPS`` entry whose source joints the motion's skeleton has."""
    names = set(motion.skeleton.names)
    for key, mapping in SOURCE_MAPS.items():
        needed = {s if isinstance(s, str) else s[1] for s in mapping.values()}
        if needed <= names:
            return key
    raise MotionValueError(
        f"the skeleton ({len(names)} joints, first {sorted(names)[:4]}) is none of the human skeletons motionhub "
        f"maps: {', '.join(SOURCE_MAPS)}"
    )


def to_canonical(motion: Motion) -> Motion:
    """A full-body human motion (any skeleton of ``SOURCE_MAPS``, or the canonical one: also as read back from a BVH
    motionhub wrote, which keeps its joints, parents and offsets but not its left/right pairing) on the canonical
    human."""
    canonical = canonical_human()
    if motion.skeleton == canonical:
        return motion
    s = motion.skeleton
    if s.names == canonical.names and list(s.parents) == list(canonical.parents):
        if np.allclose(s.offsets, canonical.offsets, atol=1e-5):
            return replace(motion, skeleton=canonical)
    return retarget_to_canonical(motion, SOURCE_MAPS[source_map_for(motion)])
