"""2D animal keypoints from annotation and tracking files other than DeepLabCut's (``hub.formats.dlc``).

All are returned as ``Keypoints2D`` (pixels, x right, y down, origin top-left; NaN = not labelled):

- **BADJA** joint annotations (``benjiebob/BADJA``): a JSON list of ``{"image_path", "joints": [[row, col] x 37],
  "visibility": [bool x 37]}``. Coordinates are (row, col) = (y, x); invisible slots become NaN. The 37 slots are
  SMALJointCatalog's; the 20 annotated ones carry their names (``BADJA_SLOTS``), the others ``slot_<k>``.
- **StanfordExtra** dog images (``benjiebob/StanfordExtra``): a JSON list of images with ``img_width``,
  ``img_height`` and ``joints`` = 24 x ``[x, y, visible]``; one "frame" per image (not a video).
- **T-LEAP** cow tracks (``hrussel/lameness-detection``): CSV ``video,frame,<kp>_x,<kp>_y,<kp>_likelihood`` x 17.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.formats.dlc import Keypoints2D
from hub.io import read_text

__all__ = ["BADJA_SLOTS", "STANFORD_EXTRA_NAMES", "read_badja", "read_stanford_extra", "read_tleap_csv"]

_BADJA_NAMED = {
    8: "upper_right_1",
    9: "upper_right_2",
    10: "upper_right_3",
    12: "upper_left_1",
    13: "upper_left_2",
    14: "upper_left_3",
    15: "neck_lower",
    18: "lower_right_1",
    19: "lower_right_2",
    20: "lower_right_3",
    22: "lower_left_1",
    23: "lower_left_2",
    24: "lower_left_3",
    25: "tail_0",
    28: "tail_3",
    31: "tail_6",
    32: "jaw",
    33: "nose",
    34: "chin",
    35: "right_ear",
    36: "left_ear",
}
BADJA_SLOTS: tuple[str, ...] = tuple(_BADJA_NAMED.get(k, f"slot_{k}") for k in range(37))
# keypoint_definitions.csv rows 0-23, in order
STANFORD_EXTRA_NAMES: tuple[str, ...] = (
    *(
        f"{side}_{leg}_{part}"
        for side, leg in (("left", "front"), ("left", "rear"), ("right", "front"), ("right", "rear"))
        for part in ("paw", "middle", "top")
    ),
    "tail_start",
    "tail_end",
    "left_ear_base",
    "right_ear_base",
    "nose",
    "chin",
    "left_ear_tip",
    "right_ear_tip",
    "left_eye",
    "right_eye",
    "withers",
    "throat",
)


def _json_list(path: Path) -> list:
    try:
        doc = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise SourceFormatError(f"not JSON: {exc.msg}", path=path, line=exc.lineno) from None
    if not isinstance(doc, list) or not doc:
        raise SourceFormatError("expected a non-empty JSON list of annotated frames", path=path)
    return doc


def _points(entry: dict, key: str, width: int, k: int, path: Path) -> np.ndarray:
    try:
        pts = np.asarray(entry[key], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        raise SourceFormatError(f"entry {k} has no numeric {key!r}", path=path, field=f"[{k}].{key}") from None
    if pts.shape != (len(pts), width) or not np.isfinite(pts).all():
        raise SourceFormatError(
            f"entry {k}: {key!r} must be finite rows of {width} numbers, got shape {pts.shape}",
            path=path,
            field=f"[{k}].{key}",
        )
    return pts


def read_badja(path: str | Path) -> Keypoints2D:
    """Read a BADJA annotation JSON; frame numbers from the image file names (``00003.jpg`` -> 3)."""
    path = Path(path)
    doc = _json_list(path)
    xy = np.full((len(doc), len(BADJA_SLOTS), 2), np.nan)
    ids = []
    for k, entry in enumerate(doc):
        if not isinstance(entry, dict):
            raise SourceFormatError(f"entry {k} is not an object", path=path, field=f"[{k}]")
        joints = _points(entry, "joints", 2, k, path)
        visible = np.asarray(entry.get("visibility", [True] * len(joints)), dtype=bool)
        if len(joints) != len(BADJA_SLOTS) or visible.shape != (len(BADJA_SLOTS),):
            raise SourceFormatError(
                f"entry {k}: expected 37 joints and 37 visibility flags, got {len(joints)} and {visible.size}",
                path=path,
                field=f"[{k}].joints",
            )
        xy[k, visible] = joints[visible][:, ::-1]  # (row, col) -> (x, y)
        ids.append(str(entry.get("image_path", k)))
    numbers = [int(m[-1]) if (m := re.findall(r"\d+", Path(i).stem)) else k for k, i in enumerate(ids)]
    return Keypoints2D(BADJA_SLOTS, xy, None, tuple(ids), np.array(numbers), "BADJA", str(path))


def read_stanford_extra(path: str | Path) -> tuple[Keypoints2D, np.ndarray]:
    """Read StanfordExtra: the keypoints (one frame per image) and the (N, 2) image sizes (width, height)."""
    path = Path(path)
    doc = _json_list(path)
    xy = np.full((len(doc), len(STANFORD_EXTRA_NAMES), 2), np.nan)
    sizes = np.zeros((len(doc), 2))
    for k, entry in enumerate(doc):
        joints = _points(entry, "joints", 3, k, path)
        if len(joints) != len(STANFORD_EXTRA_NAMES):
            raise SourceFormatError(
                f"entry {k}: expected 24 joints, got {len(joints)}", path=path, field=f"[{k}].joints"
            )
        seen = joints[:, 2] > 0
        xy[k, seen] = joints[seen, :2]
        try:
            sizes[k] = float(entry["img_width"]), float(entry["img_height"])
        except (KeyError, TypeError, ValueError):
            raise SourceFormatError(f"entry {k} has no img_width / img_height", path=path, field=f"[{k}]") from None
    ids = tuple(str(e.get("img_path", k)) for k, e in enumerate(doc))
    return Keypoints2D(STANFORD_EXTRA_NAMES, xy, None, ids, np.arange(len(doc)), "StanfordExtra", str(path)), sizes


def read_tleap_csv(path: str | Path) -> Keypoints2D:
    """Read a T-LEAP keypoint CSV (one row per video frame; the likelihood column is a constant 1 there)."""
    path = Path(path)
    rows = list(csv.reader(read_text(path).splitlines()))
    if not rows or rows[0][:2] != ["video", "frame"] or (len(rows[0]) - 2) % 3:
        raise SourceFormatError("expected a header 'video,frame,<kp>_x,<kp>_y,<kp>_likelihood,...'", path=path, line=1)
    header = rows[0]
    names = tuple(h[:-2] for h in header[2::3])
    for k, name in enumerate(names):
        if header[2 + 3 * k : 5 + 3 * k] != [f"{name}_x", f"{name}_y", f"{name}_likelihood"]:
            raise SourceFormatError(f"columns of {name!r} must be _x, _y, _likelihood", path=path, line=1, field=name)
    values, frames = [], []
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise SourceFormatError(f"row has {len(row)} columns; the header has {len(header)}", path=path, line=line)
        try:
            frames.append(int(float(row[1])))
            values.append([float(v) if v.strip() else np.nan for v in row[2:]])
        except ValueError:
            raise SourceFormatError("a cell is not a number", path=path, line=line) from None
    if not values:
        raise SourceFormatError("no frames after the header", path=path, line=2)
    table = np.array(values).reshape(len(values), len(names), 3)
    if np.isinf(table).any():
        raise SourceFormatError("infinite value", path=path, line=2 + int(np.argwhere(np.isinf(table))[0][0]))
    return Keypoints2D(
        names, table[..., :2], table[..., 2], tuple(map(str, frames)), np.array(frames), rows[1][0], str(path)
    )
