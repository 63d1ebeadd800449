"""Procedural demo motions: the embedded default when ``../shared/data`` is absent, and fast test data.

Deterministic and kinematically valid by construction: every motion is joint rotations on a
fixed skeleton (constant bone lengths), with the root height set each frame so that the lowest
toe touches the ground (z = 0).

- Dog: the MANN dog's 27-point topology, names and bone lengths (SOURCES.md section 1), in a
  standing rest pose (legs down -Z, spine along +X). Clips: ``walk`` (four-beat lateral
  sequence), ``trot`` (diagonal pairs), ``sit`` (stand -> sit), ``paw_raise`` (sitting, the left
  front paw lifted twice).
- Human: a 27-point humanoid (Hips, Spine, Chest, Neck, Head, Left/Right Shoulder, Arm, ForeArm,
  Hand, UpLeg, Leg, Foot, Toe, with End Sites), 1.75 m tall, T-pose rest. Clips: ``walk``,
  ``sit_down``, ``arm_raise``.

These are not captured motion: anything built from them says so (``meta["source"] = "demo"``).
"""

from __future__ import annotations

import numpy as np

from hub.motion import Motion
from hub.rotations import euler_to_quat, quat_identity
from hub.skeleton import Skeleton, infer_left_right

__all__ = ["dog_skeleton", "human_skeleton", "demo_dog", "demo_human", "DEMO_DOG_CLIPS", "DEMO_HUMAN_CLIPS"]

DEMO_FPS = 60
DEMO_DOG_CLIPS = ("walk", "trot", "sit", "paw_raise")
DEMO_HUMAN_CLIPS = ("walk", "sit_down", "arm_raise")


def _skeleton(spec: list[tuple[str, str | None, tuple[float, float, float], bool]]) -> Skeleton:
    names = [s[0] for s in spec]
    return Skeleton(
        names=tuple(names),
        parents=tuple(-1 if p is None else names.index(p) for _, p, _, _ in spec),
        offsets=np.array([o for _, _, o, _ in spec]),
        end_sites=tuple(e for *_, e in spec),
        left_right=infer_left_right(names),
    )


def dog_skeleton() -> Skeleton:
    """The MANN dog topology (21 joints + 6 End Sites) with its bone lengths, standing rest pose."""
    spec = [("Hips", None, (0, 0, 0), False), ("Spine", "Hips", (0, 0, 0), False), ("Spine1", "Spine", (0.19, 0, 0), False),
            ("Neck", "Spine1", (0.225, 0, 0.006), False), ("Head", "Neck", (0.14, 0, 0), False), ("Head_end", "Head", (0.17, 0, 0), True)]
    for side, s in (("Left", 1), ("Right", -1)):
        spec += [(f"{side}Shoulder", "Spine1", (0.198, s * 0.043, -0.037), False), (f"{side}Arm", f"{side}Shoulder", (0, 0, -0.08), False),
                 (f"{side}ForeArm", f"{side}Arm", (0, 0, -0.152), False), (f"{side}Hand", f"{side}ForeArm", (0, 0, -0.178), False),
                 (f"{side}Hand_end", f"{side}Hand", (0.072, 0, 0), True)]
    for side, s in (("Left", 1), ("Right", -1)):
        spec += [(f"{side}UpLeg", "Hips", (-0.06, s * 0.048, -0.077), False), (f"{side}Leg", f"{side}UpLeg", (0, 0, -0.16), False),
                 (f"{side}Foot", f"{side}Leg", (0, 0, -0.18), False), (f"{side}Foot_end", f"{side}Foot", (0, 0, -0.108), True)]
    spec += [("Tail", "Hips", (-0.068, 0, 0.007), False), ("Tail1", "Tail", (-0.12, 0, 0), False), ("Tail1_end", "Tail1", (-0.12, 0, 0), True)]
    return _skeleton(spec)  # fmt: skip


