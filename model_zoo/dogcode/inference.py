"""Mapping human motion to dog motion with a trained Dog Code model (paper eq. 2, section 5.0.4).

Offline (``Mapper.map``): trackers -> 20 fps -> R -> windows of 60 frames (10 overlap; the last
window ends at the last frame; a sequence shorter than a window is padded before its first frame with that frame,
as the live path pads) -> E^I -> D^Q (front legs) and D^Qrear (hips, spine, rear legs,
tail); overlapping frames are cross-faded linearly; the head comes from R's IK. The dog's root
follows the human's root scaled by R's size ratio. Choices after the networks: the hips height is
the one that stands the pose on its lowest paw tip (D^Qrear's own wandered, and the front paws with
it), the front paws R marks planted are put on the ground and held, and the rear paws step: held through their
own stances, lifted through their swings (``planting.py``; both off with ``plant=False``).

Online (``OnlineMapper``): tracker frames arrive at any rate and times; each 20 fps frame of the
session's clock (from its first tracker frame on) is interpolated as soon as a tracker frame at or
after it arrives, and an update follows: R of the new frame (``OnlineRetargeter``: exactly R's last
frame of the session so far, in constant time), then the networks over the last 60 R frames (the
first repeated until there are 60), decoding only the last frame (``DogCode.map_last_frame``; E^I
kept from update to update by the session's ``EncoderStream``, so only what the new frame changes is
computed), grounded and planted in place. So the networks run at 20 Hz of the user's clock, on a window that
ends at most one tracker frame before the newest, and each R frame is computed once (its
smoothing and sitting state read the past only, as a live system must). ``pose()`` returns the
target with an inertialized offset (Bollo, GDC 2018): at each new target the gap between the pose
shown and the new target is decayed to zero with a half-life of ``half_life_s``, in the pose
vector's space (6D columns re-orthonormalised on output).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from hub.dog import PAW_TIPS
from hub.errors import MotionValueError
from hub.human_body import TRACKERS
from hub.kinematics import pose_fk
from hub.motion import Motion
from hub.root_frame import yaw_matrix
from hub.rotations import matrix_to_quat, quat_to_matrix, rot6d_orthonormal, rot6d_to_matrix
from hub.skeleton import Skeleton
from hub.transforms import slerp, window_bounds
from model_zoo.dogcode.data import front_columns, human_chains, rear_columns, resample_tracks
from model_zoo.dogcode.modeling import DogCode, EncoderStream
from model_zoo.dogcode.planting import PawPlanter, RearStepper
from model_zoo.dogcode.retargeter import OnlineRetargeter, Retargeter, online_terms

__all__ = [
    "dog_document",
    "DogMotion",
    "Mapper",
    "OnlineFrame",
    "OnlineMapper",
    "update_sessions",
    "load_model",
    "dog_motion_to_motion",
    "MIN_FRAMES",
]

MIN_FRAMES = 2  # at 20 fps; a sequence shorter than one window is padded (Mapper._padded)


class OnlineFrame(NamedTuple):
    """One online update of a session: the last frame's pose (129,), R's arm weight, the planted front paws (left, right)."""

    pose: np.ndarray
    sitting: float
    planted: tuple[bool, bool]


@dataclass
class DogMotion:
    """Mapped dog motion at ``fps``: root-centric poses (T, 129), root on the ground, limb-control state."""

    fps: int
    poses: np.ndarray
    root_xy: np.ndarray  # (T, 2) m, world
    heading: np.ndarray  # (T,) rad
    sitting: np.ndarray  # (T,) 0 = legs drive the front paws, 1 = arms (blended)
    names: list[str]
    planted: np.ndarray  # (T, 2) bool: the left / right front paw is down because its human foot is


def load_model(path: str | Path) -> DogCode:
    """A saved Dog Code model (config.json + model.safetensors), loaded strictly."""
    model = DogCode.from_pretrained(str(path), strict=True)
    return model.eval()


def _orthonormal(poses: np.ndarray) -> np.ndarray:
    n = (poses.shape[-1] - 3) // 6
    rot = rot6d_orthonormal(poses[..., : 6 * n].reshape(*poses.shape[:-1], n, 6))
    return np.concatenate([rot.reshape(*poses.shape[:-1], 6 * n), poses[..., -3:]], axis=-1)


class Mapper:
    """Human trackers -> dog motion with ``model`` (None: R alone, the IK baseline)."""

    def __init__(
        self, model: DogCode | None, skeleton: Skeleton, neutral: np.ndarray | None = None, *, plant: bool = True
    ) -> None:
        self.model, self.plant = model, plant  # plant: the paw planting stage after the networks (planting.py)
        neutral = model.neutral_pose.numpy().astype(np.float64) if model is not None else neutral
        self.retargeter = Retargeter(skeleton, neutral)
        self.names = self.retargeter.names
        self.front, self.rear = front_columns(self.names), rear_columns(self.names)
        self.window, self.overlap, self.fps = (
            (model.config["window"], model.config["overlap"], model.config["fps"])
            if model is not None
            else (60, 10, 20)
        )
        self.uses_retargeter = model is None or model.config["variant"] in ("ours", "nocb")
        self.skeleton, self.tips = skeleton, [skeleton.index(n) for n in PAW_TIPS]
        self.rest_height = float(pose_fk(skeleton, self.retargeter.neutral[None])[0][0, self.tips, 2].min())
        self.planter = PawPlanter(skeleton, self.names, self.rest_height, fps=self.fps)
        self.rear_stepper = RearStepper(skeleton, self.names, self.rest_height)

    def _grounded(self, poses: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The poses with the hips height that stands each on its lowest paw tip, as high as in the neutral pose, and
        their FK (positions, world rotations) for the planting stage."""
        lifted = poses.copy()
        lifted[:, -1] = 0.0
        positions, world = pose_fk(self.skeleton, lifted)
        lift = self.rest_height - positions[:, self.tips, 2].min(axis=-1)
        lifted[:, -1] = lift
        positions[..., 2] += lift[:, None]
        return lifted, (positions, world)

    def _network(self, intermediate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Front (T, 48) and rear (T, 69) for a sequence of at least one window, windows cross-faded."""
        n = len(intermediate)
        bounds = window_bounds(n, self.window, self.overlap)
        with torch.no_grad():
            batch = torch.as_tensor(np.stack([intermediate[a:b] for a, b in bounds]), dtype=torch.float32)
            front, rear = (x.numpy().astype(np.float64) for x in self.model.map_front(batch))
        out_f, out_r, weight = np.zeros((n, front.shape[-1])), np.zeros((n, rear.shape[-1])), np.zeros((n, 1))
        ramp = np.minimum(1.0, (np.arange(self.window) + 1) / (self.overlap + 1))
        fade = np.minimum(ramp, ramp[::-1])[:, None]  # linear in and out over the overlap
        for k, (a, b) in enumerate(bounds):
            w = fade.copy()
            if a == 0:
                w[: self.overlap] = 1.0
            if b == n:
                w[-self.overlap :] = 1.0
            out_f[a:b] += w * front[k]
            out_r[a:b] += w * rear[k]
            weight[a:b] += w
        return out_f / weight, out_r / weight

    def map(
        self, positions: np.ndarray, rotations: np.ndarray, fps: float, body: np.ndarray | None = None
    ) -> DogMotion:
        """Map trackers (T, 6, 3) and (T, 6, 3, 3) at ``fps``; ``body`` (canonical reference pose at 20 fps) only for NoR."""
        if not np.isfinite(fps) or fps <= 0:
            raise MotionValueError(f"fps must be a positive number, got {fps}")
        if fps != self.fps:
            positions, rotations = resample_tracks(positions, rotations, fps, self.fps)
        if len(positions) < MIN_FRAMES:
            raise MotionValueError(
                f"the sequence is {len(positions)} frames at {self.fps} fps; Dog Code needs at least {MIN_FRAMES}"
            )
        r = self.retargeter.retarget(positions, rotations, self.fps)
        poses = r.poses.copy()
        if self.model is not None:
            if self.uses_retargeter:
                intermediate = r.poses[:, self.front]
            else:
                if body is None:
                    raise MotionValueError("the NoR variants read the full-body human pose: pass body")
                intermediate = human_chains(body[: len(r.poses)], r.sitting)
            front, rear = self._network(self._padded(intermediate))
            poses[:, self.front], poses[:, self.rear] = front[-len(poses) :], rear[-len(poses) :]
            poses, fk = self._grounded(_orthonormal(poses))
            if self.plant:  # the front legs' planting leaves the rear legs' FK as it was
                poses = self.planter.plant(poses, r.planted, r.root_xy, r.heading, fk)
                poses = self.rear_stepper.step(poses, r.root_xy, r.heading, self.fps, fk)
        return DogMotion(
            self.fps, poses, r.root_xy, r.heading, r.sitting, self.names, r.planted
        )  # R, grounding and planting keep 6D orthonormal

    def _padded(self, intermediate: np.ndarray) -> np.ndarray:
        """The networks' input padded to a whole window before its first frame with that frame, as the live path pads
        it (``OnlineMapper._window``: the first frame stands for the frames before it)."""
        short = self.window - len(intermediate)
        return (
            intermediate if short <= 0 else np.concatenate([np.repeat(intermediate[:1], short, axis=0), intermediate])
        )

    def map_last(
        self,
        windows: np.ndarray,
        last: np.ndarray,
        planted: np.ndarray,
        streams: list[EncoderStream] | None = None,
        ends: list[int] | None = None,
    ) -> np.ndarray:
        """Online updates of B sessions: R's front legs over each window (B, window, 48), R's last poses (B, 129) and
        the planted front paws over the windows (B, window, 2) -> each window's last dog pose (B, 129), decoded for
        that frame only (``DogCode.map_last_frame``; with the sessions' ``streams`` and how many frames each window has
        taken in, ``ends``, E^I computes only what the new frames change), grounded and planted in place."""
        if windows.shape[1] != self.window:
            raise MotionValueError(f"online windows must have {self.window} frames, got {windows.shape[1]}")
        last = np.array(last, dtype=np.float64)
        if self.model is None:
            return last
        with torch.no_grad():
            front, rear = (
                x.numpy().astype(np.float64)
                for x in self.model.map_last_frame(torch.as_tensor(windows, dtype=torch.float32), streams, ends)
            )
        last[:, self.front], last[:, self.rear] = front, rear
        last, fk = self._grounded(_orthonormal(last))
        if self.plant:
            pull = self.planter.last_weights(planted)
            last = self.planter.reach(last, self.planter.ground_targets(last, fk)[1], pull, fk)
        return last


def dog_document(dog: DogMotion) -> dict:
    """The JSON document of a mapped dog motion (``motionhub map`` and ``POST /v1/map/human-to-quadruped``): fps,
    names, poses, root (x, y, heading), sitting, planted."""
    return {
        "fps": dog.fps,
        "names": dog.names,
        "poses": dog.poses.round(6).tolist(),
        "root": np.column_stack([dog.root_xy, dog.heading]).round(6).tolist(),
        "sitting": dog.sitting.round(4).tolist(),
        "planted": dog.planted.tolist(),
    }


def dog_motion_to_motion(dog: DogMotion, skeleton: Skeleton) -> Motion:
    """A world-space Motion on the dog skeleton (for BVH export): the root-centric pose put on its root."""
    n = int(skeleton.rotating.sum())
    local = np.tile(np.eye(3), (len(dog.poses), skeleton.num_joints, 1, 1))
    local[:, skeleton.rotating] = rot6d_to_matrix(dog.poses[:, : 6 * n].reshape(-1, n, 6))
    yaw = yaw_matrix(dog.heading)
    local[:, 0] = yaw @ local[:, 0]
    root = np.einsum("tij,tj->ti", yaw, dog.poses[:, -3:]) + np.concatenate(
        [dog.root_xy, np.zeros((len(dog.poses), 1))], axis=1
    )
    return Motion(skeleton, float(dog.fps), root, matrix_to_quat(local), meta={"mapped_by": "motionhub dogcode"})


class OnlineMapper:
    """A live mapping session (module docstring). Feed ``push``; read ``pose``; ``close`` when done.

    ``background=True``: a thread of the session's runs ``update`` whenever a pushed frame completes a 20 fps
    frame. ``background=False``: the caller runs ``update`` (or ``update_sessions`` for several sessions) when
    ``push`` says one is due; the service does, in its event loop (``api.mapping_service.LiveUpdates``)."""

    def __init__(self, mapper: Mapper, *, half_life_s: float = 0.1, background: bool = True) -> None:
        if mapper.model is not None and not mapper.uses_retargeter:
            raise MotionValueError(
                f"online mapping reads R's output; the {mapper.model.config['variant']} variant reads the human body"
            )
        self.mapper, self.half_life_s = mapper, half_life_s
        self._lock = threading.Lock()
        self._sample: tuple[float, np.ndarray, np.ndarray] | None = (
            None  # the newest tracker frame: t, positions, quaternions
        )
        self._start, self._made = 0.0, 0  # 20 fps frames fall at start + k / fps; how many have been made
        self._made_at = 0.0  # when the oldest frame not yet updated was made
        self._pending: list[
            tuple[np.ndarray, np.ndarray]
        ] = []  # frames made and not yet retargeted: positions, rotations
        self._retargeter = OnlineRetargeter(mapper.retargeter, mapper.fps)
        self._front: np.ndarray | None = None  # (window, 48) R's front legs over the last window frames (float32)
        self._planted: np.ndarray | None = None  # (window, 2) and its planted front paws
        self._stream = EncoderStream()  # E^I's values over the window that the next frames leave as they are
        self._taken = 0  # frames the window has taken in
        self._target: np.ndarray | None = None
        self._offset = np.zeros(len(mapper.names))
        self._since = 0.0
        self.sitting, self.planted = 0.0, (False, False)
        self.updates = 0
        self.update_seconds: deque[float] = deque(
            maxlen=1200
        )  # the last minute's, each from the frame's push to its target
        self._wake, self._closed = threading.Event(), threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True, name="dogcode-online") if background else None
        if self._thread is not None:
            self._thread.start()

    def push(self, t: float, positions: np.ndarray, rotations: np.ndarray) -> bool:
        """One tracker frame at time ``t`` (s, increasing): positions (6, 3), rotations (6, 3, 3) or unit xyzw
        quaternions (6, 4). True when it completes a 20 fps frame, so that an update is due."""
        positions, rotations = np.asarray(positions, dtype=np.float64), np.asarray(rotations, dtype=np.float64)
        if positions.shape != (len(TRACKERS), 3) or rotations.shape not in ((len(TRACKERS), 3, 3), (len(TRACKERS), 4)):
            raise MotionValueError(
                f"a tracker frame is positions (6, 3) and rotations (6, 3, 3) or quaternions (6, 4), got {positions.shape} and {rotations.shape}"
            )
        finite = np.isfinite(positions).all(-1) & np.isfinite(rotations.reshape(len(TRACKERS), -1)).all(-1)
        if not finite.all():
            raise MotionValueError(
                f"tracker {TRACKERS[int(np.argmin(finite))].name} is missing (NaN): all six are needed"
            )
        quats = rotations if rotations.ndim == 2 else matrix_to_quat(rotations)
        with self._lock:
            if self._sample is not None and t <= self._sample[0]:
                raise MotionValueError(f"frame time {t} is not after the previous one ({self._sample[0]})")
            frames = self._frames_until(float(t), positions, quats)
            self._sample = (float(t), positions, quats)
            if frames and not self._pending:
                self._made_at = time.perf_counter()
            self._pending = (self._pending + frames)[-self.mapper.window :]  # an update reads no further back
        if frames and self._thread is not None:
            self._wake.set()
        return bool(frames)

    def _frames_until(self, t: float, positions: np.ndarray, quats: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """The 20 fps frames up to ``t`` not made yet, interpolated between the previous tracker frame and this one
        (positions linearly, rotations by slerp); the first tracker frame is the first 20 fps frame."""
        fps, window = self.mapper.fps, self.mapper.window
        if self._sample is None:
            self._start, self._made = t, 1
            return [(positions, quat_to_matrix(quats))]
        t0, p0, q0 = self._sample
        newest = int(np.floor((t - self._start) * fps + 1e-6))
        k = np.arange(max(self._made, newest - window + 1), newest + 1)
        self._made = max(self._made, newest + 1)
        if not len(k):
            return []
        w = np.clip((self._start + k / fps - t0) / (t - t0), 0.0, 1.0)[:, None, None]
        rotations = quat_to_matrix(slerp(q0[None], quats[None], w))
        return list(zip(p0 + (positions - p0) * w, rotations))

    def update(self) -> bool:
        """R of the frames made since the last update, then the networks for the newest window; False when no
        frame has been made since. One thread at a time (the session's own, or the caller's)."""
        return update_sessions([self]) == 1

    def _take(self) -> tuple[list[tuple[np.ndarray, np.ndarray]], float]:
        """The frames made since the last update, and when the first of them was made (perf_counter)."""
        with self._lock:
            pending, self._pending = self._pending, []
            return pending, self._made_at

    def _window(self, front: np.ndarray, planted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The last ``window`` frames of R's front legs (window, 48; float32, as the networks read them) and planted paws
        (window, 2), with the new frames'."""
        n, front = self.mapper.window, front.astype(np.float32)
        self._taken += len(front)
        if self._front is None:  # before a whole window: the first frame stands for the frames before it
            self._front, self._planted = np.repeat(front[:1], n, axis=0), np.repeat(planted[:1], n, axis=0)
        self._front = np.concatenate([self._front, front])[-n:]
        self._planted = np.concatenate([self._planted, planted])[-n:]
        return self._front, self._planted

    def set_target(self, frame: OnlineFrame, seconds: float) -> None:
        """A new network output: inertialize from the pose shown now."""
        now, target = time.monotonic(), frame.pose
        with self._lock:
            shown = self._current(now)
            self._offset = np.zeros_like(target) if shown is None else shown - target
            self._target, self._since, self.sitting, self.planted = target, now, frame.sitting, frame.planted
        self.updates += 1
        self.update_seconds.append(seconds)

    def _current(self, now: float) -> np.ndarray | None:
        if self._target is None:
            return None
        decay = 0.5 ** ((now - self._since) / self.half_life_s)
        return self._target + decay * self._offset

    def pose(self) -> np.ndarray | None:
        """The pose to show now (129,), inertialized, or None before the first update."""
        with self._lock:
            current = self._current(time.monotonic())
        return None if current is None else _orthonormal(current[None])[0]

    def _run(self) -> None:
        while not self._closed.is_set():
            self._wake.wait()
            self._wake.clear()
            if self._closed.is_set():
                break
            try:
                self.update()
            except MotionValueError:
                pass

    def close(self) -> None:
        self._closed.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=2)


