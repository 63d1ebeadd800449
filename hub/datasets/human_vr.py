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
import json
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from hub.constants import DATASET_REPO_IDS
from hub.datasets.lerobot_io import Episode, state_feature
from hub.datasets.pose_features import pose_names, position_names
from hub.datasets.spec import DatasetSpec, Source
from hub.demo import DEMO_HUMAN_CLIPS, demo_human
from hub.errors import SourceFormatError
from hub.formats import read_asf_amc, read_bvh, read_deepmimic, read_h36m_expmap, read_vr_csv
from hub.formats.vr_csv import VrTracks
from hub.human_body import SOURCE_MAPS, TRACKERS, canonical_human, retarget_to_canonical, tracker_poses
from hub.kinematics import forward_kinematics
from hub.motion import Motion
from hub.rotations import matrix_to_rot6d, quat_to_matrix, quat_to_rot6d
from hub.transforms import resample, slerp

__all__ = ["human_vr_spec", "SOURCES", "check_human_vr", "expected_frames"]

NAME = "human-vr-tracks"
FPS = 30
MAX_VR_GAP_S = 0.25  # a VR device is "missing" across a gap in its samples longer than this
CMU_TERMS = (
    "CMU Graphics Lab Motion Capture Database terms: free to use and include in products; the data may not be resold"
)
CMU_CITE = "The data used in this project was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF EIA-0196217."
SOURCES: dict[str, Source] = {
    s.key: s
    for s in (
        Source(
            "bandai-namco",
            "Bandai-Namco-Research-Motiondataset 1 and 2 (BandaiNamcoResearchInc @ 74ead3b)",
            "CC BY-NC 4.0",
            "Kobayashi et al. Motion Capture Dataset for Practical Use of AI-based Motion Editing and Stylization. arXiv:2306.08861, 2023.",
        ),
        Source("cmu-131", "CMU mocap subject 131, cgspeed BVH (via yuki-koyama/bvh11 @ c907217)", CMU_TERMS, CMU_CITE),
        Source(
            "cmu-14",
            "CMU mocap subject 14 trial 30, original ASF/AMC (via szhou0202/cpsc478_Final_Proj @ 8e6ad1d)",
            CMU_TERMS,
            CMU_CITE,
        ),
        Source(
            "h36m",
            "Human3.6M, exponential-map release (via limaosen0/DMGNN @ 67048dd)",
            "Human3.6M research licence: research use only, no redistribution. NEVER publish a dataset or model containing it.",
            "Ionescu, Papava, Olaru, Sminchisescu. Human3.6M: Large Scale Datasets and Predictive Methods for 3D Human Sensing in Natural Environments. TPAMI 36(7), 2014.",
            publishable=False,
        ),
        Source(
            "reactidle",
            "ReActIdle genuine idle clips (Enekoassets/ReActIdle @ 90b0ac7)",
            "MIT",
            "Atxa Landa, Lazkano, Rodriguez, Rodriguez-Moreno, Irigoien. Evaluating Idle Animation Believability: a User Perspective. arXiv:2509.05023, 2025.",
        ),
        Source(
            "deepmimic",
            "DeepMimic reference motions (xbpeng/DeepMimic @ 1f915c5)",
            "MIT",
            "Peng, Abbeel, Levine, van de Panne. DeepMimic: Example-Guided Deep Reinforcement Learning of Physics-Based Character Skills. ACM TOG 37(4), 2018.",
        ),
        Source(
            "deepmimic-sie",
            "DeepMimic SIE clips (xbpeng/DeepMimic data/motions/sie)",
            "CC BY-NC 4.0 (c) 2021 Sony Interactive Entertainment",
            "Peng et al., DeepMimic, ACM TOG 37(4), 2018; clips (c) 2021 Sony Interactive Entertainment.",
        ),
        Source(
            "deepmimic-amass",
            "DeepMimic amass_* clips (xbpeng/DeepMimic data/motions/amass)",
            "not stated; retargeted from AMASS, whose licence restricts redistribution: not for publication",
            "Peng et al., DeepMimic, ACM TOG 37(4), 2018; Mahmood et al., AMASS, ICCV 2019.",
            publishable=False,
        ),
        Source(
            "kinematic-maze",
            "XR motion samples of the Kinematic Maze (cschell/kinematic-maze @ edefb66)",
            "CC BY-NC-SA 4.0 (collection); each excerpt also carries its source dataset's terms",
            "Schell, Nair, Schach, Foschum, Roth, Latoschik. Navigating the Kinematic Maze: Analyzing, Standardizing and Unifying XR Motion Datasets. IEEE VR 2024 workshops.",
        ),
        Source("demo", "motionhub procedural demo motions (not captured motion)", "CC0-1.0", "motionhub hub/demo.py"),
    )
}

