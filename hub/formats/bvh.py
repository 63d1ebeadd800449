"""BVH (Biovision Hierarchy) read and write.

Reading converts to the DESIGN.md frame once: lengths to metres, Y-up files to Z-up by the proper
rotation C = ``hub.io.Y_UP_TO_Z_UP``; every local rotation becomes C R C^T and every offset C o,
so FK of the result is exactly C times FK of the file. Writing applies the inverse.

Conventions handled (see ``../shared/data/*/SOURCES.md``):
- 3- and 6-channel joints, rotation channels in any Tait-Bryan order (applied in channel order,
  intrinsic: ``Zrotation Xrotation Yrotation`` is R = Rz Rx Ry), position channels in any order.
- Position channels *replace* the OFFSET (the MANN dog's ROOT OFFSET must be ignored; Bandai
  Namco's position channels on every joint are per-frame translations). ReActIdle's root channels
  are a displacement *from* its OFFSET: pass ``root_offset="add"``.
- End Sites become points of the skeleton named ``<parent>_end``.
- Units: detected from the size of the figure in the first frame (``hub.formats.units.detect_units``) or given.
- gzip input is read transparently.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from hub.errors import MotionValueError, SourceFormatError
from hub.formats.units import detect_units
from hub.input_checks import FPS_RANGE
from hub.io import Y_UP_TO_Z_UP, atomic_write_text, read_text, unit_scale
from hub.kinematics import forward_kinematics_matrices
from hub.motion import Motion
from hub.rotations import check_euler_order, euler_to_matrix, matrix_to_euler, matrix_to_quat, quat_to_matrix
from hub.skeleton import Skeleton, infer_left_right

__all__ = ["read_bvh", "read_bvh_bytes", "write_bvh", "bvh_text", "MAX_UPLOAD_JOINTS"]

MAX_UPLOAD_JOINTS = 256  # joints and end sites of an uploaded BVH: the skeletons motionhub maps have under 100

_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}
_ROT = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}


@dataclass
class _Joint:
    name: str
    parent: int
    offset: np.ndarray
    channels: list[str] = field(default_factory=list)
    end_site: bool = False
    line: int = 0


class _Tokens:
    """Whitespace tokens of the HIERARCHY section with their line numbers."""

    def __init__(self, lines: list[str], path: Path) -> None:
        self.items = [(tok, n + 1) for n, line in enumerate(lines) for tok in line.split()]
        self.pos = 0
        self.path = path

    def next(self, what: str) -> tuple[str, int]:
        if self.pos >= len(self.items):
            last = self.items[-1][1] if self.items else 1
            raise SourceFormatError(
                f"file ends inside HIERARCHY while expecting {what}; is it truncated?", path=self.path, line=last
            )
        tok = self.items[self.pos]
        self.pos += 1
        return tok

    def expect(self, word: str) -> int:
        tok, line = self.next(repr(word))
        if tok != word:
            raise SourceFormatError(f"expected {word!r}, found {tok!r}", path=self.path, line=line)
        return line

    def floats(self, n: int, what: str) -> np.ndarray:
        values = []
        for _ in range(n):
            tok, line = self.next(what)
            try:
                values.append(float(tok))
            except ValueError:
                raise SourceFormatError(f"{what} needs {n} numbers, found {tok!r}", path=self.path, line=line) from None
        arr = np.array(values)
        if not np.isfinite(arr).all():
            raise SourceFormatError(f"{what} has NaN or infinite values", path=self.path, line=line)
        return arr


def _parse_hierarchy(tokens: _Tokens, max_joints: int | None = None) -> list[_Joint]:
    """The joints and end sites of the HIERARCHY, in file order; more than ``max_joints`` of them is refused at the
    line that exceeds it (before anything else is read)."""
    joints: list[_Joint] = []
    stack: list[int] = []
    tokens.expect("HIERARCHY")
    while True:
        tok, line = tokens.next("ROOT, JOINT, End Site, '}' or MOTION")
        if max_joints is not None and tok in ("ROOT", "JOINT", "End") and len(joints) >= max_joints:
            raise SourceFormatError(
                f"the hierarchy has more than {max_joints} joints and end sites (the skeletons motionhub maps have "
                "under 100)",
                path=tokens.path,
                line=line,
            )
        if tok in ("ROOT", "JOINT"):
            if (tok == "ROOT") != (not stack):
                raise SourceFormatError(
                    f"{tok} in the wrong place (nesting depth {len(stack)})", path=tokens.path, line=line
                )
            name, _ = tokens.next("a joint name")
            tokens.expect("{")
            tokens.expect("OFFSET")
            offset = tokens.floats(3, f"OFFSET of {name}")
            ctok, cline = tokens.next("CHANNELS")
            if ctok != "CHANNELS":
                raise SourceFormatError(
                    f"joint {name} has no CHANNELS line (found {ctok!r})", path=tokens.path, line=cline
                )
            count_tok, _ = tokens.next("the channel count")
            if not count_tok.isdigit() or int(count_tok) not in (0, 3, 6):
                raise SourceFormatError(
                    f"joint {name} declares {count_tok} channels; expected 3 or 6", path=tokens.path, line=cline
                )
            channels = [tokens.next("a channel name")[0] for _ in range(int(count_tok))]
            bad = [c for c in channels if c not in _POS and c not in _ROT]
            if bad:
                raise SourceFormatError(f"joint {name} has unknown channel {bad[0]!r}", path=tokens.path, line=cline)
            joints.append(_Joint(name, stack[-1] if stack else -1, offset, channels, line=cline))
            stack.append(len(joints) - 1)
        elif tok == "End":
            tokens.expect("Site")
            if not stack:
                raise SourceFormatError("End Site outside a joint", path=tokens.path, line=line)
            tokens.expect("{")
            tokens.expect("OFFSET")
            offset = tokens.floats(3, "End Site OFFSET")
            tokens.expect("}")
            parent = joints[stack[-1]].name
            joints.append(_Joint(f"{parent}_end", stack[-1], offset, [], end_site=True, line=line))
        elif tok == "}":
            if not stack:
                raise SourceFormatError("unbalanced '}'", path=tokens.path, line=line)
            stack.pop()
        elif tok == "MOTION":
            if stack or not joints:
                raise SourceFormatError("MOTION before the hierarchy is closed", path=tokens.path, line=line)
            return joints
        else:
            raise SourceFormatError(f"unexpected {tok!r} in HIERARCHY", path=tokens.path, line=line)


def _rotation_order(joint: _Joint, path: Path) -> str | None:
    axes = "".join(_ROT[c] for c in joint.channels if c in _ROT)
    if not axes:
        return None
    if len(axes) != 3 or len(set(axes)) != 3:
        raise SourceFormatError(
            f"joint {joint.name} has rotation channels {axes!r}; a Tait-Bryan order of three distinct axes is needed",
            path=path,
            line=joint.line,
        )
    return check_euler_order(axes)


def _parse_motion(lines: list[str], start: int, n_channels: int, path: Path) -> tuple[np.ndarray, float]:
    """Frames (N, C) and frame time from the lines after MOTION (``start`` = index of 'Frames:')."""
    header = []
    i = start
    while len(header) < 2:
        if i >= len(lines):
            raise SourceFormatError("file ends before 'Frames:' and 'Frame Time:'", path=path, line=i)
        if lines[i].strip():
            header.append((lines[i].strip(), i + 1))
        i += 1
    (frames_line, fl), (time_line, tl) = header
    try:
        if not frames_line.startswith("Frames:"):
            raise ValueError
        n_frames = int(frames_line.split(":", 1)[1])
        if n_frames < 1:
            raise ValueError
    except ValueError:
        raise SourceFormatError(f"expected 'Frames: N' (N >= 1), found {frames_line!r}", path=path, line=fl) from None
    low, high = 1.0 / FPS_RANGE[1], 1.0 / FPS_RANGE[0]
    try:
        if not time_line.startswith("Frame Time:"):
            raise ValueError
        frame_time = float(time_line.split(":", 1)[1])
        if not low <= frame_time <= high:  # NaN fails too
            raise ValueError
    except ValueError:
        raise SourceFormatError(
            f"expected 'Frame Time: seconds' in [{low:g}, {high:g}] ({FPS_RANGE[0]:g} to {FPS_RANGE[1]:g} fps), "
            f"found {time_line!r}",
            path=path,
            line=tl,
        ) from None
    rows = lines[i:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) < n_frames:
        raise SourceFormatError(
            f"header says {n_frames} frames but only {len(rows)} data lines follow; is the file truncated?",
            path=path,
            line=i + len(rows),
        )
    if len(rows) > n_frames:
        raise SourceFormatError(
            f"header says {n_frames} frames but {len(rows)} data lines follow", path=path, line=i + n_frames + 1
        )
    split = [r.split() for r in rows]
    for k, values in enumerate(split):
        if len(values) != n_channels:
            raise SourceFormatError(
                f"frame {k} has {len(values)} channel values but HIERARCHY declares {n_channels}; is the file truncated?",
                path=path,
                line=i + k + 1,
            )
    try:
        data = np.array(split, dtype=np.float64).reshape(n_frames, n_channels)
    except ValueError:
        for k, values in enumerate(split):
            try:
                np.array(values, dtype=np.float64)
            except ValueError:
                raise SourceFormatError(
                    f"frame {k} holds a value that is not a number", path=path, line=i + k + 1
                ) from None
        raise
    bad = ~np.isfinite(data)
    if bad.any():
        k, c = np.argwhere(bad)[0]
        raise SourceFormatError(f"frame {k} channel {c} is {data[k, c]}", path=path, line=i + int(k) + 1)
    return data, frame_time


def read_bvh(
    path: str | Path,
    *,
    units: str | float | None = None,
    up: Literal["y", "z"] = "y",
    root_offset: Literal["ignore", "add"] = "ignore",
    max_joints: int | None = None,
) -> Motion:
    """Read a BVH file (plain or gzip) into a Motion in the DESIGN.md frame.

    Args:
        path: the .bvh or .bvh.gz file.
        units: the file's length unit ("cm", "m", "cmu", "inch", ... or metres per unit);
            None detects it from the skeleton's size and records the reason in ``meta``.
        up: the file's up axis.
        root_offset: "ignore" (position channels replace the ROOT OFFSET) or "add".
        max_joints: refuse a hierarchy of more joints and end sites than this (None: any).

    Raises:
        SourceFormatError: naming the file and line for a malformed hierarchy, a wrong channel
            count, a truncated file, NaN or infinite values, or an unknown rotation order.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    try:
        motion_at = next(i for i, line in enumerate(lines) if line.strip() == "MOTION")
    except StopIteration:
        raise SourceFormatError(
            "no MOTION section; is this a BVH file, or is it truncated?", path=path, line=len(lines)
        ) from None
    joints = _parse_hierarchy(_Tokens(lines[: motion_at + 1], path), max_joints)
    orders = {j.name: _rotation_order(j, path) for j in joints if not j.end_site}
    n_channels = sum(len(j.channels) for j in joints)
    data, frame_time = _parse_motion(lines, motion_at + 1, n_channels, path)

    names = tuple(j.name for j in joints)
    parents = tuple(j.parent for j in joints)
    raw_offsets = np.stack([j.offset for j in joints])
    axes = Y_UP_TO_Z_UP if up == "y" else np.eye(3)

    T, J = data.shape[0], len(joints)
    local = np.tile(np.eye(3), (T, J, 1, 1))
    translations = np.broadcast_to(raw_offsets, (T, J, 3)).copy()
    per_joint_positions = False
    col = 0
    for j, joint in enumerate(joints):
        block = data[:, col : col + len(joint.channels)]
        col += len(joint.channels)
        pos_cols = [(k, _POS[c]) for k, c in enumerate(joint.channels) if c in _POS]
        if pos_cols:
            for k, axis in pos_cols:
                translations[:, j, axis] = block[:, k] + (
                    joint.offset[axis] if j == 0 and root_offset == "add" else 0.0
                )
            per_joint_positions |= j > 0
        order = orders.get(joint.name)
        if order is not None:
            angles = np.radians(block[:, [k for k, c in enumerate(joint.channels) if c in _ROT]])
            local[:, j] = euler_to_matrix(angles, order)
    if units is None:
        first = Skeleton(names, parents, raw_offsets)
        units, reason = detect_units(
            forward_kinematics_matrices(first, local[:1], translations[:1, 0], translations[:1])[0][0], names
        )
    else:
        reason = "given"
    scale = unit_scale(units)
    local = axes @ local @ axes.T
    translations = np.einsum("ij,tkj->tki", axes, translations) * scale
    skeleton = Skeleton(
        names=names,
        parents=parents,
        offsets=(raw_offsets @ axes.T) * scale,
        end_sites=tuple(j.end_site for j in joints),
        left_right=infer_left_right(names),
    )
    return Motion(
        skeleton=skeleton,
        fps=1.0 / frame_time,
        root_positions=translations[:, 0].copy(),
        rotations=matrix_to_quat(local),
        local_translations=translations if per_joint_positions else None,
        meta={
            "source_format": "bvh",
            "source_path": str(path),
            "units": units if isinstance(units, str) else f"{units} m/unit",
            "units_reason": reason,
            "up": up,
            "frame_time": frame_time,
            "rotation_orders": {k: v for k, v in orders.items() if v},
        },
    )


