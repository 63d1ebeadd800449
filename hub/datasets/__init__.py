"""The motionhub datasets: builders, the build step, validation, publishing.

``DATASETS`` maps a dataset name to its builder and its default source folder under
``../shared/data``; ``dataset_spec(name, source)`` falls back to the procedural demo motions
when no source is given and the shared data is absent (and says so).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

from hub.datasets.spec import DatasetSpec
from hub.errors import MotionhubError
from hub.paths import shared_data_dir

__all__ = ["DATASETS", "dataset_spec", "UnknownDatasetError"]

log = logging.getLogger("motionhub.datasets")


class UnknownDatasetError(MotionhubError, KeyError):
    def __str__(self) -> str:
        return str(self.args[0])


def _dog(source: Path | None, clips: list[str] | None) -> DatasetSpec:
    from hub.datasets.dog_mocap import dog_mocap_spec

    return dog_mocap_spec(source, clips=clips)


def _human(source: Path | None, clips: list[str] | None) -> DatasetSpec:
    from hub.datasets.human_vr import human_vr_spec

    return human_vr_spec(source, clips=clips)


def _icub(source: Path | None, clips: list[str] | None) -> DatasetSpec:
    from hub.datasets.icub_retargets import icub_retargets_spec

    return icub_retargets_spec(source, clips=clips)


DATASETS: dict[str, tuple[Callable[[Path | None, list[str] | None], DatasetSpec], str]] = {
    "dog-mocap": (_dog, "quadruped/ai4animation_mann_dog_bvh"),
    "human-vr-tracks": (_human, "human"),
    "icub-retargets": (_icub, "human"),
}


def dataset_spec(name: str, source: str | Path | None = None, *, clips: list[str] | None = None) -> DatasetSpec:
    """The spec of dataset ``name`` from ``source``, the shared data, or the demo motions."""
    if name not in DATASETS:
        raise UnknownDatasetError(f"unknown dataset {name!r}; available: {', '.join(DATASETS)}")
    builder, default = DATASETS[name]
    if source is None:
        shared = shared_data_dir()
        if shared is not None and (shared / default).is_dir():
            source = shared / default
            log.info("%s: building from %s", name, source)
        else:
            log.warning(
                "%s: no --source and no ../shared/data: building from the procedural demo motions (not captured motion)",
                name,
            )
    elif not Path(source).is_dir():
        raise MotionhubError(
            f"source folder {source} does not exist; pass --source DIR (default: ../shared/data/{default})"
        )
    return builder(None if source is None else Path(source), clips)
