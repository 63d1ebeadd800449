"""Skeleton: joint names, parent indices, rest offsets, End Sites and the left/right map.

A skeleton is stored next to every dataset as ``meta/skeleton.json`` (``Skeleton.to_json``) so
that any consumer can run forward kinematics::

    {"format": "motionhub.skeleton/1", "units": "m", "up": "z",
     "joints": [{"name": "Hips", "parent": -1, "offset": [0, 0, 0], "end_site": false}, ...],
     "left_right": [["LeftArm", "RightArm"], ...]}

End Sites are ordinary points of the skeleton (``end_site=True``): they have an offset but no
rotation of their own, so FK gives positions for all of them (27 points for the MANN dog).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hub.errors import MotionValueError, SourceFormatError

__all__ = ["Skeleton", "infer_left_right"]

SKELETON_FORMAT = "motionhub.skeleton/1"

# Left/right naming patterns seen in our sources: LeftArm/RightArm (MANN dog, CMU BVH),
# UpperArm_L/_R (Bandai Namco), thigh.L/.R (ReActIdle), lfemur/rfemur and LHipJoint (CMU ASF),
# left_hip/right_hip (DeepMimic).
_SIDE_PATTERNS = [
    (re.compile(r"^Left(?=[A-Z_])"), "Left", "Right"),
    (re.compile(r"^left_"), "left_", "right_"),
    (re.compile(r"_L(?=$|_)"), "_L", "_R"),
    (re.compile(r"\.L(?=$|\.)"), ".L", ".R"),
    (re.compile(r"^L(?=[A-Z])"), "L", "R"),
    (re.compile(r"^l(?=[a-z]{3,})"), "l", "r"),
]


def infer_left_right(names: tuple[str, ...] | list[str]) -> tuple[tuple[str, str], ...]:
    """Pairs (left, right) of joint names found by the naming patterns of our sources."""
    present = set(names)
    pairs = []
    for name in names:
        for pattern, left, right in _SIDE_PATTERNS:
            match = pattern.search(name)
            if match is None:
                continue
            other = name[: match.start()] + right + name[match.start() + len(left) :]
            if other in present and other != name:
                pairs.append((name, other))
                break
    return tuple(pairs)


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A kinematic tree.

    Attributes:
        names: (J,) unique joint names, parents before children.
        parents: (J,) parent index of each joint, -1 for the root (exactly one, at index 0).
        offsets: (J, 3) float64, metres: each joint's rest translation from its parent, in the
            parent's frame. The root's offset is unused (its position is the motion's root trajectory).
        end_sites: (J,) True for End Sites: points without a rotation of their own.
        left_right: (left name, right name) pairs, the creature's own anatomical sides.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    end_sites: tuple[bool, ...] = ()
    left_right: tuple[tuple[str, str], ...] = ()
    _index: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        names, parents = tuple(self.names), tuple(int(p) for p in self.parents)
        offsets = np.asarray(self.offsets, dtype=np.float64)
        end_sites = tuple(bool(e) for e in self.end_sites) or (False,) * len(names)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "end_sites", end_sites)
        object.__setattr__(self, "left_right", tuple((str(a), str(b)) for a, b in self.left_right))
        problems = []
        if len(set(names)) != len(names):
            problems.append("joint names are not unique")
        if len(parents) != len(names) or len(end_sites) != len(names) or offsets.shape != (len(names), 3):
            problems.append(
                f"{len(names)} names but {len(parents)} parents, {len(end_sites)} end-site flags "
                f"and offsets of shape {offsets.shape}"
            )
        elif not names or parents[0] != -1 or any(not 0 <= p < j for j, p in enumerate(parents) if j):
            problems.append("parents must be -1 for joint 0 and an earlier joint's index for every other joint")
        elif not np.isfinite(offsets).all():
            problems.append("offsets contain NaN or infinite values")
        index = {n: i for i, n in enumerate(names)}
        problems += [
            f"left/right pair names unknown joint {n!r}" for pair in self.left_right for n in pair if n not in index
        ]
        if problems:
            raise MotionValueError("invalid skeleton: " + "; ".join(problems))
        object.__setattr__(self, "_index", index)

    @classmethod
    def from_spec(cls, spec: list[tuple[str, str | None, tuple[float, float, float], bool]]) -> Skeleton:
        """A skeleton from rows (name, parent name or None, offset in metres, is End Site), parents first;
        the left/right map is inferred from the names."""
        names = [row[0] for row in spec]
        return cls(
            names=tuple(names),
            parents=tuple(-1 if parent is None else names.index(parent) for _, parent, _, _ in spec),
            offsets=np.array([offset for _, _, offset, _ in spec], dtype=np.float64),
            end_sites=tuple(end for *_, end in spec),
            left_right=infer_left_right(names),
        )

    # -- structure ---------------------------------------------------------------------------
    @property
    def num_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of a joint by name; the error lists the names that exist."""
        try:
            return self._index[name]
        except KeyError:
            raise MotionValueError(f"no joint {name!r} in this skeleton; joints: {', '.join(self.names)}") from None

    def children(self, j: int) -> list[int]:
        return [c for c, p in enumerate(self.parents) if p == j]

    @property
    def rotating(self) -> np.ndarray:
        """(J,) bool: joints that carry a rotation (not End Sites)."""
        return ~np.asarray(self.end_sites, dtype=bool)

    def bone_lengths(self) -> np.ndarray:
        """(J,) metres: rest distance of each joint to its parent (0 for the root)."""
        lengths = np.linalg.norm(self.offsets, axis=-1)
        lengths[0] = 0.0
        return lengths

    def mirror_permutation(self) -> np.ndarray:
        """(J,) index of each joint's mirror partner (itself for central joints)."""
        perm = np.arange(self.num_joints)
        for left, right in self.left_right:
            i, k = self.index(left), self.index(right)
            perm[i], perm[k] = k, i
        return perm

    def mirror_axis(self, *, tolerance: float = 0.01) -> int:
        """Axis (0, 1, 2) of the rest frame whose sign flips between left and right offsets.

        Found from the left/right pairs: the axis a for which every left offset equals its right
        partner's with component a negated (within ``tolerance`` metres).

        Raises:
            MotionValueError: no left/right pairs, or the rest offsets are not mirror-symmetric.
        """
        if not self.left_right:
            raise MotionValueError("this skeleton has no left/right map, so it cannot be mirrored")
        pairs = [(self.index(a), self.index(b)) for a, b in self.left_right]
        left = self.offsets[[a for a, _ in pairs]]
        right = self.offsets[[b for _, b in pairs]]
        errors = []
        for axis in range(3):
            flipped = right.copy()
            flipped[:, axis] *= -1
            errors.append(np.abs(left - flipped).max())
        axis = int(np.argmin(errors))
        if errors[axis] > tolerance:
            raise MotionValueError(
                f"rest offsets are not mirror-symmetric (best axis {'xyz'[axis]} leaves {errors[axis]:.3f} m); "
                "check the left/right map"
            )
        return axis

    def depth_first_order(self) -> list[int]:
        """Joint indices in depth-first order, children in index order (the order BVH files use)."""
        order: list[int] = []

        def visit(j: int) -> None:
            order.append(j)
            for c in self.children(j):
                visit(c)

        visit(0)
        return order

    def reordered(self, order: list[int]) -> Skeleton:
        """The same skeleton with joints in ``order`` (a permutation that keeps parents first)."""
        new_index = {old: new for new, old in enumerate(order)}
        return Skeleton(
            names=tuple(self.names[j] for j in order),
            parents=tuple(-1 if self.parents[j] < 0 else new_index[self.parents[j]] for j in order),
            offsets=self.offsets[order],
            end_sites=tuple(self.end_sites[j] for j in order),
            left_right=self.left_right,
        )

    # -- storage -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "format": SKELETON_FORMAT,
            "units": "m",
            "up": "z",
            "joints": [
                {"name": n, "parent": p, "offset": [float(v) for v in o], "end_site": e}
                for n, p, o, e in zip(self.names, self.parents, self.offsets, self.end_sites)
            ],
            "left_right": [list(pair) for pair in self.left_right],
        }

    def to_json(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def from_dict(cls, data: dict, *, path: str | Path | None = None) -> Skeleton:
        try:
            if data.get("format") != SKELETON_FORMAT:
                raise SourceFormatError(
                    f"not a motionhub skeleton (format {data.get('format')!r})", path=path, field="format"
                )
            joints = data["joints"]
            return cls(
                names=tuple(j["name"] for j in joints),
                parents=tuple(j["parent"] for j in joints),
                offsets=np.array([j["offset"] for j in joints], dtype=np.float64).reshape(-1, 3),
                end_sites=tuple(j.get("end_site", False) for j in joints),
                left_right=tuple(tuple(p) for p in data.get("left_right", [])),
            )
        except (KeyError, TypeError) as exc:
            raise SourceFormatError(f"skeleton entry is missing {exc}", path=path, field="joints") from None
        except MotionValueError as exc:
            raise SourceFormatError(str(exc), path=path) from None

    @classmethod
    def from_json(cls, path: str | Path) -> Skeleton:
        try:
            data = json.loads(Path(path).read_text())
        except json.JSONDecodeError as exc:
            raise SourceFormatError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None
        return cls.from_dict(data, path=path)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Skeleton)
            and self.names == other.names
            and self.parents == other.parents
            and self.end_sites == other.end_sites
            and self.left_right == other.left_right
            and np.array_equal(self.offsets, other.offsets)
        )

    __hash__ = None  # type: ignore[assignment]
