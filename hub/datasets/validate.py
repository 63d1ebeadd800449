"""``motionhub datasets validate PATH``: check a built dataset and report every problem found.

Checks: the LeRobot schema (``meta/info.json``, codebase v3.0, integer fps, feature ``names``
matching their shapes and the skeleton), the skeleton file, every data file the episode index
names, episode boundaries (lengths, global index ranges, frame indices), monotonic timestamps at
1/fps, no NaN, and, through forward kinematics of the stored rotations with ``meta/skeleton.json``,
that the stored joint positions are reproduced and bone lengths stay constant.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hub.constants import CODEBASE_VERSION, MOTIONHUB_META_FILE, SKELETON_FILE
from hub.errors import MotionhubError
from hub.kinematics import forward_kinematics_matrices
from hub.rotations import rot6d_to_matrix
from hub.skeleton import Skeleton

__all__ = ["ValidationReport", "validate_dataset", "read_frames", "fk_from_pose", "pose_fk", "check_kinematics"]

FK_TOLERANCE_M = 1e-4
TIMESTAMP_TOLERANCE_S = 1e-4


@dataclass
class ValidationReport:
    path: Path
    checks: list[tuple[str, bool, str]] = field(default_factory=list)

    def add(self, name: str, ok: bool, detail: str = "") -> bool:
        self.checks.append((name, bool(ok), detail))
        return bool(ok)

    @property
    def ok(self) -> bool:
        return all(ok for _, ok, _ in self.checks)

    def text(self) -> str:
        lines = [f"validate {self.path}"]
        lines += [
            f"  {'PASS' if ok else 'FAIL'}  {name}" + (f": {detail}" if detail else "")
            for name, ok, detail in self.checks
        ]
        lines.append(
            "OK" if self.ok else f"FAILED ({sum(not ok for _, ok, _ in self.checks)} of {len(self.checks)} checks)"
        )
        return "\n".join(lines)


def read_frames(root: Path, files: list[Path] | None = None) -> dict[str, np.ndarray]:
    """All frames of a dataset as numpy columns: (N,) for scalars, (N, D) for vectors."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = files if files is not None else sorted((root / "data").glob("chunk-*/file-*.parquet"))
    table = pa.concat_tables([pq.read_table(f) for f in files]) if files else None
    out: dict[str, np.ndarray] = {}
    if table is None:
        return out
    for name in table.column_names:
        col = table.column(name).combine_chunks()
        if pa.types.is_fixed_size_list(col.type) or pa.types.is_list(col.type):
            values = col.flatten().to_numpy(zero_copy_only=False)
            out[name] = values.reshape(len(col), -1)
        else:
            out[name] = col.to_numpy(zero_copy_only=False)
    return out


def pose_fk(skeleton: Skeleton, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (N, J, 3) and world rotations (N, J, 3, 3) from a pose vector (6D local rotations + root position)."""
    rotating = np.nonzero(skeleton.rotating)[0]
    state = np.asarray(state, dtype=np.float64)
    n = state.shape[0]
    mats = np.tile(np.eye(3), (n, skeleton.num_joints, 1, 1))
    mats[:, rotating] = rot6d_to_matrix(state[:, : 6 * len(rotating)].reshape(n, len(rotating), 6))
    return forward_kinematics_matrices(skeleton, mats, state[:, -3:])


def fk_from_pose(skeleton: Skeleton, state: np.ndarray) -> np.ndarray:
    """Positions (N, J, 3) from a pose vector (``pose_fk``)."""
    return pose_fk(skeleton, state)[0]


def check_kinematics(
    report: ValidationReport, skeleton: Skeleton, rotations: np.ndarray, positions: np.ndarray, what: str
) -> None:
    """Stored positions (N, J*3) against FK of stored rotations, and constant bone lengths."""
    stored = positions.reshape(len(positions), skeleton.num_joints, 3).astype(np.float64)
    fk = fk_from_pose(skeleton, rotations)
    err = float(np.abs(fk - stored).max()) if len(stored) else 0.0
    report.add(
        f"{what}: FK of the stored rotations reproduces the stored joint positions",
        err < FK_TOLERANCE_M,
        f"max error {err:.2e} m (tolerance {FK_TOLERANCE_M:g})",
    )
    bones = np.linalg.norm(stored[:, 1:] - stored[:, list(skeleton.parents[1:])], axis=-1)
    drift = float(np.abs(bones - skeleton.bone_lengths()[1:]).max()) if len(stored) else 0.0
    report.add(
        f"{what}: bone lengths constant and equal to meta/skeleton.json",
        drift < FK_TOLERANCE_M,
        f"max deviation {drift:.2e} m",
    )


def validate_dataset(path: str | Path) -> ValidationReport:
    """Validate the dataset folder ``path``; never raises for a bad dataset, reports instead."""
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
        _check_kind(report, meta, skeleton, frames, features, root)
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


def _check_kind(
    report: ValidationReport, meta: dict, skeleton: Skeleton, frames: dict, features: dict, root: Path
) -> None:
    from hub.datasets.pose_features import pose_names, position_names

    kind = meta["kind"]
    if kind == "dog-mocap":
        expected = {"observation.state": pose_names(skeleton), "observation.joint_positions": position_names(skeleton)}
        wrong = [k for k, names in expected.items() if features.get(k, {}).get("names") != names]
        report.add("feature names follow meta/skeleton.json", not wrong, f"differ: {wrong}" if wrong else "")
        if not wrong:
            check_kinematics(
                report, skeleton, frames["observation.state"], frames["observation.joint_positions"], "pose"
            )
    elif kind == "human-vr-tracks":
        from hub.datasets.human_vr import check_human_vr

        check_human_vr(report, skeleton, frames, features, meta)
    elif kind == "icub-retargets":
        from hub.datasets.icub_retargets import check_icub

        check_icub(report, frames, features, meta, root)
    else:
        report.add("known dataset kind", False, f"kind {kind!r}")
