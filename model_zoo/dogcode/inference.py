"""Mapping human motion to dog motion with a trained Dog Code model (paper eq. 2, section 5.0.4).

Offline (``Mapper.map``): trackers -> 20 fps -> R -> windows of 60 frames (10 overlap; the last
window ends at the last frame) -> E^I -> D^Q (front legs) and D^Qrear (hips, spine, rear legs,
tail); overlapping frames are cross-faded linearly; the head comes from R's IK. The dog's root
follows the human's root scaled by R's size ratio. Choices after the networks: the hips height is
the one that stands the pose on its lowest paw tip (D^Qrear's own wandered, and the front paws with
it), and the front paws R marks planted are put on the ground and held (``planting.py``; off with
``plant=False``).

Online (``OnlineMapper``): tracker frames arrive at any rate; a background thread, at 20 Hz,
resamples the last 3 s to 20 fps (the first frame repeated when less has arrived), maps that one
window and keeps its last frame as the target, decoding only what that frame needs
(``DogCode.map_last_frame``), grounded and planted in place (in the service, one ``OnlineScheduler``
thread per worker does this for all its sessions in one batch); ``pose(t)`` returns the target with an
inertialized offset (Bollo, GDC 2018): at each new target the gap between the pose shown and the
new target is decayed to zero with a half-life of ``half_life_s``, in the pose vector's space (6D
columns re-orthonormalised on output).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from hub.datasets.validate import fk_from_pose
from hub.errors import MotionValueError
from hub.human_body import TRACKERS
from hub.motion import Motion
from hub.root_frame import yaw_matrix
from hub.rotations import matrix_to_quat, matrix_to_rot6d, quat_to_matrix, rot6d_to_matrix
from hub.skeleton import Skeleton
from hub.transforms import slerp, window_bounds
from model_zoo.dogcode.data import front_columns, human_chains, rear_columns, resample_tracks
from model_zoo.dogcode.modeling import DogCode
from model_zoo.dogcode.planting import PawPlanter
from model_zoo.dogcode.retargeter import Retargeter

__all__ = ["DogMotion", "Mapper", "OnlineFrame", "OnlineMapper", "OnlineScheduler", "load_model", "dog_motion_to_motion", "PAW_TIPS"]

PAW_TIPS = ("LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end")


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
    rot = matrix_to_rot6d(rot6d_to_matrix(poses[..., : 6 * n].reshape(*poses.shape[:-1], n, 6)))
    return np.concatenate([rot.reshape(*poses.shape[:-1], 6 * n), poses[..., -3:]], axis=-1)


class Mapper:
    """Human trackers -> dog motion with ``model`` (None: R alone, the IK baseline)."""

    def __init__(self, model: DogCode | None, skeleton: Skeleton, neutral: np.ndarray | None = None, *, plant: bool = True) -> None:
        self.model, self.plant = model, plant  # plant: the front-paw planting stage after the networks (planting.py)
        neutral = model.neutral_pose.numpy().astype(np.float64) if model is not None else neutral
        self.retargeter = Retargeter(skeleton, neutral)
        self.names = self.retargeter.names
        self.front, self.rear = front_columns(self.names), rear_columns(self.names)
        self.window, self.overlap, self.fps = (model.config["window"], model.config["overlap"], model.config["fps"]) if model is not None else (60, 10, 20)
        self.uses_retargeter = model is None or model.config["variant"] in ("ours", "nocb")
        self.skeleton, self.tips = skeleton, [skeleton.index(n) for n in PAW_TIPS]
        self.rest_height = float(fk_from_pose(skeleton, self.retargeter.neutral[None])[0, self.tips, 2].min())
        self.planter = PawPlanter(skeleton, self.names, self.rest_height)

    def _grounded(self, poses: np.ndarray) -> np.ndarray:
        """The poses with the hips height that stands each on its lowest paw tip, as high as in the neutral pose."""
        lifted = poses.copy()
        lifted[:, -1] = 0.0
        lowest = fk_from_pose(self.skeleton, lifted)[:, self.tips, 2].min(axis=-1)
        lifted[:, -1] = self.rest_height - lowest
        return lifted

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

    def map(self, positions: np.ndarray, rotations: np.ndarray, fps: float, body: np.ndarray | None = None) -> DogMotion:
        """Map trackers (T, 6, 3) and (T, 6, 3, 3) at ``fps``; ``body`` (canonical reference pose at 20 fps) only for NoR."""
        if not np.isfinite(fps) or fps <= 0:
            raise MotionValueError(f"fps must be a positive number, got {fps}")
        if fps != self.fps:
            positions, rotations = resample_tracks(positions, rotations, fps, self.fps)
        if len(positions) < self.window:
            raise MotionValueError(f"the sequence is {len(positions)} frames at {self.fps} fps; Dog Code needs at least one window of {self.window} frames "
                                   f"({self.window / self.fps:.0f} s)")  # fmt: skip
        r = self.retargeter.retarget(positions, rotations, self.fps)
        poses = r.poses.copy()
        if self.model is not None:
            if self.uses_retargeter:
                intermediate = r.poses[:, self.front]
            else:
                if body is None:
                    raise MotionValueError("the NoR variants read the full-body human pose: pass body")
                intermediate = human_chains(body[: len(r.poses)], r.sitting)
            front, rear = self._network(intermediate)
            poses[:, self.front], poses[:, self.rear] = front, rear
            poses = self._grounded(_orthonormal(poses))
            if self.plant:
                poses = self.planter.plant(poses, r.planted, r.root_xy, r.heading)
        return DogMotion(self.fps, poses, r.root_xy, r.heading, r.sitting, self.names, r.planted)  # R, grounding and planting keep 6D orthonormal


    def map_windows(self, windows: list[tuple[np.ndarray, np.ndarray]]) -> list[OnlineFrame]:
        """The last frame of each window of exactly ``window`` frames at 20 fps, R and the networks run once over all
        of them (the online sessions of one worker)."""
        if any(len(p) != self.window for p, _ in windows):
            raise MotionValueError(f"online windows must have {self.window} frames")
        rs = self.retargeter.retarget_many(windows, float(self.fps))
        last = np.stack([r.poses[-1] for r in rs])
        if self.model is not None:
            with torch.no_grad():
                batch = torch.as_tensor(np.stack([r.poses[:, self.front] for r in rs]), dtype=torch.float32)
                front, rear = (x.numpy().astype(np.float64) for x in self.model.map_last_frame(batch))
            last[:, self.front], last[:, self.rear] = front, rear
            last = self._grounded(_orthonormal(last))
            if self.plant:
                pull = np.stack([self.planter.weights(r.planted)[-1] for r in rs])
                last = self.planter.reach(last, self.planter.ground_targets(last)[1], pull)
        return [OnlineFrame(p, float(r.sitting[-1]), (bool(r.planted[-1, 0]), bool(r.planted[-1, 1]))) for p, r in zip(last, rs)]


def dog_motion_to_motion(dog: DogMotion, skeleton: Skeleton) -> Motion:
    """A world-space Motion on the dog skeleton (for BVH export): the root-centric pose put on its root."""
    n = int(skeleton.rotating.sum())
    local = np.tile(np.eye(3), (len(dog.poses), skeleton.num_joints, 1, 1))
    local[:, skeleton.rotating] = rot6d_to_matrix(dog.poses[:, : 6 * n].reshape(-1, n, 6))
    yaw = yaw_matrix(dog.heading)
    local[:, 0] = yaw @ local[:, 0]
    root = np.einsum("tij,tj->ti", yaw, dog.poses[:, -3:]) + np.concatenate([dog.root_xy, np.zeros((len(dog.poses), 1))], axis=1)
    return Motion(skeleton, float(dog.fps), root, matrix_to_quat(local), meta={"mapped_by": "motionhub dogcode"})


class OnlineMapper:
    """A live mapping session (module docstring). Feed ``push``; read ``pose``; ``close`` when done.

    With a ``scheduler`` the session is updated in that scheduler's batch (one thread for all the
    sessions of a worker); without, it gets a 20 Hz scheduler of its own."""

    def __init__(self, mapper: Mapper, *, rate_hz: float = 20.0, half_life_s: float = 0.1, history_s: float = 3.0,
                 scheduler: "OnlineScheduler | None" = None) -> None:  # fmt: skip
        self.mapper, self.rate_hz, self.half_life_s = mapper, rate_hz, half_life_s
        self.history_s = history_s + 0.5
        self._times, self._positions, self._quats = np.zeros(0), np.zeros((0, len(TRACKERS), 3)), np.zeros((0, len(TRACKERS), 4))
        self._lock = threading.Lock()
        self._target: np.ndarray | None = None
        self._offset = np.zeros(len(mapper.names))
        self._since = 0.0
        self.sitting, self.planted = 0.0, (False, False)
        self.update_seconds: list[float] = []
        self._own_scheduler = scheduler is None  # a session on its own gets a scheduler of its own
        self.scheduler = OnlineScheduler(mapper, rate_hz) if scheduler is None else scheduler
        self.scheduler.register(self)

    def push(self, t: float, positions: np.ndarray, rotations: np.ndarray) -> None:
        """One tracker frame at time ``t`` (s, increasing): positions (6, 3), rotations (6, 3, 3)."""
        positions, rotations = np.asarray(positions, dtype=np.float64), np.asarray(rotations, dtype=np.float64)
        if positions.shape != (len(TRACKERS), 3) or rotations.shape != (len(TRACKERS), 3, 3):
            raise MotionValueError(f"a tracker frame is positions (6, 3) and rotations (6, 3, 3), got {positions.shape} and {rotations.shape}")
        if not (np.isfinite(positions).all() and np.isfinite(rotations).all()):
            k = int(np.argwhere(~(np.isfinite(positions).all(-1) & np.isfinite(rotations).all((-1, -2))))[0][0])
            raise MotionValueError(f"tracker {TRACKERS[k].name} is missing (NaN): all six are needed")
        with self._lock:
            if len(self._times) and t <= self._times[-1]:
                raise MotionValueError(f"frame time {t} is not after the previous one ({self._times[-1]})")
            keep = self._times > t - self.history_s  # the last history_s seconds, and this frame
            self._times = np.append(self._times[keep], float(t))
            self._positions = np.concatenate([self._positions[keep], positions[None]])
            self._quats = np.concatenate([self._quats[keep], matrix_to_quat(rotations)[None]])  # quaternions once, not at every window

    def window(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The last 60 frames at 20 fps ending at the newest sample (first frame repeated to fill), or None."""
        with self._lock:
            if not len(self._times):
                return None
            times, pos, quat = self._times, self._positions, self._quats  # replaced, never written in place, by push
        fps, n = self.mapper.fps, self.mapper.window
        grid = np.maximum(times[-1] - np.arange(n)[::-1] / fps, times[0])
        i = np.clip(np.searchsorted(times, grid, side="right") - 1, 0, len(times) - 1)
        j = np.minimum(i + 1, len(times) - 1)
        span = np.where(j > i, times[j] - times[i], 1.0)
        w = np.clip((grid - times[i]) / span, 0.0, 1.0)[:, None]
        positions = pos[i] + (pos[j] - pos[i]) * w[:, :, None]
        rotations = quat_to_matrix(slerp(quat[i], quat[j], w[:, :, None]))
        return positions, rotations

    def update(self) -> bool:
        """Map the current window once (what the 20 Hz thread does); False when no frame has arrived."""
        win = self.window()
        if win is None:
            return False
        start = time.perf_counter()
        [frame] = self.mapper.map_windows([win])
        self.set_target(frame, time.perf_counter() - start)
        return True

    def set_target(self, frame: OnlineFrame, seconds: float) -> None:
        """A new network output: inertialize from the pose shown now."""
        now, target = time.monotonic(), frame.pose
        with self._lock:
            shown = self._current(now)
            self._offset = np.zeros_like(target) if shown is None else shown - target
            self._target, self._since, self.sitting, self.planted = target, now, frame.sitting, frame.planted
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

    def close(self) -> None:
        self.scheduler.unregister(self)
        if self._own_scheduler:
            self.scheduler.close()


