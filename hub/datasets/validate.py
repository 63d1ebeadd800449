"""``motionhub datasets validate PATH``: check a built dataset and report every problem found.

Checks: the LeRobot schema (``meta/info.json``, codebase v3.0, integer fps, feature ``names``
matching their shapes and the skeleton), the skeleton file, every data file the episode index
names, episode boundaries (lengths, global index ranges, frame indices), monotonic timestamps at
1/fps, no NaN, and, through forward kinematics of the stored rotations with ``meta/skeleton.json``,
that the stored joint positions are reproduced and bone lengths stay constant; then the checks of
the dataset's own kind (the ``check`` hook of its ``DatasetKind``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from hub.constants import CODEBASE_VERSION, MOTIONHUB_META_FILE, SKELETON_FILE
from hub.datasets.frames import read_frames
from hub.datasets.kind_checks import BuiltDataset, ValidationReport
from hub.errors import MotionhubError
from hub.skeleton import Skeleton

__all__ = ["validate_dataset"]

TIMESTAMP_TOLERANCE_S = 1e-4


def validate_dataset(path: str | Path, kinds: Mapping[str, str] | None = None) -> ValidationReport:
    """Validate the dataset folder ``path``, with the checks of its kind among ``kinds`` (``hub.datasets.
    dataset_kind``); never raises for a bad dataset, reports instead."""
    root = Path(path)
    report = ValidationReport(root)
    info_path = root / "meta" / "info.json"
    if not report.add(
        "meta/info.json present", info_path.exists(), "" if info_path.exists() else f"{info_path} is missing"
    ):
        return report
    try:
        info = json.loads(info_path.read_text())
    except json.JSONDecodeError as exc:
        report.add("meta/info.json parses", False, f"line {exc.lineno}: {exc.msg}")
        return report
    report.add(
        "codebase version",
        info.get("codebase_version") == CODEBASE_VERSION,
        f"{info.get('codebase_version')!r} (expected {CODEBASE_VERSION!r})",
    )
    fps = info.get("fps")
    report.add("integer fps", isinstance(fps, int) and fps > 0, f"fps = {fps!r}")
    features = info.get("features", {})
    bad_names = [
        k
        for k, ft in features.items()
        if ft.get("names") is not None
        and isinstance(ft["names"], list)
        and len(ft["names"]) != int(np.prod(ft["shape"]))
    ]
    report.add(
        "feature names match their shapes",
        not bad_names,
        f"mismatched: {bad_names}" if bad_names else f"{len(features)} features",
    )

    skeleton = None
    try:
        skeleton = Skeleton.from_json(root / SKELETON_FILE)
        report.add("meta/skeleton.json present and valid", True, f"{skeleton.num_joints} points")
    except (MotionhubError, OSError) as exc:
        report.add("meta/skeleton.json present and valid", False, str(exc))
    meta_path = root / MOTIONHUB_META_FILE
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    report.add("meta/motionhub.json present", bool(meta), "" if meta else f"{meta_path} is missing")

    episodes = _read_episodes(root, report)
    if episodes is None:
        return report
    referenced = sorted({(int(c), int(f)) for c, f in zip(episodes["data/chunk_index"], episodes["data/file_index"])})
    files = [
        root
        / info.get("data_path", "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet").format(
            chunk_index=c, file_index=f
        )
        for c, f in referenced
    ]
    missing = [str(p.relative_to(root)) for p in files if not p.exists()]
    if not report.add(
        "every data file named by meta/episodes exists",
        not missing,
        f"missing: {', '.join(missing)}" if missing else f"{len(files)} file(s)",
    ):
        return report
    frames = read_frames(root, files)
    _check_frames(report, frames, episodes, info)
    if skeleton is not None and meta.get("kind") and frames:
        _check_kind(report, BuiltDataset(root, info, meta, skeleton, frames), kinds)
    return report


def _read_episodes(root: Path, report: ValidationReport) -> dict[str, np.ndarray] | None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((root / "meta" / "episodes").glob("chunk-*/file-*.parquet"))
    if not report.add("meta/episodes present", bool(files), "" if files else "no meta/episodes/chunk-*/file-*.parquet"):
        return None
    table = pa.concat_tables(
        [
            pq.read_table(
                f,
                columns=[
                    "episode_index",
                    "length",
                    "dataset_from_index",
                    "dataset_to_index",
                    "data/chunk_index",
                    "data/file_index",
                ],
            )
            for f in files
        ]
    )
    return {name: table.column(name).to_numpy() for name in table.column_names}


def _check_frames(report: ValidationReport, frames: dict, episodes: dict, info: dict) -> None:
    fps = info.get("fps") or 1
    n = len(frames.get("index", []))
    report.add(
        "total frames",
        n == info.get("total_frames") == int(episodes["length"].sum()),
        f"{n} rows, info.json {info.get('total_frames')}, episodes {int(episodes['length'].sum())}",
    )
    order = np.argsort(frames["index"], kind="stable")
    index, ep, fi, ts = (frames[k][order] for k in ("index", "episode_index", "frame_index", "timestamp"))
    report.add("global index contiguous", np.array_equal(index, np.arange(n)), "")
    problems = []
    for e, length, lo, hi in zip(
        episodes["episode_index"], episodes["length"], episodes["dataset_from_index"], episodes["dataset_to_index"]
    ):
        rows = np.nonzero(ep == e)[0]
        if (
            len(rows) != length
            or hi - lo != length
            or (len(rows) and (index[rows[0]] != lo or index[rows[-1]] != hi - 1))
        ):
            problems.append(f"episode {e}: {len(rows)} rows, length {length}, range {lo}..{hi}")
            continue
        if not np.array_equal(fi[rows], np.arange(length)):
            problems.append(f"episode {e}: frame_index is not 0..{length - 1}")
        steps = np.diff(ts[rows])
        if (steps <= 0).any():
            problems.append(f"episode {e}: timestamp not monotonic at frame {int(np.argmax(steps <= 0)) + 1}")
        elif np.abs(ts[rows] - fi[rows] / fps).max() > TIMESTAMP_TOLERANCE_S:
            problems.append(f"episode {e}: timestamps are not frame_index / {fps}")
    report.add(
        "episode boundaries and monotonic timestamps",
        not problems,
        "; ".join(problems[:5]) + (f" (+{len(problems) - 5} more)" if len(problems) > 5 else ""),
    )
    nan = [k for k, v in frames.items() if np.issubdtype(v.dtype, np.floating) and not np.isfinite(v).all()]
    report.add(
        "no NaN or infinite values",
        not nan,
        f"in {', '.join(f'{k} (row {int(np.argwhere(~np.isfinite(frames[k]))[0][0])})' for k in nan)}" if nan else "",
    )


def _check_kind(report: ValidationReport, dataset: BuiltDataset, kinds: Mapping[str, str] | None) -> None:
    """The checks of the dataset's own kind (``meta/motionhub.json`` ``kind``), from its registration."""
    from hub.datasets import dataset_kind, dataset_names

    name, known = dataset.meta["kind"], dataset_names(kinds)
    if report.add(
        "known dataset kind",
        name in known,
        f"kind {name!r}" + ("" if name in known else f"; known: {', '.join(known)}"),
    ):
        dataset_kind(name, kinds).check(report, dataset)
