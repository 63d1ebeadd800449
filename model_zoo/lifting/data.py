"""Lifting data from ``motionhub/dog-mocap``: the 16 video-dog points in the world, seen by virtual cameras.

Training samples are drawn on the fly: an episode (in proportion to its length), a centre frame, the receptive
field's window around it (clamped at the clip's ends, i.e. edge padding as at inference), one random camera
(``cameras.sample_cameras``, outside the held-out azimuth sectors), the window projected into pixels with Gaussian
jitter (``jitter`` body scales; the tracker's residual), screen-normalised. Targets: the centre frame's joints in
the camera frame relative to the root, and the root's position in the camera frame.

Test views: each held-out clip (and its mirror) cut into ``SEGMENT``-frame pieces, each seen by ``test_cameras``
static cameras from the held-out sectors with a fixed seed; nothing of these clips or camera poses is used in
training or normalisation (the inputs are screen-normalised, there are no fitted statistics).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hub.constants import MOTIONHUB_META_FILE, SKELETON_FILE
from hub.datasets.dog_mocap import FPS as MOCAP_FPS
from hub.datasets.dog_mocap import world_positions
from hub.datasets.frames import read_frames
from hub.errors import BuildError, ConfigError
from hub.skeleton import Skeleton
from model_zoo.lifting.cameras import Cameras, normalise, project, sample_cameras, to_camera
from model_zoo.lifting.configuration import LiftingConfig
from model_zoo.lifting.keypoints import load_map, video_dog

__all__ = ["DogClip", "Batch", "View", "load_clips", "split", "at_rate", "sample_batch", "held_out_views", "SEGMENT"]

SEGMENT = 300  # frames (5 s at 60 fps) per test camera


@dataclass(frozen=True)
class DogClip:
    clip: str
    mirrored: bool
    task: str
    points: np.ndarray  # (T, 16, 3) world, m
    facing: np.ndarray  # (T,) yaw, rad


@dataclass(frozen=True)
class Batch:
    inputs: np.ndarray  # (B, RF + L - 1, 16, 2) screen-normalised
    pose: np.ndarray  # (B, L, 16, 3) root-relative, camera frame, m
    root: np.ndarray  # (B, L, 3) camera frame, m


@dataclass(frozen=True)
class View:
    """A test segment seen by one camera: pixels (T, 16, 2), camera-frame joints (T, 16, 3), image size."""

    clip: str
    mirrored: bool
    pixels: np.ndarray
    camera_points: np.ndarray
    size: np.ndarray
    cameras: Cameras


def mann_to_video_dog(skeleton: Skeleton) -> np.ndarray:
    """Indices of the 16 video-dog points among the dog skeleton's 27."""
    table = load_map("mann_dog").sources
    return np.array([skeleton.names.index(table[n][0]) for n in video_dog().names])


def load_clips(root: Path) -> list[DogClip]:
    """Every episode of a dog-mocap build as world video-dog points."""
    skeleton = Skeleton.from_json(root / SKELETON_FILE)
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    if meta.get("kind") != "dog-mocap":
        raise BuildError(f"{root} is not a dog-mocap dataset (meta kind {meta.get('kind')!r})")
    frames = read_frames(root)
    cols = mann_to_video_dog(skeleton)
    clips = []
    for e in meta["episodes"]:
        rows = np.nonzero(frames["episode_index"] == e["episode_index"])[0]
        rows = rows[np.argsort(frames["frame_index"][rows])]
        ep = {k: v[rows] for k, v in frames.items()}
        world = world_positions(ep, skeleton)[:, cols]
        clips.append(
            DogClip(
                e["clip"],
                bool(e["mirrored"]),
                e["task"],
                world,
                ep["observation.root_trajectory"][:, 2].astype(np.float64),
            )
        )
    return clips


def split(clips: list[DogClip], cfg: LiftingConfig) -> tuple[list[DogClip], list[DogClip]]:
    """(train, test): the test clips with their mirrors held out."""
    held = set(cfg.test_clips)
    return [c for c in clips if c.clip not in held], [c for c in clips if c.clip in held]


