"""Motion metrics: each a short pure function over numpy arrays, SI units (metres, seconds, radians).

Definitions follow VideoPose3D ``common/loss.py`` (Protocols #1-#3, velocity error) and the
papers in ``../shared/papers``; suites convert to mm and degrees and put the unit in the key.
"""

from __future__ import annotations

import numpy as np

from hub.errors import MotionValueError

__all__ = [
    "mpjpe",
    "per_joint_mpjpe",
    "p_mpjpe",
    "n_mpjpe",
    "mpjve",
    "joint_rmse_deg",
    "foot_skating",
    "jitter",
    "check_pair",
]


def check_pair(pred: np.ndarray, target: np.ndarray, *, min_frames: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Both arrays as float64 with the same shape (..., J, 3), finite and non-empty; else MotionValueError naming both shapes."""
    pred, target = np.asarray(pred, dtype=np.float64), np.asarray(target, dtype=np.float64)
    if pred.shape != target.shape:
        raise MotionValueError(f"prediction {pred.shape} and target {target.shape} must have the same shape")
    if pred.ndim < 2 or pred.shape[-1] != 3:
        raise MotionValueError(f"positions must be (..., J, 3), got {pred.shape}")
    if pred.size == 0 or (pred.ndim >= 3 and pred.shape[0] < min_frames):
        raise MotionValueError(f"empty sequence: need at least {min_frames} frame(s), got {pred.shape}")
    for name, a in (("prediction", pred), ("target", target)):
        if not np.isfinite(a).all():
            raise MotionValueError(
                f"{name} has NaN or infinite values (first at index {tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])})"
            )
    return pred, target


def _root_relative(x: np.ndarray, root: int | None) -> np.ndarray:
    return x if root is None else x - x[..., root : root + 1, :]


def per_joint_mpjpe(pred: np.ndarray, target: np.ndarray, *, root: int | None = 0) -> np.ndarray:
    """(J,) mean Euclidean error per joint over all frames, after subtracting the root joint (None: no alignment), metres."""
    pred, target = check_pair(pred, target)
    err = np.linalg.norm(_root_relative(pred, root) - _root_relative(target, root), axis=-1)
    return err.reshape(-1, err.shape[-1]).mean(axis=0)


def mpjpe(pred: np.ndarray, target: np.ndarray, *, root: int | None = 0) -> float:
    """Mean per-joint position error (Protocol #1): mean Euclidean joint distance, root-relative, metres. Shapes (..., J, 3)."""
    pred, target = check_pair(pred, target)
    return float(np.linalg.norm(_root_relative(pred, root) - _root_relative(target, root), axis=-1).mean())


def _procrustes(pred: np.ndarray, target: np.ndarray, *, rotate: bool) -> np.ndarray:
    """Per frame, the similarity (rotation if ``rotate``, uniform scale, translation) that best maps pred onto target."""
    mu_p, mu_t = pred.mean(axis=-2, keepdims=True), target.mean(axis=-2, keepdims=True)
    p, t = pred - mu_p, target - mu_t
    if not rotate:
        scale = np.sum(p * t, axis=(-2, -1), keepdims=True) / np.maximum(
            np.sum(p * p, axis=(-2, -1), keepdims=True), 1e-18
        )
        return scale * p + mu_t
    h = np.swapaxes(p, -1, -2) @ t  # (..., 3, 3)
    u, s, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(u @ vt))  # reflection fix: det(R) = -1 -> flip the last axis
    s[..., -1] *= d
    u[..., :, -1] *= d[..., None]
    r = u @ vt  # p @ r maps pred onto target (row vectors)
    scale = s.sum(axis=-1)[..., None, None] / np.maximum(np.sum(p * p, axis=(-2, -1), keepdims=True), 1e-18)
    return scale * (p @ r) + mu_t


def p_mpjpe(pred: np.ndarray, target: np.ndarray) -> float:
    """MPJPE after per-frame similarity Procrustes alignment: rotation, translation and scale (Protocol #2), metres."""
    pred, target = check_pair(pred, target)
    return float(np.linalg.norm(_procrustes(pred, target, rotate=True) - target, axis=-1).mean())


def n_mpjpe(pred: np.ndarray, target: np.ndarray, *, root: int | None = 0) -> float:
    """MPJPE after a per-frame least-squares scale of the root-relative prediction (Protocol #3), metres."""
    pred, target = check_pair(pred, target)
    p, t = _root_relative(pred, root), _root_relative(target, root)
    scale = np.sum(p * t, axis=(-2, -1), keepdims=True) / np.maximum(np.sum(p * p, axis=(-2, -1), keepdims=True), 1e-18)
    return float(np.linalg.norm(scale * p - t, axis=-1).mean())


def mpjve(pred: np.ndarray, target: np.ndarray, fps: float) -> float:
    """Mean per-joint velocity error: mean norm of the difference of the first time differences, in m/s at ``fps``.

    VideoPose3D's ``mean_velocity_error`` is the same quantity per frame (m/frame): divide by fps to compare.
    Shapes (T, J, 3), T >= 2.
    """
    pred, target = check_pair(pred, target, min_frames=2)
    if pred.ndim < 3:
        raise MotionValueError(f"velocity needs frames: (T, J, 3), got {pred.shape}")
    if not fps > 0:
        raise MotionValueError(f"fps must be > 0, got {fps}")
    return float(np.linalg.norm(np.diff(pred, axis=0) - np.diff(target, axis=0), axis=-1).mean() * fps)


def joint_rmse_deg(pred: np.ndarray, target: np.ndarray, names: list[str], *, joints: list[str] | None = None) -> float:
    """Root-mean-square joint angle error in degrees over the named joints (ADHERENT's measure).

    Args:
        pred, target: (T, N) joint angles in radians, columns named by ``names``.
        joints: the joints to include (default all); unknown names raise, listing the valid ones.
    """
    pred, target = np.asarray(pred, dtype=np.float64), np.asarray(target, dtype=np.float64)
    if pred.shape != target.shape or pred.ndim != 2 or pred.shape[1] != len(names):
        raise MotionValueError(
            f"joint angles must both be (T, {len(names)}) for {len(names)} names; got {pred.shape} and {target.shape}"
        )
    if pred.shape[0] == 0:
        raise MotionValueError("empty sequence: no frames")
    if not (np.isfinite(pred).all() and np.isfinite(target).all()):
        raise MotionValueError("joint angles have NaN or infinite values")
    joints = list(names) if joints is None else joints
    unknown = [j for j in joints if j not in names]
    if unknown:
        raise MotionValueError(f"unknown joints {unknown}; valid: {', '.join(names)}")
    idx = [names.index(j) for j in joints]
    diff = np.angle(np.exp(1j * (pred[:, idx] - target[:, idx])))  # wrap to (-pi, pi]
    return float(np.degrees(np.sqrt(np.mean(diff**2))))


def foot_skating(feet: np.ndarray, fps: float, *, height: float = 0.05, speed: float = 0.5) -> float:
    """Fraction of contact frames in which a foot slides.

    A foot is in contact in a frame when it is below ``height`` m; it slides when it also moves
    faster than ``speed`` m/s horizontally (central differences). The fraction is sliding
    foot-frames over contact foot-frames (0 when there is no contact). Thresholds follow the
    HumanML3D-derived ratio (5 cm, 0.5 m/s).

    Args:
        feet: (T, F, 3) foot (or paw) positions, metres, Z up, ground at z = 0.
    """
    feet = np.asarray(feet, dtype=np.float64)
    if feet.ndim != 3 or feet.shape[-1] != 3 or feet.shape[0] < 2:
        raise MotionValueError(f"feet must be (T >= 2, F, 3), got {feet.shape}")
    if not np.isfinite(feet).all():
        raise MotionValueError("feet have NaN or infinite values")
    planar = np.linalg.norm(np.gradient(feet[..., :2], 1.0 / fps, axis=0), axis=-1)
    contact = feet[..., 2] < height
    return float((contact & (planar > speed)).sum() / max(int(contact.sum()), 1))


def jitter(positions: np.ndarray, fps: float) -> float:
    """Mean jerk: mean norm of the third time derivative of the positions (T >= 4, J, 3), m/s^3."""
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[-1] != 3 or positions.shape[0] < 4:
        raise MotionValueError(f"positions must be (T >= 4, J, 3), got {positions.shape}")
    if not np.isfinite(positions).all():
        raise MotionValueError("positions have NaN or infinite values")
    return float(np.linalg.norm(np.diff(positions, n=3, axis=0), axis=-1).mean() * fps**3)
