"""``motionhub/dog-mocap``: the MANN dog motion capture (Zhang et al. 2018) as a LeRobot dataset.

One episode per BVH clip plus its mirrored copy (``episode.mirrored``), 60 fps. Task = the behaviour most of the
clip's frames show, measured (``behaviours``: lying, sitting, begging, paw raising, standing, walking, trotting,
running, jumping, by the hips' and neck's heights above the lowest paw, the front paw tips and the planar speed);
the clip's motion type from ``clips.csv`` (motion_imitation's name, ``dog_sit_stand00`` -> ``sit_stand``) is kept
beside it as ``source_task``, and each episode lists the fraction of its frames in each behaviour. Per frame:

| key | shape | what |
|---|---|---|
| observation.state | 129 | Dog Code pose (5.0.1): 21 joints x 6D local rotation (Hips in the root-centric frame) + Hips position (m, root-centric) |
| observation.root_trajectory | 6 | ground position x, y (m, world), heading (rad), planar velocity forward, left (m/s), yaw rate (rad/s) |
| observation.joint_positions | 81 | all 27 points (21 joints + 6 End Sites), m, root-centric |
| observation.foot_contacts | 4 | 1 where a toe is within 5 cm of the ground and slower than 0.4 m/s (LF, RF, LH, RH) |
| episode.mirrored | 1 | 1 for the mirrored copy of a clip |
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

from hub.constants import DATASET_REPO_IDS
from hub.datasets.kind_checks import BuiltDataset, ValidationReport, check_kinematics
from hub.datasets.lerobot_io import Episode, state_feature
from hub.datasets.pose_features import (
    ROOT_TRAJECTORY_NAMES,
    contacts,
    pose_names,
    pose_vector,
    position_names,
    root_trajectory,
)
from hub.datasets.spec import DatasetKind, DatasetSpec, Source, same_maker
from hub.demo import DEMO_DOG_CLIPS, demo_dog, dog_skeleton
from hub.dog import PAW_TIPS
from hub.errors import SourceFormatError
from hub.formats import read_bvh
from hub.motion import Motion
from hub.root_frame import to_root_centric, yaw_matrix
from hub.skeleton import Skeleton
from hub.transforms import mirror

__all__ = ["dog_mocap_spec", "motion_type", "behaviours", "episode_behaviours", "BEHAVIOURS", "world_positions", "KIND"]

NAME = "dog-mocap"
FPS = 60
MANN = Source(
    key="mann-dog",
    name="AI4Animation MANN dog motion capture (via Roudovic/MyMANN @ 5ce2364)",
    licence="CC BY-NC 4.0",
    citation="He Zhang, Sebastian Starke, Taku Komura, Jun Saito. Mode-Adaptive Neural Networks for Quadruped Motion Control. ACM TOG 37(4), SIGGRAPH 2018.",
)
DEMO = Source(
    key="demo",
    name="motionhub procedural demo motions (not captured motion)",
    licence="CC0-1.0",
    citation="motionhub hub/demo.py",
)


BEHAVIOURS = ("lying", "sitting", "begging", "paw_raising", "standing", "walking", "trotting", "running", "jumping")
LOW_HIPS_M = 0.30  # hips below this above the lowest paw: sitting, lying or begging (standing: 0.44-0.48)
SITTING_NECK_M = 0.30  # with the hips low, the neck above this: sitting (chest up), below: lying
RAISED_PAW_M = 0.15  # a front paw tip above this over the lowest paw is raised (clips.csv's measure)
AIRBORNE_M = 0.15  # every paw tip above the ground by this: jumping (in the air, or on a raised surface)
SPEEDS_MPS = (0.2, 1.5, 2.8)  # standing < walking < trotting < running (clips.csv's speed bands)


def behaviours(joint_positions: np.ndarray, planar_speed: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """What the dog does in each frame (T,) of ``BEHAVIOURS``, from its joint positions (T, J, 3; z up, the ground at
    0) and the planar speed of its root (T,) m/s. Heights are above the frame's lowest paw tip, so a dog standing on a
    box stands. In order: the speed band; with the hips low, sitting (neck high) or lying; one front paw raised while
    low or still: paw raising, both while low: begging (on the hind legs); all paws off the ground: jumping."""
    z = np.asarray(joint_positions)[..., 2]
    paws = z[:, [skeleton.index(n) for n in PAW_TIPS]]
    ground = paws.min(axis=1)
    hips, neck = (z[:, skeleton.index(n)] - ground for n in ("Hips", "Neck"))
    raised = (paws[:, :2] - ground[:, None] > RAISED_PAW_M).sum(axis=1)
    out = np.array(BEHAVIOURS[4:8], dtype=object)[np.searchsorted(SPEEDS_MPS, planar_speed, side="right")]
    low = hips < LOW_HIPS_M
    out[low] = np.where(neck[low] > SITTING_NECK_M, "sitting", "lying")
    out[(low | (planar_speed < SPEEDS_MPS[0])) & (raised == 1)] = "paw_raising"
    out[low & (raised == 2)] = "begging"
    out[ground > AIRBORNE_M] = "jumping"
    return out


def _dominant(labels: np.ndarray) -> tuple[str, dict[str, float]]:
    """The most frequent behaviour and the fraction of frames in each (those that occur, in BEHAVIOURS' order)."""
    fractions = {b: float(np.mean(labels == b)) for b in BEHAVIOURS if (labels == b).any()}
    return max(fractions, key=fractions.get), {b: round(f, 4) for b, f in fractions.items()}


def motion_type(clip_name: str) -> str:
    """``dog_sit_stand00`` -> ``sit_stand``; the task of a clip."""
    return re.sub(r"\d+$", "", re.sub(r"^dog_", "", clip_name)) or "unknown"


def read_clips_csv(source: Path) -> list[dict]:
    path = source / "clips.csv"
    if not path.exists():
        raise SourceFormatError(
            "clips.csv not found: the dog mocap folder must hold clips.csv and the <clip>.bvh.gz files", path=path
        )
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for n, row in enumerate(rows, start=2):
        for key in ("file", "clip", "clip_name_motion_imitation"):
            if key not in row:
                raise SourceFormatError(f"missing column {key!r}", path=path, line=1, field=key)
        if not (source / row["file"]).exists():
            raise SourceFormatError(f"names {row['file']}, which is not in {source}", path=path, line=n, field="file")
    return rows


def episode_frames(motion: Motion, mirrored: bool) -> dict[str, np.ndarray]:
    world = motion.positions()
    pose = to_root_centric(motion)
    return {
        "observation.state": pose_vector(motion, pose),
        "observation.root_trajectory": root_trajectory(pose, motion.fps),
        "observation.joint_positions": pose.positions.reshape(motion.num_frames, -1),
        "observation.foot_contacts": contacts(motion, list(PAW_TIPS), world),
        "episode.mirrored": np.full((motion.num_frames, 1), int(mirrored)),
    }


def features(skeleton) -> dict:
    return {
        "observation.state": state_feature(pose_names(skeleton)),
        "observation.root_trajectory": state_feature(ROOT_TRAJECTORY_NAMES),
        "observation.joint_positions": state_feature(position_names(skeleton)),
        "observation.foot_contacts": state_feature([f"{f}.contact" for f in PAW_TIPS]),
        "episode.mirrored": state_feature(["mirrored"], dtype="int64"),
    }


def clip_episodes(skeleton, first: str, item: tuple) -> list[tuple[dict, Episode]]:
    """A clip of the dog mocap (``(clip, load, info, source task)``) and its mirror, the behaviour measured on each."""
    clip, load, info, source_task = item
    motion = load()
    if motion.fps != FPS:
        raise SourceFormatError(f"clip {clip} is at {motion.fps} fps; the dog mocap is 60 fps", path=info["file"])
    if motion.skeleton.names != skeleton.names:
        raise SourceFormatError(f"clip {clip} has a different hierarchy than {first}", path=info["file"])
    made = []
    for mirrored, m in ((False, motion), (True, mirror(motion))):
        frames = episode_frames(m, mirrored)
        task, fractions = _dominant(episode_behaviours(frames, m.skeleton))
        licence = (DEMO if info["source"] == "demo" else MANN).licence
        info_m = {
            **info,
            "task": task,
            "source_task": source_task,
            "behaviours": fractions,
            "mirrored": mirrored,
            "frames": m.num_frames,
            "licence": licence,
        }
        made.append((info_m, Episode(task=task, frames=frames)))
    return made


def dog_mocap_spec(source: Path | None, *, clips: list[str] | None = None) -> DatasetSpec:
    """The dataset from the BVH folder ``source`` (all clips of clips.csv, or ``clips``), or the demo motions."""
    if source is None:
        skeleton = dog_skeleton()
        items = [
            (
                name,
                lambda name=name: demo_dog(name),
                {"clip": f"demo_{name}", "file": "hub/demo.py", "source": "demo"},
                name,
            )
            for name in DEMO_DOG_CLIPS
        ]
    else:
        rows = read_clips_csv(source)
        if clips:
            unknown = sorted(set(clips) - {r["clip"] for r in rows})
            if unknown:
                raise SourceFormatError(f"clips {unknown} are not in clips.csv", path=source / "clips.csv")
            rows = [r for r in rows if r["clip"] in clips]
        skeleton = read_bvh(source / rows[0]["file"]).skeleton
        items = [
            (
                r["clip"],
                lambda r=r: read_bvh(source / r["file"]),
                {
                    "clip": r["clip"],
                    "file": r["file"],
                    "source": MANN.key,
                    "clip_name_motion_imitation": r["clip_name_motion_imitation"],
                },
                motion_type(r["clip_name_motion_imitation"]),
            )
            for r in rows
        ]
    spec = DatasetSpec(
        name=NAME,
        repo_id=DATASET_REPO_IDS[NAME],
        kind=NAME,
        robot_type="dog",
        fps=FPS,
        features=features(skeleton),
        skeleton=skeleton,
        units=items,
        make_episodes=same_maker(clip_episodes, skeleton, items[0][0]),
        sources={"demo": DEMO} if source is None else {MANN.key: MANN},
        from_demo=source is None,
        extra_meta={
            "feet": list(PAW_TIPS),
            "root_frame": "Dog Code 5.0.1; smoothing sigma 0.1 s",
            "contacts": "height < 0.05 m and planar speed < 0.4 m/s",
        },
    )

    return spec


def check_dog_mocap(report: ValidationReport, dataset: BuiltDataset) -> None:
    """The checks of a dog-mocap build: feature names from the skeleton, FK of the poses reproduces the positions."""
    expected = {
        "observation.state": pose_names(dataset.skeleton),
        "observation.joint_positions": position_names(dataset.skeleton),
    }
    wrong = [k for k, names in expected.items() if dataset.names(k) != names]
    report.add("feature names follow meta/skeleton.json", not wrong, f"differ: {wrong}" if wrong else "")
    if not wrong:
        frames = dataset.frames
        check_kinematics(
            report, dataset.skeleton, frames["observation.state"], frames["observation.joint_positions"], "pose"
        )


def episode_behaviours(frames: dict[str, np.ndarray], skeleton: Skeleton) -> np.ndarray:
    """``behaviours`` of an episode's frames (the dataset's columns: root-centric joint positions, root trajectory)."""
    positions = frames["observation.joint_positions"].reshape(-1, skeleton.num_joints, 3).astype(np.float64)
    trajectory = frames["observation.root_trajectory"].astype(np.float64)
    return behaviours(positions, np.hypot(trajectory[:, 3], trajectory[:, 4]), skeleton)


def world_positions(frames: dict[str, np.ndarray], skeleton: Skeleton) -> np.ndarray:
    """(T, J, 3) world positions of an episode: the root-centric positions put back on its root trajectory."""
    local = frames["observation.joint_positions"].reshape(-1, skeleton.num_joints, 3).astype(np.float64)
    traj = frames["observation.root_trajectory"].astype(np.float64)
    origin = np.stack([traj[:, 0], traj[:, 1], np.zeros(len(traj))], axis=1)
    return np.einsum("tij,tkj->tki", yaw_matrix(traj[:, 2]), local) + origin[:, None]


KIND = DatasetKind(
    NAME,
    "quadruped/ai4animation_mann_dog_bvh",
    dog_mocap_spec,
    check_dog_mocap,
    world_positions,
    view_label="dog mocap",
)