CMU_131_TASKS = {"131_01": "start-walk-stop", "131_02": "start-walk-stop", "131_03": "start-hop-stop"}
DEEPMIMIC_TASKS = {
    "humanoid3d_walk": "walk",
    "humanoid3d_jog": "jog",
    "humanoid3d_run": "run",
    "amass_humanoid3d_ready_to_walk_mirror": "idle-to-walk",
    "amass_humanoid3d_walk_to_ready_mirror": "walk-to-idle",
    "sie_humanoid3d_run_left00": "run-turn-left",
    "sie_humanoid3d_run_right00": "run-turn-right",
}
VR_TASKS = {
    "who_is_alyx": "vr-half-life-alyx",
    "liebers_labstudy21_bowling": "vr-bowling",
    "rmiller_ball22": "vr-ball-throw",
    "moore_cross_domain23": "vr-assembly",
    "boxrr_beatsaber23": "vr-beat-saber",
    "vr_net": "vr-gameplay",
    "liebers_beatsaber23": "vr-beat-saber",
}


class Clip:
    """One source clip: an id (path under the source folder, no extension), its source, task and loader."""

    def __init__(
        self, clip_id: str, source: str, task: str, load: Callable[[], Motion | VrTracks], mapping: str | None, **info
    ) -> None:
        self.id, self.source, self.task, self.load, self.mapping, self.info = clip_id, source, task, load, mapping, info


def _stem(path: Path) -> str:
    name = path.name
    for ext in (".gz", ".bvh", ".txt", ".csv", ".amc"):
        name = name.removesuffix(ext)
    return name


def _bandai_clips(root: Path) -> list[Clip]:
    def labels(n: int, kind: str) -> list[str]:  # cfg/dataset-2_content_label.txt: "dataset-2_walk" per line
        return [line.split("_", 1)[1] for line in (root / "cfg" / f"dataset-{n}_{kind}_label.txt").read_text().split()]

    contents, styles = ({n: labels(n, kind) for n in (1, 2)} for kind in ("content", "style"))
    clips = []
    for folder in ("dataset-1", "dataset-2", "dataset-2-takes"):
        for path in sorted((root / folder).glob("*.bvh*")):
            n = 1 if folder == "dataset-1" else 2
            label = json.loads(path.with_name(_stem(path) + ".json").read_text())
            clips.append(
                Clip(
                    f"bandai_namco/{folder}/{_stem(path)}",
                    "bandai-namco",
                    contents[n][label["content"]],
                    lambda p=path: read_bvh(p),
                    "bandai",
                    style=styles[n][label["style"]],
                    file=str(path),
                )
            )
    return clips