def human_skeleton() -> Skeleton:
    """A 1.75 m humanoid in T-pose (arms along +-Y, legs down -Z, facing +X)."""
    spec = [("Hips", None, (0, 0, 0), False), ("Spine", "Hips", (0, 0, 0.1), False), ("Chest", "Spine", (0, 0, 0.2), False),
            ("Neck", "Chest", (0, 0, 0.22), False), ("Head", "Neck", (0, 0, 0.1), False), ("Head_end", "Head", (0, 0, 0.18), True)]
    for side, s in (("Left", 1), ("Right", -1)):
        spec += [(f"{side}Shoulder", "Chest", (0, s * 0.04, 0.18), False), (f"{side}Arm", f"{side}Shoulder", (0, s * 0.14, 0), False),
                 (f"{side}ForeArm", f"{side}Arm", (0, s * 0.28, 0), False), (f"{side}Hand", f"{side}ForeArm", (0, s * 0.25, 0), False),
                 (f"{side}Hand_end", f"{side}Hand", (0, s * 0.08, 0), True)]
    for side, s in (("Left", 1), ("Right", -1)):
        spec += [(f"{side}UpLeg", "Hips", (0, s * 0.09, -0.05), False), (f"{side}Leg", f"{side}UpLeg", (0, 0, -0.42), False),
                 (f"{side}Foot", f"{side}Leg", (0, 0, -0.41), False), (f"{side}Toe", f"{side}Foot", (0.13, 0, -0.06), False),
                 (f"{side}Toe_end", f"{side}Toe", (0.05, 0, 0), True)]
    return _skeleton(spec)  # fmt: skip


class _Pose:
    """Per-frame Euler angles (intrinsic ZYX: yaw, pitch, roll; radians) per joint."""

    def __init__(self, skeleton: Skeleton, n: int) -> None:
        self.sk, self.angles = skeleton, np.zeros((n, skeleton.num_joints, 3))

    def pitch(self, name: str, value) -> None:  # about the joint's Y axis (left): + tips +X downwards
        self.angles[:, self.sk.index(name), 1] += value

    def roll(self, name: str, value) -> None:  # about X (forward)
        self.angles[:, self.sk.index(name), 2] += value

    def yaw(self, name: str, value) -> None:
        self.angles[:, self.sk.index(name), 0] += value

    def motion(self, fps: int, forward: np.ndarray, toes: list[str], clip: str, creature: str) -> Motion:
        rotations = euler_to_quat(self.angles, "ZYX")
        rotations[:, list(np.nonzero(self.sk.end_sites)[0])] = quat_identity()
        root = np.zeros((len(forward), 3))
        root[:, 0] = forward
        probe = Motion(self.sk, fps, root, rotations).positions()
        root[:, 2] = -probe[:, [self.sk.index(t) for t in toes], 2].min(axis=1)
        meta = {"source": "demo", "source_format": "procedural", "clip": clip, "creature": creature,
                "licence": "CC0-1.0 (procedural, generated by motionhub)", "units": "m"}  # fmt: skip
        return Motion(self.sk, fps, root, rotations, meta=meta)


