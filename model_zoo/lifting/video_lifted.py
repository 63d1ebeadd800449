"""``motionhub/video-lifted-animal``: real 2D animal keypoints tracked, lifted to 3D by the store's STGNet and
retargeted onto AlienGo; projected held-out dog mocap beside them as a benchmark with ground truth.

A dataset kind of the lifting method (it needs the trained checkpoint ``motionhub/lifting-stgnet``), declared in
``method.py`` (``Method.dataset_kinds``). 30 fps (the rate of the real videos we have; the
15 fps horse tracks are lifted at 15 fps and interpolated to 30, the 60 fps mocap is taken every other frame).

Episodes (``../shared/data/video2d/SOURCES.md``):
- BADJA (MIT): the dog, horse, cat and cow clips (``dog``, ``dog-agility``, ``rs_dog``, ``horsejump-high``,
  ``horsejump-low``, ``cat_jump``, ``cows``), mapped with ``keypoints/badja.json``. Only ``rs_dog`` is labelled in
  every frame; the others every 3-5 frames: the frames between are missing detections that the tracker bridges, and
  ``observation.annotated`` marks the labelled ones. Frame rate not published: 30 fps assumed. Image size not stored:
  the smallest of 854 x 480, 1280 x 720, 1920 x 1080 and 3840 x 2160 that holds every label (estimated; in the meta).
- T-LEAP cow tracks (Apache-2.0), 20 clips, 1920 x 1080 (the repository's plotting default), 30 fps assumed.
- The Auburn horses' DeepLabCut tracks (CC BY-NC-ND 4.0: no converted copy may be shared) only with
  ``with_unpublishable``; the dataset is then marked unpublishable and ``motionhub datasets push`` refuses it.
- ``benchmark``: the lifting suite's held-out views (``model_zoo.lifting.data.held_out_views``: the clips the
  checkpoint's config held out of training, unmirrored, seen from held-out camera sectors), at 30 fps, with their
  ground-truth 3D (``reference.*``).

Per frame: the raw and tracked 2D (px, video-dog order; a missing raw point is 0 with ``observation.keypoints_seen``
0; a point the clip never shows is 0 in the tracked 2D too, and named in the episode's ``tracking``), the lifted 3D
in the camera and the ground frames, the ground truth in the camera frame where there is one
(``reference.has_truth``), and AlienGo (``hub.robots``): ``observation.state`` = base position, base quaternion
(x y z w), 12 joints (FL, FR, RL, RR x hip, thigh, calf); ``action`` = the 12 joint targets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from hub.constants import DATASET_REPO_IDS
from hub.datasets.kind_checks import BuiltDataset, ValidationReport
from hub.datasets.lerobot_io import Episode, state_feature
from hub.datasets.spec import DatasetKind, DatasetSpec, Source
from hub.errors import InputError
from hub.robots.quadruped import JOINT_NAMES, ROBOTS, load_quadruped
from hub.robots.quadruped_retarget import DogKeypoints, retargeter
from hub.skeleton import Skeleton
from model_zoo.lifting.keypoints import video_dog

__all__ = ["KIND", "NAME", "FPS"]

NAME = "video-lifted-animal"
FPS = 30
ROBOT = "aliengo"
BADJA_CLIPS = ("dog", "dog-agility", "rs_dog", "horsejump-high", "horsejump-low", "cat_jump", "cows")
IMAGE_SIZES = ((854, 480), (1280, 720), (1920, 1080), (3840, 2160))
SOURCES = {
    "badja": Source(
        "badja",
        "BADJA (benjiebob/BADJA @ 6ee5bcd)",
        "MIT",
        "B. Biggs, T. Roddick, A. Fitzgibbon, R. Cipolla. Creatures great and SMAL: Recovering the shape and motion "
        "of animals from video. ACCV 2018.",
    ),
    "tleap": Source(
        "tleap",
        "T-LEAP cow lameness keypoints (hrussel/lameness-detection)",
        "Apache-2.0",
        "H. Russello, R. van der Tol, M. Holzhauer, E. J. van Henten, G. Kootstra. Video-based automatic lameness "
        "detection of dairy cows using pose estimation and multiple locomotion traits. Comput. Electron. Agric. 223 "
        "(2024) 109040.",
    ),
    "auburn-horse": Source(
        "auburn-horse",
        "Auburn horse gait DeepLabCut tracks",
        "CC BY-NC-ND 4.0",
        "See ../shared/data/video2d/SOURCES.md (horse_dlc_gait_auburn).",
        publishable=False,
    ),
    "mann-dog": Source(
        "mann-dog",
        "AI4Animation MANN dog motion capture, projected through virtual cameras (the lifting benchmark)",
        "CC BY-NC 4.0",
        "He Zhang, Sebastian Starke, Taku Komura, Jun Saito. Mode-Adaptive Neural Networks for Quadruped Motion "
        "Control. ACM TOG 37(4), SIGGRAPH 2018.",
    ),
}


@dataclass(frozen=True)
class Clip2D:
    """A real 2D sequence on video-dog, on a dense timeline at ``fps``: pixels (NaN = missing), likelihoods."""

    clip: str
    source: str
    animal: str
    xy: np.ndarray  # (T, 16, 2)
    likelihood: np.ndarray  # (T, 16)
    annotated: np.ndarray  # (T,) bool: a label or detection exists in the frame
    fps: float
    image_size: tuple[int, int]
    image_size_known: bool
    truth_camera: np.ndarray | None = None  # (T, 16, 3), the benchmark's ground truth


def _estimated_size(xy: np.ndarray) -> tuple[int, int]:
    top = np.nanmax(xy.reshape(-1, 2), axis=0)
    return next(((w, h) for w, h in IMAGE_SIZES if top[0] <= w and top[1] <= h), IMAGE_SIZES[-1])


def badja_clips(folder: Path) -> list[Clip2D]:
    """The BADJA clips where the video-dog set applies, their labelled frames placed on a dense timeline."""
    from hub.formats import read_badja
    from model_zoo.lifting.keypoints import load_map, to_video_dog

    clips = []
    for name in BADJA_CLIPS:
        points = read_badja(folder / f"{name}.json")
        xy, lik = to_video_dog(points, load_map("badja"))
        frames = points.frame_numbers - points.frame_numbers.min()
        dense_xy = np.full((frames.max() + 1, *xy.shape[1:]), np.nan)
        dense_lik = np.zeros((frames.max() + 1, xy.shape[1]))
        dense_xy[frames], dense_lik[frames] = xy, lik
        annotated = np.zeros(len(dense_xy), bool)
        annotated[frames] = True
        animal = next(a for a in ("dog", "horse", "cat", "cow") if a in name or (a == "dog" and name == "rs_dog"))
        clips.append(
            Clip2D(f"badja/{name}", "badja", animal, dense_xy, dense_lik, annotated, 30.0, _estimated_size(xy), False)
        )
    return clips


def tleap_clips(folder: Path) -> list[Clip2D]:
    from hub.formats import read_tleap_csv
    from model_zoo.lifting.keypoints import load_map, to_video_dog

    clips = []
    for path in sorted(folder.glob("*.csv")):
        xy, lik = to_video_dog(read_tleap_csv(path), load_map("cow_tleap"))
        seen = np.isfinite(xy[..., 0]).any(axis=1)
        clips.append(Clip2D(f"tleap/{path.stem}", "tleap", "cow", xy, lik, seen, 30.0, (1920, 1080), False))
    return clips


def horse_clips(folder: Path) -> list[Clip2D]:
    from hub.formats import read_dlc
    from model_zoo.lifting.keypoints import load_map, to_video_dog

    clips = []
    for path in sorted(folder.glob("*.h5")):
        xy, lik = to_video_dog(read_dlc(path), load_map("horse_auburn"))
        seen = np.isfinite(xy[..., 0]).any(axis=1)
        name = path.stem.split("DLC_")[0]
        clips.append(Clip2D(f"auburn/{name}", "auburn-horse", "horse", xy, lik, seen, 15.0, (2208, 1242), True))
    return clips


def benchmark_clips(dog_mocap: Path, cfg) -> list[Clip2D]:
    """The held-out views (``held_out_views``) of the unmirrored clips that ``cfg`` (the lifting checkpoint's own
    config) held out of training, every other frame (30 fps)."""
    from model_zoo.lifting.data import held_out_views, load_clips

    views = held_out_views([c for c in load_clips(dog_mocap) if c.clip in cfg.test_clips and not c.mirrored], cfg)
    clips = []
    for k, v in enumerate(views):
        xy = v.pixels[::2]
        ones = np.ones(xy.shape[:2])
        size = (int(v.size[0]), int(v.size[1]))
        clips.append(
            Clip2D(
                f"benchmark/{v.clip}/view{k:03d}",
                "mann-dog",
                "dog",
                xy,
                ones,
                ones[:, 0] > 0,
                30.0,
                size,
                True,
                v.camera_points[::2],
            )
        )
    return clips


def _to_rate(values: np.ndarray, fps: float) -> np.ndarray:
    """(T, ...) values at ``fps`` linearly interpolated to ``FPS`` (the identity when equal)."""
    if round(fps) == FPS:
        return values
    t_from = np.arange(len(values)) / fps
    t_to = np.arange(0.0, t_from[-1] + 1e-9, 1.0 / FPS)
    flat = values.reshape(len(values), -1).astype(np.float64)
    out = np.stack([np.interp(t_to, t_from, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape(len(t_to), *values.shape[1:])


def episode_frames(clip: Clip2D, model) -> tuple[dict[str, np.ndarray], dict]:
    """The per-frame arrays of one episode and its meta figures."""
    from model_zoo.lifting.pipeline import lift_keypoints
    from model_zoo.lifting.tracking import TrackerConfig

    lifted = lift_keypoints(model, clip.xy, clip.likelihood, clip.image_size, clip.fps, TrackerConfig())
    seen = np.isfinite(clip.xy[..., 0]).astype(np.float64)
    raw = np.nan_to_num(clip.xy)
    per_frame = {
        "raw": raw,
        "seen": seen,
        "tracked": np.nan_to_num(lifted.tracked),  # a point never seen in the clip stays 0 (tracking.joints_never_seen)
        "camera": lifted.joints_camera,
        "world": lifted.joints_world,
        "annotated": clip.annotated.astype(np.float64),
        "truth": clip.truth_camera if clip.truth_camera is not None else np.zeros_like(lifted.joints_camera),
    }
    per_frame = {k: _to_rate(v, clip.fps) for k, v in per_frame.items()}
    per_frame["seen"] = (per_frame["seen"] > 0.5).astype(np.float64)
    per_frame["annotated"] = (per_frame["annotated"] > 0.5).astype(np.float64)
    dog = DogKeypoints.from_positions(video_dog().names, per_frame["world"], FPS)
    robot = retargeter(ROBOT).retarget(dog)
    motion = robot.motion
    n = motion.num_frames
    frames = {
        "observation.keypoints_2d_raw": per_frame["raw"].reshape(n, -1),
        "observation.keypoints_seen": per_frame["seen"],
        "observation.keypoints_2d_tracked": per_frame["tracked"].reshape(n, -1),
        "observation.joints_3d_camera": per_frame["camera"].reshape(n, -1),
        "observation.joints_3d": per_frame["world"].reshape(n, -1),
        "observation.annotated": per_frame["annotated"][:, None],
        "reference.joints_3d_camera": per_frame["truth"].reshape(n, -1),
        "reference.has_truth": np.full((n, 1), float(clip.truth_camera is not None)),
        "observation.state": np.concatenate([motion.root_positions, motion.root_rotations, motion.joint_angles], 1),
        "action": motion.joint_angles,
    }
    info = {
        "clip": clip.clip,
        "source": clip.source,
        "animal": clip.animal,
        "task": f"{clip.animal} ({clip.source})",
        "licence": SOURCES[clip.source].licence,
        "frames": n,
        "source_fps": clip.fps,
        "fps_known": clip.source in ("auburn-horse", "mann-dog"),
        "camera": {
            "image_size": list(clip.image_size),
            "image_size_known": clip.image_size_known,
            "pitch_down_deg_estimated": lifted.summary["ground"]["camera_pitch_down_deg"],
        },
        "annotated_frames": int(per_frame["annotated"].sum()),
        "ground_truth": clip.truth_camera is not None,
        "tracking": lifted.summary["tracking"],
        "bone_length_cv_mean": lifted.summary["bone_length_cv_mean"],
        "robot": robot.summary(),
    }
    return frames, info


def features() -> dict:
    names = video_dog().names
    xy = [f"{n}.{a}" for n in names for a in "xy"]
    xyz = [f"{n}.{a}" for n in names for a in "xyz"]
    return {
        "observation.keypoints_2d_raw": state_feature(xy),
        "observation.keypoints_seen": state_feature(list(names)),
        "observation.keypoints_2d_tracked": state_feature(xy),
        "observation.joints_3d_camera": state_feature(xyz),
        "observation.joints_3d": state_feature(xyz),
        "observation.annotated": state_feature(["annotated"]),
        "reference.joints_3d_camera": state_feature(xyz),
        "reference.has_truth": state_feature(["has_truth"]),
        "observation.state": state_feature(["x", "y", "z", "qx", "qy", "qz", "qw", *JOINT_NAMES]),
        "action": state_feature(list(JOINT_NAMES)),
    }


def standing_bones(points: np.ndarray) -> np.ndarray:
    """(16, 3) median bone vectors (child minus parent, in the dog's heading frame: x forward, y left, z up) of the
    upright frames (withers above 90 % of its 95th-percentile height) of (N, 16, 3) video-dog points."""
    kp = video_dog()
    withers, tail = points[:, kp.names.index("withers")], points[:, kp.names.index("tail_base")]
    upright = withers[:, 2] > 0.9 * np.percentile(withers[:, 2], 95)
    forward = withers[upright] - tail[upright]
    forward[:, 2] = 0.0
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    up = np.broadcast_to([0.0, 0.0, 1.0], forward.shape)
    frame = np.stack([forward, np.cross(up, forward), up], axis=-1)  # columns: x, y, z of the heading frame
    bones = np.zeros((len(kp.names), 3))
    for a, b in kp.edges:
        bones[b] = np.median(np.einsum("nji,nj->ni", frame, points[upright, b] - points[upright, a]), axis=0)
    return bones


def video_dog_skeleton(bones: np.ndarray) -> Skeleton:
    """The 16 video-dog points as a tree from the withers (the edges of ``video_dog.json``), rest offsets ``bones``
    (``standing_bones`` of the dog mocap)."""
    kp = video_dog()
    parents = [-1] * kp.num_joints
    for a, b in kp.edges:
        parents[b] = a
    order = [kp.root]
    while len(order) < kp.num_joints:
        order += [j for j in range(kp.num_joints) if parents[j] in order and j not in order]
    return Skeleton(
        tuple(kp.names[j] for j in order),
        tuple(-1 if parents[j] < 0 else order.index(parents[j]) for j in order),
        bones[order],
    )


def clip_lifter(home: Path) -> Callable[[Clip2D], list[tuple[dict, Episode]]]:
    """What each worker of a build makes once: the store's STGNet, lifting a clip into its episode."""
    from hub.store import HubStore
    from model_zoo.lifting.method import repo_id
    from model_zoo.registry import load_checkpoint

    model, _ = load_checkpoint(HubStore(home), repo_id("stgnet"))
    return partial(clip_episode, model)


def clip_episode(model, clip: Clip2D) -> list[tuple[dict, Episode]]:
    """A 2D clip tracked, lifted and retargeted: its one episode."""
    frames, info = episode_frames(clip, model)
    return [(info, Episode(task=info["task"], frames=frames))]


def video_lifted_spec(
    source: Path | None, *, clips: list[str] | None = None, store=None, with_unpublishable: bool = False
) -> DatasetSpec:
    """The dataset from the 2D folder ``source`` (``../shared/data/video2d``) and the store's STGNet and dog mocap."""
    import fnmatch

    from hub.store import HubStore
    from model_zoo.lifting.configuration import LiftingConfig
    from model_zoo.lifting.data import load_clips
    from model_zoo.lifting.method import repo_id
    from model_zoo.registry import load_checkpoint

    if source is None:
        raise InputError(f"{NAME} lifts real 2D keypoints: it needs ../shared/data/video2d (or --source); no demo")
    store = store or HubStore()
    model, revision = load_checkpoint(store, repo_id("stgnet"))
    items = badja_clips(source / "badja" / "joint_annotations") + tleap_clips(
        source / "cow_tleap_lameness" / "03_2023_keypoints"
    )
    if with_unpublishable:
        items += horse_clips(source / "horse_dlc_gait_auburn")
    dog_mocap = store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    items += benchmark_clips(dog_mocap, LiftingConfig.from_dict(model.config))
    if clips:
        items = [c for c in items if any(fnmatch.fnmatch(c.clip, p) for p in clips)]
    if not items:
        raise InputError(f"no clips match {clips}")
    robot = ROBOTS[ROBOT]
    spec = DatasetSpec(
        name=NAME,
        repo_id=DATASET_REPO_IDS[NAME],
        kind=NAME,
        robot_type=ROBOT,
        fps=FPS,
        features=features(),
        skeleton=video_dog_skeleton(standing_bones(np.concatenate([c.points for c in load_clips(dog_mocap)]))),
        units=items,
        make_episodes=partial(clip_lifter, store.root),
        sources={k: SOURCES[k] for k in dict.fromkeys(c.source for c in items)},
        from_demo=False,
        extra_meta={
            "keypoints": list(video_dog().names),
            "lifting_model": {"repo_id": repo_id("stgnet"), "revision": revision},
            "robot": {"name": ROBOT, "urdf": robot.urdf, "joint_names": list(JOINT_NAMES)},
            "state": "base position (m, world), base quaternion (x y z w), 12 joints (rad)",
            "world": "Z up, ground z = 0 (fitted through the lifted paws), metres",
            "camera_frame": "x right, y down, z forward (OpenCV), metres",
        },
    )

    return spec


def check_video_lifted(report: ValidationReport, dataset: BuiltDataset) -> None:
    """The kind's checks: the keypoint names, AlienGo's joints within its limits, unit base quaternions, truth where
    claimed."""
    names = video_dog().names
    report.add(
        "3D points are the 16 video-dog points in order",
        dataset.names("observation.joints_3d") == [f"{n}.{a}" for n in names for a in "xyz"],
        "",
    )
    frames = dataset.frames
    state = frames["observation.state"].astype(np.float64)
    robot = load_quadruped(ROBOT)
    joints = state[:, 7:]
    outside = (joints < robot.lower - 1e-5) | (joints > robot.upper + 1e-5)
    report.add("AlienGo joints within the URDF limits", not outside.any(), f"{int(outside.any(axis=1).sum())} frames")
    norms = np.linalg.norm(state[:, 3:7], axis=1)
    report.add(
        "base quaternions are unit",
        bool(np.all(np.abs(norms - 1) < 1e-3)),
        f"norms {norms.min():.4f}..{norms.max():.4f}",
    )
    meta_truth = {e["episode_index"]: e["ground_truth"] for e in dataset.meta["episodes"]}
    has = np.asarray(frames["reference.has_truth"]).reshape(-1) > 0.5
    stated = np.array([meta_truth[int(e)] for e in frames["episode_index"]])
    report.add("reference.has_truth agrees with each episode's ground_truth", bool(np.all(has == stated)), "")


def world_positions(frames: dict[str, np.ndarray], skeleton: Skeleton) -> np.ndarray:
    """(T, 16, 3) the lifted dog in the ground frame, in the skeleton's order."""
    points = frames["observation.joints_3d"].reshape(len(frames["observation.joints_3d"]), -1, 3)
    order = [video_dog().names.index(n) for n in skeleton.names]
    return points[:, order].astype(np.float64)


def view_robot(rec, root: Path, frames: dict[str, np.ndarray], fps: int) -> list[tuple[str, np.ndarray, str]]:
    """AlienGo with its meshes beside the lifted dog, and the tracked 2D keypoints on an upright image plane."""
    import rerun as rr

    from hub.paths import shared_data_dir
    from hub.rerun_robot import log_urdf_robot

    data = shared_data_dir()
    state = frames["observation.state"].astype(np.float64)
    beside = np.array([0.0, -1.0, 0.0])
    drawn = []
    if data is not None:
        spec = ROBOTS[ROBOT]
        base = state[:, :3] + beside
        log_urdf_robot(
            rec,
            "world/aliengo",
            data / spec.urdf,
            list(JOINT_NAMES),
            state[:, 7:],
            base,
            state[:, 3:7],
            fps,
            package_path=data / spec.package_path,
        )
        drawn.append(("world/aliengo", base, "AlienGo, retargeted from the lifted dog"))
    pixels = frames["observation.keypoints_2d_tracked"].reshape(len(state), -1, 2).astype(np.float64)
    plane = np.stack([np.zeros(pixels.shape[:2]), 1.0 + pixels[..., 0] / 1000.0, 1.5 - pixels[..., 1] / 1000.0], -1)
    for t in range(len(plane)):
        rec.set_time("frame", sequence=t)
        rec.log("world/keypoints_2d", rr.Points3D(plane[t], radii=0.01))
    drawn.append(("world/keypoints_2d", plane.mean(axis=1), "tracked 2D keypoints (1 px = 1 mm)"))
    return drawn


KIND = DatasetKind(
    NAME,
    "video2d",
    video_lifted_spec,
    check_video_lifted,
    world_positions,
    view_robot,
    view_label="the lifted dog",
    options=("store", "with_unpublishable"),
)
