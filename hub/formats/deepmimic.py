"""DeepMimic motion JSON (``{"Loop": ..., "Frames": [[dt, root pos 3, root rot 4, ...], ...]}``).

Frame layout (DeepMimic README, 44 numbers for ``humanoid3d``): frame duration (s), root position
(3, m), root rotation (4), then per joint in the character file's order its rotation: a quaternion
**w, x, y, z** for ``spherical`` joints, one angle (rad, about the joint's Z axis) for ``revolute``
joints, nothing for ``fixed`` joints. The character file (``characters/humanoid3d.txt``) gives the
skeleton: ``Parent`` and ``AttachX/Y/Z`` offsets in metres. Axes: Y up, forward +X, right +Z;
converted to Z up, left +Y by (x, y, z) -> (x, -z, y).

Choice: the humanoid has no head joint; an End Site is added at the ``neck`` body's
attach point (the centre of the head shape in ``BodyDefs``), named ``neck_end`` as BVH names
End Sites, so an HMD can be placed on it.
The frame rate is 1 / the first frame's duration (the last frame's is 0 in some clips). Joints
are returned in depth-first order (as BVH stores them), not the character file's order.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.io import read_text
from hub.motion import Motion
from hub.rotations import matrix_to_quat, quat_to_matrix
from hub.skeleton import Skeleton, infer_left_right

__all__ = ["read_deepmimic", "DEEPMIMIC_TO_Z_UP"]

DEEPMIMIC_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_WIDTH = {"none": 0, "spherical": 4, "revolute": 1, "fixed": 0}


def _load_json(path: Path) -> object:
    try:
        return json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise SourceFormatError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None


def _character(path: Path) -> tuple[list[dict], np.ndarray | None]:
    data = _load_json(path)
    try:
        joints = data["Skeleton"]["Joints"]
        head = next((b for b in data.get("BodyDefs", []) if b.get("Name") == "neck"), None)
    except (KeyError, TypeError):
        raise SourceFormatError("character file lacks Skeleton.Joints", path=path, field="Skeleton.Joints") from None
    head_offset = None if head is None else np.array([head["AttachX"], head["AttachY"], head["AttachZ"]], float)
    return joints, head_offset


def read_deepmimic(path: str | Path, character: str | Path | None = None) -> Motion:
    """Read a DeepMimic motion file.

    Args:
        path: the motion JSON.
        character: the character JSON; default ``<motion dir>/../characters/humanoid3d.txt``.
    """
    path = Path(path)
    character = Path(character) if character else path.parent.parent / "characters" / "humanoid3d.txt"
    if not character.exists():
        raise SourceFormatError(
            f"character file {character} not found; pass character= (DeepMimic's data/characters/humanoid3d.txt)",
            path=path,
        )
    joints, head_offset = _character(character)
    data = _load_json(path)
    if not isinstance(data, dict) or not isinstance(data.get("Frames"), list) or not data["Frames"]:
        raise SourceFormatError("expected an object with a non-empty 'Frames' list", path=path, field="Frames")
    width = 1 + 3 + 4 + sum(_WIDTH[j["Type"]] for j in joints[1:])
    rows = data["Frames"]
    for k, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != width:
            raise SourceFormatError(
                f"frame {k} has {len(row) if isinstance(row, list) else 'no'} values; {character.name} needs {width}",
                path=path,
                field=f"Frames[{k}]",
            )
    frames = np.array(rows, dtype=np.float64)
    if not np.isfinite(frames).all():
        k = int(np.argwhere(~np.isfinite(frames))[0][0])
        raise SourceFormatError(f"frame {k} has NaN or infinite values", path=path, field=f"Frames[{k}]")
    T = frames.shape[0]
    wxyz_to_xyzw = [1, 2, 3, 0]
    local = [quat_to_matrix(frames[:, 4:8][:, wxyz_to_xyzw])]
    col = 8
    for joint in joints[1:]:
        kind = joint["Type"]
        if kind == "spherical":
            local.append(quat_to_matrix(frames[:, col : col + 4][:, wxyz_to_xyzw]))
        elif kind == "revolute":
            angle = frames[:, col]
            c, s = np.cos(angle), np.sin(angle)
            m = np.zeros((T, 3, 3))
            m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1], m[:, 2, 2] = c, -s, s, c, 1.0
            local.append(m)
        else:
            local.append(np.tile(np.eye(3), (T, 1, 1)))
        col += _WIDTH[kind]
    names = [j["Name"] for j in joints]
    parents = [j["Parent"] for j in joints]
    offsets = [np.array([j["AttachX"], j["AttachY"], j["AttachZ"]], float) for j in joints]
    end_sites = [False] * len(joints)
    if head_offset is not None:
        names.append("neck_end")
        parents.append(names.index("neck"))
        offsets.append(head_offset)
        end_sites.append(True)
        local.append(np.tile(np.eye(3), (T, 1, 1)))
    axes = DEEPMIMIC_TO_Z_UP
    mats = axes @ np.stack(local, axis=1) @ axes.T
    dt = frames[0, 0]
    return Motion(
        skeleton=Skeleton(
            tuple(names), tuple(parents), np.stack(offsets) @ axes.T, tuple(end_sites), infer_left_right(names)
        ),
        fps=1.0 / dt,
        root_positions=frames[:, 1:4] @ axes.T,
        rotations=matrix_to_quat(mats),
        meta={
            "source_format": "deepmimic",
            "source_path": str(path),
            "character_path": str(character),
            "loop": data.get("Loop"),
            "units": "m",
            "units_reason": "DeepMimic uses metres",
        },
    ).depth_first()