def _fmt(values: np.ndarray) -> str:
    return " ".join(f"{v:.6f}" for v in values)


def write_bvh(
    motion: Motion,
    path: str | Path,
    *,
    units: str | float = "cm",
    up: Literal["y", "z"] = "y",
    default_order: str = "ZXY",
) -> None:
    """Write ``motion`` as BVH (``bvh_text``), atomically: a failure leaves nothing behind."""
    atomic_write_text(path, bvh_text(motion, units=units, up=up, default_order=default_order))


def bvh_text(
    motion: Motion, *, units: str | float = "cm", up: Literal["y", "z"] = "y", default_order: str = "ZXY"
) -> str:
    """``motion`` as BVH text, converting back to ``up`` and ``units``.

    The root gets 6 channels (position then rotation) and a zero OFFSET (so both root-offset
    conventions read it back the same); other joints 3 rotation channels, or 6 when the motion has
    per-frame ``local_translations``. Rotation orders come from ``meta["rotation_orders"]`` where a
    joint has one, else ``default_order``. Values are written with 6 decimals (1e-8 m in cm).
    """
    check_euler_order(default_order)
    sk = motion.skeleton
    orders = {n: check_euler_order(o) for n, o in motion.meta.get("rotation_orders", {}).items()}
    scale = unit_scale(units)
    axes = Y_UP_TO_Z_UP if up == "y" else np.eye(3)
    for j in range(1, sk.num_joints):
        if sk.end_sites[sk.parents[j]]:
            raise MotionValueError(
                f"End Site {sk.names[sk.parents[j]]} has a child ({sk.names[j]}); BVH cannot store that"
            )
    with_positions = motion.local_translations is not None
    local = axes.T @ quat_to_matrix(motion.rotations) @ axes
    translations = motion.translations().copy()
    translations[:, 0] = motion.root_positions
    translations = np.einsum("ji,tkj->tki", axes, translations) / scale
    offsets = (sk.offsets @ axes) / scale

    out = ["HIERARCHY"]
    columns: list[np.ndarray] = []

    def emit(j: int, depth: int) -> None:
        pad = "  " * depth
        name = sk.names[j]
        if sk.end_sites[j]:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}  OFFSET {_fmt(offsets[j])}", f"{pad}}}"])
            return
        order = orders.get(name, default_order)
        out.append(f"{pad}{'ROOT' if j == 0 else 'JOINT'} {name}")
        out.append(f"{pad}{{")
        out.append(f"{pad}  OFFSET {_fmt(np.zeros(3) if j == 0 else offsets[j])}")
        rot_names = [f"{a}rotation" for a in order.upper()]
        if j == 0 or with_positions:
            out.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {' '.join(rot_names)}")
            columns.append(translations[:, j])
        else:
            out.append(f"{pad}  CHANNELS 3 {' '.join(rot_names)}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # gimbal lock: the matrix still round-trips
            columns.append(np.degrees(matrix_to_euler(local[:, j], order)))
        for c in sk.children(j):
            emit(c, depth + 1)
        out.append(f"{pad}}}")

    emit(0, 0)
    data = np.concatenate(columns, axis=1)
    out += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {1.0 / motion.fps:.7f}"]
    out += [_fmt(row) for row in data]
    return "\n".join(out) + "\n"


BVH_MEDIA_TYPES = ("text/plain", "application/x-bvh", "text/x-bvh")  # how a BVH request body is sent


def read_bvh_bytes(data: bytes, name: str = "uploaded BVH", max_joints: int = MAX_UPLOAD_JOINTS) -> Motion:
    """A BVH given as bytes (a request body); its errors name ``name`` and the line, not a temporary file. A hierarchy
    of more than ``max_joints`` joints and end sites is refused before its motion is read (an upload of thousands of
    joints would hold a work thread for seconds)."""
    import tempfile

    with tempfile.NamedTemporaryFile(suffix=".bvh") as f:
        f.write(data)
        f.flush()
        try:
            return read_bvh(f.name, max_joints=max_joints)
        except SourceFormatError as exc:
            raise SourceFormatError(str(exc).replace(f.name, name).replace(Path(f.name).name, name)) from None
