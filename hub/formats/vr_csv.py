"""VR tracking CSV of ``human/xr_motion_samples`` (the "Kinematic Maze" standard).

One row per sample; columns by **name** (the order differs per file): ``delta_time_ms`` (ms since
start), and for each device ``head``, ``left_hand``, ``right_hand``: ``<dev>_pos_x/_y/_z``
(centimetres) and ``<dev>_rot_x/_y/_z/_w`` (unit quaternion; some files list w first, which the
names make irrelevant). Unity axes: X right, Y up, Z forward, **left-handed**. Extra columns
(``Unnamed: 0``, an empty-named row index, ``delta_time_s``) are ignored.

Conversion to the DESIGN.md frame: p = M p_unity with M = [[0,0,1],[-1,0,0],[0,1,0]] (forward ->
X, right -> -Y, up -> Z; det M = -1, the change of handedness) and R = M R_unity M^T, a proper
rotation. Empty cells (a device not tracked yet) are kept as missing in ``valid``, never invented.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.io import read_text
from hub.rotations import matrix_to_quat, quat_to_matrix

__all__ = ["VrTracks", "read_vr_csv", "UNITY_TO_Z_UP", "VR_DEVICES"]

VR_DEVICES = ("head", "left_hand", "right_hand")
UNITY_TO_Z_UP = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_CM = 0.01


@dataclass(eq=False)
class VrTracks:
    """6-DoF device tracks sampled at (possibly irregular) times.

    Attributes:
        times: (T,) seconds since the first sample (non-decreasing; repeats are kept as recorded).
        positions: device -> (T, 3) metres, DESIGN.md frame; NaN where not tracked.
        rotations: device -> (T, 4) xyzw; NaN where not tracked.
        valid: device -> (T,) bool, False where the row has no value for that device.
    """

    times: np.ndarray
    positions: dict[str, np.ndarray]
    rotations: dict[str, np.ndarray]
    valid: dict[str, np.ndarray]
    meta: dict = field(default_factory=dict)

    @property
    def num_samples(self) -> int:
        return self.times.shape[0]

    def median_rate(self) -> float:
        """Samples per second from the median positive time step."""
        steps = np.diff(self.times)
        steps = steps[steps > 0]
        return float(1.0 / np.median(steps)) if steps.size else float("nan")


def read_vr_csv(path: str | Path) -> VrTracks:
    """Read a VR tracking CSV (head + two hand controllers)."""
    path = Path(path)
    rows = list(csv.reader(read_text(path).splitlines()))
    if not rows:
        raise SourceFormatError("empty file", path=path, line=1)
    header = rows[0]
    col = {name: k for k, name in enumerate(header)}
    needed = ["delta_time_ms"] + [
        f"{d}_{q}" for d in VR_DEVICES for q in ("pos_x", "pos_y", "pos_z", "rot_x", "rot_y", "rot_z", "rot_w")
    ]
    missing = [n for n in needed if n not in col]
    if missing:
        raise SourceFormatError(f"missing columns {missing}", path=path, line=1, field=missing[0])
    data = np.full((len(rows) - 1, len(needed)), np.nan)
    for r, row in enumerate(rows[1:]):
        line = r + 2
        if len(row) != len(header):
            raise SourceFormatError(f"row has {len(row)} cells; the header has {len(header)}", path=path, line=line)
        for k, name in enumerate(needed):
            cell = row[col[name]].strip()
            if not cell:
                continue
            try:
                data[r, k] = float(cell)
            except ValueError:
                raise SourceFormatError(f"{cell!r} is not a number", path=path, line=line, field=name) from None
            if not np.isfinite(data[r, k]):
                raise SourceFormatError(f"{name} is {cell}", path=path, line=line, field=name)
    if np.isnan(data[:, 0]).any():
        r = int(np.argwhere(np.isnan(data[:, 0]))[0][0])
        raise SourceFormatError("delta_time_ms is empty", path=path, line=r + 2, field="delta_time_ms")
    times = data[:, 0] / 1000.0
    if (np.diff(times) < 0).any():
        r = int(np.argwhere(np.diff(times) < 0)[0][0]) + 1
        raise SourceFormatError("delta_time_ms goes backwards", path=path, line=r + 2, field="delta_time_ms")
    positions, rotations, valid = {}, {}, {}
    for d, device in enumerate(VR_DEVICES):
        block = data[:, 1 + 7 * d : 8 + 7 * d]
        ok = ~np.isnan(block).any(axis=1)
        pos = np.full((len(times), 3), np.nan)
        rot = np.full((len(times), 4), np.nan)
        pos[ok] = block[ok, :3] @ UNITY_TO_Z_UP.T * _CM
        if ok.any():
            norms = np.linalg.norm(block[ok, 3:], axis=1)
            if np.abs(norms - 1).max() > 0.05:
                r = int(np.nonzero(ok)[0][np.argmax(np.abs(norms - 1))])
                raise SourceFormatError(
                    f"{device} quaternion has norm {norms.max():.3f}; expected unit quaternions",
                    path=path,
                    line=r + 2,
                    field=f"{device}_rot_w",
                )
            rot[ok] = matrix_to_quat(UNITY_TO_Z_UP @ quat_to_matrix(block[ok, 3:]) @ UNITY_TO_Z_UP.T)
        positions[device], rotations[device], valid[device] = pos, rot, ok
    return VrTracks(
        times=times - times[0],
        positions=positions,
        rotations=rotations,
        valid=valid,
        meta={
            "source_format": "vr-csv",
            "source_path": str(path),
            "units": "cm",
            "axes": "unity (x right, y up, z forward, left-handed)",
        },
    )
