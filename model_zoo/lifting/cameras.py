"""Virtual cameras (eq. 19, ``P2d = K E P3d``): random pinhole cameras around a dog, and projection into pixels.

Frames: the world is the hub's (Z up, X forward, Y left); a camera frame is OpenCV's (x right, y down, z forward).
A camera looks at a target point (the dog's mean position over the window, 0.3 m above the ground) from a
horizontal ``distance``, a ``height`` above the ground and an ``azimuth`` around the dog measured from the dog's
facing at the window's middle frame (0 = in front of the dog looking back at it, pi/2 = on its left side), with a
small roll. Intrinsics: square pixels, a horizontal field of view, the principal point near the image centre,
image sizes of real animal videos. The camera is static for a window (a panning camera is not modelled).

What the network reads of a camera (``ray_inputs``): the normalised camera ray ``K^-1 [u, v, 1]`` of each point,
with the intrinsics the user gives (``--focal-px`` / ``--fov-deg``, the principal point default the image centre) or,
when none is given, a focal length of ``DEFAULT_FOV_DEG`` and a flag saying that it is a guess (``user_camera``).
In rays the off-axis geometry is explicit (a dog at the image's edge is seen from the side of its ray, not from the
front) and the 2D body size is the body's size over its depth, so the same checkpoint reads a 35 degree and a 100
degree lens alike.

Held out for testing: the azimuth sectors ``HELD_OUT_AZIMUTH`` (front-left and its mirror, front-right, oblique
views) are never sampled for training; the test cameras are drawn only from them. Because mirrored clips are in the
training set, both sides of the sector are held out together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "CameraRanges",
    "Cameras",
    "UserCamera",
    "DEFAULT_FOV_DEG",
    "HELD_OUT_AZIMUTH",
    "IMAGE_SIZES",
    "sample_cameras",
    "turned",
    "project",
    "normalise",
    "focal_of_fov",
    "user_camera",
    "ray_inputs",
    "off_axis_deg",
]

# (width, height) of the animal videos we have (SOURCES.md): DAVIS / T-LEAP 1920x1080, BADJA extra videos 1280x720,
# the Auburn horses' ZED 2208x1242, DeepLabCut's golden mouse 1500x1350, and 854x480 (DAVIS 480p)
IMAGE_SIZES = np.array([[1920, 1080], [1280, 720], [2208, 1242], [1500, 1350], [854, 480]], dtype=np.float64)
HELD_OUT_AZIMUTH = (np.deg2rad(30.0), np.deg2rad(60.0))  # and its mirror image (-60, -30) degrees
# the horizontal field of view assumed when the user gives no intrinsics: the middle of what phones and camcorders
# film with (about 50-75 degrees in landscape); what the guess costs is in model_zoo/lifting/README.md
DEFAULT_FOV_DEG = 60.0
FOV_LIMITS = (1.0, 175.0)  # degrees: what a lens the user gives may span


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


def turned(cameras: Cameras, yaw: np.ndarray) -> Cameras:
    """The cameras turned about the world's vertical by ``yaw`` (N,) rad where they stand (positive: to the left), so
    the dog they were aimed at is seen that far off the image's centre."""
    c, s = np.cos(yaw), np.sin(yaw)
    rz = np.zeros((len(yaw), 3, 3))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s, s, c, 1.0
    return Cameras(cameras.K, cameras.R @ rz.transpose(0, 2, 1), cameras.centre, cameras.size)


def half_fov(cameras: Cameras) -> np.ndarray:
    """(N,) half the horizontal field of view, rad."""
    return np.arctan(cameras.size[:, 0] / 2 / cameras.K[:, 0, 0])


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


def focal_of_fov(width: float | np.ndarray, fov_deg: float | np.ndarray) -> np.ndarray:
    """The focal length (px) of a horizontal field of view over an image ``width`` px wide."""
    return np.asarray(width) / (2 * np.tan(np.deg2rad(fov_deg) / 2))


