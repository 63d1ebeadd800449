"""Rotation conversions in numpy (float64 in, float64 out).

Conventions (DESIGN.md): quaternions are **x, y, z, w**; matrices act on column vectors; the 6D
representation (Zhou et al. 2019) is the first two *columns* of the matrix, stored as
``(..., 6) = [c0x, c0y, c0z, c1x, c1y, c1z]``; Euler orders follow scipy: upper case = intrinsic
(``"ZXY"`` means R = Rz(a) Rx(b) Ry(c), as BVH channels), lower case = extrinsic.

scipy's ``Rotation`` does the heavy lifting; this module only adds batching over any leading shape
and the 6D representation. ``hub.rotations_torch`` has the same functions in torch.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from hub.errors import MotionValueError

__all__ = [
    "quat_to_matrix",
    "matrix_to_quat",
    "matrix_to_rot6d",
    "rot6d_to_matrix",
    "rot6d_orthonormal",
    "quat_to_rot6d",
    "euler_to_matrix",
    "matrix_to_euler",
    "euler_to_quat",
    "axis_angle_to_matrix",
    "matrix_to_axis_angle",
    "axis_angle_to_quat",
    "quat_to_axis_angle",
    "quat_multiply",
    "quat_inverse",
    "quat_identity",
    "quat_canonical",
    "check_euler_order",
]

_TAIT_BRYAN = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}


def check_euler_order(order: str) -> str:
    """Return ``order`` if it is a Tait-Bryan order (``"ZXY"`` intrinsic, ``"zxy"`` extrinsic)."""
    if not isinstance(order, str) or len(order) != 3 or order.upper() not in _TAIT_BRYAN:
        raise MotionValueError(
            f"unknown rotation order {order!r}: use three distinct axes, upper case for intrinsic "
            f"(BVH channel order, e.g. 'ZXY') or lower case for extrinsic; valid: {sorted(_TAIT_BRYAN)}"
        )
    if not (order.isupper() or order.islower()):
        raise MotionValueError(f"rotation order {order!r} mixes upper and lower case")
    return order


def _flat(a: np.ndarray, tail: tuple[int, ...]) -> tuple[np.ndarray, tuple[int, ...]]:
    a = np.asarray(a, dtype=np.float64)
    if a.shape[a.ndim - len(tail) :] != tail:
        raise MotionValueError(f"expected an array of shape (..., {', '.join(map(str, tail))}), got {a.shape}")
    lead = a.shape[: a.ndim - len(tail)]
    return a.reshape((-1, *tail)), lead


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) xyzw -> (..., 3, 3). Non-unit quaternions are normalised."""
    f, lead = _flat(q, (4,))
    return Rotation.from_quat(f).as_matrix().reshape(*lead, 3, 3)


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 4) xyzw with w >= 0."""
    f, lead = _flat(m, (3, 3))
    return quat_canonical(Rotation.from_matrix(f).as_quat()).reshape(*lead, 4)


def matrix_to_rot6d(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 6): the first two columns, column by column."""
    m = np.asarray(m, dtype=np.float64)
    return np.concatenate([m[..., :, 0], m[..., :, 1]], axis=-1)


def rot6d_to_matrix(r: np.ndarray) -> np.ndarray:
    """(..., 6) -> (..., 3, 3) by Gram-Schmidt (Zhou et al. 2019, eq. 16)."""
    c = rot6d_orthonormal(r)
    c0, c1 = c[..., :3], c[..., 3:]
    return np.stack([c0, c1, np.cross(c0, c1)], axis=-1)


def rot6d_orthonormal(r: np.ndarray) -> np.ndarray:
    """(..., 6) -> (..., 6): the first two columns of ``rot6d_to_matrix(r)``, without building the matrix."""
    r = np.asarray(r, dtype=np.float64)
    if r.shape[-1] != 6:
        raise MotionValueError(f"expected an array of shape (..., 6), got {r.shape}")
    a, b = r[..., :3], r[..., 3:]
    c0 = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b - np.sum(c0 * b, axis=-1, keepdims=True) * c0
    return np.concatenate([c0, b / np.linalg.norm(b, axis=-1, keepdims=True)], axis=-1)


def quat_to_rot6d(q: np.ndarray) -> np.ndarray:
    """(..., 4) xyzw -> (..., 6)."""
    return matrix_to_rot6d(quat_to_matrix(q))


def euler_to_matrix(angles: np.ndarray, order: str) -> np.ndarray:
    """(..., 3) radians, in the order's axis sequence -> (..., 3, 3)."""
    f, lead = _flat(angles, (3,))
    return Rotation.from_euler(check_euler_order(order), f).as_matrix().reshape(*lead, 3, 3)


def matrix_to_euler(m: np.ndarray, order: str) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) radians; middle angle in [-pi/2, pi/2], the others in (-pi, pi]."""
    f, lead = _flat(m, (3, 3))
    return Rotation.from_matrix(f).as_euler(check_euler_order(order)).reshape(*lead, 3)


def euler_to_quat(angles: np.ndarray, order: str) -> np.ndarray:
    """(..., 3) radians -> (..., 4) xyzw."""
    return matrix_to_quat(euler_to_matrix(angles, order))


def axis_angle_to_matrix(v: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vector (axis * angle, radians; exponential map) -> (..., 3, 3)."""
    f, lead = _flat(v, (3,))
    return Rotation.from_rotvec(f).as_matrix().reshape(*lead, 3, 3)


def matrix_to_axis_angle(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) rotation vector with angle in [0, pi]."""
    f, lead = _flat(m, (3, 3))
    return Rotation.from_matrix(f).as_rotvec().reshape(*lead, 3)


def axis_angle_to_quat(v: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vector -> (..., 4) xyzw."""
    f, lead = _flat(v, (3,))
    return quat_canonical(Rotation.from_rotvec(f).as_quat()).reshape(*lead, 4)


def quat_to_axis_angle(q: np.ndarray) -> np.ndarray:
    """(..., 4) xyzw -> (..., 3) rotation vector."""
    f, lead = _flat(q, (4,))
    return Rotation.from_quat(f).as_rotvec().reshape(*lead, 3)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of xyzw quaternions (the rotation b first, then a); broadcasts."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_inverse(q: np.ndarray) -> np.ndarray:
    """Inverse of unit xyzw quaternions (the conjugate)."""
    q = np.asarray(q, dtype=np.float64)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_identity(shape: tuple[int, ...] = ()) -> np.ndarray:
    """Identity quaternions of the given leading shape, (..., 4) xyzw."""
    q = np.zeros((*shape, 4))
    q[..., 3] = 1.0
    return q


def quat_canonical(q: np.ndarray) -> np.ndarray:
    """The same rotations with w >= 0 (q and -q are one rotation)."""
    q = np.asarray(q, dtype=np.float64)
    return np.where(q[..., 3:4] < 0, -q, q)
