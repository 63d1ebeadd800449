"""DeepLabCut 2D keypoints: labeled-data CSV / H5 and video-analysis CSV / H5.

CSV layout: header rows ``scorer``, [``individuals`` (multi-animal)], ``bodyparts``, ``coords``,
then one row per frame. The index is either one column (a frame number, or the image path
``labeled-data/<video>/img0067.png``) or three columns (``labeled-data``, video, image file:
newer DLC). ``coords`` are ``x, y`` (labels) or ``x, y, likelihood`` (tracking). Pixels, origin at
the top-left, y down. Empty cells (unlabelled points) become NaN. H5 files hold the same table
(pandas ``df_with_missing``, read with PyTables through ``pandas.read_hdf``).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.io import read_text

__all__ = ["Keypoints2D", "read_dlc", "read_dlc_csv", "read_dlc_h5"]

_HEADER_ROWS = ("scorer", "individuals", "bodyparts", "coords")


@dataclass(eq=False)
class Keypoints2D:
    """2D keypoints over frames.

    Attributes:
        bodyparts: (K,) point names; for multi-animal files ``<individual>/<bodypart>``.
        xy: (T, K, 2) float64 pixels (x right, y down, origin top-left); NaN = not labelled.
        likelihood: (T, K) in [0, 1] for tracking output, None for human labels.
        frame_ids: (T,) the index cells as written (image path or frame number).
        frame_numbers: (T,) int video frame numbers (from ``img0067.png`` or the index).
        scorer: the scorer / network name.
    """

    bodyparts: tuple[str, ...]
    xy: np.ndarray
    likelihood: np.ndarray | None
    frame_ids: tuple[str, ...]
    frame_numbers: np.ndarray
    scorer: str
    source_path: str = ""

    @property
    def num_frames(self) -> int:
        return self.xy.shape[0]


def _frame_number(frame_id: str, k: int) -> int:
    digits = re.findall(r"(\d+)", Path(frame_id).stem if "/" in frame_id or "." in frame_id else frame_id)
    return int(digits[-1]) if digits else k


def _assemble(
    scorer: str,
    individuals: list[str] | None,
    bodyparts: list[str],
    coords: list[str],
    index: list[str],
    values: np.ndarray,
    path: Path,
    first_line: int,
) -> Keypoints2D:
    """Build Keypoints2D from column labels and a (T, C) value table."""
    names = [f"{i}/{b}" for i, b in zip(individuals, bodyparts)] if individuals else list(bodyparts)
    points: list[str] = []
    for n in names:
        if n not in points:
            points.append(n)
    want = ["x", "y", "likelihood"] if "likelihood" in coords else ["x", "y"]
    col = {(n, c): k for k, (n, c) in enumerate(zip(names, coords))}
    for p in points:
        for c in want:
            if (p, c) not in col:
                raise SourceFormatError(
                    f"body part {p!r} has no {c!r} column", path=path, line=first_line - 1, field="coords"
                )
    unknown = sorted(set(coords) - {"x", "y", "likelihood"})
    if unknown:
        raise SourceFormatError(
            f"unknown coords {unknown}; expected x, y[, likelihood]", path=path, line=first_line - 1, field="coords"
        )
    xy = np.stack([values[:, [col[(p, "x")], col[(p, "y")]]] for p in points], axis=1)
    likelihood = np.stack([values[:, col[(p, "likelihood")]] for p in points], axis=1) if "likelihood" in want else None
    bad = np.isinf(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise SourceFormatError(
            f"infinite value in column {c}", path=path, line=first_line + int(r), field=f"column {c}"
        )
    return Keypoints2D(
        bodyparts=tuple(points),
        xy=xy,
        likelihood=likelihood,
        frame_ids=tuple(index),
        frame_numbers=np.array([_frame_number(f, k) for k, f in enumerate(index)]),
        scorer=scorer,
        source_path=str(path),
    )


def read_dlc_csv(path: str | Path) -> Keypoints2D:
    """Read a DeepLabCut CSV (labeled-data or video analysis, one or three index columns)."""
    path = Path(path)
    rows = list(csv.reader(read_text(path).splitlines()))
    header = []
    for row in rows[:4]:
        if row and row[0] in _HEADER_ROWS:
            header.append(row)
        else:
            break
    kinds = [r[0] for r in header]
    if kinds not in (["scorer", "bodyparts", "coords"], ["scorer", "individuals", "bodyparts", "coords"]):
        bad = 0 if kinds[:1] != ["scorer"] else len(header)
        got = rows[bad][0] if len(rows) > bad and rows[bad] else "(nothing)"
        raise SourceFormatError(
            f"not a DeepLabCut CSV: header rows must be scorer, [individuals,] bodyparts, coords; row {bad + 1} starts with {got!r}",
            path=path,
            line=bad + 1,
        )
    width = len(header[0])
    for k, row in enumerate(header):
        if len(row) != width:
            raise SourceFormatError(
                f"header row {row[0]!r} has {len(row)} columns, the scorer row {width}", path=path, line=k + 1
            )
    scorer_row = header[0]
    n_index = next((k for k in range(1, width) if scorer_row[k]), width)
    if n_index not in (1, 3) or n_index == width:
        raise SourceFormatError(f"expected 1 or 3 index columns, found {n_index}", path=path, line=1, field="scorer")
    coords = header[-1][n_index:]
    bodyparts = header[-2][n_index:]
    individuals = header[1][n_index:] if len(header) == 4 else None
    first = len(header) + 1
    index, values = [], []
    for k, row in enumerate(rows[len(header) :]):
        if not row:
            continue
        line = first + k
        if len(row) != width:
            raise SourceFormatError(f"row has {len(row)} columns; the header has {width}", path=path, line=line)
        index.append("/".join(row[:n_index]) if n_index == 3 else row[0])
        try:
            values.append([float(v) if v.strip() else np.nan for v in row[n_index:]])
        except ValueError:
            c = next(c for c, v in enumerate(row[n_index:]) if v.strip() and not _is_float(v))
            raise SourceFormatError(
                f"cell {row[n_index + c]!r} is not a number", path=path, line=line, field=f"column {n_index + c + 1}"
            ) from None
    if not values:
        raise SourceFormatError("no frames after the header", path=path, line=first)
    return _assemble(scorer_row[n_index], individuals, bodyparts, coords, index, np.array(values), path, first)


def _is_float(v: str) -> bool:
    try:
        float(v)
        return True
    except ValueError:
        return False


def read_dlc_h5(path: str | Path) -> Keypoints2D:
    """Read a DeepLabCut H5 table (needs PyTables, a motionhub dependency)."""
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_hdf(path)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SourceFormatError(f"not a readable DeepLabCut H5 table ({exc})", path=path) from None
    levels = list(df.columns.names)
    if levels not in (["scorer", "bodyparts", "coords"], ["scorer", "individuals", "bodyparts", "coords"]):
        raise SourceFormatError(
            f"column levels are {levels}; expected scorer, [individuals,] bodyparts, coords", path=path, field="columns"
        )
    cols = df.columns
    individuals = list(cols.get_level_values("individuals")) if "individuals" in levels else None
    index = ["/".join(map(str, i)) if isinstance(i, tuple) else str(i) for i in df.index]
    return _assemble(
        str(cols.get_level_values("scorer")[0]),
        individuals,
        list(cols.get_level_values("bodyparts")),
        list(cols.get_level_values("coords")),
        index,
        df.to_numpy(dtype=np.float64),
        path,
        1,
    )


def read_dlc(path: str | Path) -> Keypoints2D:
    """Read a DeepLabCut CSV or H5 file by its extension."""
    path = Path(path)
    return read_dlc_h5(path) if path.suffix.lower() in (".h5", ".hdf5") else read_dlc_csv(path)
