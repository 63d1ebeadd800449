"""ADHERENT's MANN features from an iCub walking episode at 50 Hz (``../shared/notes/adherent-notes.md`` sections 2-4).

Per frame t: the base position p_t (``root_link``, m, world), the ground base direction b_t (``root_link``'s -x in
the world, ground-projected, unit), the ground chest direction c_t (``chest``'s +z, ground-projected, unit) and the
facing f_t = unit(b_t + c_t). The local frame of frame i has its origin at p_i on the ground, x along f_i, y 90 deg
to the left. Velocities are forward differences: the one attached to sample k is (p_{k+1} - p_k) / dt.

Input x_i (137): base positions, facing directions and base velocities at the 12 window samples -50, -40, ..., 0,
+10, ..., +60 frames (t = -1.0 ... +1.2 s) in the local frame of i, each block past (6, the present included) then
future (6), (x, y) interleaved; the trajectory length; joint positions and velocities of frame i - 1.
Output y_i (103): the 6 future base positions, facings and velocities in the local frame of i + 1; joint positions
and velocities of frame i; the base velocity from i - 1 to i (forward, left) in the ground-base frame of i - 1 and
its yaw rate. 103 is the released code's layout; the paper's 101 would drop the two base-velocity terms (100, 101),
from which the released generator takes the newest base velocity of its trajectory history (notes section 7), so we
keep them.

Choice (the released code is inconsistent, notes section 9): the trajectory length x[72] is the 2-D path length
through the 12 window positions in the local frame, in training and in generation alike (the released training used
the 3-D global path, its generator another formula); rotation-invariant, so the same number either way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "WINDOW",
    "PAST",
    "X_DIM",
    "Y_DIM",
    "DT",
    "EpisodeFrames",
    "ground_direction",
    "facing_directions",
    "to_local",
    "episode_xy",
    "valid_frames",
    "trajectory_length",
    "X_SLICES",
    "Y_SLICES",
]

DT = 0.02  # 50 Hz
WINDOW = np.array([-50, -40, -30, -20, -10, 0, 10, 20, 30, 40, 50, 60])  # frames of the 50 Hz stream
PAST = 6  # window samples up to and including the present
JOINTS = 32
X_DIM, Y_DIM = 137, 103
X_SLICES = {
    "past_positions": slice(0, 12),
    "future_positions": slice(12, 24),
    "past_facings": slice(24, 36),
    "future_facings": slice(36, 48),
    "past_velocities": slice(48, 60),
    "future_velocities": slice(60, 72),
    "trajectory_length": slice(72, 73),
    "joints": slice(73, 105),
    "joint_velocities": slice(105, 137),
}
Y_SLICES = {
    "future_positions": slice(0, 12),
    "future_facings": slice(12, 24),
    "future_velocities": slice(24, 36),
    "joints": slice(36, 68),
    "joint_velocities": slice(68, 100),
    "base_velocity": slice(100, 102),
    "yaw_rate": slice(102, 103),
}


@dataclass(frozen=True)
class EpisodeFrames:
    """What the features read of one episode (50 Hz): joints (T, 32) rad, base positions (T, 3) m, ground base
    directions (T, 2) and ground chest directions (T, 2), unit vectors in the world."""

    joints: np.ndarray
    base_positions: np.ndarray
    base_directions: np.ndarray
    chest_directions: np.ndarray


def ground_direction(vectors: np.ndarray) -> np.ndarray:
    """(..., 3) world vectors -> (..., 2) their ground projections, normalised."""
    xy = np.asarray(vectors, dtype=np.float64)[..., :2]
    return xy / np.linalg.norm(xy, axis=-1, keepdims=True)


def facing_directions(base_directions: np.ndarray, chest_directions: np.ndarray) -> np.ndarray:
    """(T, 2) facing: the unit bisector of the ground base and chest directions."""
    s = base_directions + chest_directions
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def to_local(vectors: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """(N, K, 2) world ground vectors -> the local frame whose x is ``facing`` (N, 2): (v . f, v . left(f))."""
    left = np.stack([-facing[:, 1], facing[:, 0]], axis=-1)
    return np.stack([np.einsum("nkd,nd->nk", vectors, facing), np.einsum("nkd,nd->nk", vectors, left)], axis=-1)


def trajectory_length(window_positions: np.ndarray) -> np.ndarray:
    """(N, 12, 2) window positions -> (N,) the path length through them (m)."""
    return np.linalg.norm(np.diff(window_positions, axis=1), axis=-1).sum(axis=1)


def valid_frames(num_frames: int) -> np.ndarray:
    """The frames i of an episode that have a whole (x_i, y_i): the window of i + 1 and its last velocity inside."""
    return np.arange(-WINDOW[0], num_frames - WINDOW[-1] - 2)


def _signed_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad, counter-clockwise positive) from unit 2-D vectors a to b."""
    return np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1))


def _windows(frame: np.ndarray, positions: np.ndarray, facings: np.ndarray, velocities: np.ndarray) -> tuple:
    """Positions, facings, velocities (N, 12, 2) at the window samples of each ``frame``, in its local frame."""
    idx = frame[:, None] + WINDOW[None]
    f = facings[frame]
    return (
        to_local(positions[idx] - positions[frame][:, None], f),
        to_local(facings[idx], f),
        to_local(velocities[idx], f),
    )


def _flat(a: np.ndarray) -> np.ndarray:
    return a.reshape(len(a), -1)


def episode_xy(ep: EpisodeFrames) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X (N, 137), Y (N, 103), frames i (N,)) of one episode; empty when it is shorter than a window (113 frames)."""
    frames = valid_frames(len(ep.joints))
    if len(frames) == 0:
        return np.zeros((0, X_DIM)), np.zeros((0, Y_DIM)), frames
    p = np.asarray(ep.base_positions, dtype=np.float64)[:, :2]
    f = facing_directions(ep.base_directions, ep.chest_directions)
    v = np.diff(p, axis=0, append=p[-1:]) / DT  # the velocity of sample k: from k to k + 1
    q = np.asarray(ep.joints, dtype=np.float64)
    qd = np.diff(q, axis=0, prepend=q[:1]) / DT  # frame k: from k - 1 to k
    pos, fac, vel = _windows(frames, p, f, v)
    x = np.concatenate(
        [
            _flat(pos[:, :PAST]),
            _flat(pos[:, PAST:]),
            _flat(fac[:, :PAST]),
            _flat(fac[:, PAST:]),
            _flat(vel[:, :PAST]),
            _flat(vel[:, PAST:]),
            trajectory_length(pos)[:, None],
            q[frames - 1],
            qd[frames - 1],
        ],
        axis=1,
    )
    npos, nfac, nvel = _windows(frames + 1, p, f, v)
    b_prev, b_now = ep.base_directions[frames - 1], ep.base_directions[frames]
    step = to_local((p[frames] - p[frames - 1])[:, None], b_prev)[:, 0] / DT
    y = np.concatenate(
        [
            _flat(npos[:, PAST:]),
            _flat(nfac[:, PAST:]),
            _flat(nvel[:, PAST:]),
            q[frames],
            qd[frames],
            step,
            (_signed_angle(b_prev, b_now) / DT)[:, None],
        ],
        axis=1,
    )
    return x, y, frames
