"""What Dog Code takes in: six tracker poses, from a tracker JSON document or a full-body human motion.

Tracker JSON (the body of ``POST /v1/map/human-to-quadruped`` and of ``motionhub map FILE.json``)::

    {"fps": 30, "trackers": [[[x, y, z, qx, qy, qz, qw] x 6 devices] per frame]}

devices in the order headset, left_controller, right_controller, pelvis, left_foot, right_foot;
metres, world Z up; quaternions x y z w. A full-body motion (BVH of a supported human skeleton) is
retargeted onto the canonical human and its trackers are read off it (``hub.human_body``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hub.errors import MotionValueError, SourceFormatError, SourceNotFoundError
from hub.human_body import TRACKERS, canonical_human, to_canonical, tracker_poses
from hub.input_checks import check_bounded, check_fps, float_array, unit_quaternions
from hub.kinematics import forward_kinematics
from hub.motion import Motion
from hub.rotations import quat_to_matrix

__all__ = [
    "trackers_from_array",
    "trackers_from_motion",
    "trackers_from_bvh",
    "read_tracker_file",
    "tracker_quaternions",
]


def trackers_from_array(trackers, fps) -> tuple[np.ndarray, np.ndarray, float]:
    """(positions (T, 6, 3), rotations (T, 6, 3, 3), fps) from a (T, 6, 7) array-like; errors name the field."""
    fps = check_fps(fps)
    positions, quats = tracker_quaternions(trackers)
    return positions, quat_to_matrix(quats), fps


def tracker_quaternions(trackers, field: str = "trackers") -> tuple[np.ndarray, np.ndarray]:
    """(positions (T, 6, 3), unit xyzw quaternions (T, 6, 4)) from a (T, 6, 7) array-like; errors name the field
    (``hub.input_checks``: positions within 1 km, quaternions normalisable)."""
    shape = "(frames, 6 devices, [x, y, z, qx, qy, qz, qw])"
    array = float_array(trackers, field, shape)
    if array.ndim != 3 or array.shape[1:] != (len(TRACKERS), 7) or not len(array):
        raise MotionValueError(
            f"{field} must have shape {shape} (devices {', '.join(t.name for t in TRACKERS)}), got {array.shape}"
        )
    positions = check_bounded(array[..., :3], field)
    return positions, unit_quaternions(array[..., 3:], field)


def trackers_from_motion(motion: Motion) -> tuple[np.ndarray, np.ndarray, float]:
    """The six trackers of a full-body human motion (any skeleton of ``SOURCE_MAPS``, or the canonical one)."""
    canon = canonical_human()
    body = to_canonical(motion)
    pos, world = forward_kinematics(canon, body.rotations, body.root_positions)
    positions, rotations = tracker_poses(canon, pos, world)
    return check_bounded(positions, "the tracker positions of the motion"), rotations, check_fps(body.fps)


def trackers_from_bvh(data: bytes) -> tuple[np.ndarray, np.ndarray, float]:
    """The six trackers of a full-body human BVH given as bytes (a request body)."""
    from hub.formats import read_bvh_bytes

    return trackers_from_motion(read_bvh_bytes(data))


def read_tracker_file(path: Path) -> tuple[np.ndarray, np.ndarray, float]:
    """The trackers of a tracker JSON document or of a full-body human motion file (any format the hub reads)."""
    from hub.formats import read_motion

    path = Path(path)
    if not path.exists():
        raise SourceNotFoundError(f"{path}: no such file")
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise SourceFormatError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None
        if not isinstance(data, dict) or "trackers" not in data or "fps" not in data:
            raise SourceFormatError("a tracker JSON needs 'fps' and 'trackers'", path=path, field="trackers")
        return trackers_from_array(data["trackers"], data["fps"])
    motion = read_motion(path)
    if not isinstance(motion, Motion):
        raise SourceFormatError(
            f"a {type(motion).__name__} is not a full-body human motion: Dog Code needs six trackers "
            "(a 3-point VR recording lacks the pelvis and feet)",
            path=path,
        )
    return trackers_from_motion(motion)