def update_sessions(sessions: list[OnlineMapper]) -> int:
    """One update for each session (of one ``Mapper``) with frames made since its last: their R frames in one batch, their
    windows in one network call (an event loop updating the sessions whose frames arrived together); returns how many
    were updated. A session's update time runs from the push that made its frame to its new target."""
    taken = [(s, *s._take()) for s in sessions]
    taken = [(s, frames, made_at) for s, frames, made_at in taken if frames]
    if not taken:
        return 0
    mapper = taken[0][0].mapper
    if any(s.mapper is not mapper for s, _, _ in taken):
        raise ValueError("update_sessions batches sessions of one Mapper")
    counts = [len(frames) for _, frames, _ in taken]
    frames = [f for _, session_frames, _ in taken for f in session_frames]
    terms = online_terms(
        [s._retargeter for s, _, _ in taken], np.stack([p for p, _ in frames]), np.stack([q for _, q in frames]), counts
    )
    r = mapper.retargeter.retargeted([terms])[0]
    ends = np.cumsum(counts)
    windows = [
        s._window(r.poses[a:b, mapper.front], r.planted[a:b]) for (s, _, _), a, b in zip(taken, ends - counts, ends)
    ]
    last = ends - 1
    poses = mapper.map_last(
        np.stack([w for w, _ in windows]),
        r.poses[last],
        np.stack([p for _, p in windows]),
        [s._stream for s, _, _ in taken],
        [s._taken for s, _, _ in taken],
    )
    done = time.perf_counter()
    for (s, _, made_at), k, pose in zip(taken, last, poses):
        s.set_target(
            OnlineFrame(pose, float(r.sitting[k]), (bool(r.planted[k, 0]), bool(r.planted[k, 1]))), done - made_at
        )
    return len(taken)
