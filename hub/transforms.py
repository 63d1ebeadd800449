"""Operations on whole motions: mirroring, resampling, windowing."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hub.errors import MotionValueError
from hub.motion import Motion, normalize_fps
from hub.rotations import matrix_to_quat, quat_to_matrix

__all__ = ["mirror", "resample", "slerp", "window_bounds", "windows"]

WORLD_MIRROR_AXIS = 1  # the sagittal plane of the world frame is XZ: Y (left) flips


def _reflection(axis: int) -> np.ndarray:
    m = np.eye(3)
    m[axis, axis] = -1.0
    return m


def mirror(motion: Motion) -> Motion:
    """Left/right mirror image of ``motion`` on the same skeleton.

    World positions reflect across the XZ plane (y -> -y). With M_w that reflection and M_r the
    reflection of the skeleton's rest frame (``Skeleton.mirror_axis``), local rotations become
    M_r R M_r, the root's world rotation M_w R M_r, and the left and right joints swap data, so
    that FK of the result is the reflected FK of the input (up to the rest asymmetry of the
    skeleton, 1.5 mm for the MANN dog). Mirroring twice gives back the input.
    """
    sk = motion.skeleton
    mr, mw = _reflection(sk.mirror_axis()), _reflection(WORLD_MIRROR_AXIS)
    perm = sk.mirror_permutation()
    mats = quat_to_matrix(motion.rotations)[:, perm]
    mats = mr @ mats @ mr
    mats[:, 0] = mw @ quat_to_matrix(motion.rotations[:, 0]) @ mr
    lt = None
    if motion.local_translations is not None:
        lt = motion.local_translations[:, perm] @ mr
        lt[:, 0] = motion.local_translations[:, 0] @ mw
    meta = dict(motion.meta, mirrored=not motion.meta.get("mirrored", False))
    return replace(
        motion,
        root_positions=motion.root_positions @ mw,
        rotations=matrix_to_quat(mats),
        local_translations=lt,
        meta=meta,
    )


def slerp(q0: np.ndarray, q1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation of xyzw quaternions, shortest path; w broadcasts over (..., 1)."""
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)
    dot = np.clip(np.abs(dot), -1.0, 1.0)
    theta = np.arccos(dot)
    sin = np.sin(theta)
    small = sin < 1e-9
    safe = np.where(small, 1.0, sin)
    a = np.where(small, 1.0 - w, np.sin((1.0 - w) * theta) / safe)
    b = np.where(small, w, np.sin(w * theta) / safe)
    q = a * q0 + b * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def resample(motion: Motion, fps: float) -> Motion:
    """Resample to ``fps`` over the same duration: slerp for rotations, linear for positions.

    Output frame k is at time k / fps for k = 0 .. floor(duration * fps). Frames that fall on
    source frames (within 1e-6 frame) are copied exactly.
    """
    fps = normalize_fps(fps)
    if motion.num_frames < 2:
        raise MotionValueError("cannot resample a motion with fewer than 2 frames")
    n = int(np.floor(motion.duration * fps + 1e-6)) + 1
    u = np.arange(n) * (motion.fps / fps)
    nearest = np.round(u)
    u = np.where(np.abs(u - nearest) < 1e-6, nearest, u)
    i0 = np.minimum(np.floor(u).astype(int), motion.num_frames - 2)
    w = u - i0
    exact = u == np.round(u)
    src = np.round(u).astype(int)

    def lerp(a: np.ndarray) -> np.ndarray:
        out = a[i0] + (a[i0 + 1] - a[i0]) * w.reshape(-1, *([1] * (a.ndim - 1)))
        out[exact] = a[src[exact]]
        return out

    rotations = slerp(motion.rotations[i0], motion.rotations[i0 + 1], w[:, None, None])
    rotations[exact] = motion.rotations[src[exact]]
    lt = None if motion.local_translations is None else lerp(motion.local_translations)
    return replace(
        motion,
        fps=fps,
        root_positions=lerp(motion.root_positions),
        rotations=rotations,
        local_translations=lt,
        meta=dict(motion.meta),
    )


def window_bounds(num_frames: int, length: int, overlap: int, *, cover_tail: bool = True) -> list[tuple[int, int]]:
    """[start, stop) of windows of ``length`` frames that overlap by ``overlap`` frames.

    Dog Code: tau = 60 frames with a 10-frame overlap. Choice: with ``cover_tail`` a last window
    ends at the last frame when the regular stride leaves frames uncovered; a clip shorter than
    ``length`` gives no window.
    """
    if length <= 0 or not 0 <= overlap < length:
        raise MotionValueError(f"window length must be > 0 and 0 <= overlap < length; got {length}, {overlap}")
    stride = length - overlap
    bounds = [(s, s + length) for s in range(0, num_frames - length + 1, stride)]
    if cover_tail and bounds and bounds[-1][1] < num_frames:
        bounds.append((num_frames - length, num_frames))
    return bounds


def windows(motion: Motion, length: int, overlap: int, *, cover_tail: bool = True) -> list[Motion]:
    """The motion cut into windows (see ``window_bounds``)."""
    return [motion.slice(a, b) for a, b in window_bounds(motion.num_frames, length, overlap, cover_tail=cover_tail)]
