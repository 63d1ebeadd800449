"""IsaacLab's AMP motion ``.npz`` (the layout of ``isaaclab_tasks/direct/humanoid_amp/motions``), for robot motions.

Arrays: ``fps`` (scalar), ``dof_names`` (D,), ``body_names`` (B,), ``dof_positions`` and ``dof_velocities`` (T, D),
``body_positions`` (T, B, 3, world, m), ``body_rotations`` (T, B, 4), ``body_linear_velocities`` and
``body_angular_velocities`` (T, B, 3, world). IsaacLab stores quaternions **w, x, y, z**: they are converted here at the
boundary (inside motionhub they are x, y, z, w). Choice: velocities are forward differences, the last frame
repeating the one before (as the AMP JSON writer), angular ones the world-frame rotation vector of
R_{i+1} R_i^T over the frame time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.formats.amp_json import forward_difference
from hub.io import atomic_path
from hub.rotations import quat_inverse, quat_multiply, quat_to_axis_angle

__all__ = ["write_isaaclab_npz", "read_isaaclab_npz"]

KEYS = (
    "fps",
    "dof_names",
    "body_names",
    "dof_positions",
    "dof_velocities",
    "body_positions",
    "body_rotations",
    "body_linear_velocities",
    "body_angular_velocities",
)


def write_isaaclab_npz(
    path: str | Path,
    *,
    fps: float,
    dof_names: list[str],
    dof_positions: np.ndarray,
    body_names: list[str],
    body_positions: np.ndarray,
    body_rotations: np.ndarray,
) -> None:
    """Write the npz atomically from positions and x y z w rotations; velocities are derived (module doc)."""
    dt = 1.0 / fps
    relative = quat_multiply(body_rotations[1:], quat_inverse(body_rotations[:-1]))
    angular = np.zeros(body_positions.shape)
    angular[:-1] = quat_to_axis_angle(relative) / dt
    angular[-1] = angular[-2] if len(angular) > 1 else 0.0
    arrays = {
        "fps": np.float64(fps),
        "dof_names": np.array(dof_names),
        "body_names": np.array(body_names),
        "dof_positions": dof_positions.astype(np.float32),
        "dof_velocities": forward_difference(dof_positions, dt).astype(np.float32),
        "body_positions": body_positions.astype(np.float32),
        "body_rotations": np.roll(body_rotations, 1, axis=-1).astype(np.float32),  # xyzw -> wxyz
        "body_linear_velocities": forward_difference(body_positions, dt).astype(np.float32),
        "body_angular_velocities": angular.astype(np.float32),
    }
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


def read_isaaclab_npz(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of an IsaacLab motion npz, ``body_rotations`` back in x y z w; names as lists."""
    path = Path(path)
    try:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise SourceFormatError(f"not a readable npz: {exc}", path=path) from None
    missing = [k for k in KEYS if k not in arrays]
    if missing:
        raise SourceFormatError(f"missing arrays {missing}", path=path, field=missing[0])
    arrays["body_rotations"] = np.roll(arrays["body_rotations"], -1, axis=-1)
    arrays["dof_names"], arrays["body_names"] = arrays["dof_names"].tolist(), arrays["body_names"].tolist()
    arrays["fps"] = float(arrays["fps"])
    return arrays
