"""A user's 2D keypoint file to 3D dog motion: read, map onto video-dog, track, lift, put on the ground.

Inputs: DeepLabCut CSV / H5 (labels or tracking, with likelihoods), BADJA JSON, T-LEAP CSV. The keypoint map is
the user's (``--keypoint-map``) or the shipped map that covers most of the file's body parts. The camera is the
user's (``cameras.user_camera``: ``--focal-px`` / ``--fov-deg``, ``--principal-point``) or the default guess.

Each lifted frame has a ``frame_confidence`` in [0, 1]: the mean over the 16 points of the confidence of the
detections the tracker used in the frames the frame's 3D rests on most (a centred window of ``CONFIDENCE_WINDOW``
frames; a bridged or missing point counts 0), so a frame lifted from few keypoints says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hub.errors import InputError, SourceFormatError
from hub.formats import read_badja, read_dlc, read_tleap_csv
from hub.formats.dlc import Keypoints2D
from hub.io import read_text
from model_zoo.lifting.cameras import UserCamera, user_camera
from model_zoo.lifting.inference import camera_to_world, in_front, lift_pixels
from model_zoo.lifting.keypoints import guess_map, load_map, to_video_dog, video_dog
from model_zoo.lifting.tracking import TrackerConfig, track

__all__ = [
    "MIN_FRAMES",
    "CONFIDENCE_WINDOW",
    "Lifted",
    "read_keypoints",
    "read_mapped",
    "lift_keypoints",
    "lift_file",
    "bone_length_cv",
    "frame_confidence",
]

MIN_FRAMES = 3
CONFIDENCE_WINDOW = 9  # frames


@dataclass(frozen=True)
class Lifted:
    names: tuple[str, ...]
    fps: float
    raw: np.ndarray  # (T, J, 2) px on video-dog, NaN = missing
    tracked: np.ndarray  # (T, J, 2) px
    joints_camera: np.ndarray  # (T, J, 3) m
    root_camera: np.ndarray  # (T, 3) m
    joints_world: np.ndarray  # (T, J, 3) m, Z up, ground z = 0
    confidence: np.ndarray  # (T, J)
    frame_confidence: np.ndarray  # (T,)
    summary: dict

    def document(self) -> dict:
        """The JSON that ``motionhub lift --out OUT.json`` writes (NaN as null)."""

        def rounded(a: np.ndarray, nd: int) -> list:
            return np.where(np.isfinite(a), np.round(a, nd), np.nan).tolist()

        doc = {
            "names": list(self.names),
            "fps": self.fps,
            "frames": len(self.raw),
            "keypoints_2d_raw": rounded(self.raw, 2),
            "keypoints_2d_tracked": rounded(self.tracked, 2),
            "joints_3d_camera": rounded(self.joints_camera, 5),
            "root_camera": rounded(self.root_camera, 5),
            "joints_3d_world": rounded(self.joints_world, 5),
            "confidence": rounded(self.confidence, 3),
            "frame_confidence": rounded(self.frame_confidence, 3),
            "frames_note": "camera frame: x right, y down, z forward (OpenCV), metres; world: Z up, X the camera's view on the ground",
            **self.summary,
        }
        return _nan_to_none(doc)


def _nan_to_none(value):
    if isinstance(value, float):
        return None if not np.isfinite(value) else value
    if isinstance(value, list):
        return [_nan_to_none(v) for v in value]
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    return value


def read_keypoints(path: Path) -> Keypoints2D:
    """Any supported 2D keypoint file, by its extension and first line."""
    path = Path(path)
    if not path.is_file():
        raise SourceFormatError("file not found", path=path)
    suffix = path.suffix.lower()
    if suffix in (".h5", ".hdf5"):
        return read_dlc(path)
    if suffix == ".json":
        return read_badja(path)
    if suffix == ".csv":
        first = read_text(path).split("\n", 1)[0]
        return read_tleap_csv(path) if first.startswith("video,frame,") else read_dlc(path)
    raise SourceFormatError(
        f"unsupported keypoint file {suffix!r}: give a DeepLabCut .csv / .h5, a BADJA .json or a T-LEAP .csv", path=path
    )


def bone_length_cv(points: np.ndarray, edges: tuple[tuple[int, int], ...]) -> np.ndarray:
    """(E,) coefficient of variation over frames of each edge's length (NaN frames ignored)."""
    i, j = np.array(edges).T
    lengths = np.linalg.norm(points[:, i] - points[:, j], axis=-1)
    return np.nanstd(lengths, axis=0) / np.nanmean(lengths, axis=0)