class OnlineScheduler:
    """One 20 Hz thread that updates all registered sessions together: one R pass and one network call
    over their windows per tick (the sessions' update time is the tick's)."""

    def __init__(self, mapper: Mapper, rate_hz: float = 20.0) -> None:
        self.mapper, self.rate_hz = mapper, rate_hz
        self._sessions: set[OnlineMapper] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True, name="dogcode-scheduler")
        self._thread.start()

    def register(self, session: OnlineMapper) -> None:
        with self._lock:
            self._sessions.add(session)

    def unregister(self, session: OnlineMapper) -> None:
        with self._lock:
            self._sessions.discard(session)

    def tick(self) -> int:
        """Update every session that has frames; returns how many were updated."""
        with self._lock:
            sessions = list(self._sessions)
        start = time.perf_counter()
        ready = [(s, w) for s in sessions if (w := s.window()) is not None]
        if not ready:
            return 0
        results = self.mapper.map_windows([w for _, w in ready])
        seconds = time.perf_counter() - start
        for (session, _), frame in zip(ready, results):
            session.set_target(frame, seconds)
        return len(ready)

    def _run(self) -> None:
        period = 1.0 / self.rate_hz
        next_time = time.monotonic()
        while not self._stop.is_set():
            try:
                self.tick()
            except MotionValueError:
                pass
            next_time = max(next_time + period, time.monotonic() - period)  # never try to catch up a backlog
            self._stop.wait(max(0.0, next_time - time.monotonic()))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
