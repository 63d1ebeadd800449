"""Rotation conversions in torch, differentiable, with the conventions of ``hub.rotations``.

Quaternions x, y, z, w; column-vector matrices; 6D = first two columns; Euler orders as scipy
(upper case intrinsic, lower case extrinsic; Tait-Bryan orders). Every function keeps the dtype
and device of its input and batches over any leading shape.
"""

from __future__ import annotations

import torch

from hub.rotations import check_euler_order

__all__ = [
    "quat_to_matrix",
    "matrix_to_quat",
    "matrix_to_rot6d",
    "rot6d_to_matrix",
    "euler_to_matrix",
    "matrix_to_euler",
    "axis_angle_to_matrix",
    "matrix_to_axis_angle",
    "axis_angle_to_quat",
    "quat_to_axis_angle",
    "quat_multiply",
]

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """(..., 4) xyzw -> (..., 3, 3). Non-unit quaternions are normalised."""
    q = q / q.norm(dim=-1, keepdim=True)
    x, y, z, w = q.unbind(-1)
    m = torch.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - z * w),
            2 * (x * z + y * w),
            2 * (x * y + z * w),
            1 - 2 * (x * x + z * z),
            2 * (y * z - x * w),
            2 * (x * z - y * w),
            2 * (y * z + x * w),
            1 - 2 * (x * x + y * y),
        ],
        dim=-1,
    )
    return m.reshape(*q.shape[:-1], 3, 3)


def matrix_to_quat(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 4) xyzw with w >= 0, from the best-conditioned of four candidates."""
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    # 4*x^2, 4*y^2, 4*z^2, 4*w^2 (each >= 0 for a rotation)
    sq = torch.stack([1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22, 1 + m00 + m11 + m22], dim=-1)
    root = torch.sqrt(torch.clamp(sq, min=1e-12))
    # Row k: the quaternion (times 4*q_k) computed from the k-th largest component.
    cand = torch.stack(
        [
            torch.stack([sq[..., 0], m01 + m10, m02 + m20, m21 - m12], dim=-1),
            torch.stack([m01 + m10, sq[..., 1], m12 + m21, m02 - m20], dim=-1),
            torch.stack([m02 + m20, m12 + m21, sq[..., 2], m10 - m01], dim=-1),
            torch.stack([m21 - m12, m02 - m20, m10 - m01, sq[..., 3]], dim=-1),
        ],
        dim=-2,
    ) / (2 * root[..., None])
    best = sq.argmax(dim=-1)
    q = torch.gather(cand, -2, best[..., None, None].expand(*best.shape, 1, 4)).squeeze(-2)
    q = q / q.norm(dim=-1, keepdim=True)
    return torch.where(q[..., 3:4] < 0, -q, q)


def matrix_to_rot6d(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 6): the first two columns."""
    return torch.cat([m[..., :, 0], m[..., :, 1]], dim=-1)


def rot6d_to_matrix(r: torch.Tensor) -> torch.Tensor:
    """(..., 6) -> (..., 3, 3) by Gram-Schmidt (Zhou et al. 2019)."""
    a, b = r[..., :3], r[..., 3:]
    c0 = torch.nn.functional.normalize(a, dim=-1)
    c1 = torch.nn.functional.normalize(b - (c0 * b).sum(-1, keepdim=True) * c0, dim=-1)
    c2 = torch.linalg.cross(c0, c1, dim=-1)
    return torch.stack([c0, c1, c2], dim=-1)


def _axis_matrix(axis: int, angle: torch.Tensor) -> torch.Tensor:
    c, s = torch.cos(angle), torch.sin(angle)
    one, zero = torch.ones_like(angle), torch.zeros_like(angle)
    if axis == 0:
        rows = [one, zero, zero, zero, c, -s, zero, s, c]
    elif axis == 1:
        rows = [c, zero, s, zero, one, zero, -s, zero, c]
    else:
        rows = [c, -s, zero, s, c, zero, zero, zero, one]
    return torch.stack(rows, dim=-1).reshape(*angle.shape, 3, 3)


def euler_to_matrix(angles: torch.Tensor, order: str) -> torch.Tensor:
    """(..., 3) radians -> (..., 3, 3). Intrinsic "ZXY": R = Rz(a0) Rx(a1) Ry(a2)."""
    order = check_euler_order(order)
    mats = [_axis_matrix(_AXIS[ax.upper()], angles[..., i]) for i, ax in enumerate(order)]
    if order.islower():  # extrinsic: the first rotation is applied first, in fixed axes
        mats = mats[::-1]
    return mats[0] @ mats[1] @ mats[2]


def matrix_to_euler(m: torch.Tensor, order: str) -> torch.Tensor:
    """(..., 3, 3) -> (..., 3) radians, the inverse of ``euler_to_matrix`` (middle angle in [-pi/2, pi/2])."""
    order = check_euler_order(order)
    intrinsic = order.upper() if order.isupper() else order.upper()[::-1]
    i, j, k = (_AXIS[a] for a in intrinsic)
    sign = 1.0 if (j - i) % 3 == 1 else -1.0  # +1 for cyclic (even) axis sequences
    a = torch.atan2(-sign * m[..., j, k], m[..., k, k])
    b = torch.asin(torch.clamp(sign * m[..., i, k], -1.0, 1.0))
    c = torch.atan2(-sign * m[..., i, j], m[..., i, i])
    out = torch.stack([a, b, c], dim=-1)
    return out if order.isupper() else out.flip(-1)


def axis_angle_to_quat(v: torch.Tensor) -> torch.Tensor:
    """(..., 3) rotation vector -> (..., 4) xyzw; smooth at zero angle."""
    angle = v.norm(dim=-1, keepdim=True)
    half = angle / 2
    small = angle < 1e-6
    # sin(x/2)/x, with its Taylor series near 0 so the gradient stays finite.
    safe = torch.where(small, torch.ones_like(angle), angle)
    k = torch.where(small, 0.5 - angle**2 / 48, torch.sin(half) / safe)
    return torch.cat([v * k, torch.cos(half)], dim=-1)


def quat_to_axis_angle(q: torch.Tensor) -> torch.Tensor:
    """(..., 4) xyzw -> (..., 3) rotation vector with angle in [0, pi]."""
    q = torch.where(q[..., 3:4] < 0, -q, q)
    q = q / q.norm(dim=-1, keepdim=True)
    s = q[..., :3].norm(dim=-1, keepdim=True)
    angle = 2 * torch.atan2(s, q[..., 3:4])
    small = s < 1e-8
    safe = torch.where(small, torch.ones_like(s), s)
    k = torch.where(small, 2.0 / q[..., 3:4], angle / safe)
    return q[..., :3] * k


def axis_angle_to_matrix(v: torch.Tensor) -> torch.Tensor:
    """(..., 3) rotation vector -> (..., 3, 3)."""
    return quat_to_matrix(axis_angle_to_quat(v))


def matrix_to_axis_angle(m: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 3) rotation vector."""
    return quat_to_axis_angle(matrix_to_quat(m))


def quat_multiply(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a * b of xyzw quaternions (b first, then a); broadcasts."""
    ax, ay, az, aw = a.unbind(-1)
    bx, by, bz, bw = b.unbind(-1)
    return torch.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        dim=-1,
    )
