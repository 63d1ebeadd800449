"""``motionhub/human-vr-tracks``: what a VR user's six devices report, with the full body beside them.

The human side of Dog Code (D^H). Every full-body clip of ``../shared/data/human`` (Bandai Namco
with its extra takes, CMU 131 and 14, Human3.6M, ReActIdle, DeepMimic) is retargeted onto the
canonical human of ``hub.human_body`` and resampled to 30 fps; the six trackers (headset, two
controllers, pelvis, two feet) are fixed rigid offsets from their joints. The real 3-point VR
recordings of ``xr_motion_samples`` are episodes of their own, with the pelvis and foot trackers
(and the full body) marked missing, never invented.

| key | shape | what |
|---|---|---|
| observation.trackers | 54 | per tracker: position x, y, z (m, world, Z up) + orientation as 6D |
| observation.tracker_mask | 6 | 1 where the tracker has a value in this frame |
| reference.pose | 129 | canonical full body: 21 joints x 6D local rotation + Hips position (m, world) |
| reference.joint_positions | 78 | canonical full body: 26 points (21 joints + 5 End Sites; m, world) |
| reference.mask | 1 | 1 where the full body is known (0 in the real VR episodes) |

Choice: 30 fps (Bandai Namco's native rate, the largest source; Dog Code's 20 Hz models resample).
"""

from __future__ import annotations

import fnmatch
from pathlib import Path

import numpy as np

from hub.constants import DATASET_REPO_IDS
from hub.datasets.human_sources import SOURCES, Clip, source_clips
from hub.datasets.kind_checks import BuiltDataset, ValidationReport, check_kinematics
from hub.datasets.lerobot_io import Episode, state_feature
from hub.datasets.pose_features import pose_names, position_names
from hub.datasets.spec import DatasetKind, DatasetSpec, same_maker
from hub.demo import DEMO_HUMAN_CLIPS, demo_human
from hub.errors import SourceFormatError
from hub.formats.vr_csv import VrTracks
from hub.human_body import SOURCE_MAPS, TRACKERS, canonical_human, retarget_to_canonical, tracker_poses
from hub.kinematics import forward_kinematics, pose_fk
from hub.motion import Motion
from hub.rotations import matrix_to_rot6d, quat_to_matrix, quat_to_rot6d
from hub.skeleton import Skeleton
from hub.transforms import resample, slerp

__all__ = ["human_vr_spec", "check_human_vr", "world_positions", "expected_frames", "KIND"]

NAME = "human-vr-tracks"
FPS = 30
MAX_VR_GAP_S = 0.25  # a VR device is "missing" across a gap in its samples longer than this


def expected_frames(duration_s: float, fps: int = FPS) -> int:
    """Frames after resampling a clip of ``duration_s`` seconds to ``fps`` (``hub.transforms.resample``)."""
    return int(np.floor(duration_s * fps + 1e-6)) + 1


