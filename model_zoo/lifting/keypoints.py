"""The video keypoint set (``keypoints/video_dog.json``) and the maps of other keypoint sets onto it.

``video-dog`` has the 16 points that dog video annotations actually carry and the MANN dog skeleton can give: per leg
the elbow / stifle, the carpus / hock and the paw, then tail base, withers, head and nose (the file says why). Shoulders
and hips are left out: neither BADJA (3 points a leg) nor StanfordExtra labels them. Eyes are never labelled in the
StanfordExtra sample and ears are not in the MANN skeleton, so the head point is the midpoint of the ear bases in the
annotations and the skull joint in the mocap.

A map (``keypoints/<name>.json`` or a user's file) is ``{"map": {"<video-dog name>": "<source name>" or
[names averaged]}}``; targets it leaves out are missing (NaN) in every frame. Shipped: ``mann_dog`` (the dog mocap's
27 points), ``badja`` (37 slots), ``stanford_extra`` (24), ``horse_auburn`` (16 DeepLabCut body parts) and
``cow_tleap`` (17); the last two also give their own skeleton edges for tracking and limb-length statistics.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError, UnknownNameError
from hub.formats.dlc import Keypoints2D
from hub.skeleton import Skeleton

__all__ = ["KeypointSet", "KeypointMap", "video_dog", "shipped_maps", "load_map", "guess_map", "to_video_dog"]

DATA = Path(__file__).parent / "keypoints"


@dataclass(frozen=True)
class KeypointSet:
    """Named keypoints with a skeleton graph: ``edges`` as index pairs, the ``root``, left/right ``mirror_pairs``."""

    name: str
    names: tuple[str, ...]
    edges: tuple[tuple[int, int], ...]
    root: int
    mirror_pairs: tuple[tuple[int, int], ...] = ()
    paws: tuple[int, ...] = ()

    @property
    def num_joints(self) -> int:
        return len(self.names)

    def adjacency(self) -> np.ndarray:
        """(J, J) symmetric 0/1 adjacency of the skeleton graph (no self loops)."""
        a = np.zeros((self.num_joints, self.num_joints))
        for i, j in self.edges:
            a[i, j] = a[j, i] = 1.0
        return a

    def mirror_permutation(self) -> np.ndarray:
        """Index permutation that swaps left and right."""
        perm = np.arange(self.num_joints)
        for i, j in self.mirror_pairs:
            perm[i], perm[j] = j, i
        return perm

    def tree(self) -> tuple[Skeleton, np.ndarray]:
        """The graph as a hub ``Skeleton`` rooted at ``root`` (parents before children; zero offsets, for drawing)
        and the order of its joints in this set's indices (``points[:, order]`` matches it)."""
        order, parents = [self.root], [-1]
        adjacency = self.adjacency()
        for joint in order:
            for child in np.nonzero(adjacency[joint])[0]:
                if child not in order:
                    order.append(int(child))
                    parents.append(order.index(joint))
        skeleton = Skeleton(tuple(self.names[k] for k in order), tuple(parents), np.zeros((len(order), 3)))
        return skeleton, np.array(order)


@cache
def video_dog() -> KeypointSet:
    doc = json.loads((DATA / "video_dog.json").read_text())
    index = {n: k for k, n in enumerate(doc["names"])}
    return KeypointSet(
        name=doc["name"],
        names=tuple(doc["names"]),
        edges=tuple((index[a], index[b]) for a, b in doc["edges"]),
        root=index[doc["root"]],
        mirror_pairs=tuple((index[a], index[b]) for a, b in doc["mirror_pairs"]),
        paws=tuple(index[p] for p in doc["paws"]),
    )


@dataclass(frozen=True)
class KeypointMap:
    """How to compute each video-dog point from a source's named points (a list is averaged)."""

    name: str
    sources: dict[str, tuple[str, ...]]  # video-dog name -> source names
    source_edges: tuple[tuple[str, str], ...] = ()

    def source_names(self) -> set[str]:
        return {s for names in self.sources.values() for s in names}


def shipped_maps() -> list[str]:
    return sorted(p.stem for p in DATA.glob("*.json") if p.stem != "video_dog")