def _ramp(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """Smooth 0 -> 1 between ``start`` and ``end`` seconds (smoothstep)."""
    x = np.clip((t - start) / (end - start), 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _step_cycle(phase: np.ndarray, stride: float, duty: float) -> tuple[np.ndarray, np.ndarray]:
    """Foot offset ahead of its hip (m) and lift (0..1) over a gait cycle.

    Stance (phase < duty): the foot moves back at the body's speed (offset from +stride/2 to
    -stride/2), so it stays put on the ground; swing: it returns forward while lifted.
    """
    stance = phase < duty
    u = np.where(stance, phase / duty, (phase - duty) / (1 - duty))
    offset = np.where(stance, stride / 2 - stride * u, -stride / 2 + stride * (u * u * (3 - 2 * u)))
    lift = np.where(stance, 0.0, np.sin(np.pi * u))
    return offset, lift


def demo_dog(clip: str, *, seconds: float = 4.0, fps: int = DEMO_FPS) -> Motion:
    """A procedural dog clip: one of ``DEMO_DOG_CLIPS``."""
    if clip not in DEMO_DOG_CLIPS:
        raise ValueError(f"unknown demo dog clip {clip!r}; choose from {DEMO_DOG_CLIPS}")
    n = int(round(seconds * fps))
    t = np.arange(n) / fps
    pose = _Pose(dog_skeleton(), n)
    pose.pitch("Hips", 0.1)  # the front legs are shorter: tip the body forward so all four paws reach the ground
    pose.pitch("Neck", -0.5)
    pose.pitch("Head", 0.6)
    pose.pitch("Tail", -0.4)
    pose.pitch("Tail1", 0.2 * np.sin(2 * np.pi * 1.5 * t))
    for side in ("Left", "Right"):  # standing posture: slightly bent joints
        pose.pitch(f"{side}Arm", 0.15), pose.pitch(f"{side}ForeArm", -0.25), pose.pitch(f"{side}Hand", 0.1)
        pose.pitch(f"{side}UpLeg", -0.45), pose.pitch(f"{side}Leg", 0.7), pose.pitch(f"{side}Foot", -0.35)
    forward = np.zeros(n)
    if clip in ("walk", "trot"):
        freq, speed, duty = (1.6, 0.9, 0.7) if clip == "walk" else (2.6, 2.0, 0.5)
        phases = {"LeftUpLeg": 0.0, "LeftArm": 0.25, "RightUpLeg": 0.5, "RightArm": 0.75}
        if clip == "trot":
            phases = {"LeftArm": 0.0, "RightUpLeg": 0.0, "RightArm": 0.5, "LeftUpLeg": 0.5}
        for joint, phase in phases.items():
            offset, lift = _step_cycle((freq * t + phase) % 1.0, speed / freq * duty, duty)
            lower = joint.replace("UpLeg", "Leg").replace("Arm", "ForeArm")
            reach = 0.33 if "Arm" in joint else 0.448  # joint to toe: forearm + paw, or thigh + shank + foot
            pose.pitch(joint, -np.arctan2(offset, reach))  # swing the paw to ``offset`` ahead of the joint
            pose.pitch(lower, 0.9 * lift if "Leg" in joint else -0.9 * lift)  # fold the leg to lift the paw
        forward = speed * t
    elif clip in ("sit", "paw_raise"):
        s = _ramp(t, 0.5, 1.7) if clip == "sit" else np.ones(n)
        pose.pitch("Hips", -0.75 * s)  # rear goes down
        pose.pitch("Spine1", 0.15 * s)
        for side in ("Left", "Right"):
            pose.pitch(f"{side}Arm", 0.55 * s), pose.pitch(f"{side}ForeArm", 0.1 * s)
            pose.pitch(f"{side}UpLeg", -1.6 * s), pose.pitch(f"{side}Leg", 1.9 * s), pose.pitch(f"{side}Foot", 0.05 * s)
        if clip == "paw_raise":
            lift = _ramp(t, 0.6, 1.0) - _ramp(t, 1.6, 2.0) + _ramp(t, 2.4, 2.8) - _ramp(t, 3.4, 3.8)
            pose.pitch("LeftArm", -1.9 * lift), pose.pitch("LeftForeArm", 1.1 * lift)
    return pose.motion(fps, forward, ["LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end"], clip, "dog")


def demo_human(clip: str, *, seconds: float = 4.0, fps: int = DEMO_FPS) -> Motion:
    """A procedural human clip: one of ``DEMO_HUMAN_CLIPS``."""
    if clip not in DEMO_HUMAN_CLIPS:
        raise ValueError(f"unknown demo human clip {clip!r}; choose from {DEMO_HUMAN_CLIPS}")
    n = int(round(seconds * fps))
    t = np.arange(n) / fps
    pose = _Pose(human_skeleton(), n)
    for side, s in (("Left", 1), ("Right", -1)):  # arms down from the T-pose
        pose.roll(f"{side}Arm", -s * 1.35)
    forward = np.zeros(n)
    if clip == "walk":
        freq, speed, duty = 0.9, 1.2, 0.6
        for side, phase in (("Left", 0.0), ("Right", 0.5)):
            offset, lift = _step_cycle((freq * t + phase) % 1.0, speed / freq * duty, duty)
            pose.pitch(f"{side}UpLeg", -np.arctan2(offset, 0.9) - 0.5 * lift)
            pose.pitch(f"{side}Leg", 1.0 * lift)
            pose.pitch(f"{side}Arm", 0.6 * np.arctan2(offset, 0.9))  # arms swing against the legs
            pose.pitch(f"{side}ForeArm", -0.3)
        forward = speed * t
    elif clip == "sit_down":
        s = _ramp(t, 0.8, 2.4)
        pose.pitch("Spine", 0.25 * s)
        for side in ("Left", "Right"):
            pose.pitch(f"{side}UpLeg", -1.45 * s), pose.pitch(f"{side}Leg", 1.45 * s)
            pose.pitch(f"{side}ForeArm", -0.8 * s)
    elif clip == "arm_raise":
        up = _ramp(t, 0.7, 1.6) - _ramp(t, 2.6, 3.5)
        pose.roll("RightArm", -2.8 * up)  # the right arm goes up over the head
    return pose.motion(fps, forward, ["LeftToe_end", "RightToe_end", "LeftFoot", "RightFoot"], clip, "human")
