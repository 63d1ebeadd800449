"""What a dataset builder hands to the build step (``DatasetSpec``), and what a dataset kind registers (``DatasetKind``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from hub.datasets.lerobot_io import Episode
from hub.skeleton import Skeleton

__all__ = ["DatasetKind", "DatasetSpec", "EpisodeMaker", "Source", "same_maker"]

# what one unit of a build (a source clip) becomes: its episodes (a clip and its mirror, say), each with its info
EpisodeMaker = Callable[[Any], list[tuple[dict, Episode]]]


def same_maker(function: Callable[..., list[tuple[dict, Episode]]], *args: Any) -> Callable[[], EpisodeMaker]:
    """A spec's ``make_episodes`` for a builder with nothing heavy to build per worker: ``function(*args, unit)``."""
    return partial(partial, function, *args)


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
        units: the build's work, one item per source clip, in episode order.
        make_episodes: ``() -> EpisodeMaker``, called once per worker (in this process, or in each Ray actor: it is
            what travels to them, so it builds its heavy state itself, and holds no reference to the spec); the
            maker turns a unit into its episodes, each with its info (clip, source key, file, mirrored, ...).
        episode_info: one dict per episode, filled as the build writes them.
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
    units: list
    make_episodes: Callable[[], EpisodeMaker]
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