def _parse_map(doc: object, name: str, path: Path | None) -> KeypointMap:
    target = video_dog().names
    table = doc.get("map") if isinstance(doc, dict) else None
    if not isinstance(table, dict) or not table:
        raise SourceFormatError(
            'a keypoint map is a JSON object {"map": {"<video-dog name>": "<your name>"}}', path=path, field="map"
        )
    sources = {}
    for key, value in table.items():
        if key not in target:
            raise SourceFormatError(
                f"{key!r} is not a video-dog keypoint; they are: {', '.join(target)}", path=path, field=f"map.{key}"
            )
        names = (value,) if isinstance(value, str) else tuple(value) if isinstance(value, list) else ()
        if not names or not all(isinstance(v, str) and v for v in names):
            raise SourceFormatError(
                "each value must be a body-part name or a list of names", path=path, field=f"map.{key}"
            )
        sources[key] = names
    edges = tuple(tuple(e) for e in doc.get("edges", []))
    return KeypointMap(name, sources, edges)


def load_map(name_or_path: str | Path) -> KeypointMap:
    """A shipped map by name (``badja``, ``stanford_extra``, ...) or a user's JSON map file."""
    path = Path(name_or_path)
    if path.suffix.lower() == ".json" or path.exists():
        if not path.is_file():
            raise SourceFormatError("keypoint map file not found", path=path, field="--keypoint-map")
        try:
            doc = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise SourceFormatError(
                f"not JSON: {exc.msg}", path=path, line=exc.lineno, field="--keypoint-map"
            ) from None
        return _parse_map(doc, path.stem, path)
    if str(name_or_path) not in shipped_maps():
        raise UnknownNameError(
            f"unknown keypoint map {str(name_or_path)!r}: give a JSON file or one of {', '.join(shipped_maps())}"
        )
    return _parse_map(json.loads((DATA / f"{name_or_path}.json").read_text()), str(name_or_path), None)


def guess_map(bodyparts: tuple[str, ...], path: str | Path | None = None) -> KeypointMap:
    """The identity map when the file already uses video-dog names, else the shipped map that covers most points."""
    if set(video_dog().names) <= set(bodyparts):
        return KeypointMap("video_dog", {n: (n,) for n in video_dog().names})
    best = max((load_map(n) for n in shipped_maps()), key=lambda m: len(m.source_names() & set(bodyparts)))
    if not best.source_names() & set(bodyparts):
        raise SourceFormatError(
            f"none of the body parts ({', '.join(bodyparts[:8])}{'...' if len(bodyparts) > 8 else ''}) is a known "
            f'keypoint; give --keypoint-map (a JSON {{"map": {{"<video-dog name>": "<your name>"}}}} or one of '
            f"{', '.join(shipped_maps())})",
            path=path,
            field="bodyparts",
        )
    return best


def to_video_dog(points: Keypoints2D, keypoint_map: KeypointMap) -> tuple[np.ndarray, np.ndarray]:
    """(T, 16, 2) pixels and (T, 16) likelihoods of a source's keypoints on the video-dog set.

    A point computed from several source points is their mean, missing if any is; its likelihood is their minimum.
    Human labels (no likelihood) count as 1 where labelled.
    """
    index = {n: k for k, n in enumerate(points.bodyparts)}
    missing = sorted(keypoint_map.source_names() - set(index))
    used = [t for t, names in keypoint_map.sources.items() if all(n in index for n in names)]
    if not used:
        raise SourceFormatError(
            f"none of the map's body parts is in the file (missing: {', '.join(missing[:8])})",
            path=points.source_path or None,
            field="bodyparts",
        )
    lik_src = points.likelihood if points.likelihood is not None else np.isfinite(points.xy[..., 0]).astype(float)
    T = points.num_frames
    xy = np.full((T, video_dog().num_joints, 2), np.nan)
    lik = np.zeros((T, video_dog().num_joints))
    for target in used:
        cols = [index[n] for n in keypoint_map.sources[target]]
        k = video_dog().names.index(target)
        xy[:, k] = points.xy[:, cols].mean(axis=1)
        lik[:, k] = np.where(np.isfinite(xy[:, k, 0]), lik_src[:, cols].min(axis=1), 0.0)
    return xy, lik
