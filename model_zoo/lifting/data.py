"""Lifting data from ``motionhub/dog-mocap``: the 16 video-dog points in the world, seen by virtual cameras.

Training samples are drawn on the fly: an episode (in proportion to its length), a centre frame, the receptive
field's window around it (clamped at the clip's ends, i.e. edge padding as at inference), one random camera
(``cameras.sample_cameras``, outside the held-out azimuth sectors, fields of view ``fov_range_deg``, turned by up to
``aim_offset`` of its half field of view), the window projected into pixels with Gaussian jitter (``jitter`` body
scales; the tracker's residual). With rays (``camera_input``) points are then lost the way video loses them
(``lose_points``: out of the image, a stretch of frames per point with ``missing_rate``, single frames with a quarter
of it), filled as inference fills them (``inference.fill_missing``, per window) and flagged as not seen; the rays
use the image centre as principal point (what a user who gives a focal length and no principal point gets) and,
in ``focal_unknown_rate`` of the windows, the default focal length, flagged as a guess. Targets: the supervised
frames' joints in the camera frame relative to the root, and the root's position in the camera frame.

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
from model_zoo.lifting.cameras import (
    DEFAULT_FOV_DEG,
    CameraRanges,
    Cameras,
    UserCamera,
    focal_of_fov,
    half_fov,
    normalise,
    project,
    ray_inputs,
    sample_cameras,
    to_camera,
    turned,
    user_camera,
)
from model_zoo.lifting.configuration import LiftingConfig
from model_zoo.lifting.inference import fill_missing
from model_zoo.lifting.keypoints import load_map, video_dog

__all__ = [
    "DogClip",
    "Batch",
    "View",
    "load_clips",
    "split",
    "at_rate",
    "sample_batch",
    "lose_points",
    "in_image",
    "held_out_views",
    "leaving_views",
    "SEGMENT",
    "LEAVING_SHARE",
]

SEGMENT = 300  # frames (5 s at 60 fps) per test camera
LOST_STRETCH = 30  # frames (1 s at the budget's 30 fps)
TEST_RANGES = CameraRanges()  # the test cameras: 40-75 degree lenses, 2.5-8 m away
LEAVING_SHARE = 1 / 3  # of the frames of a ``leaving_views`` view with part of the dog out of the image


@dataclass(frozen=True)
class DogClip:
    clip: str
    mirrored: bool
    task: str
    points: np.ndarray  # (T, 16, 3) world, m
    facing: np.ndarray  # (T,) yaw, rad


@dataclass(frozen=True)
class Batch:
    inputs: np.ndarray  # (B, RF + L - 1, 16, 4) rays (cameras.ray_inputs) or (..., 2) screen-normalised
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

    def user_camera(self, focal_given: bool = True) -> UserCamera:
        """The camera as a user would give it: its focal length (or none), the principal point at the image centre."""
        return user_camera(tuple(self.size), float(self.cameras.K[0, 0, 0]) if focal_given else None)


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


def in_image(pixels: np.ndarray, size: np.ndarray) -> np.ndarray:
    """(...) whether each (..., 2) pixel lies inside its image of ``size`` (..., 2) (False for NaN)."""
    with np.errstate(invalid="ignore"):
        return ((pixels >= 0) & (pixels < size)).all(-1)


def lose_points(pixels: np.ndarray, size: np.ndarray, rng: np.random.Generator, rate: float) -> np.ndarray:
    """(B, T, J) which points of (B, T, J, 2) windows a video keeps: inside the image (``size`` (B, 2)), not in a
    lost stretch (each point with chance ``rate`` per window: a stretch of up to ``LOST_STRETCH`` frames, an occluded
    leg's), not dropped alone (chance ``rate`` / 4 per point and frame)."""
    b, t, j, _ = pixels.shape
    seen = in_image(pixels, size[:, None, None, :])
    lost = rng.random((b, j)) < rate
    start = rng.integers(0, t, (b, j))
    length = rng.integers(1, LOST_STRETCH + 1, (b, j))
    frame = np.arange(t)[None, :, None]
    stretch = lost[:, None] & (frame >= start[:, None]) & (frame < (start + length)[:, None])
    return seen & ~stretch & (rng.random((b, t, j)) >= rate / 4)


def _filled(pixels: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """Each window's lost points filled as inference fills a clip's; a window with nothing seen keeps its pixels."""
    out = pixels.copy()
    for k in range(len(pixels)):
        if seen[k].any():
            out[k] = fill_missing(np.where(seen[k][..., None], pixels[k], np.nan))[0]
    return out


def _ray_batch(pixels: np.ndarray, cameras: Cameras, rng: np.random.Generator, cfg: LiftingConfig) -> np.ndarray:
    """Rays of (B, T, J, 2) windows as a user's video gives them (module docstring)."""
    seen = lose_points(pixels, cameras.size, rng, cfg.missing_rate)
    given = rng.random(len(pixels)) >= cfg.focal_unknown_rate
    focal = np.where(given, cameras.K[:, 0, 0], focal_of_fov(cameras.size[:, 0], DEFAULT_FOV_DEG))
    filled = _filled(pixels, seen)
    return ray_inputs(filled, seen, focal[:, None], cameras.size[:, None] / 2, given[:, None])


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
    ranges = CameraRanges(fov_deg=cfg.fov_range_deg)
    cameras = sample_cameras(rng, target, facing, ranges, min_distance=_reach(windows, target))
    if cfg.aim_offset > 0:
        cameras = turned(cameras, rng.uniform(-1.0, 1.0, size) * cfg.aim_offset * half_fov(cameras))
    cam, pixels = _view(windows, cameras)
    pixels = _jitter(pixels, rng, cfg.jitter)
    mid = cam[:, rf // 2 : rf // 2 + n_out]
    root = mid[:, :, video_dog().root]
    if cfg.camera_input == "rays":
        inputs = _ray_batch(pixels, cameras, rng, cfg)
    else:
        inputs = normalise(pixels, cameras.size[:, None, None, :]).astype(np.float32)
    return Batch(
        inputs,
        (mid - root[:, :, None]).astype(np.float32),
        root.astype(np.float32),
    )


def held_out_views(
    clips: list[DogClip],
    cfg: LiftingConfig,
    seed: int = 1234,
    held_out_cameras: bool = True,
    segment: int = SEGMENT,
    ranges: CameraRanges = TEST_RANGES,
) -> list[View]:
    """Held-out clips under held-out cameras (module docstring), the same for every model and run; with
    ``held_out_cameras=False`` under cameras of the training sectors (a validation set of training clips, or the
    paper's protocol on the test clips); each view ``segment`` frames of a clip at most, its cameras from ``ranges``
    (the default: 40-75 degree lenses, 2.5-8 m away)."""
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
                rng, target, facing, ranges, held_out=held_out_cameras, min_distance=_reach(seg[None], target[:1])
            )
            cam, pixels = _view(np.repeat(seg[None], n, axis=0), cameras)
            for k in range(n):
                one = Cameras(
                    cameras.K[k : k + 1], cameras.R[k : k + 1], cameras.centre[k : k + 1], cameras.size[k : k + 1]
                )
                views.append(View(c.clip, c.mirrored, pixels[k], cam[k], cameras.size[k], one))
    return views


def _leaving(view: View, share: float) -> View | None:
    """``view``'s camera turned (2 degree steps, either way) until at least ``share`` of the frames have a point
    out of the image, those points NaN; None if no turn within the field of view does it."""
    for degrees in np.arange(2.0, np.degrees(half_fov(view.cameras)[0]) * 2, 2.0):
        for sign in (1.0, -1.0):
            cameras = turned(view.cameras, np.array([sign * np.deg2rad(degrees)]))
            cam, pixels = _view(view.camera_points[None] @ view.cameras.R[0] + view.cameras.centre[0], cameras)
            inside = in_image(pixels[0], view.size)
            if (~inside).any(1).mean() >= share and inside.all(1).any():
                return View(
                    view.clip, view.mirrored, np.where(inside[..., None], pixels[0], np.nan), cam[0], view.size, cameras
                )
    return None


def leaving_views(
    clips: list[DogClip], cfg: LiftingConfig, seed: int = 4321, share: float = LEAVING_SHARE
) -> tuple[list[View], list[View]]:
    """A dog that leaves the frame: the held-out clips filmed from 3-7 m by cameras of the held-out sectors, each
    turned until part of the dog is out of the image in ``share`` of the frames (those points left empty, as
    DeepLabCut leaves undetected parts); and the same cameras unturned, the views that stay in view all along (the
    reference). Nothing here was seen in training: the clips, the camera sectors and this seed."""
    ranges = CameraRanges(distance=(3.0, 7.0))
    leaving, staying = [], []
    for view in held_out_views(clips, cfg, seed, ranges=ranges):
        if in_image(view.pixels, view.size).all():
            staying.append(view)
        turned_view = _leaving(view, share)
        if turned_view is not None:
            leaving.append(turned_view)
    return leaving, staying
