"""Scoring an uploaded motion (``POST /v1/eval/score``): which scores apply to it is decided here, by its morphology.

A motion arrives as pose vectors (JSON arrays), a BVH, or a LeRobot-style parquet with ``observation.state``. Each
morphology of ``MORPHOLOGIES`` names the skeleton its pose vectors follow and the scores that apply: the dog (the
MANN skeleton of ``motionhub/dog-mocap``) gets the GMM-Mahalanobis fits found in the hub store
(``motionhub/dog-gmm-*``) and the jitter of its FK positions; a humanoid or robot morphology adds its own entry. The
service only calls ``Scorer``. The scored motion is saved in the hub store's report area (``ScoringReports``:
bounded, least recently used dropped) so that ``GET /v1/reports/{id}``, in any worker, renders its Rerun report
once, on demand.
"""

from __future__ import annotations

import fcntl
import json
import multiprocessing
import os
import shutil
import tempfile
import threading
import time
import uuid
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eval.gmm import PoseGMM, score_plot
from eval.metrics import METRICS as REGISTRY
from eval.metrics import Metric, upload_metrics
from eval.registry import SuiteResult
from eval.reports import write_report
from hub.constants import DATASET_REPO_IDS
from hub.datasets.pose_features import pose_names, pose_vector
from hub.demo import dog_skeleton
from hub.errors import MotionhubError, MotionValueError, RepoNotFoundError
from hub.formats import read_bvh_bytes
from hub.input_checks import Limits, check_bounded, check_fps, check_rot6d, float_array
from hub.kinematics import pose_fk
from hub.root_frame import to_root_centric
from hub.skeleton import Skeleton
from hub.store import HubStore

__all__ = [
    "Scorer",
    "ScoredMotion",
    "ScoringReports",
    "render_score_report",
    "Morphology",
    "MorphologySpec",
    "GMM_METRICS",
    "METRICS",
    "MORPHOLOGIES",
]

METRICS = upload_metrics()  # what a scoring call computes (eval.metrics): the GMM scores and jitter
GMM_METRICS = {m: REGISTRY[m].gmm for m in METRICS if REGISTRY[m].gmm}  # metric -> the GMM fit it scores by
RENDERS_PER_CHILD = 16  # reports a rendering child process writes before it is replaced (its threads freed)
# Default: the per-pose scores of Dog Code's Table 1 (half and full pose); windows and jitter on request.
DEFAULT_METRICS = ("gmm_half_pose", "gmm_full_pose")


@dataclass(frozen=True)
class MorphologySpec:
    """What scores a morphology gets: its reference dataset (whose ``meta/skeleton.json`` its poses follow; the demo
    skeleton stands in when the store lacks it), its GMM fits (metric -> model repo name) and default metrics."""

    dataset: str
    gmm_repos: dict[str, str]
    default_metrics: tuple[str, ...]
    fallback_skeleton: Callable[[], Skeleton]


MORPHOLOGIES: dict[str, MorphologySpec] = {
    "dog": MorphologySpec("dog-mocap", GMM_METRICS, DEFAULT_METRICS, dog_skeleton),
}


@dataclass
class Morphology:
    """A morphology as loaded from the store: its skeleton, pose-vector names and fitted GMMs."""

    name: str
    skeleton: Skeleton
    names: list[str]
    gmms: dict[str, PoseGMM]
    default_metrics: tuple[str, ...]

    @property
    def available(self) -> list[str]:
        return [m for m in METRICS if m in self.gmms or REGISTRY[m].gmm is None]


def load_morphology(store: HubStore, name: str, spec: MorphologySpec) -> Morphology:
    try:
        skeleton = Skeleton.from_json(store.existing_dataset_dir(DATASET_REPO_IDS[spec.dataset]) / "meta/skeleton.json")
    except RepoNotFoundError:
        skeleton = spec.fallback_skeleton()
    gmms = {}
    for metric, repo in spec.gmm_repos.items():
        path = store.model_dir(f"motionhub/{repo}")
        if (path / "config.json").exists():
            gmms[metric] = PoseGMM.from_pretrained(path)
    return Morphology(name, skeleton, pose_names(skeleton), gmms, spec.default_metrics)


