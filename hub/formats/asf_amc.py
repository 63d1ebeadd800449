"""CMU Acclaim skeleton (ASF) and motion (AMC) files.

Acclaim convention (``../shared/data/human/SOURCES.md`` section 6): for each bone C is its
``axis`` rotation (``axis ax ay az XYZ``: X applied first, so C = Rz Ry Rx), M the ``dof``
rotations applied in the listed order, the local rotation L = C M C^-1 and the global
R = R_parent L; a bone ends at start + length * R * direction. The root has a translation and
a rotation (``order TX TY TZ RX RY RZ``).

As a motionhub Skeleton: joint ``root`` plus one joint per bone, placed at the bone's *start*
(its parent bone's end), with offset = the parent bone's length * direction and rotation L.
Leaf bones get an End Site ``<bone>_end`` at their end. So the joint ``lfoot`` is the left ankle
(the ``ltibia`` end). Units: ``length 0.45`` means one unit is 1/0.45 inch (0.05644 m). Y up,
converted to Z up as for BVH. AMC carries no rate: CMU records at 120 fps (``fps`` argument).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.io import Y_UP_TO_Z_UP, read_text
from hub.motion import Motion
from hub.rotations import euler_to_matrix, matrix_to_quat
from hub.skeleton import Skeleton, infer_left_right

__all__ = ["read_asf_amc", "AsfSkeleton", "read_asf"]


class AsfSkeleton:
    """The parsed ASF: bones in hierarchy order with their dofs."""

    def __init__(self) -> None:
        self.length_unit = 1.0  # ASF units per inch factor ("length 0.45")
        self.degrees = True
        self.root_order: list[str] = []
        self.bones: dict[str, dict] = {}
        self.parent: dict[str, str] = {}

    @property
    def metres_per_unit(self) -> float:
        return 0.0254 / self.length_unit


def _floats(tokens: list[str], path: Path, line: int, what: str) -> np.ndarray:
    try:
        values = np.array([float(t) for t in tokens])
    except ValueError:
        raise SourceFormatError(f"{what} must be numbers, found {' '.join(tokens)!r}", path=path, line=line) from None
    if not np.isfinite(values).all():
        raise SourceFormatError(f"{what} has NaN or infinite values", path=path, line=line)
    return values


def read_asf(path: str | Path) -> AsfSkeleton:
    """Parse an ASF file."""
    path = Path(path)
    asf = AsfSkeleton()
    section, bone, hierarchy_open = None, None, False
    for n, raw in enumerate(read_text(path).splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith(":"):
            section = line.split()[0][1:]
            continue
        tok = line.split()
        if section == "units":
            if tok[0] == "length":
                asf.length_unit = float(_floats(tok[1:2], path, n, "length")[0])
            elif tok[0] == "angle":
                asf.degrees = tok[1].startswith("deg")
        elif section == "root":
            if tok[0] == "order":
                asf.root_order = [t.lower() for t in tok[1:]]
        elif section == "bonedata":
            if tok[0] == "begin":
                bone = {"line": n, "dof": [], "axis": np.zeros(3), "axis_order": "XYZ"}
            elif tok[0] == "end":
                if bone is None or "name" not in bone or "direction" not in bone or "length" not in bone:
                    raise SourceFormatError("bone block without name, direction or length", path=path, line=n)
                asf.bones[bone["name"]] = bone
                bone = None
            elif bone is not None:
                if tok[0] == "name":
                    bone["name"] = tok[1]
                elif tok[0] == "direction":
                    bone["direction"] = _floats(tok[1:4], path, n, "direction")
                elif tok[0] == "length":
                    bone["length"] = float(_floats(tok[1:2], path, n, "length")[0])
                elif tok[0] == "axis":
                    bone["axis"] = _floats(tok[1:4], path, n, "axis")
                    bone["axis_order"] = tok[4].upper() if len(tok) > 4 else "XYZ"
                elif tok[0] == "dof":
                    bone["dof"] = [t.lower() for t in tok[1:]]
        elif section == "hierarchy":
            if tok[0] == "begin":
                hierarchy_open = True
            elif tok[0] == "end":
                hierarchy_open = False
            elif hierarchy_open:
                for child in tok[1:]:
                    if child not in asf.bones:
                        raise SourceFormatError(f"hierarchy names unknown bone {child!r}", path=path, line=n)
                    asf.parent[child] = tok[0]
    if not asf.bones or not asf.parent:
        raise SourceFormatError("no :bonedata or :hierarchy section", path=path)
    return asf


def _depth_first(asf: AsfSkeleton, name: str = "root") -> list[str]:
    """Bones below ``name`` in depth-first file order (BVH's order, so a BVH round trip keeps it)."""
    order = []
    for child in (b for b in asf.bones if asf.parent.get(b) == name):
        order += [child] + _depth_first(asf, child)
    return order


def _dof_matrix(dofs: list[str], values: np.ndarray, degrees: bool) -> np.ndarray:
    """(T, 3, 3): the dof rotations, first listed applied first."""
    rot = [(d[1].lower(), values[:, k]) for k, d in enumerate(dofs) if d.startswith("r")]
    if not rot:
        return np.tile(np.eye(3), (values.shape[0], 1, 1))
    angles = np.stack([v for _, v in rot], axis=-1)
    angles = np.radians(angles) if degrees else angles
    result = np.tile(np.eye(3), (values.shape[0], 1, 1))
    for k, (axis, _) in enumerate(rot):
        single = np.zeros((values.shape[0], 3))
        single[:, "xyz".index(axis)] = angles[:, k]
        result = euler_to_matrix(single, "xyz") @ result
    return result


def read_asf_amc(asf_path: str | Path, amc_path: str | Path, *, fps: float = 120.0) -> Motion:
    """Read a CMU ASF skeleton and AMC motion into a Motion (Z up, metres)."""
    asf = read_asf(asf_path)
    amc_path = Path(amc_path)
    bones = _depth_first(asf)
    channel = {"root": asf.root_order, **{b: asf.bones[b]["dof"] for b in bones}}
    frames: list[dict[str, np.ndarray]] = []
    for n, raw in enumerate(read_text(amc_path).splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#") or line.startswith(":"):
            continue
        tok = line.split()
        if len(tok) == 1 and tok[0].isdigit():
            if frames and len(frames[-1]) - 1 != len([b for b in channel if channel[b]]):
                missing = sorted(set(b for b in channel if channel[b]) - set(frames[-1]))
                raise SourceFormatError(f"frame {frames[-1]['#']} lacks bones {missing}", path=amc_path, line=n)
            frames.append({"#": int(tok[0])})
            continue
        if not frames:
            raise SourceFormatError(f"bone values before the first frame number: {tok[0]!r}", path=amc_path, line=n)
        name = tok[0]
        if name not in channel:
            raise SourceFormatError(f"unknown bone {name!r} (not in {Path(asf_path).name})", path=amc_path, line=n)
        if len(tok) - 1 != len(channel[name]):
            raise SourceFormatError(
                f"bone {name} has {len(tok) - 1} values but its dof declares {len(channel[name])}",
                path=amc_path,
                line=n,
            )
        frames[-1][name] = _floats(tok[1:], amc_path, n, f"values of {name}")
    if not frames:
        raise SourceFormatError("no frames", path=amc_path)
    T = len(frames)
    scale = asf.metres_per_unit
    values = {b: np.stack([f[b] for f in frames]) if channel[b] else np.zeros((T, 0)) for b in channel}

    names, parents, offsets, local, end_sites = ["root"], [-1], [np.zeros(3)], [None], [False]
    identity = np.tile(np.eye(3), (T, 1, 1))
    for b in bones:
        bone, parent = asf.bones[b], asf.parent[b]
        names.append(b)
        parents.append(names.index(parent))
        offsets.append(
            np.zeros(3) if parent == "root" else asf.bones[parent]["length"] * asf.bones[parent]["direction"]
        )
        end_sites.append(False)
        ax = np.radians(bone["axis"]) if asf.degrees else bone["axis"]
        c = euler_to_matrix(ax[None], bone["axis_order"].lower())[0]
        local.append(c @ _dof_matrix(bone["dof"], values[b], asf.degrees) @ c.T)
        if not any(asf.parent.get(k) == b for k in bones):  # a leaf: its end is an End Site
            names.append(f"{b}_end")
            parents.append(len(names) - 2)
            offsets.append(bone["length"] * bone["direction"])
            end_sites.append(True)
            local.append(identity)
    root_vals = values["root"]
    pos_idx = [asf.root_order.index(f"t{a}") for a in "xyz"]
    root_rot = [d for d in asf.root_order if d.startswith("r")]
    # The root's :root axis / orientation / position are zero in CMU's ASF files, so its rotation is its dofs alone.
    local[0] = _dof_matrix(root_rot, root_vals[:, [asf.root_order.index(d) for d in root_rot]], asf.degrees)
    mats = np.stack(local, axis=1)
    axes = Y_UP_TO_Z_UP
    mats = axes @ mats @ axes.T
    skeleton = Skeleton(
        names=tuple(names),
        parents=tuple(parents),
        offsets=np.stack(offsets) @ axes.T * scale,
        end_sites=tuple(end_sites),
        left_right=infer_left_right(names),
    )
    return Motion(
        skeleton=skeleton,
        fps=fps,
        root_positions=root_vals[:, pos_idx] @ axes.T * scale,
        rotations=matrix_to_quat(mats),
        meta={
            "source_format": "asf/amc",
            "source_path": str(amc_path),
            "skeleton_path": str(asf_path),
            "units": f"cmu (1/{asf.length_unit:g} inch = {scale:.5f} m)",
            "units_reason": "ASF :units length",
            "fps_reason": "AMC carries no rate; CMU's capture rate given as fps",
        },
    )
