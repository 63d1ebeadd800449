"""What a dataset builder hands to the build step (``DatasetSpec``), and what a dataset kind registers (``DatasetKind``)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hub.datasets.lerobot_io import Episode
from hub.skeleton import Skeleton

__all__ = ["DatasetKind", "DatasetSpec", "Source"]


@dataclass(frozen=True)
class Source:
    """A data source and its terms, as ``SOURCES.md`` states them."""

    key: str
    name: str
    licence: str
    citation: str
    publishable: bool = True


@dataclass
class DatasetSpec:
    """A dataset to build.

    Attributes:
        name: e.g. ``dog-mocap``; repo_id ``motionhub/<name>``.
        kind: the ``DatasetKind`` it is validated and viewed as (``dog-mocap``, ``human-vr-tracks``, ...).
        episodes: a generator of episodes; ``episode_info`` gets one dict per episode as it runs
            (clip, source key, file, mirrored, ...).
        from_demo: True when built from the procedural demo motions, not captured data.
        extra_files: files copied into the dataset (path inside the dataset -> source file).
    """

    name: str
    repo_id: str
    kind: str
    robot_type: str
    fps: int
    features: dict
    skeleton: Skeleton
    episodes: Iterator[Episode]
    sources: dict[str, Source]
    from_demo: bool
    episode_info: list[dict] = field(default_factory=list)
    extra_meta: dict = field(default_factory=dict)
    extra_files: dict[str, Path] = field(default_factory=dict)


@dataclass(frozen=True)
class DatasetKind:
    """What the hub needs of one kind of dataset, registered once in its module as ``KIND`` (``hub.datasets.DATASETS``).

    Attributes:
        name: the dataset name (``motionhub/<name>``) and the ``kind`` of its ``meta/motionhub.json``.
        default_source: its source folder under ``../shared/data``.
        spec: ``(source or None for the demo motions, *, clips=patterns or None) -> DatasetSpec``.
        check: ``(ValidationReport, BuiltDataset) -> None``: the checks of this kind after the generic ones.
        world_positions: ``(frames of one episode, skeleton) -> (T, J, 3)`` world positions of its skeleton, metres.
        view: ``(rerun recording, dataset root, frames of one episode, fps) -> [(entity path, base positions (T, 3),
            label)]`` draws what the skeleton does not (robots, through ``hub.rerun_robot``) and says where, or None.
        view_offset: where ``datasets view`` draws the skeleton relative to its world positions (metres; beside a robot).
        view_label: what ``datasets view`` calls the skeleton (its 3D label and legend).
        options: the keyword options ``spec`` takes beyond ``clips`` (``store``: the hub store, for a kind that
            needs a trained model; ``with_unpublishable``: sources whose licence forbids sharing converted copies).
    """

    name: str
    default_source: str
    spec: Callable[..., DatasetSpec]
    check: Callable[[Any, Any], None]
    world_positions: Callable[[dict, Skeleton], Any]
    view: Callable[[Any, Path, dict, int], list[tuple[str, Any, str]]] | None = None
    view_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    view_label: str = "skeleton"
    options: tuple[str, ...] = ()
