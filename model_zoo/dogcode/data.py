"""Training and test data of Dog Code from the hub datasets (paper section 5.0.1).

- D^Q: the ``motionhub/dog-mocap`` windows all of whose frames show locomotion, idling, sitting or paw
  raising (``DogCodeConfig.dog_behaviours``, measured per frame by ``hub.datasets.dog_mocap.behaviours``,
  not the clips' names; its mirrored copies are in the dataset), ``observation.state`` split into the
  two front-leg chains (48) and the rest without the head (69: hips, spine, rear legs, tail, hips
  position). Its 60 fps frames are read as 20 fps frames (slowed down x 3).
- D^H: the ``motionhub/human-vr-tracks`` episodes with all six trackers, but the test clips and the
  held-out walking styles (``human_split``), at 20 fps, each also mirrored; D^I = R(D^H). For NoR the
  human's leg (standing) or arm (sitting) rotations take R's place.
- Windows of 60 frames with 10 frames of overlap.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hub.constants import MOTIONHUB_META_FILE, SKELETON_FILE
from hub.datasets.dog_mocap import episode_behaviours
from hub.datasets.frames import episode_frames, read_frames
from hub.datasets.pose_features import pose_names
from hub.human_body import TRACKERS, canonical_human
from hub.rotations import matrix_to_quat, quat_to_matrix, rot6d_to_matrix
from hub.skeleton import Skeleton
from hub.transforms import slerp, window_bounds
from model_zoo.dogcode.configuration import DogCodeConfig
from model_zoo.dogcode.retargeter import FRONT_CHAINS, Retargeter, neutral_pose

__all__ = [
    "DogData",
    "HumanClip",
    "load_dog",
    "load_human",
    "human_split",
    "front_columns",
    "rear_columns",
    "resample_tracks",
    "mirror_tracks",
    "human_chains",
    "intermediate_windows",
]

HUMAN_LEGS = ("UpLeg", "Leg", "Foot", "Toe")
HUMAN_ARMS = ("Arm", "ForeArm", "Hand", "Hand_end")
MIRROR = np.diag([1.0, -1.0, 1.0])
TRACKER_SWAP = [
    next(
        j
        for j, u in enumerate(TRACKERS)
        if u.name == t.name.replace("left", "#").replace("right", "left").replace("#", "right")
    )
    for t in TRACKERS
]


@dataclass
class DogData:
    skeleton: Skeleton
    names: list[str]
    front: np.ndarray  # (N, 60, 48) windows
    rear: np.ndarray  # (N, 60, 69)
    neutral: np.ndarray  # (129,)
    episodes: list[int]


@dataclass
class HumanClip:
    clip: str
    fps: float
    positions: np.ndarray  # (T, 6, 3) trackers
    rotations: np.ndarray  # (T, 6, 3, 3)
    body: np.ndarray  # (T, 129) canonical reference pose (for NoR and the report)


def front_columns(names: list[str]) -> list[int]:
    return [names.index(f"{j}.rot6d.{k}") for side in ("left", "right") for j in FRONT_CHAINS[side] for k in range(6)]


def rear_columns(names: list[str]) -> list[int]:
    excluded = {j for chain in FRONT_CHAINS.values() for j in chain} | {"Neck", "Head"}
    return [i for i, n in enumerate(names) if n.split(".")[0] not in excluded]


def _windows(array: np.ndarray, cfg: DogCodeConfig) -> list[np.ndarray]:
    return [array[a:b] for a, b in window_bounds(len(array), cfg.window, cfg.overlap) if b - a == cfg.window]


def load_dog(root: Path, cfg: DogCodeConfig) -> DogData:
    skeleton = Skeleton.from_json(root / SKELETON_FILE)
    names = pose_names(skeleton)
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    frames = read_frames(root)
    state = frames["observation.state"].astype(np.float64)
    traj = frames["observation.root_trajectory"].astype(np.float64)
    neutral = neutral_pose(skeleton, state, np.hypot(traj[:, 3], traj[:, 4]))
    front_cols, rear_cols = front_columns(names), rear_columns(names)
    front, rear, kept = [], [], []
    step = 3 // cfg.dog_slowdown  # 60 fps frames per 20 fps frame
    for e in meta["episodes"]:
        ep = episode_frames(frames, e["episode_index"])
        selected = np.isin(episode_behaviours(ep, skeleton), cfg.dog_behaviours)
        pose = ep["observation.state"].astype(np.float64)
        for phase in range(step):
            for w, ok in zip(_windows(pose[phase::step], cfg), _windows(selected[phase::step], cfg)):
                if ok.all():
                    front.append(w[:, front_cols])
                    rear.append(w[:, rear_cols])
                    kept.append(e["episode_index"])
    return DogData(skeleton, names, np.stack(front), np.stack(rear), neutral, sorted(set(kept)))


def resample_tracks(
    positions: np.ndarray, rotations: np.ndarray, fps_in: float, fps_out: float
) -> tuple[np.ndarray, np.ndarray]:
    """Trackers on a new rate: positions linearly, rotations by slerp; the retained grid starts at 0."""
    n = len(positions)
    grid = np.arange(int(np.floor((n - 1) / fps_in * fps_out + 1e-6)) + 1) * fps_in / fps_out
    i = np.clip(np.floor(grid).astype(int), 0, max(n - 2, 0))
    w = (grid - i)[:, None] if n > 1 else np.zeros((len(grid), 1))
    j = np.minimum(i + 1, n - 1)
    pos = positions[i] + (positions[j] - positions[i]) * w[:, :, None]
    q = slerp(matrix_to_quat(rotations[i]), matrix_to_quat(rotations[j]), w[:, :, None])
    return pos, quat_to_matrix(q)


def mirror_tracks(positions: np.ndarray, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The left/right mirror image of a tracker sequence (y -> -y, left and right devices swapped)."""
    return positions[:, TRACKER_SWAP] @ MIRROR, MIRROR @ rotations[:, TRACKER_SWAP] @ MIRROR


