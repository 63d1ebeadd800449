"""Lifting a clip: 2D pixels -> 3D joints in the camera frame, and into the hub's Z-up world by the ground contacts.

``lift_pixels``: missing points are interpolated in time (a joint never seen takes its nearest seen neighbour in the
skeleton graph, confidence 0) and, for a camera-aware lifter, flagged as not seen; the clip is resampled to the
model's rate by linear interpolation, padded at both ends by repeating its first and last frames (so a clip shorter
than the receptive field is lifted, not refused), turned into camera rays with the user's camera (``UserCamera``;
none given: the default field of view, flagged) or screen-normalised for a checkpoint from before the rays, run
through the dilated model in one pass, and resampled back to the input's frames. No point is answered behind the
camera: a joint the network puts nearer than ``MIN_DEPTH`` is put at that depth in the direction it has from the
camera (x / |z|, y / |z|: one behind the camera mirrored to the front), and counted (``in_front``).
With the config's ``test_flip`` (VideoPose3D's test-time augmentation) the clip mirrored left to right (x negated
on the normalised screen, left and right joints swapped) goes through in the same pass, and its prediction,
mirrored back, is averaged with the plain one (measured on the budget STGNet, every 12th training clip under
held-out cameras: 64.7 mm plain, 56.8 averaged; the validation split in ``model_zoo/lifting/README.md``).

``camera_to_world``: the camera's pitch and roll are not known for a user's video, so they are estimated from the
paws: the ground is the plane through the paws' lowest positions (per paw, the frames in its lowest
``CONTACT_QUANTILE`` of heights along the current up estimate, refitted twice by least squares), Z is its normal,
X the camera's viewing direction on the ground, and the ground is at z = 0.
"""

from __future__ import annotations

import numpy as np
import torch

from hub.datasets.dog_mocap import FPS as MOCAP_FPS
from hub.errors import InputError
from model_zoo.lifting.cameras import UserCamera, normalise, ray_inputs, user_camera
from model_zoo.lifting.configuration import LiftingConfig
from model_zoo.lifting.keypoints import video_dog
from model_zoo.lifting.modeling import Lifter

__all__ = ["fill_missing", "lift_pixels", "lift_views", "in_front", "camera_to_world", "CONTACT_QUANTILE", "MIN_DEPTH"]

CONTACT_QUANTILE = 0.2
MIN_DEPTH = 0.1  # m


