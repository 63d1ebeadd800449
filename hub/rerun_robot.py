"""A URDF robot in a Rerun recording: its meshes through rerun's URDF loader, moved by joint angles and a base pose."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["log_urdf_robot"]


def log_urdf_robot(rec, path: str, urdf: str | Path, joints: list[str], angles: np.ndarray, base_positions: np.ndarray,
                   base_quaternions: np.ndarray, fps: float, package_path: str | Path | None = None) -> None:  # fmt: skip
    """Log the robot of ``urdf`` under ``path`` on the ``frame`` and ``time`` timelines.

    ``angles`` (T, len(joints)) rad; the URDF's root link is put at ``base_positions`` (T, 3) with
    ``base_quaternions`` (T, 4, x y z w). ``package_path`` resolves ``package://`` mesh URIs.
    """
    import rerun as rr
    import rerun.urdf as rru

    if package_path:
        os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(filter(None, [str(package_path), os.environ.get("ROS_PACKAGE_PATH")]))
    tree = rru.UrdfTree.from_file_path(str(urdf), entity_path_prefix=path)
    tree.log_urdf_to_recording(rec)
    n = len(angles)
    times = [rr.TimeColumn("frame", sequence=np.arange(n)), rr.TimeColumn("time", duration=np.arange(n) / fps)]
    for k, name in enumerate(joints):
        rec.send_columns(f"{path}/joint_transforms/{name}", indexes=times,
                         columns=tree.get_joint_by_name(name).compute_transform_columns(np.asarray(angles[:, k], dtype=np.float64)))  # fmt: skip
    rec.send_columns(path, indexes=times, columns=rr.Transform3D.columns(translation=base_positions, quaternion=base_quaternions))