def human_chains(body: np.ndarray, sitting: np.ndarray) -> np.ndarray:
    """NoR's input (T, 48): the canonical human's leg rotations, or arm rotations where R would be sitting."""
    canon = canonical_human()
    names = pose_names(canon)

    def cols(parts: tuple[str, ...]) -> list[int]:
        return [
            names.index(f"{side}{p}.rot6d.{k}")
            for side in ("Left", "Right")
            for p in parts
            if f"{side}{p}.rot6d.0" in names
            for k in range(6)
        ]

    legs, arms = body[:, cols(HUMAN_LEGS)], body[:, cols(("Shoulder", *HUMAN_ARMS[:3]))]
    return np.where(sitting[:, None] > 0.5, arms, legs)


SPLITS = ("train", "test", "styles")


def human_split(episode: dict, cfg: DogCodeConfig) -> str:
    """Where a human-vr-tracks episode belongs: ``test`` (a test clip), ``styles`` (a held-out walking style) or
    ``train`` (D^H)."""
    if episode["clip"] in cfg.test_clips:
        return "test"
    return "styles" if episode.get("style") in cfg.test_styles else "train"


def load_human(root: Path, cfg: DogCodeConfig, *, split: str = "train") -> list[HumanClip]:
    """The full-body human clips of one split (``human_split``) at ``cfg.fps``."""
    if split not in SPLITS:
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    frames = read_frames(root)
    fps_in = json.loads((root / "meta" / "info.json").read_text())["fps"]
    clips = []
    for e in meta["episodes"]:
        if e.get("vr_only") or human_split(e, cfg) != split:
            continue
        rows = np.nonzero(frames["episode_index"] == e["episode_index"])[0]
        rows = rows[np.argsort(frames["frame_index"][rows])]
        t = frames["observation.trackers"][rows].reshape(len(rows), len(TRACKERS), 9).astype(np.float64)
        pos, rot = resample_tracks(t[..., :3], rot6d_to_matrix(t[..., 3:]), fps_in, cfg.fps)
        body = frames["reference.pose"][rows].astype(np.float64)
        grid = np.clip(np.round(np.arange(len(pos)) * fps_in / cfg.fps).astype(int), 0, len(body) - 1)
        clips.append(HumanClip(e["clip"], float(cfg.fps), pos, rot, body[grid]))
    return clips


def intermediate_windows(
    clips: list[HumanClip], retargeter: Retargeter, cfg: DogCodeConfig, *, mirrored: bool = True
) -> np.ndarray:
    """D^I (or NoR's human chains) as (N, 60, 48) windows."""
    out = []
    for clip in clips:
        mirror = mirrored and cfg.uses_retargeter  # NoR reads the (unmirrored) body
        versions = [(clip.positions, clip.rotations)] + (
            [mirror_tracks(clip.positions, clip.rotations)] if mirror else []
        )
        for pos, rot in versions:
            r = retargeter.retarget(pos, rot, clip.fps)
            data = (
                r.poses[:, front_columns(retargeter.names)]
                if cfg.uses_retargeter
                else human_chains(clip.body, r.sitting)
            )
            out += _windows(data, cfg)
    return np.stack(out)
