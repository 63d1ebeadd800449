"""Human3.6M exponential-map text files (the motion-prediction release: 99 floats per line, 50 fps).

Layout (``../shared/data/human/SOURCES.md`` section 7): columns 0-2 are the root translation
*increment* and 3-5 the root rotation increment (axis-angle), both in the previous root frame;
columns 3+3j .. 5+3j (j = 1..31) the local rotation of joint j. Integration (the public loaders'
``revert_coordinate_space``): R_t = exp(r_t) R_{t-1}, T_t = T_{t-1} + R_{t-1}^T d_t, R_0 = I, T_0 = 0.
The public loaders use row vectors (p_j = o_j R_parent + p_parent, R_j = exp(r_j) R_parent), so
in motionhub's column convention every rotation is the transpose: local = exp(r_j)^T.

The skeleton is not in the files: it is the 32-joint skeleton of those loaders, in millimetres,
Y up, toes +Z, the subject's left +X (converted to Z up and metres like BVH).
LICENCE: Human3.6M data is research-only and must never be published (DESIGN.md, SOURCES.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.io import Y_UP_TO_Z_UP, read_text
from hub.motion import Motion
from hub.rotations import axis_angle_to_matrix, matrix_to_quat
from hub.skeleton import Skeleton, infer_left_right

__all__ = ["read_h36m_expmap", "H36M_SKELETON_MM"]

H36M_FPS = 50
_PARENTS = (
    -1,
    0,
    1,
    2,
    3,
    4,
    0,
    6,
    7,
    8,
    9,
    0,
    11,
    12,
    13,
    14,
    12,
    16,
    17,
    18,
    19,
    20,
    19,
    22,
    12,
    24,
    25,
    26,
    27,
    28,
    27,
    30,
)
_NAMES = (
    "Hips",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "RightToeBase",
    "RightToeBase_end",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "LeftToeBase",
    "LeftToeBase_end",
    "Spine",
    "Spine1",
    "Neck",
    "Head",
    "Head_end",
    "LeftShoulder",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "LeftHandThumb",
    "LeftHandThumb_end",
    "LeftWrist",
    "LeftWrist_end",
    "RightShoulder",
    "RightArm",
    "RightForeArm",
    "RightHand",
    "RightHandThumb",
    "RightHandThumb_end",
    "RightWrist",
    "RightWrist_end",
)
# Offsets in mm (row j = joint j), from the public Human3.6M loaders.
H36M_SKELETON_MM = np.array(
    [
        [0, 0, 0],
        [-132.95, 0, 0],
        [0, -442.89, 0],
        [0, -454.21, 0],
        [0, 0, 162.77],
        [0, 0, 75.00],
        [132.95, 0, 0],
        [0, -442.89, 0],
        [0, -454.21, 0],
        [0, 0, 162.77],
        [0, 0, 75.00],
        [0, 0.1, 0],
        [0, 233.38, 0],
        [0, 257.08, 0],
        [0, 121.13, 0],
        [0, 115.00, 0],
        [0, 257.08, 0],
        [0, 151.03, 0],
        [0, 278.88, 0],
        [0, 251.73, 0],
        [0, 0, 0],
        [0, 0, 100.00],
        [0, 100.00, 0],
        [0, 0, 0],
        [0, 257.08, 0],
        [0, 151.03, 0],
        [0, 278.89, 0],
        [0, 251.73, 0],
        [0, 0, 0],
        [0, 0, 100.00],
        [0, 137.50, 0],
        [0, 0, 0],
    ]
)
_END_SITES = tuple(name.endswith("_end") for name in _NAMES)


def h36m_skeleton() -> Skeleton:
    """The 32-joint Human3.6M skeleton in the DESIGN.md frame (metres, Z up)."""
    return Skeleton(
        names=_NAMES,
        parents=_PARENTS,
        offsets=H36M_SKELETON_MM @ Y_UP_TO_Z_UP.T / 1000.0,
        end_sites=_END_SITES,
        left_right=infer_left_right(_NAMES),
    )


def read_h36m_expmap(path: str | Path) -> Motion:
    """Read a Human3.6M exp-map text file; root increments integrated from the origin."""
    path = Path(path)
    rows = []
    for n, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != 99:
            raise SourceFormatError(f"expected 99 comma-separated values, found {len(cells)}", path=path, line=n)
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise SourceFormatError("a value is not a number", path=path, line=n) from None
        if not np.isfinite(values).all():
            col = int(np.argwhere(~np.isfinite(values))[0][0])
            raise SourceFormatError(f"column {col} is not finite", path=path, line=n, field=f"column {col}")
        rows.append(values)
    if not rows:
        raise SourceFormatError("no frames", path=path)
    data = np.array(rows)
    T = data.shape[0]
    local_row = axis_angle_to_matrix(data[:, 3:].reshape(T, 32, 3))  # row-vector convention
    root_row = np.empty((T, 3, 3))
    root_pos = np.empty((T, 3))
    r_prev, t_prev = np.eye(3), np.zeros(3)
    for t in range(T):
        r = local_row[t, 0] @ r_prev
        t_now = t_prev + r_prev.T @ data[t, :3]
        root_row[t], root_pos[t] = r, t_now
        r_prev, t_prev = r, t_now
    local_row[:, 0] = root_row
    local = np.swapaxes(local_row, -1, -2)  # column-vector convention
    local[:, list(np.nonzero(_END_SITES)[0])] = np.eye(3)
    axes = Y_UP_TO_Z_UP
    local = axes @ local @ axes.T
    return Motion(
        skeleton=h36m_skeleton(),
        fps=H36M_FPS,
        root_positions=root_pos @ axes.T / 1000.0,
        rotations=matrix_to_quat(local),
        meta={
            "source_format": "h36m-expmap",
            "source_path": str(path),
            "units": "mm",
            "units_reason": "Human3.6M release",
            "licence": "Human3.6M research licence: research use only, never publish",
        },
    )
