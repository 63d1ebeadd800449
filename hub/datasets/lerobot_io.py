"""Writing motion episodes with lerobot's own dataset writer (LeRobot v3.0).

Two paths, the same files:

- ``plain``: lerobot's documented loop, ``add_frame`` per frame then ``save_episode``.
- ``fast`` (default): the whole episode handed to ``save_episode(episode_data=...)`` as arrays,
  validated once per episode here (shapes, dtypes, finite values) instead of once per frame, and
  with lerobot's per-row image embedding skipped, since these datasets have no image features
  (``embed_images`` maps over every row; with no image columns it returns the table unchanged).
  Parquet files, metadata and statistics are written by lerobot itself; the benchmark
  ``benchmarks/bench_dataset_write.py`` checks that both paths give identical tables.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hub.errors import MotionValueError, UnknownNameError

__all__ = ["Episode", "write_episodes", "state_feature"]


@dataclass
class Episode:
    """One episode: a task string and per-frame arrays, one (T, D) array per feature key."""

    task: str
    frames: dict[str, np.ndarray]

    @property
    def length(self) -> int:
        return len(next(iter(self.frames.values())))


def state_feature(names: list[str], dtype: str = "float32") -> dict:
    """A 1-D LeRobot feature with a flat ``names`` list (one name per number)."""
    return {"dtype": dtype, "shape": (len(names),), "names": list(names)}


def _check_episode(episode: Episode, features: dict, index: int) -> dict[str, np.ndarray]:
    problems, arrays = [], {}
    n = episode.length
    for key, ft in features.items():
        if key not in episode.frames:
            problems.append(f"missing feature {key!r}")
            continue
        a = np.asarray(episode.frames[key]).astype(ft["dtype"], copy=False)
        if a.shape != (n, *ft["shape"]):
            problems.append(f"{key!r} has shape {a.shape}, expected ({n}, {', '.join(map(str, ft['shape']))})")
        elif np.issubdtype(a.dtype, np.floating) and not np.isfinite(a).all():
            problems.append(f"{key!r} has NaN or infinite values at frame {int(np.argwhere(~np.isfinite(a))[0][0])}")
        arrays[key] = a
    extra = sorted(set(episode.frames) - set(features))
    if extra:
        problems.append(f"features not declared: {extra}")
    if n == 0:
        problems.append("no frames")
    if problems:
        raise MotionValueError(f"episode {index} ({episode.task}): " + "; ".join(problems))
    return arrays


@contextmanager
def _without_image_embedding() -> Iterator[None]:
    import lerobot.datasets.dataset_writer as writer_module

    original = writer_module.embed_images
    writer_module.embed_images = lambda dataset: dataset
    try:
        yield
    finally:
        writer_module.embed_images = original


def write_episodes(
    root: Path,
    repo_id: str,
    fps: int,
    features: dict,
    episodes: Iterable[Episode],
    *,
    robot_type: str,
    mode: str = "fast",
) -> int:
    """Create a LeRobot dataset at ``root`` (must not exist) and write ``episodes``; returns the count.

    ``features`` are the user features (lerobot adds timestamp, frame_index, episode_index,
    index and task_index). Image and video features are not supported on the fast path.
    """
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    if not isinstance(fps, int) or fps <= 0:
        raise MotionValueError(f"LeRobot needs an integer fps > 0, got {fps!r}")
    if any(ft["dtype"] in ("image", "video") for ft in features.values()):
        raise MotionValueError("motion datasets here are state-only: image and video features are not supported")
    dataset = LeRobotDataset.create(
        repo_id, fps=fps, features=features, root=root, robot_type=robot_type, use_videos=False
    )
    count = 0
    try:
        for count, episode in enumerate(episodes, start=1):
            arrays = _check_episode(episode, features, count - 1)
            n = episode.length
            if mode == "plain":
                for i in range(n):
                    dataset.add_frame({**{k: v[i] for k, v in arrays.items()}, "task": episode.task})
                dataset.save_episode()
            elif mode == "fast":
                buffer = {
                    "size": n,
                    "task": [episode.task] * n,
                    "episode_index": count - 1,
                    "index": [],
                    "task_index": [],
                    "frame_index": np.arange(n),
                    "timestamp": np.arange(n) / fps,
                    **arrays,
                }
                with _without_image_embedding():
                    dataset.save_episode(episode_data=buffer)
            else:
                raise UnknownNameError(f"unknown write mode {mode!r}; use 'fast' or 'plain'")
    finally:
        dataset.finalize()
    return count
