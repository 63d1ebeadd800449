"""Virtual cameras (eq. 19, ``P2d = K E P3d``): random pinhole cameras around a dog, and projection into pixels.

Frames: the world is the hub's (Z up, X forward, Y left); a camera frame is OpenCV's (x right, y down, z forward).
A camera looks at a target point (the dog's mean position over the window, 0.3 m above the ground) from a
horizontal ``distance``, a ``height`` above the ground and an ``azimuth`` around the dog measured from the dog's
facing at the window's middle frame (0 = in front of the dog looking back at it, pi/2 = on its left side), with a
small roll. Intrinsics: square pixels, a horizontal field of view, the principal point near the image centre,
image sizes of real animal videos. The camera is static for a window (a panning camera is not modelled).

Held out for testing: the azimuth sectors ``HELD_OUT_AZIMUTH`` (front-left and its mirror, front-right, oblique
views) are never sampled for training; the test cameras are drawn only from them. Because mirrored clips are in the
training set, both sides of the sector are held out together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CameraRanges", "Cameras", "HELD_OUT_AZIMUTH", "IMAGE_SIZES", "sample_cameras", "project", "normalise"]

# (width, height) of the animal videos we have (SOURCES.md): DAVIS / T-LEAP 1920x1080, BADJA extra videos 1280x720,
# the Auburn horses' ZED 2208x1242, DeepLabCut's golden mouse 1500x1350, and 854x480 (DAVIS 480p)
IMAGE_SIZES = np.array([[1920, 1080], [1280, 720], [2208, 1242], [1500, 1350], [854, 480]], dtype=np.float64)
HELD_OUT_AZIMUTH = (np.deg2rad(30.0), np.deg2rad(60.0))  # and its mirror image (-60, -30) degrees


@dataclass(frozen=True)
class CameraRanges:
    """Uniform ranges the virtual cameras are drawn from."""

    fov_deg: tuple[float, float] = (40.0, 75.0)  # horizontal field of view
    distance: tuple[float, float] = (2.5, 8.0)  # m, horizontal, to the target
    height: tuple[float, float] = (0.2, 2.0)  # m, camera above the ground
    roll_deg: float = 5.0
    principal_jitter: float = 0.03  # of the image size


@dataclass(frozen=True)
class Cameras:
    """N cameras: intrinsics (N, 3, 3), world -> camera rotation (N, 3, 3), centre (N, 3), image size (N, 2)."""

    K: np.ndarray
    R: np.ndarray
    centre: np.ndarray
    size: np.ndarray

    def __len__(self) -> int:
        return len(self.K)


def _azimuths(rng: np.random.Generator, n: int, held_out: bool) -> np.ndarray:
    lo, hi = HELD_OUT_AZIMUTH
    width = hi - lo
    if held_out:
        a = rng.uniform(lo, hi, n)
        return np.where(rng.random(n) < 0.5, a, -a)
    # the circle without the two sectors, drawn uniformly
    a = rng.uniform(0.0, 2 * np.pi - 2 * width, n)
    a = np.where(a >= lo, a + width, a)  # skip (lo, hi)
    return np.where(a >= 2 * np.pi - hi, a + width, a)  # skip (2 pi - hi, 2 pi - lo)


def look_at(centre: np.ndarray, target: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """(N, 3, 3) world -> camera rotations (rows: camera x right, y down, z forward) with Z up in the image."""
    z = target - centre
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    x = np.cross(z, np.array([0.0, 0.0, 1.0]))
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    c, s = np.cos(roll)[:, None], np.sin(roll)[:, None]
    x, y = c * x + s * y, -s * x + c * y
    return np.stack([x, y, z], axis=1)


def sample_cameras(
    rng: np.random.Generator,
    target: np.ndarray,
    facing: np.ndarray,
    ranges: CameraRanges = CameraRanges(),
    *,
    held_out: bool = False,
    min_distance: np.ndarray | float = 0.0,
) -> Cameras:
    """One camera per (N, 3) target and (N,) facing yaw (rad) of the dog, at least ``min_distance`` (N,) away (so a
    dog that travels during the window stays in front of the camera)."""
    n = len(target)
    size = IMAGE_SIZES[rng.integers(len(IMAGE_SIZES), size=n)]
    fov = np.deg2rad(rng.uniform(*ranges.fov_deg, n))
    f = size[:, 0] / (2 * np.tan(fov / 2))
    principal = size / 2 * (1 + rng.uniform(-ranges.principal_jitter, ranges.principal_jitter, (n, 2)))
    K = np.zeros((n, 3, 3))
    K[:, 0, 0] = K[:, 1, 1] = f
    K[:, :2, 2] = principal
    K[:, 2, 2] = 1.0
    azimuth = facing + _azimuths(rng, n, held_out)
    distance = np.maximum(rng.uniform(*ranges.distance, n), min_distance)
    centre = target + distance[:, None] * np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros(n)], axis=1)
    centre[:, 2] = rng.uniform(*ranges.height, n)
    R = look_at(centre, target, np.deg2rad(rng.uniform(-ranges.roll_deg, ranges.roll_deg, n)))
    return Cameras(K, R, centre, size)


def to_camera(points: np.ndarray, cameras: Cameras) -> np.ndarray:
    """World points (N, ..., 3) into each camera's frame (N, ..., 3), metres."""
    shape = points.shape
    flat = points.reshape(len(points), -1, 3) - cameras.centre[:, None, :]
    return np.matmul(flat, cameras.R.transpose(0, 2, 1)).reshape(shape)


def project(points_camera: np.ndarray, cameras: Cameras) -> np.ndarray:
    """Camera-frame points (N, ..., 3) to pixels (N, ..., 2) (eq. 19); points behind the camera give NaN."""
    shape = points_camera.shape
    flat = points_camera.reshape(len(points_camera), -1, 3)
    z = flat[..., 2:3]
    focal = np.stack([cameras.K[:, 0, 0], cameras.K[:, 1, 1]], axis=-1)[:, None, :]  # square pixels, no skew
    uv = flat[..., :2] / np.where(z > 1e-3, z, np.nan) * focal + cameras.K[:, None, :2, 2]
    return uv.reshape(*shape[:-1], 2)


def normalise(pixels: np.ndarray, size: np.ndarray) -> np.ndarray:
    """VideoPose3D's screen normalisation: x to [-1, 1] over the width, y scaled alike (aspect kept).

    ``size`` is (..., 2) width, height broadcastable to the pixels' leading axes."""
    w = size[..., 0:1]
    h = size[..., 1:2]
    return pixels / w * 2 - np.concatenate([np.ones_like(w), h / w], axis=-1)
