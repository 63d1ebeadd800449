"""Building a dataset into the hub store: atomically, idempotently, with progress.

Output tree (``$MOTIONHUB_HOME/datasets/motionhub/<name>/``)::

    meta/info.json, meta/stats.json, meta/tasks.parquet, meta/episodes/...   (lerobot)
    data/chunk-000/file-000.parquet                                           (lerobot)
    meta/skeleton.json      the kinematic tree (hub.skeleton.Skeleton.to_json)
    meta/motionhub.json     kind, sources and licences, per-episode provenance, build command
    README.md               the dataset card (datasets_cards/<name>.md + a generated build summary)

Everything is written into ``$MOTIONHUB_HOME/tmp/`` first, validated, then renamed into place.

The per-clip work (retargeting, lifting, feature extraction: the spec's ``make_episodes``) runs on a
``hub.distributed.Runner``: in this process, or fanned out over Ray with ``--ray``; the episodes come back in the
units' order and are written here, by the one LeRobot writer, so a Ray build is byte for byte the serial one.
"""

from __future__ import annotations

import json
import logging
import shutil
import sys
import time
from collections.abc import Iterator, Mapping
from dataclasses import asdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from hub.constants import CARD_FILE, MOTIONHUB_META_FILE, SKELETON_FILE
from hub.datasets.lerobot_io import Episode, write_episodes
from hub.datasets.spec import DatasetSpec
from hub.datasets.validate import validate_dataset
from hub.distributed import IN_PROCESS, Runner, ordered_map
from hub.errors import BuildError, MotionhubError
from hub.paths import REPO_ROOT
from hub.store import HubStore

__all__ = ["build_dataset", "card_path"]

log = logging.getLogger("motionhub.datasets")


def card_path(name: str) -> Path:
    return REPO_ROOT / "datasets_cards" / f"{name}.md"


def _summary(spec: DatasetSpec, seconds: float) -> str:
    info = spec.episode_info
    frames = sum(e["frames"] for e in info)
    by_task: dict[str, int] = {}
    for e in info:
        by_task[e["task"]] = by_task.get(e["task"], 0) + e["frames"]
    lines = (
        [
            "",
            "## Build summary (generated)",
            "",
            f"- Built from: {'the procedural demo motions (NOT captured motion)' if spec.from_demo else 'the real source data'}",
            f"- Command: `motionhub {' '.join(sys.argv[1:]) if sys.argv[0].endswith('motionhub') else 'datasets build ' + spec.name}`",
            f"- Episodes: {len(info)}, frames: {frames}, fps: {spec.fps}, duration: {frames / spec.fps / 60:.1f} min",
            f"- Build time: {seconds:.0f} s",
            "",
            "",
            "Sources and licences of this build:",
            "",
        ]
        + [
            f"- {s.name}: {s.licence}{'' if s.publishable else ' (must never be published)'}. {s.citation}"
            for s in spec.sources.values()
        ]
        + [
            "",
            "| task | frames |",
            "|---|---|",
        ]
        + [f"| {t} | {n} |" for t, n in sorted(by_task.items())]
    )
    return "\n".join(lines) + "\n"


def _episodes(spec: DatasetSpec, made: Iterator[list[tuple[dict, Episode]]]) -> Iterator[Episode]:
    """The episodes of each unit's work, in the units' order; ``episode_info`` filled."""
    for pairs in made:
        for info, episode in pairs:
            spec.episode_info.append(info)
            yield episode


def build_dataset(
    spec: DatasetSpec,
    store: HubStore,
    *,
    mode: str = "fast",
    kinds: Mapping[str, str] | None = None,
    runner: Runner = IN_PROCESS,
) -> Path:
    """Write ``spec`` into the store and return the dataset folder, validated as its kind among ``kinds``
    (``hub.datasets.dataset_kind``), the clips' work done on ``runner``. Replaces an earlier build."""

    final = store.dataset_dir(spec.repo_id)
    start = time.perf_counter()
    card = card_path(spec.name)
    try:
        with (
            store.staging(final) as tmp,
            tqdm(total=len(spec.units), desc=f"building {spec.name}", unit="clip", disable=None) as bar,
        ):
            # started before the writer is imported and created: Ray's workers boot meanwhile
            made = ordered_map(spec.make_episodes, spec.units, runner, lambda *_: bar.update())
            episodes = _episodes(spec, made)
            write_episodes(tmp, spec.repo_id, spec.fps, spec.features, episodes, robot_type=spec.robot_type, mode=mode)
            spec.skeleton.to_json(tmp / SKELETON_FILE)
            for name, path in spec.extra_files.items():
                shutil.copyfile(path, tmp / name)
            meta = {
                "format": "motionhub.dataset/1",
                "kind": spec.kind,
                "name": spec.name,
                "from_demo": spec.from_demo,
                "publishable": all(s.publishable for s in spec.sources.values()),
                "sources": {k: asdict(s) for k, s in spec.sources.items()},
                "episodes": [{"episode_index": i, **e} for i, e in enumerate(spec.episode_info)],
                **spec.extra_meta,
            }
            (tmp / MOTIONHUB_META_FILE).write_text(json.dumps(meta, indent=1, default=_json_default) + "\n")
            text = card.read_text() if card.exists() else f"# {spec.repo_id}\n"
            (tmp / CARD_FILE).write_text(text.rstrip() + "\n" + _summary(spec, time.perf_counter() - start))
            report = validate_dataset(tmp, kinds)
            if not report.ok:
                raise BuildError(f"the built {spec.name} failed validation, nothing was written:\n{report.text()}")
    except BuildError:
        raise
    except MotionhubError as exc:  # a source file is malformed: its error names the file and line
        raise BuildError(f"building {spec.name} failed: {exc}; nothing was written to {store.root}") from exc
    except Exception as exc:  # lerobot or the disk failed mid-build
        raise BuildError(
            f"building {spec.name} failed ({type(exc).__name__}: {exc}); nothing was written to {store.root}"
        ) from exc
    log.info(
        "built %s: %d episodes in %.0f s -> %s",
        spec.repo_id,
        len(spec.episode_info),
        time.perf_counter() - start,
        final,
    )
    return final


def _json_default(value):
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value))