def frame_confidence(confidence: np.ndarray) -> np.ndarray:
    """(T,) the mean point confidence over a centred ``CONFIDENCE_WINDOW`` of (T, J) confidences (module docstring)."""
    per_frame = confidence.mean(1)
    kernel = np.ones(CONFIDENCE_WINDOW) / CONFIDENCE_WINDOW
    pad = CONFIDENCE_WINDOW // 2
    return np.convolve(np.pad(per_frame, pad, mode="edge"), kernel, mode="valid")


def lift_keypoints(
    model,
    xy: np.ndarray,
    likelihood: np.ndarray,
    image_size: tuple[float, float],
    fps: float,
    tracker: TrackerConfig,
    camera: UserCamera | None = None,
) -> Lifted:
    """Track and lift (T, 16, 2) video-dog pixels with (T, 16) likelihoods, seen by ``camera`` (default: a guess)."""
    kp = video_dog()
    if len(xy) < MIN_FRAMES:
        raise InputError(f"the clip has {len(xy)} frames; at least {MIN_FRAMES} are needed to track and lift it")
    seen = np.isfinite(xy[..., 0]) & (likelihood >= tracker.min_confidence)
    if not seen.any():
        raise InputError("every keypoint is missing or below the likelihood threshold in every frame")
    tracked = track(xy, likelihood, fps, tracker)
    camera = camera or user_camera(image_size)
    pose, root = lift_pixels(model, tracked.xy, image_size, fps, camera=camera, seen=tracked.used)
    pose, moved = in_front(pose, root)
    joints_camera = pose + root[:, None]
    world, ground = camera_to_world(joints_camera)
    confidence = np.where(tracked.used, np.nan_to_num(likelihood), 0.0)
    confidence[:, ~seen.any(0)] = 0.0
    frames = frame_confidence(confidence)
    cv = bone_length_cv(joints_camera, kp.edges)
    summary = {
        "tracking": {
            "swapped_frames": tracked.swaps,
            "bridged_points": tracked.bridged,
            "outliers": int(tracked.outliers.sum()),
            "joints_never_seen": [kp.names[j] for j in np.nonzero(~seen.any(0))[0]],
        },
        "bone_length_cv": {f"{kp.names[a]}-{kp.names[b]}": round(float(c), 4) for (a, b), c in zip(kp.edges, cv)},
        "bone_length_cv_mean": round(float(np.mean(cv)), 4),
        "ground": ground,
        "camera": camera.summary(),
        "points_moved_in_front_of_the_camera": moved,
        "frames_with_confidence_below_half": int((frames < 0.5).sum()),
    }
    return Lifted(kp.names, fps, xy, tracked.xy, joints_camera, root, world, confidence, frames, summary)


def read_mapped(
    path: Path, image_size: tuple[float, float] | None, fps: float, keypoint_map: str | Path | None = None
) -> tuple[np.ndarray, np.ndarray, dict]:
    """A user's file on video-dog: (T, 16, 2) pixels, (T, 16) likelihoods and where they came from; every check of
    ``motionhub lift``'s input happens here, before a model is loaded."""
    if image_size is None:
        raise InputError(f"{Path(path).name}: the image size is not stored in keypoint files; give --image-size W H")
    if len(image_size) != 2 or not all(np.isfinite(v) and v > 0 for v in image_size):
        raise InputError(f"--image-size must be two positive numbers W H, got {image_size}")
    if not (np.isfinite(fps) and 0 < fps <= 1000):
        raise InputError(f"--fps must be in (0, 1000], got {fps}")
    kmap = load_map(keypoint_map) if keypoint_map else None
    points = read_keypoints(path)
    kmap = kmap or guess_map(points.bodyparts, path)
    xy, likelihood = to_video_dog(points, kmap)
    if not np.isfinite(xy).any():
        raise SourceFormatError(
            f"every mapped keypoint is empty in every frame (map {kmap.name})", path=path, field="bodyparts"
        )
    if len(xy) < MIN_FRAMES:
        raise SourceFormatError(f"the clip has {len(xy)} frames; at least {MIN_FRAMES} are needed", path=path)
    return xy, likelihood, {"file": Path(path).name, "keypoint_map": kmap.name, "image_size": list(image_size)}


def lift_file(
    model,
    path: Path,
    image_size: tuple[float, float] | None,
    fps: float,
    keypoint_map: str | Path | None = None,
    tracker: TrackerConfig | None = None,
    camera: UserCamera | None = None,
) -> Lifted:
    """``motionhub lift``: read ``path``, map it onto video-dog, track and lift."""
    xy, likelihood, source = read_mapped(path, image_size, fps, keypoint_map)
    lifted = lift_keypoints(model, xy, likelihood, image_size, fps, tracker or TrackerConfig(), camera)
    lifted.summary["source"] = source
    return lifted
