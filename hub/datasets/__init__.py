"""The motionhub datasets: builders, the build step, validation, publishing.

``DATASETS`` names each dataset kind's module; the module registers its ``DatasetKind`` (builder, default source
under ``../shared/data``, validation checks, world positions, view) as ``KIND``, loaded when first asked for by
``dataset_kind(name)``. ``dataset_spec(name, source)`` falls back to the procedural demo motions when no source is
given and the shared data is absent (and says so). A new kind is its module plus one line here.
"""

from __future__ import annotations

import importlib
import logging
from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.datasets.spec import DatasetKind, DatasetSpec
from hub.errors import MotionhubError, SourceNotFoundError, UnknownNameError
from hub.paths import shared_data_dir

__all__ = ["DATASETS", "dataset_kind", "dataset_spec", "repo_id_of"]

log = logging.getLogger("motionhub.datasets")

DATASETS: dict[str, str] = {
    "dog-mocap": "hub.datasets.dog_mocap",
    "human-vr-tracks": "hub.datasets.human_vr",
    "icub-retargets": "hub.datasets.icub_retargets",
}


def dataset_kind(name: str) -> DatasetKind:
    """The registration of dataset ``name``."""
    if name not in DATASETS:
        raise UnknownNameError(f"unknown dataset {name!r}; available: {', '.join(DATASETS)}")
    kind = importlib.import_module(DATASETS[name]).KIND
    if kind.name != name:
        raise MotionhubError(f"{DATASETS[name]} registers {kind.name!r}, not {name!r}")
    return kind


def repo_id_of(name: str) -> str:
    """The repo id of a dataset given by name (``dog-mocap``) or already as a repo id (``org/name``)."""
    return DATASET_REPO_IDS.get(name, name)


def dataset_spec(name: str, source: str | Path | None = None, *, clips: list[str] | None = None) -> DatasetSpec:
    """The spec of dataset ``name`` from ``source``, the shared data, or the demo motions."""
    kind = dataset_kind(name)
    if source is None:
        shared = shared_data_dir()
        if shared is not None and (shared / kind.default_source).is_dir():
            source = shared / kind.default_source
            log.info("%s: building from %s", name, source)
        else:
            log.warning(
                "%s: no --source and no ../shared/data: building from the procedural demo motions (not captured motion)",
                name,
            )
    elif not Path(source).is_dir():
        raise SourceNotFoundError(
            f"source folder {source} does not exist; pass --source DIR (default: ../shared/data/{kind.default_source})"
        )
    return kind.spec(None if source is None else Path(source), clips=clips)