def at_rate(clips: list[DogClip], fps: int) -> list[DogClip]:
    """The clips at the model's rate ``fps``: every (60 / fps)-th frame of the 60 fps mocap (a divisor of 60)."""
    if MOCAP_FPS % fps:
        raise ConfigError(f"fps must divide the dog mocap's {MOCAP_FPS} fps, got {fps}")
    k = MOCAP_FPS // fps
    return [replace(c, points=c.points[::k], facing=c.facing[::k]) for c in clips]


def _view(points: np.ndarray, cameras: Cameras) -> tuple[np.ndarray, np.ndarray]:
    cam = to_camera(points, cameras)
    return cam, project(cam, cameras)


def _reach(windows: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N,) the farthest any point of each (N, T, J, 3) window gets from its target on the ground, plus 1.5 m."""
    return np.linalg.norm((windows - target[:, None, None])[..., :2], axis=-1).max(axis=(1, 2)) + 1.5


def _jitter(pixels: np.ndarray, rng: np.random.Generator, amount: float) -> np.ndarray:
    """Gaussian noise of ``amount`` times each sample's body scale (its bounding-box diagonal at the centre)."""
    centre = pixels[:, pixels.shape[1] // 2]
    scale = np.linalg.norm(centre.max(1) - centre.min(1), axis=-1)
    return pixels + rng.normal(0.0, 1.0, pixels.shape) * (amount * scale)[:, None, None, None]


def sample_batch(clips: list[DogClip], rng: np.random.Generator, cfg: LiftingConfig, size: int) -> Batch:
    """``size`` windows of ``receptive_field + outputs - 1`` frames, each seen by one training camera; targets for
    their ``outputs`` middle frames (the frames a dense pass over the window gives)."""
    rf, n_out = cfg.receptive_field, cfg.outputs
    lengths = np.array([len(c.points) for c in clips], dtype=np.float64)
    which = rng.choice(len(clips), size=size, p=lengths / lengths.sum())
    first = (rng.random(size) * lengths[which]).astype(int) - n_out // 2  # first supervised frame
    offsets = np.arange(rf + n_out - 1) - rf // 2
    windows = np.stack(
        [clips[k].points[np.clip(c + offsets, 0, len(clips[k].points) - 1)] for k, c in zip(which, first)]
    )
    facing = np.array(
        [clips[k].facing[np.clip(c + n_out // 2, 0, len(clips[k].facing) - 1)] for k, c in zip(which, first)]
    )
    target = windows[:, :, video_dog().root].mean(1)
    target[:, 2] = 0.3
    cameras = sample_cameras(rng, target, facing, min_distance=_reach(windows, target))
    cam, pixels = _view(windows, cameras)
    pixels = _jitter(pixels, rng, cfg.jitter)
    mid = cam[:, rf // 2 : rf // 2 + n_out]
    root = mid[:, :, video_dog().root]
    return Batch(
        normalise(pixels, cameras.size[:, None, None, :]).astype(np.float32),
        (mid - root[:, :, None]).astype(np.float32),
        root.astype(np.float32),
    )


def held_out_views(
    clips: list[DogClip], cfg: LiftingConfig, seed: int = 1234, held_out_cameras: bool = True, segment: int = SEGMENT
) -> list[View]:
    """Held-out clips under held-out cameras (module docstring), the same for every model and run; with
    ``held_out_cameras=False`` under cameras of the training sectors (a validation set of training clips); each view
    ``segment`` frames of a clip at most."""
    rng = np.random.default_rng(seed)
    views = []
    for c in clips:
        for start in range(0, len(c.points), segment):
            seg = c.points[start : start + segment]
            if len(seg) < 30:
                continue
            n = cfg.test_cameras
            target = np.repeat(seg[:, video_dog().root].mean(0, keepdims=True), n, axis=0)
            target[:, 2] = 0.3
            facing = np.full(n, c.facing[start + len(seg) // 2])
            cameras = sample_cameras(
                rng, target, facing, held_out=held_out_cameras, min_distance=_reach(seg[None], target[:1])
            )
            cam, pixels = _view(np.repeat(seg[None], n, axis=0), cameras)
            for k in range(n):
                one = Cameras(
                    cameras.K[k : k + 1], cameras.R[k : k + 1], cameras.centre[k : k + 1], cameras.size[k : k + 1]
                )
                views.append(View(c.clip, c.mirrored, pixels[k], cam[k], cameras.size[k], one))
    return views