@dataclass
class ScoredMotion:
    morphology: str
    poses: np.ndarray  # (T, D) pose vectors of the morphology
    fps: float
    scores: dict


def _check_parquet_types(schema) -> None:
    """observation.state a list of numbers per row, timestamp numbers: from the schema, before anything is read."""
    import pyarrow as pa

    state = schema.field("observation.state").type
    numeric = (pa.types.is_floating, pa.types.is_integer)
    is_list = pa.types.is_list(state) or pa.types.is_large_list(state) or pa.types.is_fixed_size_list(state)
    if not is_list or not any(t(state.value_type) for t in numeric):
        raise MotionValueError(f"observation.state must be a list of numbers per row, got {state}")
    if "timestamp" in schema.names and not any(t(schema.field("timestamp").type) for t in numeric):
        raise MotionValueError(f"timestamp must be seconds (numbers), got {schema.field('timestamp').type}")


def _parquet_values(parquet, columns: list[str]) -> int:
    """The numbers the ``columns`` of a parquet hold, from its metadata (every row group's column chunks)."""
    meta = parquet.metadata
    paths = [meta.schema.column(i).path for i in range(meta.num_columns)]
    keep = [i for i, path in enumerate(paths) if any(path == c or path.startswith(c + ".") for c in columns)]
    return sum(meta.row_group(g).column(i).num_values for g in range(meta.num_row_groups) for i in keep)


