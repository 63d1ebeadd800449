"""What a dataset builder hands to the build step: features, episodes, skeleton, sources."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from hub.datasets.lerobot_io import Episode
from hub.skeleton import Skeleton

__all__ = ["DatasetSpec", "Source"]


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
        kind: what ``validate`` checks it as (``dog-mocap``, ``human-vr-tracks``).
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