def _resample(values: np.ndarray, t_from: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    flat = values.reshape(len(values), -1)
    out = np.stack([np.interp(t_to, t_from, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape(len(t_to), *values.shape[1:])


def fill_missing(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, J, 2) with NaNs -> filled copy and (J,) whether each joint was seen at all."""
    xy = xy.copy()
    T, J, _ = xy.shape
    seen = np.isfinite(xy[..., 0])
    t = np.arange(T)
    for j in np.nonzero(seen.any(0))[0]:
        ok = seen[:, j]
        for a in range(2):
            xy[:, j, a] = np.interp(t, t[ok], xy[ok, j, a])
    present = seen.any(0)
    if not present.any():
        raise InputError("no keypoint is seen in any frame")
    adjacency = video_dog().adjacency() if J == video_dog().num_joints else np.zeros((J, J))
    filled = present.copy()
    while not filled.all():  # breadth-first from the seen joints along the skeleton
        grow = [j for j in np.nonzero(~filled)[0] if (adjacency[j] * filled).any()]
        if not grow:
            grow = list(np.nonzero(~filled)[0])
            xy[:, grow] = np.nanmean(xy[:, filled], axis=1, keepdims=True)
            break
        for j in grow:
            xy[:, j] = xy[:, np.nonzero(adjacency[j] * filled)[0][0]]
        filled[grow] = True
    return xy, present


def _mirrored(x: torch.Tensor, perm: np.ndarray) -> torch.Tensor:
    """(..., J, D) points mirrored left to right: x negated, left and right joints swapped."""
    x = x[..., perm, :].clone()
    x[..., 0] = -x[..., 0]
    return x


@torch.no_grad()
def _predict(model: Lifter, x: torch.Tensor, flip: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """The dilated pass over one (T, J, 2) normalised clip, averaged with its mirror's when ``flip``."""
    if not flip:
        pose, root = model(x[None], dense=True)
        return pose[0], root[0]
    perm = video_dog().mirror_permutation()
    pose, root = model(torch.stack([x, _mirrored(x, perm)]), dense=True)
    return (pose[0] + _mirrored(pose[1], perm)) / 2, (root[0] + root[1] * torch.tensor([-1.0, 1.0, 1.0])) / 2


def _network_input(model: Lifter, pixels: np.ndarray, seen: np.ndarray, camera: UserCamera) -> np.ndarray:
    """(T, J, 4) rays for a camera-aware lifter, (T, J, 2) screen coordinates for one from before."""
    if model.rays:
        return ray_inputs(pixels, seen, np.float64(camera.focal), np.array(camera.principal), camera.focal_given)
    return normalise(pixels, np.asarray(camera.size, dtype=np.float64)[None, None, :]).astype(np.float32)


def in_front(pose: np.ndarray, root: np.ndarray) -> tuple[np.ndarray, int]:
    """Root-relative ``pose`` (T, J, 3) with every joint at least ``MIN_DEPTH`` in front of the camera (a nearer one
    put at that depth in its direction from the camera, module docstring), and how many were moved."""
    joints = pose + root[:, None]
    near = joints[..., 2] < MIN_DEPTH
    if near.any():
        z = joints[..., 2:3]
        ray = joints[..., :2] / np.where(np.abs(z) > 1e-6, np.abs(z), 1e-6)  # the direction the pixel sees
        joints = np.where(near[..., None], np.concatenate([ray * MIN_DEPTH, np.full_like(z, MIN_DEPTH)], -1), joints)
    return joints - root[:, None], int(near.sum())


def lift_pixels(
    model: Lifter,
    xy: np.ndarray,
    size: tuple[float, float],
    fps: float,
    flip: bool | None = None,
    camera: UserCamera | None = None,
    seen: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(T, 16, 2) pixels of a clip at ``fps`` -> root-relative joints (T, 16, 3) and root (T, 3), camera frame, m;
    ``flip`` (default: the config's ``test_flip``) averages with the mirrored clip; ``camera`` (default: the image
    centre and the default field of view); ``seen`` (T, 16): the points detected (default: those not NaN)."""
    xy = np.asarray(xy, dtype=np.float64)
    seen = np.isfinite(xy[..., 0]) if seen is None else seen & np.isfinite(xy[..., 0])
    xy, _ = fill_missing(xy)
    camera = camera or user_camera(size)
    T = len(xy)
    rate = model.config["fps"]
    t_in = np.arange(T) / fps
    t_model = np.arange(int(np.floor(t_in[-1] * rate + 1e-9)) + 1) / rate
    if abs(fps - rate) > 1e-9:  # a point counts as seen at a model frame if it is seen at the nearer input frame
        pixels, seen = _resample(xy, t_in, t_model), seen[np.rint(t_model * fps).astype(int).clip(0, T - 1)]
    else:
        pixels = xy
    pad = model.receptive_field // 2
    x = _network_input(model, pixels, seen.astype(np.float64), camera)
    x = np.concatenate([np.repeat(x[:1], pad, 0), x, np.repeat(x[-1:], pad, 0)])
    flip = model.config.get("test_flip", LiftingConfig.test_flip) if flip is None else flip
    pose, root = _predict(model, torch.from_numpy(x), flip)
    pose, root = pose.double().numpy(), root.double().numpy()
    if len(t_model) != T or abs(fps - rate) > 1e-9:
        pose, root = _resample(pose, t_model, t_in), _resample(root, t_model, t_in)
    return pose, root


def lift_views(
    model: Lifter, views: list, flip: bool | None = None, focal_given: bool = True
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(root-relative joints (T, 16, 3), root (T, 3)) for test views (``data.View``, at the dog mocap's rate), with
    their focal length given or not (a checkpoint from before the rays reads neither)."""
    return [lift_pixels(model, v.pixels, tuple(v.size), MOCAP_FPS, flip, v.user_camera(focal_given)) for v in views]


def _plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane n . p = d through (N, 3) points."""
    centre = points.mean(0)
    _, _, vt = np.linalg.svd(points - centre)
    n = vt[-1]
    return n, float(n @ centre)


def camera_to_world(joints_camera: np.ndarray) -> tuple[np.ndarray, dict]:
    """(T, 16, 3) camera-frame joints -> Z-up world joints, ground z = 0 (module docstring), and the fit's figures."""
    paws = joints_camera[:, list(video_dog().paws)]  # (T, 4, 3)
    up = np.array([0.0, -1.0, 0.0])  # the camera's y points down
    for _ in range(3):
        heights = paws @ up
        contacts = np.concatenate(
            [paws[heights[:, k] <= np.quantile(heights[:, k], CONTACT_QUANTILE), k] for k in range(paws.shape[1])]
        )
        n, _ = _plane(contacts)
        up = n if n @ up > 0 else -n
    ground = float(contacts.mean(0) @ up)
    forward = np.array([0.0, 0.0, 1.0]) - up * up[2]
    if np.linalg.norm(forward) < 1e-6:  # looking straight down: the image's up direction is forward
        forward = np.array([0.0, -1.0, 0.0]) - up * -up[1]
    forward /= np.linalg.norm(forward)
    left = np.cross(up, forward)
    R = np.stack([forward, left, up])  # rows: world axes in camera coordinates
    world = joints_camera @ R.T
    world[..., 2] -= ground
    contact_heights = (contacts @ up) - ground
    info = {
        "ground_normal_camera": up.round(4).tolist(),
        "camera_pitch_down_deg": round(float(np.degrees(-np.arcsin(np.clip(up[2], -1, 1)))), 2),
        "paw_contact_height_std_cm": round(float(contact_heights.std() * 100), 2),
    }
    return world, info
