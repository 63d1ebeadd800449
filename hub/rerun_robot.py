"""A URDF robot in a Rerun recording: its meshes through rerun's URDF loader, moved by joint angles and a base pose.

Rerun (0.28 and later) places URDF links by named transform frames: the loader logs every link's
geometry under ``<prefix>/<robot name>/...`` with a ``CoordinateFrame`` ``<name>/<link>`` and the
fixed joints to ``/tf_static``; here each moving joint gets its ``Transform3D`` between its named
parent and child frames, and the root link's frame is attached to the parent entity's implicit frame
(``tf#/<parent>``) by the base pose, so the robot moves in that entity's space.

Mesh units: rerun 0.33's loader logs a mesh at the URDF's ``scale`` alone and ignores the unit and
up axis a COLLADA file declares (``<asset><unit meter=..>``, ``<up_axis>``), as ROS's loaders
(assimp) do not: unitree's AlienGo ``calf.dae`` is in inches (``meter="0.0254"``) and came out
39x too large. ``log_urdf_robot`` logs every mesh's pose again with the declared unit folded into
its scale and the up axis into its rotation (``mesh_poses``). STL and OBJ declare no unit: metres,
the URDF convention.
"""

from __future__ import annotations

import os
import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from hub.errors import SourceFormatError

__all__ = ["log_urdf_robot", "MeshPose", "mesh_poses", "mesh_unit"]

# rotation taking a mesh's declared up axis to Z (about X for Y_UP, about Y for X_UP), quaternion x y z w
_UP_AXIS = {
    "Z_UP": (0.0, 0.0, 0.0, 1.0),
    "Y_UP": tuple(Rotation.from_euler("x", 90, degrees=True).as_quat()),
    "X_UP": tuple(Rotation.from_euler("y", -90, degrees=True).as_quat()),
}


@dataclass(frozen=True)
class MeshPose:
    """Where one URDF mesh goes: its link, which visual or collision element, and the pose rerun should use."""

    link: str
    kind: str  # "visual" or "collision"
    index: int
    file: Path
    unit_m: float
    up_axis: str
    translation: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    scale: tuple[float, float, float]


def mesh_unit(path: Path) -> tuple[float, str]:
    """(metres per unit, up axis) a mesh file declares: COLLADA's ``<unit meter>`` and ``<up_axis>``, else (1, Z_UP)."""
    if path.suffix.lower() != ".dae":
        return 1.0, "Z_UP"
    head = path.read_bytes()[:8192].decode("utf-8", "replace")  # <asset> opens a COLLADA file
    unit = re.search(r"<unit\b[^>]*\bmeter=\"([^\"]+)\"", head)
    up = re.search(r"<up_axis>\s*(\w+)\s*</up_axis>", head)
    up_axis = up.group(1) if up else "Y_UP"  # COLLADA's default
    if up_axis not in _UP_AXIS:
        raise SourceFormatError(f"unknown <up_axis> {up_axis!r}", path=path)
    return (float(unit.group(1)) if unit else 1.0), up_axis


def _resolve(filename: str, urdf: Path, package_path: Path | None) -> Path:
    if filename.startswith("package://"):
        if package_path is None:
            raise SourceFormatError(f"mesh {filename} needs a package path", path=urdf)
        return Path(package_path) / filename.removeprefix("package://")
    return (urdf.parent / filename.removeprefix("file://")).resolve()


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split()) if text else default


def mesh_poses(urdf: str | Path, package_path: str | Path | None = None) -> list[MeshPose]:
    """Every mesh element of ``urdf``, with its pose in its link: URDF origin, URDF scale times the file's unit."""
    urdf = Path(urdf)
    poses = []
    for link in ET.parse(urdf).getroot().iter("link"):
        for kind in ("visual", "collision"):
            for index, element in enumerate(link.findall(kind)):
                mesh = element.find("geometry/mesh")
                if mesh is None:
                    continue
                file = _resolve(mesh.get("filename", ""), urdf, package_path and Path(package_path))
                unit, up = mesh_unit(file)
                origin = element.find("origin")
                xyz = _floats(origin.get("xyz") if origin is not None else None, (0.0, 0.0, 0.0))
                rpy = _floats(origin.get("rpy") if origin is not None else None, (0.0, 0.0, 0.0))
                rotation = Rotation.from_euler("xyz", rpy) * Rotation.from_quat(_UP_AXIS[up])
                poses.append(
                    MeshPose(
                        link.get("name"),
                        kind,
                        index,
                        file,
                        unit,
                        up,
                        xyz,
                        tuple(rotation.as_quat()),
                        tuple(unit * s for s in _floats(mesh.get("scale"), (1.0, 1.0, 1.0))),
                    )
                )
    return poses


def _renamed(urdf: Path, name: str, folder: Path) -> Path:
    """``urdf`` as robot ``name`` in ``folder`` (relative mesh paths made absolute), or ``urdf`` if it has that name."""
    tree = ET.parse(urdf)
    if tree.getroot().get("name") == name:
        return urdf
    tree.getroot().set("name", name)
    for mesh in tree.getroot().iter("mesh"):
        filename = mesh.get("filename", "")
        if "://" not in filename or filename.startswith("file://"):
            mesh.set("filename", str(_resolve(filename, urdf, None)))
    out = folder / urdf.name
    tree.write(out)
    return out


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
    """Log the robot of ``urdf`` at ``path`` (e.g. ``world/aliengo``) on the ``frame`` and ``time`` timelines.

    ``angles`` (T, len(joints)) rad; the URDF's root link is put at ``base_positions`` (T, 3) with
    ``base_quaternions`` (T, 4, x y z w) in the space of ``path``'s parent entity. ``package_path``
    resolves ``package://`` mesh URIs. The last part of ``path`` prefixes the robot's frame names, so
    several robots (the same URDF twice included) can share a recording. Everything goes under ``path``, which
    must have two parts (rerun 0.33's loader takes its entity prefix as one part): the loader's
    ``visual_geometries`` and ``collision_geometries`` (the URDF's robot is renamed after ``path`` for it),
    ``joint_transforms`` and ``base``.
    """
    import rerun as rr
    import rerun.urdf as rru

    if package_path:
        os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(
            filter(None, [str(package_path), os.environ.get("ROS_PACKAGE_PATH")])
        )
    parent, _, name = path.rpartition("/")
    if not parent or "/" in parent:
        raise ValueError(f"a robot's entity path has two parts (world/aliengo), not {path!r}")
    with tempfile.TemporaryDirectory() as folder:
        named = _renamed(Path(urdf), name, Path(folder))
        tree = rru.UrdfTree.from_file_path(str(named), entity_path_prefix=parent, frame_prefix=f"{name}/")
        tree.log_urdf_to_recording(rec)
    for pose in mesh_poses(urdf, package_path):
        paths = (tree.get_visual_geometry_paths if pose.kind == "visual" else tree.get_collision_geometry_paths)(
            pose.link
        )
        entity = next((p for p in paths if p.endswith(f"/{pose.kind}_{pose.index}")), None)
        if entity is not None:
            rec.log(
                entity,
                rr.InstancePoses3D(translations=[pose.translation], quaternions=[pose.quaternion], scales=[pose.scale]),
                static=True,
            )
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
