"""The numeric checks of a motion someone gives the hub, in one place for every way in (JSON, BVH, parquet, a live
frame): finite numbers of the right dtype within physical ranges, and the size limits of ``Limits``.

Every check raises ``MotionValueError`` (422 in the service) naming the field and the first bad index, or
``LimitExceededError`` (413) naming the limit; the array checks return what they checked. The ranges:

- frames per second in [1, 1000] (a BVH ``Frame Time`` in [1 ms, 1 s]);
- positions within 1 km of the origin (``MAX_POSITION_M``), in metres;
- quaternions normalisable: finite and not zero (scaled by their largest component before the norm, so that 1e300
  does not overflow to infinity);
- pose vectors (6D rotations and a root position) within ``MAX_POSITION_M`` too, their 6D rotations not degenerate
  (neither column zero, the two not parallel);
- a live frame's time ``t`` finite, in [0, ``MAX_TIME_S``] (a year) and within ``MAX_TIME_STEP_S`` of the frame before
  (a clock that jumps 1e20 s would leave the session waiting for ever).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hub.errors import LimitExceededError, MotionValueError

__all__ = [
    "Limits",
    "FPS_RANGE",
    "MAX_POSITION_M",
    "check_fps",
    "float_array",
    "check_bounded",
    "unit_quaternions",
    "check_rot6d",
    "check_time",
    "count_numbers",
]

FPS_RANGE = (1.0, 1000.0)
MAX_POSITION_M = 1000.0
MAX_TIME_S = 365 * 24 * 3600.0
MAX_TIME_STEP_S = 3600.0


@dataclass(frozen=True)
class Limits:
    """How much one request may ask: checked before its body is decoded and before its answer is built.

    Attributes:
        max_frames: frames of a motion in (poses, tracker samples, BVH frames, parquet rows).
        max_frames_out: frames of a motion out, after resampling (20 fps for Dog Code: 30 min).
        max_values: numbers in one request body (an upper bound counted in the text before it is parsed, read from
            a parquet's metadata): 4 M, 31,000 poses of 129 numbers or 95,000 tracker frames.
    """

    max_frames: int = 100_000
    max_frames_out: int = 36_000
    max_values: int = 4_000_000

    def check_frames(self, n: int, field: str) -> None:
        if n > self.max_frames:
            raise LimitExceededError(f"{field} has {n} frames; at most {self.max_frames} are accepted (max_frames)")

    def check_frames_out(self, n: int, what: str) -> None:
        if n > self.max_frames_out:
            raise LimitExceededError(
                f"{what} would be {n} frames; at most {self.max_frames_out} are answered (max_frames_out): "
                "send a shorter motion or a higher fps"
            )

    def check_values(self, n: int, field: str = "body") -> None:
        if n > self.max_values:
            raise LimitExceededError(f"{field} holds {n} numbers; at most {self.max_values} (max_values)")


def count_numbers(body: bytes, media_type: str) -> int:
    """An upper bound of the numbers a text body holds, counted before anything is parsed (``bytes.count``, about
    0.6 ms a MB): for JSON its commas + 1, for other text (a BVH) its white-space characters + 1."""
    if media_type.endswith("json"):
        return body.count(b",") + 1
    return body.count(b" ") + body.count(b"\t") + body.count(b"\n") + 1


def check_fps(fps, field: str = "fps") -> float:
    """``fps`` as a float in ``FPS_RANGE``."""
    try:
        value = float(fps)
    except (TypeError, ValueError, OverflowError):
        raise MotionValueError(f"{field} must be a number of frames per second, got {fps!r}") from None
    low, high = FPS_RANGE
    if not math.isfinite(value) or not low <= value <= high:
        raise MotionValueError(f"{field} must be in [{low:g}, {high:g}] frames per second, got {value!r}")
    return value


def float_array(value, field: str, shape: str) -> np.ndarray:
    """``value`` (nested lists, an array) as float64; ragged rows, strings or booleans get an error naming ``field``
    and the expected ``shape`` (words, e.g. "(frames, 129)")."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise MotionValueError(f"{field} must be numbers of shape {shape}, with rows of one length") from None
    return array


def check_bounded(array: np.ndarray, field: str, bound: float = MAX_POSITION_M, unit: str = "m") -> np.ndarray:
    """``array`` with every value finite and within ``bound``; the error names the first bad index."""
    bad = ~(np.abs(array) <= bound)  # NaN compares false: caught with the infinities
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "".join(f"[{i}]" for i in index[: max(array.ndim - 1, 2)])
        value = float(array[index])
        reason = "is not finite" if not math.isfinite(value) else f"is beyond {bound:g}{unit and ' ' + unit}"
        raise MotionValueError(f"{field}{where} {reason} ({value!r})")
    return array


def unit_quaternions(quats: np.ndarray, field: str) -> np.ndarray:
    """(..., 4) quaternions normalised; each finite and not zero (scaled before the norm, so no overflow)."""
    check_bounded(quats, field, bound=np.finfo(np.float64).max, unit="")
    scale = np.abs(quats).max(axis=-1, keepdims=True)
    zero = scale[..., 0] < 1e-12
    if zero.any():
        index = "".join(f"[{int(i)}]" for i in np.argwhere(zero)[0])
        raise MotionValueError(f"{field}{index} is a zero quaternion")
    scaled = quats / scale
    return scaled / np.linalg.norm(scaled, axis=-1, keepdims=True)


def check_rot6d(rot6d: np.ndarray, field: str, joints: list[str]) -> np.ndarray:
    """(frames, joints, 6) 6D rotations that Gram-Schmidt can make a rotation of: neither column zero, the two not
    parallel (each within 1e-6 of its length); the error names the frame and the joint."""
    a, b = rot6d[..., :3], rot6d[..., 3:]
    na, nb = np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1)
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    bad = ~((na > 1e-6) & (nb > 1e-6) & (cross > 1e-6 * na * nb))
    if bad.any():
        t, j = (int(i) for i in np.argwhere(bad)[0])
        raise MotionValueError(
            f"{field}[{t}]: the 6D rotation of {joints[j]} is degenerate (a zero or the two columns parallel): "
            f"{np.round(rot6d[t, j], 6).tolist()}"
        )
    return rot6d


def check_time(t, previous: float | None, field: str = "t") -> float:
    """A live frame's time in seconds: finite, in [0, a year], at most an hour after the ``previous`` frame's."""
    if isinstance(t, bool) or not isinstance(t, int | float):
        raise MotionValueError(f"{field} must be a number of seconds, got {t!r}")
    try:
        value = float(t)
    except OverflowError:  # a 400-digit integer
        raise MotionValueError(
            f"{field} must be a number of seconds below {MAX_TIME_S:g}, got a {len(str(t))}-digit one"
        ) from None
    if not math.isfinite(value) or not 0 <= value <= MAX_TIME_S:
        raise MotionValueError(f"{field} must be finite seconds in [0, {MAX_TIME_S:g}], got {value!r}")
    if previous is not None and value - previous > MAX_TIME_STEP_S:
        raise MotionValueError(
            f"{field} = {value:g} s jumps {value - previous:g} s after the previous frame; at most {MAX_TIME_STEP_S:g} s"
        )
    return value
