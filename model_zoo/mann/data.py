"""MANN's training data from ``motionhub/icub-retargets`` (50 Hz): per episode the features of ``features.py``, and the
split (``MannConfig.split``).

The chest direction needs the ``chest`` frame, which the dataset does not store: it comes from pinocchio FK of the
stored joints on the dataset's own URDF (``meta/icub.urdf``), composed with the stored ``root_link`` pose.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hub.constants import MOTIONHUB_META_FILE
from hub.datasets.frames import episode_frames, read_frames
from hub.datasets.icub_retargets import DIRECTION_BINS, STILL_MPS
from hub.errors import MotionhubError
from hub.robots.icub import ICub
from hub.rotations import quat_to_matrix
from model_zoo.mann.configuration import MannConfig
from model_zoo.mann.features import DT, WINDOW, X_SLICES, EpisodeFrames, episode_xy, ground_direction

__all__ = ["Episode", "load_episodes", "split_samples", "Samples", "sample_types", "balanced_weights", "WALKING_TYPES"]

URDF_FILE = "meta/icub.urdf"
HORIZON_S = WINDOW[-1] * DT  # the window's last future knot, 1.2 s ahead
TURN_IN_PLACE_DEG = 15.0  # a still sample whose facing turns more than this over the horizon turns in place
WALKING_TYPES = ("standing", "turn-in-place", *dict.fromkeys(name for _, name in DIRECTION_BINS))
CHEST_FRAME = "chest"


@dataclass(frozen=True)
class Episode:
    """One episode of icub-retargets with its features."""

    index: int
    clip: str
    task: str
    mirrored: bool
    frames: EpisodeFrames
    base_quaternions: np.ndarray  # (T, 4) root_link orientations, x y z w
    x: np.ndarray  # (N, 137)
    y: np.ndarray  # (N, 103)
    rows: np.ndarray  # (N,) the frame i of each sample


@dataclass(frozen=True)
class Samples:
    """Stacked samples of some episodes: x (N, 137), y (N, 103), and which episode and frame each came from."""

    x: np.ndarray
    y: np.ndarray
    episode: np.ndarray
    frame: np.ndarray

    def __len__(self) -> int:
        return len(self.x)


def chest_directions(robot: ICub, joints: np.ndarray, base_quaternions: np.ndarray) -> np.ndarray:
    """(T, 2) ground chest directions (``chest``'s +z in the world) from stored joints and ``root_link`` orientations."""
    chest, base = robot.model.getFrameId(CHEST_FRAME), robot.base_id
    local = np.empty((len(joints), 3))
    for t, q in enumerate(joints):
        root, frame = robot.placements(q, [base, chest])
        local[t] = root.rotation.T @ frame.rotation[:, 2]  # the chest's z axis in root_link coordinates
    return ground_direction(np.einsum("tij,tj->ti", quat_to_matrix(base_quaternions), local))


def load_episodes(root: Path) -> list[Episode]:
    """Every episode of the icub-retargets dataset at ``root`` with its (x, y) samples."""
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    if meta.get("kind") != "icub-retargets":
        raise MotionhubError(f"{root} is not an icub-retargets dataset (kind {meta.get('kind')!r})")
    robot = ICub(root / URDF_FILE)
    frames = read_frames(root)
    out = []
    for info in meta["episodes"]:
        ep = episode_frames(frames, info["episode_index"])
        joints = ep["observation.state"].astype(np.float64)
        quats = ep["observation.base_orientation"].astype(np.float64)
        base_dir = ground_direction(-quat_to_matrix(quats)[:, :, 0])  # root_link's -x: the robot's forward
        frames_ep = EpisodeFrames(
            joints, ep["observation.base_position"].astype(np.float64), base_dir, chest_directions(robot, joints, quats)
        )
        x, y, rows = episode_xy(frames_ep)
        out.append(
            Episode(
                info["episode_index"], info["clip"], info["task"], bool(info["mirrored"]), frames_ep, quats, x, y, rows
            )
        )
    return out


def sample_types(x: np.ndarray) -> np.ndarray:
    """(N,) the walking type of each sample (``WALKING_TYPES``) from where its window goes: still (the base under
    ``STILL_MPS`` on average to the last future knot) is standing or, when the facing turns by more than
    ``TURN_IN_PLACE_DEG`` over the horizon, turning in place; else the direction of travel against the facing,
    binned as the dataset's tasks (``hub.datasets.icub_retargets.DIRECTION_BINS``)."""
    end = x[:, X_SLICES["future_positions"]][:, -2:]
    facing = x[:, X_SLICES["future_facings"]][:, -2:]
    moving = np.linalg.norm(end, axis=1) / HORIZON_S >= STILL_MPS
    turn = np.degrees(np.abs(np.arctan2(facing[:, 1], facing[:, 0])))
    angle = np.degrees(np.abs(np.arctan2(end[:, 1], end[:, 0])))
    edges = np.array([edge for edge, _ in DIRECTION_BINS])
    names = np.array([name for _, name in DIRECTION_BINS])
    still = np.where(turn > TURN_IN_PLACE_DEG, "turn-in-place", "standing")
    return np.where(moving, names[np.searchsorted(edges, angle, side="right")], still)


def balanced_weights(types: np.ndarray, balance: float) -> np.ndarray:
    """Sampling probabilities (N,) that weigh each walking type by its count to the power ``-balance``: 0 draws every
    sample alike, 1 every type alike."""
    _, inverse, counts = np.unique(types, return_inverse=True, return_counts=True)
    w = counts[inverse].astype(np.float64) ** -balance
    return w / w.sum()


def _stack(episodes: list[Episode]) -> Samples:
    return Samples(
        np.concatenate([e.x for e in episodes]) if episodes else np.zeros((0, 137)),
        np.concatenate([e.y for e in episodes]) if episodes else np.zeros((0, 103)),
        np.concatenate([np.full(len(e.x), e.index) for e in episodes]) if episodes else np.zeros(0, int),
        np.concatenate([e.rows for e in episodes]) if episodes else np.zeros(0, int),
    )


def split_samples(episodes: list[Episode], cfg: MannConfig) -> tuple[Samples, Samples]:
    """(train, test). ``episodes``: the episodes of ``cfg.test_clips`` (each with its mirror) are the test set.
    ``tail``: the samples concatenated in episode order, the last ``tail_fraction`` the test set, the sample at the
    boundary dropped (the paper's split)."""
    if cfg.split == "episodes":
        missing = sorted(set(cfg.test_clips) - {e.clip for e in episodes})
        if missing:
            raise MotionhubError(f"the test clips {missing} are not in icub-retargets; rebuild it or set test_clips")
        test = [e for e in episodes if e.clip in cfg.test_clips]
        return _stack([e for e in episodes if e.clip not in cfg.test_clips]), _stack(test)
    everything = _stack(episodes)
    cut = int(round(len(everything) * (1 - cfg.tail_fraction)))
    take = lambda a, s: Samples(a.x[s], a.y[s], a.episode[s], a.frame[s])  # noqa: E731
    return take(everything, slice(0, cut - 1)), take(everything, slice(cut, None))