def _tracker_vector(positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """(T, 6 * 9): per tracker position (3) then 6D orientation (6)."""
    return np.concatenate([positions, matrix_to_rot6d(rotations)], axis=-1).reshape(len(positions), -1)


def body_frames(motion: Motion) -> dict[str, np.ndarray]:
    """Features of a canonical-skeleton motion at the dataset rate."""
    sk = motion.skeleton
    pos, world = forward_kinematics(sk, motion.rotations, motion.root_positions)
    t_pos, t_rot = tracker_poses(sk, pos, world)
    n = motion.num_frames
    return {
        "observation.trackers": _tracker_vector(t_pos, t_rot),
        "observation.tracker_mask": np.ones((n, len(TRACKERS))),
        "reference.pose": np.concatenate(
            [quat_to_rot6d(motion.rotations[:, sk.rotating]).reshape(n, -1), motion.root_positions], axis=1
        ),
        "reference.joint_positions": pos.reshape(n, -1),
        "reference.mask": np.ones((n, 1)),
    }


def vr_frames(tracks: VrTracks, skeleton) -> dict[str, np.ndarray]:
    """Features of a real 3-point recording: resampled to 30 fps; pelvis, feet and body masked."""
    grid = np.arange(expected_frames(float(tracks.times[-1]))) / FPS
    n = len(grid)
    positions = np.zeros((n, len(TRACKERS), 3))
    rotations = np.tile(np.eye(3), (n, len(TRACKERS), 1, 1))
    mask = np.zeros((n, len(TRACKERS)))
    for k, device in ((0, "head"), (1, "left_hand"), (2, "right_hand")):
        ok = tracks.valid[device]
        t, p, q = tracks.times[ok], tracks.positions[device][ok], tracks.rotations[device][ok]
        keep = np.r_[np.diff(t) > 0, True]  # repeated timestamps: keep the last sample
        t, p, q = t[keep], p[keep], q[keep]
        if len(t) < 2:
            continue
        i = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 2)
        w = np.clip((grid - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
        valid = (grid >= t[0]) & (grid <= t[-1]) & (t[i + 1] - t[i] <= MAX_VR_GAP_S)
        positions[valid, k] = (p[i] + (p[i + 1] - p[i]) * w[:, None])[valid]
        rotations[valid, k] = quat_to_matrix(slerp(q[i], q[i + 1], w[:, None]))[valid]
        mask[:, k] = valid
    return {
        "observation.trackers": _tracker_vector(positions, rotations),
        "observation.tracker_mask": mask,
        "reference.pose": np.zeros((n, 6 * int(skeleton.rotating.sum()) + 3)),
        "reference.joint_positions": np.zeros((n, 3 * skeleton.num_joints)),
        "reference.mask": np.zeros((n, 1)),
    }


def features(skeleton) -> dict:
    tracker_names = [f"{t.name}.{a}" for t in TRACKERS for a in ("x", "y", "z", *(f"rot6d.{k}" for k in range(6)))]
    return {
        "observation.trackers": state_feature(tracker_names),
        "observation.tracker_mask": state_feature([f"{t.name}.valid" for t in TRACKERS]),
        "reference.pose": state_feature(pose_names(skeleton)),
        "reference.joint_positions": state_feature(position_names(skeleton)),
        "reference.mask": state_feature(["body.valid"]),
    }


def clip_episodes(skeleton, clip: Clip) -> list[tuple[dict, Episode]]:
    """A human clip as one episode: a VR recording's trackers, or a body motion on ``skeleton`` and its trackers."""
    data = clip.load()
    info = {
        "clip": clip.id,
        "source": clip.source,
        "task": clip.task,
        "licence": SOURCES[clip.source].licence,
        "publishable": SOURCES[clip.source].publishable,
        **clip.info,
    }
    if isinstance(data, VrTracks):
        frames = vr_frames(data, skeleton)
        info.update(source_rate_hz=round(data.median_rate(), 2), source_duration_s=float(data.times[-1]), vr_only=True)
    else:
        body = data if clip.mapping is None else retarget_to_canonical(data, SOURCE_MAPS[clip.mapping])
        body = resample(body, FPS) if body.fps != FPS else body
        frames = body_frames(body)
        info.update(
            source_fps=data.fps,
            source_frames=data.num_frames,
            source_duration_s=data.duration,
            retarget_scale=body.meta.get("retarget_scale"),
            vr_only=False,
        )
    info["frames"] = len(frames["reference.mask"])
    return [(info, Episode(task=clip.task, frames=frames))]


def human_vr_spec(source: Path | None, *, clips: list[str] | None = None) -> DatasetSpec:
    """The dataset from the human folder ``source`` (all clips, or those matching ``clips`` patterns), or the demo motions."""
    skeleton = canonical_human()
    if source is None:
        items = [
            Clip(f"demo/{c}", "demo", c.replace("_", "-"), lambda c=c: demo_human(c), None, file="hub/demo.py")
            for c in DEMO_HUMAN_CLIPS
        ]
    else:
        items = source_clips(source)
        if clips:
            items = [c for c in items if any(fnmatch.fnmatch(c.id, pattern) for pattern in clips)]
        if not items:
            raise SourceFormatError(f"no clips found{' matching ' + ', '.join(clips) if clips else ''}", path=source)
    used = {c.source for c in items}
    spec = DatasetSpec(
        name=NAME,
        repo_id=DATASET_REPO_IDS[NAME],
        kind=NAME,
        robot_type="human_vr",
        fps=FPS,
        features=features(skeleton),
        skeleton=skeleton,
        units=items,
        make_episodes=same_maker(clip_episodes, skeleton),
        sources={k: SOURCES[k] for k in SOURCES if k in used},
        from_demo=source is None,
        extra_meta={
            "trackers": [
                {"name": t.name, "joint": t.joint, "offset_m": list(t.offset), "note": t.note} for t in TRACKERS
            ],
            "frame": "world, Z up, X forward, Y left, metres; orientations as 6D (first two matrix columns)",
        },
    )

    return spec


def check_human_vr(report: ValidationReport, dataset: BuiltDataset) -> None:
    """The checks of a human-vr-tracks build: names, masks, the reference body's FK, the trackers' rigid offsets."""
    skeleton, frames = dataset.skeleton, dataset.frames
    expected = dataset.names("reference.pose") == pose_names(skeleton)
    report.add("feature names follow meta/skeleton.json", expected, "")
    body = frames["reference.mask"].reshape(-1) > 0.5
    tmask = frames["observation.tracker_mask"]
    report.add(
        "masks are 0 or 1", bool(np.isin(tmask, (0, 1)).all() and np.isin(frames["reference.mask"], (0, 1)).all()), ""
    )
    if not expected or not body.any():
        return
    check_kinematics(
        report, skeleton, frames["reference.pose"][body], frames["reference.joint_positions"][body], "reference body"
    )
    n = int(body.sum())
    pos, world = pose_fk(skeleton, frames["reference.pose"][body])
    t_pos, t_rot = tracker_poses(skeleton, pos, world)
    stored = frames["observation.trackers"][body].reshape(n, len(TRACKERS), 9).astype(np.float64)
    err_p = float(np.abs(stored[..., :3] - t_pos).max())
    err_r = float(np.abs(stored[..., 3:] - matrix_to_rot6d(t_rot)).max())
    report.add(
        "trackers are fixed rigid offsets from their joints",
        err_p < 1e-4 and err_r < 1e-4,
        f"max position error {err_p:.2e} m, orientation {err_r:.2e}",
    )


def world_positions(frames: dict[str, np.ndarray], skeleton: Skeleton) -> np.ndarray:
    """(T, J, 3) world positions of the reference body (zeros where ``reference.mask`` is 0)."""
    return frames["reference.joint_positions"].reshape(-1, skeleton.num_joints, 3).astype(np.float64)


KIND = DatasetKind(
    NAME,
    "human",
    human_vr_spec,
    check_human_vr,
    world_positions,
    view_label="the human mocap its trackers (green) come from",
)