@dataclass(frozen=True)
class UserCamera:
    """A video's camera as the user knows it: the image size, a focal length (px, square pixels), the principal
    point (px), and whether the focal length was given (False: ``DEFAULT_FOV_DEG``'s)."""

    size: tuple[float, float]
    focal: float
    principal: tuple[float, float]
    focal_given: bool

    def summary(self) -> dict:
        fov = float(np.degrees(2 * np.arctan(self.size[0] / 2 / self.focal)))
        return {
            "focal_px": round(self.focal, 2),
            "horizontal_fov_deg": round(fov, 2),
            "principal_point_px": [round(v, 2) for v in self.principal],
            "focal_given": self.focal_given,
        }


def _positive(value: float | None, name: str, upper: float) -> float | None:
    from hub.errors import InputError

    if value is None:
        return None
    if not (isinstance(value, (int, float)) and np.isfinite(value) and 0 < value < upper):
        raise InputError(f"{name} must be a finite number in (0, {upper:g}), got {value}")
    return float(value)


def user_camera(
    size: tuple[float, float],
    focal_px: float | None = None,
    fov_deg: float | None = None,
    principal: tuple[float, float] | None = None,
) -> UserCamera:
    """The camera from what the user gives: ``focal_px`` or ``fov_deg`` (horizontal, not both; neither: the
    default's guess) and the ``principal`` point (default: the image centre).

    Raises:
        InputError: a non-positive or non-finite value, both a focal length and a field of view, a lens outside
            ``FOV_LIMITS``, a principal point that is not two numbers inside the image; the message names the option.
    """
    from hub.errors import InputError

    focal_px = _positive(focal_px, "--focal-px (focal_px)", 1e6)
    fov_deg = _positive(fov_deg, "--fov-deg (fov_deg)", 180.0)
    if focal_px is not None and fov_deg is not None:
        raise InputError("give --focal-px (focal_px) or --fov-deg (fov_deg), not both")
    if len(size) != 2 or not all(np.isfinite(v) and v > 0 for v in size):
        raise InputError(f"--image-size must be two positive numbers W H, got {tuple(size)}")
    w, h = float(size[0]), float(size[1])
    if principal is None:
        principal = (w / 2, h / 2)
    elif len(principal) != 2 or not all(np.isfinite(v) and 0 <= v <= lim for v, lim in zip(principal, (w, h))):
        raise InputError(
            f"--principal-point (principal_point) must be two numbers CX CY inside the image, got {principal}"
        )
    given = focal_px is not None or fov_deg is not None
    focal = focal_px if focal_px is not None else float(focal_of_fov(w, fov_deg if fov_deg else DEFAULT_FOV_DEG))
    fov = float(np.degrees(2 * np.arctan(w / 2 / focal)))
    if not FOV_LIMITS[0] <= fov <= FOV_LIMITS[1]:
        name = "--focal-px (focal_px)" if focal_px is not None else "--fov-deg (fov_deg)"
        raise InputError(
            f"{name} gives a horizontal field of view of {fov:.3g} degrees over the {w:g} px wide image; a lens "
            f"between {FOV_LIMITS[0]:g} and {FOV_LIMITS[1]:g} degrees is needed"
        )
    return UserCamera((w, h), focal, (float(principal[0]), float(principal[1])), given)


def ray_inputs(
    pixels: np.ndarray, visible: np.ndarray, focal: np.ndarray, principal: np.ndarray, focal_given: np.ndarray
) -> np.ndarray:
    """The network's input (..., J, 4): each point's ray ``K^-1 [u, v, 1]`` (x, y), whether it was seen, whether the
    focal length was given. ``pixels`` (..., J, 2) without NaN; ``focal``, ``focal_given`` (...) and ``principal``
    (..., 2) broadcast over its leading axes."""
    focal, given = np.asarray(focal, dtype=np.float64), np.asarray(focal_given, dtype=np.float64)
    rays = (pixels - np.asarray(principal)[..., None, :]) / focal[..., None, None]
    flags = np.broadcast_to(given[..., None], visible.shape)
    return np.concatenate([rays, visible[..., None], flags[..., None]], axis=-1).astype(np.float32)


def off_axis_deg(points_camera: np.ndarray) -> np.ndarray:
    """The angle (deg) between the optical axis and each camera-frame point's direction."""
    return np.degrees(np.arccos(points_camera[..., 2] / np.linalg.norm(points_camera, axis=-1)))
