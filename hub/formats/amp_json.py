"""AMP / motion_imitation robot motion JSON (quadruped robots: Laikago, A1, AlienGo).

Both formats are ``{"LoopMode", "FrameDuration", "EnableCycleOffsetPosition",
"EnableCycleOffsetRotation", ["MotionWeight"], "Frames"}``, world Z up, metres, radians:

- motion_imitation (19 values per frame): root position (3), root quaternion xyzw (4),
  12 joint angles.
- AMP (61 values): the 19 above, then 4 toe positions in the base frame (12), base linear
  velocity (3) and angular velocity (3) in the base frame, joint velocities (12), toe velocities
  (12); velocities are forward differences (frame i+1 - frame i) / FrameDuration.

The leg order is **not in the file**; the sources use two, so every call says which:
``"FR_FL_RR_RL"`` (motion_imitation, Alescontrela's AMP_for_hardware, Unitree URDFs) or
``"FL_FR_RL_RR"`` (zerenluo123's A1 data, the HKU AlienGo data). Each leg's three angles are
(hip abduction, thigh, calf). In memory a ``RobotMotion`` always holds the legs in
``CANONICAL_LEG_ORDER`` (FL, FR, RL, RR); ``write_amp_json`` writes the order asked for.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from hub.errors import SourceFormatError, UnsupportedConversionError
from hub.io import atomic_write_text, read_text
from hub.motion import normalize_fps
from hub.rotations import quat_inverse, quat_multiply, quat_to_axis_angle, quat_to_matrix

__all__ = [
    "RobotMotion",
    "read_amp_json",
    "write_amp_json",
    "LegOrder",
    "CANONICAL_LEG_ORDER",
    "forward_difference",
    "amp_json_text",
]

LegOrder = Literal["FR_FL_RR_RL", "FL_FR_RL_RR"]
CANONICAL_LEG_ORDER: LegOrder = "FL_FR_RL_RR"
_LEGS = {"FR_FL_RR_RL": ("FR", "FL", "RR", "RL"), "FL_FR_RL_RR": ("FL", "FR", "RL", "RR")}


def _leg_permutation(src: LegOrder, dst: LegOrder) -> list[int]:
    if src not in _LEGS or dst not in _LEGS:
        raise UnsupportedConversionError(
            f"unknown leg order {src if src not in _LEGS else dst!r}; use one of {sorted(_LEGS)}"
        )
    return [_LEGS[src].index(leg) for leg in _LEGS[dst]]


def _reorder(values: np.ndarray, src: LegOrder, dst: LegOrder) -> np.ndarray:
    """Reorder (T, 12) per-leg triples between leg orders."""
    perm = _leg_permutation(src, dst)
    return values.reshape(-1, 4, 3)[:, perm].reshape(-1, 12)


@dataclass(eq=False)
class RobotMotion:
    """A quadruped robot's motion, legs in ``CANONICAL_LEG_ORDER`` (FL, FR, RL, RR).

    Attributes:
        fps: frames per second (1 / FrameDuration).
        root_positions: (T, 3) metres, world, Z up.
        root_rotations: (T, 4) xyzw, base orientation in the world.
        joint_angles: (T, 12) radians, per leg (hip abduction, thigh, calf).
        toe_positions: (T, 12) metres in the base frame, per leg (x, y, z), or None.
        meta: LoopMode, the cycle-offset flags, MotionWeight, the source and its leg order.
    """

    fps: float
    root_positions: np.ndarray
    root_rotations: np.ndarray
    joint_angles: np.ndarray
    toe_positions: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def num_frames(self) -> int:
        return self.root_positions.shape[0]

    def toes_world(self) -> np.ndarray:
        """(T, 4, 3) the toe positions in the world (from the base pose and the base-frame toes)."""
        rotations = quat_to_matrix(self.root_rotations)
        return self.root_positions[:, None] + np.einsum("tij,tkj->tki", rotations, self.toe_positions.reshape(-1, 4, 3))


def read_amp_json(path: str | Path, *, leg_order: LegOrder) -> RobotMotion:
    """Read a motion_imitation (19 values/frame) or AMP (61 values/frame) JSON file.

    Args:
        leg_order: the file's leg order, which the file itself does not state (see module doc).
    """
    path = Path(path)
    _leg_permutation(leg_order, CANONICAL_LEG_ORDER)
    try:
        data = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise SourceFormatError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None
    for key in ("FrameDuration", "Frames"):
        if not isinstance(data, dict) or key not in data:
            raise SourceFormatError(f"missing key {key!r}", path=path, field=key)
    rows = data["Frames"]
    widths = {len(r) if isinstance(r, list) else -1 for r in rows}
    if not rows or len(widths) != 1 or widths.pop() not in (19, 61):
        raise SourceFormatError(
            "every frame must hold 19 (motion_imitation) or 61 (AMP) numbers", path=path, field="Frames"
        )
    frames = np.array(rows, dtype=np.float64)
    if not np.isfinite(frames).all():
        k = int(np.argwhere(~np.isfinite(frames))[0][0])
        raise SourceFormatError(f"frame {k} has NaN or infinite values", path=path, field=f"Frames[{k}]")
    dt = float(data["FrameDuration"])
    if not dt > 0:
        raise SourceFormatError(f"FrameDuration must be > 0, got {dt}", path=path, field="FrameDuration")
    meta = {k: v for k, v in data.items() if k != "Frames"}
    meta.update(
        source_format="amp-json" if frames.shape[1] == 61 else "motion_imitation-json",
        source_path=str(path),
        source_leg_order=leg_order,
    )
    return RobotMotion(
        fps=normalize_fps(1.0 / dt),
        root_positions=frames[:, 0:3],
        root_rotations=frames[:, 3:7],
        joint_angles=_reorder(frames[:, 7:19], leg_order, CANONICAL_LEG_ORDER),
        toe_positions=_reorder(frames[:, 19:31], leg_order, CANONICAL_LEG_ORDER) if frames.shape[1] == 61 else None,
        meta=meta,
    )


def forward_difference(x: np.ndarray, dt: float) -> np.ndarray:
    d = np.zeros_like(x)
    d[:-1] = (x[1:] - x[:-1]) / dt
    d[-1] = d[-2] if len(x) > 1 else 0.0
    return d


def amp_velocities(motion: RobotMotion) -> np.ndarray:
    """(T, 30) AMP velocity columns 31:61, forward differences, canonical leg order."""
    dt = 1.0 / motion.fps
    inv = quat_to_matrix(quat_inverse(motion.root_rotations))
    lin = np.einsum("tij,tj->ti", inv, forward_difference(motion.root_positions, dt))
    rel = quat_multiply(quat_inverse(motion.root_rotations[:-1]), motion.root_rotations[1:])
    ang = np.zeros_like(lin)
    ang[:-1] = quat_to_axis_angle(rel) / dt
    ang[-1] = ang[-2] if len(ang) > 1 else 0.0
    return np.concatenate(
        [lin, ang, forward_difference(motion.joint_angles, dt), forward_difference(motion.toe_positions, dt)], axis=1
    )


def write_amp_json(
    motion: RobotMotion,
    path: str | Path,
    *,
    leg_order: LegOrder,
    layout: Literal["amp", "motion_imitation"] = "amp",
) -> None:
    """Write ``amp_json_text`` of ``motion`` to ``path``, atomically."""
    atomic_write_text(path, amp_json_text(motion, leg_order=leg_order, layout=layout))


def amp_json_text(
    motion: RobotMotion, *, leg_order: LegOrder, layout: Literal["amp", "motion_imitation"] = "amp"
) -> str:
    """``motion`` with the legs in ``leg_order`` as AMP (61 columns; toe positions needed) or motion_imitation
    (19 columns) JSON text, one frame a line as the sources write it.

    Choice: the velocity columns are recomputed as forward differences, the last frame repeating
    the previous one (the sources' convention for the last frame is not documented); angular
    velocity is the base-frame rotation vector of R_i^T R_{i+1} divided by the frame time (the
    sources' own angular velocities differ from it by less than 0.03 rad/s in 99 % of frames, the rounding of their
    5-decimal quaternions; no other convention fits them better).
    """
    _leg_permutation(CANONICAL_LEG_ORDER, leg_order)
    cols = [motion.root_positions, motion.root_rotations, _reorder(motion.joint_angles, CANONICAL_LEG_ORDER, leg_order)]
    if layout == "amp":
        if motion.toe_positions is None:
            raise UnsupportedConversionError(
                "AMP layout needs toe positions; write layout='motion_imitation' or add them"
            )
        vel = amp_velocities(motion)
        cols += [
            _reorder(motion.toe_positions, CANONICAL_LEG_ORDER, leg_order),
            vel[:, :6],
            _reorder(vel[:, 6:18], CANONICAL_LEG_ORDER, leg_order),
            _reorder(vel[:, 18:30], CANONICAL_LEG_ORDER, leg_order),
        ]
    frames = np.concatenate(cols, axis=1)
    header = {
        "LoopMode": motion.meta.get("LoopMode", "Wrap"),
        "FrameDuration": round(1.0 / motion.fps, 5),
        "EnableCycleOffsetPosition": motion.meta.get("EnableCycleOffsetPosition", True),
        "EnableCycleOffsetRotation": motion.meta.get("EnableCycleOffsetRotation", True),
    }
    if "MotionWeight" in motion.meta:
        header["MotionWeight"] = motion.meta["MotionWeight"]
    lines = ["{"] + [f'"{k}": {json.dumps(v)},' for k, v in header.items()] + ["", '"Frames":', "["]
    lines += [
        "  [" + ", ".join(f"{v:.5f}" for v in row) + "]" + ("," if k < len(frames) - 1 else "")
        for k, row in enumerate(frames)
    ]
    lines += ["]", "}"]
    return "\n".join(lines) + "\n"