class Scorer:
    """Loads each morphology's skeleton and GMM fits from the store once; finds the morphology of a motion; scores it."""

    def __init__(
        self, store: HubStore, *, limits: Limits | None = None, max_reports: int, max_report_bytes: int = 1 << 30
    ) -> None:
        self.store, self.limits, self.max_reports = store, limits or Limits(), max_reports
        self.morphologies: dict[str, Morphology] = {}
        self.reports = ScoringReports(store.root / "reports", max_reports=max_reports, max_bytes=max_report_bytes)

    def load(self) -> Scorer:
        import pyarrow.parquet  # noqa: F401  (imported here, not on the first parquet request: 0.3 s)

        self.morphologies = {name: load_morphology(self.store, name, spec) for name, spec in MORPHOLOGIES.items()}
        return self

    @property
    def available(self) -> list[str]:
        return sorted({m for morphology in self.morphologies.values() for m in morphology.available}, key=METRICS.index)

    def _by_width(self, width: int, what: str) -> Morphology:
        for morphology in self.morphologies.values():
            if len(morphology.names) == width:
                return morphology
        known = ", ".join(f"{m.name} {len(m.names)}" for m in self.morphologies.values())
        raise MotionValueError(
            f"{what} has {width} numbers per pose; a scored morphology has: {known} numbers per pose"
        )

    # -- inputs -----------------------------------------------------------------------------------
    def poses_from_json(self, poses: list[list[float]], names: list[str] | None) -> tuple[str, np.ndarray]:
        """(morphology, poses) of JSON pose vectors: by their ``names`` when given (reordered to the morphology's), else
        by their width."""
        array = float_array(poses, "motion.poses", "(frames, numbers per pose)")
        if array.ndim != 2 or array.shape[0] == 0:
            raise MotionValueError(f"motion.poses must be a non-empty list of poses (T, D), got shape {array.shape}")
        if names is None:
            return self._by_width(array.shape[1], "motion.poses").name, array
        morphology = max(self.morphologies.values(), key=lambda m: len(set(m.names) & set(names)))
        missing = [n for n in morphology.names if n not in names]
        if missing:
            raise MotionValueError(
                f"motion.names lacks {missing[:5]}{' ...' if len(missing) > 5 else ''}; names must be the "
                f"observation.state names of {DATASET_REPO_IDS[MORPHOLOGIES[morphology.name].dataset]}"
            )
        if array.shape[1] != len(names):
            raise MotionValueError(f"motion.poses has {array.shape[1]} numbers per pose but motion.names {len(names)}")
        return morphology.name, array[:, [names.index(n) for n in morphology.names]]

    def poses_from_bvh(self, data: bytes) -> tuple[str, np.ndarray, float]:
        """(morphology, poses, fps) of a BVH whose skeleton is a scored morphology's."""
        motion = read_bvh_bytes(data)
        self.limits.check_frames(motion.num_frames, "the BVH")
        for morphology in self.morphologies.values():
            if motion.skeleton.names == morphology.skeleton.names:
                return morphology.name, pose_vector(motion, to_root_centric(motion)), float(motion.fps)
        raise MotionValueError(
            f"the BVH skeleton ({len(motion.skeleton.names)} points, first {motion.skeleton.names[:3]}) is none of the "
            f"scored morphologies' ({', '.join(self.morphologies)}; the dog: the MANN skeleton)"
        )

    def poses_from_parquet(self, data: bytes) -> tuple[str, np.ndarray, float | None]:
        """(morphology by width, poses, fps from the timestamps or None) of a LeRobot-style parquet."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:  # ParquetFile over the bytes: half the cost of read_table; the request threads already share the cores
            parquet = pq.ParquetFile(pa.BufferReader(data))
        except (pa.ArrowInvalid, OSError) as exc:
            raise MotionValueError(f"the body is not a readable parquet file ({exc})") from None
        schema = parquet.schema_arrow
        if "observation.state" not in schema.names:
            raise MotionValueError(f"the parquet has no 'observation.state' column (columns: {schema.names[:8]})")
        _check_parquet_types(schema)
        wanted = [c for c in ("observation.state", "timestamp") if c in schema.names]
        self.limits.check_frames(parquet.metadata.num_rows, "observation.state")  # from the metadata: nothing read yet
        self.limits.check_values(_parquet_values(parquet, wanted), "the parquet")
        try:
            table = parquet.read(columns=wanted, use_threads=False)
        except (pa.ArrowInvalid, OSError) as exc:
            raise MotionValueError(f"the parquet's columns cannot be read ({exc})") from None
        col = table.column("observation.state").combine_chunks()
        if not len(col) or col.null_count:
            raise MotionValueError(
                f"observation.state has {len(col)} rows, {col.null_count} of them null: one pose per row"
            )
        values = col.flatten()
        if len(values) % len(col) or values.null_count:
            raise MotionValueError("observation.state rows must all hold the same count of numbers, none null")
        poses = values.to_numpy(zero_copy_only=False).reshape(len(col), -1).astype(np.float64)
        fps = None
        if "timestamp" in table.column_names and len(table) > 1:
            ts = table.column("timestamp").to_numpy(zero_copy_only=False).astype(np.float64)
            step = float(np.median(np.diff(ts)))
            fps = check_fps(1.0 / step if step > 0 else float("inf"), "the fps of timestamp (1 / its median step)")
        return self._by_width(poses.shape[1], "observation.state").name, poses, fps

    # -- scoring ----------------------------------------------------------------------------------
    def score(self, morphology: str, poses: np.ndarray, fps: float, metrics: list[str] | None) -> tuple[str, dict]:
        """Score ``poses`` of ``morphology`` with ``metrics`` (default: the morphology's); returns (report id, scores)."""
        body = self.morphologies[morphology]
        metrics = list(dict.fromkeys(metrics or [m for m in body.default_metrics if m in body.gmms] or body.available))
        unknown = [m for m in metrics if m not in METRICS]
        if unknown:
            raise MotionValueError(f"unknown metrics {unknown[:5]}; the metrics are: {', '.join(METRICS)}")
        missing = [m for m in metrics if m in MORPHOLOGIES[morphology].gmm_repos and m not in body.gmms]
        if missing:
            raise MotionhubError(f"metrics {missing} need fitted GMMs in the store; run: motionhub eval run datasets")
        self.limits.check_frames(len(poses), "motion.poses")
        check_bounded(poses, "motion.poses", unit="(m or 6D rotation component)")
        rot = [k for k, n in enumerate(body.names) if ".rot6d." in n]
        joints = [body.names[k].partition(".")[0] for k in rot[::6]]
        check_rot6d(poses[:, rot].reshape(len(poses), -1, 6), "motion.poses", joints)
        fps = check_fps(fps, "motion.fps")
        short = [m for m in metrics if len(poses) < REGISTRY[m].min_frames]
        if short:
            raise MotionValueError(f"{short[0]} needs at least {REGISTRY[short[0]].min_frames} poses")
        scores = {m: _score(REGISTRY[m], body, poses, fps) for m in metrics}
        report_id = uuid.uuid4().hex
        self.reports.save(report_id, ScoredMotion(morphology, poses, fps, scores))
        return report_id, scores

    def report(self, report_id: str) -> Path | None:
        """The Rerun report of a scoring call (rendered on its first request, by whichever worker gets it), or None."""
        return self.reports.rendered(report_id, lambda scored: self.morphologies[scored.morphology].skeleton)


def _score(spec: Metric, body: Morphology, poses: np.ndarray, fps: float) -> dict:
    """One metric of a scored motion: a GMM score per frame (and its mean), or a value of the whole motion."""
    if spec.gmm is None:
        return {"value": spec.function(pose_fk(body.skeleton, poses)[0], fps), "unit": spec.unit}
    gmm = body.gmms[spec.name]
    values = gmm.score_motion(poses, body.names)
    return {
        "mean": float(values.mean()),
        "per_frame": np.round(values.astype(np.float64), 4).tolist(),
        "unit": spec.unit,
        "model": f"motionhub/{gmm.config.name}",
        "window_fps": gmm.config.window_fps if gmm.config.window > 1 else None,
    }


def render_score_report(skeleton: Skeleton, scored: ScoredMotion, out: Path) -> None:
    """Write the report of a scoring call into ``out``: the motion's skeleton and its per-frame scores."""
    positions = pose_fk(skeleton, scored.poses)[0]
    scored_frames = {m: s for m, s in scored.scores.items() if "per_frame" in s}
    series = {f"metrics/{m}/{scored.morphology}": np.asarray(s["per_frame"]) for m, s in scored_frames.items()}
    plots = [score_plot(f"metrics/{m}", s["model"].rpartition("/")[2]) for m, s in scored_frames.items()]
    rows = [(m, round(s.get("mean", s.get("value", 0.0)), 4), s["unit"]) for m, s in scored.scores.items()]
    drawn = {
        "path": f"world/{scored.morphology}",
        "label": f"the scored {scored.morphology} motion",
        "skeleton": skeleton,
        "positions": positions,
        "fps": scored.fps,
    }
    result = SuiteResult("score", scored.scores, rows, [drawn], series, int(round(scored.fps)), plots=plots)
    write_report(result, out, command="POST /v1/eval/score")


def _die_with_parent() -> None:
    """In a rendering child: exit once the process that started it is gone, however it ended (a thread that polls
    the parent id each second; ``prctl(PR_SET_PDEATHSIG)`` would fire when the parent's spawning *thread* ends, a
    worker thread that may well end first). A service killed mid-render would otherwise leave its child behind,
    holding its memory and its output pipe."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


class ScoringReports:
    """The reports of scoring calls, on disk in the hub store (``<store>/reports/<id>/``), shared by every worker.

    A scored motion is saved when it is scored (``motion.npz``: morphology, fps, poses; ``scores.json``), not held in
    memory. Its Rerun report is rendered once, on its first request, under a file lock (other requests, in any worker,
    wait for it and then read the same file), into a temporary folder whose ``report.rrd`` is renamed into place: a
    reader sees the whole file or none, and it never changes after. At most ``max_reports`` are kept and at most
    ``max_bytes`` on disk; the least recently requested go first. The order is the folders' modification times set
    explicitly in nanoseconds on each save and request (``_touch``): the kernel stamps a file's own times from a
    coarse clock, so two touches milliseconds apart could tie and leave the order to the directory's.
    """

    def __init__(self, root: Path, *, max_reports: int, max_bytes: int) -> None:
        self.root, self.max_reports, self.max_bytes = Path(root), max_reports, max_bytes
        self.renders = 0  # reports this process rendered
        self._last_use_ns = 0  # the last time _touch set
        self._pool: ProcessPoolExecutor | None = None
        self._pool_lock = threading.Lock()

    def _render(self, skeleton: Skeleton, scored: ScoredMotion, out: Path) -> None:
        """``render_score_report`` in a child process: rerun-sdk never stops a Python recording's threads (rerun issue
        #2116; 4 threads per recording here), so they die with the child, which is replaced after ``RENDERS_PER_CHILD``
        reports. Spawned, not forked: the parent holds torch's and uvicorn's threads."""
        with self._pool_lock:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(
                    1,
                    mp_context=multiprocessing.get_context("spawn"),
                    max_tasks_per_child=RENDERS_PER_CHILD,
                    initializer=_die_with_parent,
                )
            pool = self._pool
        pool.submit(render_score_report, skeleton, scored, out).result()
        self.renders += 1

    def close(self) -> None:
        """Stop the rendering child (the service's shutdown)."""
        with self._pool_lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)

    def save(self, report_id: str, scored: ScoredMotion) -> None:
        self.root.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{report_id}-", dir=self.root))
        np.savez(staging / "motion.npz", poses=scored.poses, fps=scored.fps, morphology=scored.morphology)
        (staging / "scores.json").write_text(json.dumps(scored.scores))
        staging.rename(self.root / report_id)
        try:
            self._touch(self.root / report_id)
        except FileNotFoundError:  # evicted at once by another call's quota
            pass
        self._evict()

    def rendered(self, report_id: str, skeleton_of: Callable[[ScoredMotion], Skeleton]) -> Path | None:
        """The rendered report ``report_id`` (rendered now if it is the first request), or None if it is not kept."""
        folder = self.root / report_id
        rrd = folder / "report.rrd"
        if not (folder / "scores.json").exists():
            return None
        try:
            if not rrd.exists():
                with open(folder / ".lock", "w") as lock:
                    fcntl.flock(lock, fcntl.LOCK_EX)
                    if not rrd.exists():
                        with tempfile.TemporaryDirectory(prefix=".render-", dir=folder) as staging:
                            scored = self._load(folder)
                            self._render(skeleton_of(scored), scored, Path(staging))
                            os.replace(Path(staging) / "report.rrd", rrd)
            self._touch(folder)
        except FileNotFoundError:  # evicted meanwhile by another call
            return None
        return rrd

    def _touch(self, folder: Path) -> None:
        """Mark ``folder`` as used now: its times set to the fine clock, later than any this process set before."""
        with self._pool_lock:
            self._last_use_ns = max(time.time_ns(), self._last_use_ns + 1)
            now = self._last_use_ns
        os.utime(folder, ns=(now, now))

    @staticmethod
    def _load(folder: Path) -> ScoredMotion:
        with np.load(folder / "motion.npz") as motion:
            poses, fps, morphology = motion["poses"], float(motion["fps"]), str(motion["morphology"])
        return ScoredMotion(morphology, poses, fps, json.loads((folder / "scores.json").read_text()))

    def _evict(self) -> None:
        """Drop the least recently used reports beyond the count and disk quotas. Other threads and workers evict
        at the same time: a folder gone meanwhile is skipped."""
        folders = []
        for folder in self.root.iterdir():
            if not folder.name.startswith("."):
                try:
                    folders.append((folder.stat().st_mtime_ns, _folder_bytes(folder), folder))
                except FileNotFoundError:
                    continue
        folders.sort(key=lambda f: f[0], reverse=True)
        total = 0
        for k, (_, size, folder) in enumerate(folders):
            total += size
            if k >= self.max_reports or (k > 0 and total > self.max_bytes):
                shutil.rmtree(folder, ignore_errors=True)


def _folder_bytes(folder: Path) -> int:
    """The bytes of the files in ``folder`` (FileNotFoundError if the folder itself is gone)."""
    total = 0
    for entry in os.scandir(folder):
        try:
            total += entry.stat().st_size if entry.is_file() else 0
        except FileNotFoundError:
            pass
    return total
