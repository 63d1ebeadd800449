"""A URDF robot in a Rerun recording: its meshes through rerun's URDF loader, moved by joint angles and a base pose.

Rerun (0.28 and later) places URDF links by named transform frames: the loader logs every link's
geometry under ``<parent>/<robot name>/...`` with a ``CoordinateFrame`` ``<name>/<link>`` and the
fixed joints to ``/tf_static``; here each moving joint gets its ``Transform3D`` between its named
parent and child frames, and the root link's frame is attached to the parent entity's implicit frame
(``tf#/<parent>``) by the base pose, so the robot moves in that entity's space.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["log_urdf_robot"]


def log_urdf_robot(
    rec,
    path: str,
    urdf: str | Path,
    joints: list[str],
    angles: np.ndarray,
    base_positions: np.ndarray,
    base_quaternions: np.ndarray,
    fps: float,
    package_path: str | Path | None = None,
) -> None:
    """Log the robot of ``urdf`` at ``path`` (e.g. ``world/icub``) on the ``frame`` and ``time`` timelines.

    ``angles`` (T, len(joints)) rad; the URDF's root link is put at ``base_positions`` (T, 3) with
    ``base_quaternions`` (T, 4, x y z w) in the space of ``path``'s parent entity. ``package_path``
    resolves ``package://`` mesh URIs. The last part of ``path`` prefixes the robot's frame names, so
    several robots can share a recording.
    """
    import rerun as rr
    import rerun.urdf as rru

    if package_path:
        os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(
            filter(None, [str(package_path), os.environ.get("ROS_PACKAGE_PATH")])
        )
    parent, _, name = path.rpartition("/")
    tree = rru.UrdfTree.from_file_path(str(urdf), entity_path_prefix=parent or None, frame_prefix=f"{name}/")
    tree.log_urdf_to_recording(rec)
    n = len(angles)
    times = [rr.TimeColumn("frame", sequence=np.arange(n)), rr.TimeColumn("time", duration=np.arange(n) / fps)]
    for k, joint in enumerate(joints):
        rec.send_columns(
            f"{path}/joint_transforms/{joint}",
            indexes=times,
            columns=tree.get_joint_by_name(joint).compute_transform_columns(np.asarray(angles[:, k], dtype=np.float64)),
        )
    root = f"{name}/{tree.root_link().name}"
    rec.send_columns(
        f"{path}/base",
        indexes=times,
        columns=rr.Transform3D.columns(
            translation=base_positions,
            quaternion=base_quaternions,
            parent_frame=[f"tf#/{parent}"] * n,
            child_frame=[root] * n,
        ),
    )