def _clips(source: Path) -> list[Clip]:
    clips: list[Clip] = []
    if (source / "bandai_namco").is_dir():
        clips += _bandai_clips(source / "bandai_namco")
    for path in sorted((source / "cmu_subject131").glob("*.bvh")):
        clips.append(
            Clip(
                f"cmu_subject131/{path.stem}",
                "cmu-131",
                CMU_131_TASKS.get(path.stem, "walk"),
                lambda p=path: read_bvh(p),
                "cmu-bvh",
                file=str(path),
            )
        )
    for amc in sorted((source / "cmu_subject14").glob("*.amc")):
        clips.append(
            Clip(
                f"cmu_subject14/{amc.stem}",
                "cmu-14",
                "sit",
                lambda a=amc: read_asf_amc(a.with_name("14.asf"), a),
                "cmu-asf",
                file=str(amc),
            )
        )
    for path in sorted((source / "h36m_expmap").glob("S*/*.txt")):
        task = "sit-on-floor" if path.stem.startswith("sittingdown") else "sit"
        clips.append(
            Clip(
                f"h36m_expmap/{path.parent.name}/{path.stem}",
                "h36m",
                task,
                lambda p=path: read_h36m_expmap(p),
                "h36m",
                file=str(path),
            )
        )
    for path in sorted((source / "reactidle").glob("*.bvh")):
        clips.append(
            Clip(
                f"reactidle/{path.stem}",
                "reactidle",
                "idle",
                lambda p=path: read_bvh(p, root_offset="add"),
                "reactidle",
                file=str(path),
            )
        )
    for path in sorted((source / "deepmimic" / "motions").glob("*.txt")):
        if path.stem not in DEEPMIMIC_TASKS:
            continue
        key = (
            "deepmimic-sie"
            if path.stem.startswith("sie_")
            else "deepmimic-amass"
            if path.stem.startswith("amass_")
            else "deepmimic"
        )
        clips.append(
            Clip(
                f"deepmimic/{path.stem}",
                key,
                DEEPMIMIC_TASKS[path.stem],
                lambda p=path: read_deepmimic(p),
                "deepmimic",
                file=str(path),
            )
        )
    for path in sorted((source / "xr_motion_samples").glob("*.csv")):
        task = next((t for k, t in VR_TASKS.items() if path.name.startswith(k)), "vr")
        clips.append(
            Clip(
                f"xr_motion_samples/{path.stem}",
                "kinematic-maze",
                task,
                lambda p=path: read_vr_csv(p),
                None,
                file=str(path),
            )
        )
    return clips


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


def human_vr_spec(source: Path | None, *, clips: list[str] | None = None) -> DatasetSpec:
    """The dataset from the human folder ``source`` (all clips, or those matching ``clips`` patterns), or the demo motions."""
    skeleton = canonical_human()
    if source is None:
        items = [
            Clip(f"demo/{c}", "demo", c.replace("_", "-"), lambda c=c: demo_human(c), None, file="hub/demo.py")
            for c in DEMO_HUMAN_CLIPS
        ]
    else:
        items = _clips(source)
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
        episodes=iter(()),
        sources={k: SOURCES[k] for k in SOURCES if k in used},
        from_demo=source is None,
        extra_meta={
            "trackers": [
                {"name": t.name, "joint": t.joint, "offset_m": list(t.offset), "note": t.note} for t in TRACKERS
            ],
            "frame": "world, Z up, X forward, Y left, metres; orientations as 6D (first two matrix columns)",
        },
    )

    def episodes() -> Iterator[Episode]:
        for clip in items:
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
                info.update(
                    source_rate_hz=round(data.median_rate(), 2), source_duration_s=float(data.times[-1]), vr_only=True
                )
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
            spec.episode_info.append(info)
            yield Episode(task=clip.task, frames=frames)

    spec.episodes = episodes()
    return spec


def check_human_vr(report, skeleton, frames: dict, features: dict, meta: dict) -> None:
    """Validation of the human-vr-tracks kind (called by ``hub.datasets.validate``)."""
    from hub.datasets.validate import check_kinematics, pose_fk

    expected = features and features.get("reference.pose", {}).get("names") == pose_names(skeleton)
    report.add("feature names follow meta/skeleton.json", bool(expected), "")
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
