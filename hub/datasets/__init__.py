"""The motionhub datasets: builders, the build step, validation, publishing.

``DATASETS`` names each dataset kind's module; the module registers its ``DatasetKind`` (builder, default source
under ``../shared/data``, validation checks, world positions, view) as ``KIND``, loaded when first asked for by
``dataset_kind(name)``. ``dataset_spec(name, source)`` falls back to the procedural demo motions when no source is
given and the shared data is absent (and says so). A new kind is its module plus one line here; a kind that needs a
trained model (``video-lifted-animal`` lifts with the lifting method's checkpoint) lives with its method in
``model_zoo`` and is declared by it (``Method.dataset_kinds``); ``model_zoo.registry.dataset_kinds()`` gives every
kind, and the functions here that look a kind up take that mapping as ``kinds`` (the import direction stays hub <-
model_zoo; without it they know the hub's own kinds). Such kinds have no demo motions.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Mapping
from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.datasets.spec import DatasetKind, DatasetSpec
from hub.errors import MotionhubError, SourceNotFoundError, UnknownNameError
from hub.paths import shared_data_dir

__all__ = ["DATASETS", "dataset_kind", "dataset_names", "dataset_spec", "repo_id_of"]

log = logging.getLogger("motionhub.datasets")

DATASETS: dict[str, str] = {
    "dog-mocap": "hub.datasets.dog_mocap",
    "human-vr-tracks": "hub.datasets.human_vr",
    "icub-retargets": "hub.datasets.icub_retargets",
}


def dataset_names(kinds: Mapping[str, str] | None = None) -> list[str]:
    """The kinds of ``kinds`` (name -> module; default the hub's own, ``DATASETS``)."""
    return list(kinds or DATASETS)


def dataset_kind(name: str, kinds: Mapping[str, str] | None = None) -> DatasetKind:
    """The registration of dataset ``name`` among ``kinds`` (default the hub's own)."""
    modules = kinds or DATASETS
    if name not in modules:
        raise UnknownNameError(f"unknown dataset {name!r}; available: {', '.join(modules)}")
    kind = importlib.import_module(modules[name]).KIND
    if kind.name != name:
        raise MotionhubError(f"{modules[name]} registers {kind.name!r}, not {name!r}")
    return kind


def repo_id_of(name: str) -> str:
    """The repo id of a dataset given by name (``dog-mocap``) or already as a repo id (``org/name``)."""
    return DATASET_REPO_IDS.get(name, name)


def dataset_spec(
    name: str,
    source: str | Path | None = None,
    *,
    clips: list[str] | None = None,
    kinds: Mapping[str, str] | None = None,
    **options,
) -> DatasetSpec:
    """The spec of dataset ``name`` (one of ``kinds``) from ``source``, the shared data, or the demo motions.
    ``options`` (the hub store, ``with_unpublishable``) go to the kinds that take them (``DatasetKind.options``)."""
    kind = dataset_kind(name, kinds)
    unknown = sorted(k for k, v in options.items() if v and k not in kind.options)
    if unknown:
        raise UnknownNameError(f"{name} takes no {', '.join(unknown)}; it takes: {', '.join(kind.options) or 'none'}")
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
    taken = {k: v for k, v in options.items() if k in kind.options}
    return kind.spec(None if source is None else Path(source), clips=clips, **taken)
