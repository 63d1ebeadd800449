"""``motionhub eval run robot-retarget``: dog motion onto AlienGo (Imitation from Videos eqs. 24-25), measured.

Clips: the dog-mocap clips held out of lifting's training (``LiftingConfig.test_clips``: walk, run/trot, sit-stand,
turn, step-up jump; read from their BVH, their first 20 s), the walk's walking part alone (it starts lying down), and BADJA's ``rs_dog`` lifted by the store's STGNet (when it is there; its
image size and frame rate are not published, 1280 x 720 and 30 fps assumed as in the lifting suite).

Per clip: joints outside the URDF limits, frames over the velocity limits, the lowest toe (mm below the ground
is negative), toe skating in stance (``eval.metrics.foot_skating``) against the source's (its planted paw tips
lowered by their paw heights), the keypoint tracking error per keypoint (the first term of eq. 24, mm), the largest
joint difference between the whole clip and the clip retargeted from 10 random start offsets (deg), frames per
second (one thread), and the MuJoCo smoke test (``eval.physics``: torques against the limits, foot penetration,
tracking, pass), and the same smoke test of the HKU AlienGo video retargets for comparison. AMP files of two clips
against the HKU files: value ranges side by side.
"""

from __future__ import annotations

import datetime
import logging
import tempfile
import time
from pathlib import Path

import numpy as np

from eval.metrics import foot_skating
from eval.physics import replay
from eval.registry import SuiteResult, register_suite
from hub.errors import InputError, RepoNotFoundError
from hub.formats import read_amp_json, read_bvh
from hub.paths import shared_data_dir
from hub.rerun_views import Plot
from hub.robots.quadruped import HKU_VIDEO_RETARGETS, JOINT_NAMES, ROBOTS, write_motion
from hub.robots.quadruped_retarget import KEYPOINT_NAMES, DogKeypoints, QuadrupedRetarget, retargeter
from hub.store import HubStore

__all__ = ["robot_retarget_suite", "aliengo_drawing", "retarget_figures", "start_offset_deg", "amp_ranges"]

log = logging.getLogger("motionhub.eval")

BVH_DIR = "quadruped/ai4animation_mann_dog_bvh"
RS_DOG = "video2d/badja/joint_annotations/rs_dog.json"
ROBOT = "aliengo"
OFFSETS = 10
SKATING_RATIO = 2.0  # the goal: robot toe skating at most twice the source's
SEGMENTS = {"D1_008_KAN01_002 walking (frames 420-911)": ("D1_008_KAN01_002", 420, 911)}  # the walk without lying
AMP_CLIPS = (*SEGMENTS, "D1_010_KAN01_003")  # written as AMP files beside the HKU ones: walk, run
MAX_CLIP_FRAMES = 1200  # 20 s at 60 fps: the clips' first 20 s (the start-offset test retargets each 11 times)


def start_offset_deg(dog: DogKeypoints, full: QuadrupedRetarget, seed: int = 0) -> float:
    """The largest joint difference (deg) between ``full`` and the clip retargeted from ``OFFSETS`` random starts."""
    tool = retargeter(ROBOT)
    worst = 0.0
    for start in np.random.default_rng(seed).integers(1, max(dog.num_frames // 2, 2), OFFSETS):
        part = tool.retarget(dog.slice(int(start))).motion.joint_angles
        worst = max(worst, float(np.degrees(np.abs(part - full.motion.joint_angles[start:])).max()))
    return worst


def retarget_figures(dog: DogKeypoints, with_offsets: bool = True) -> tuple[dict, QuadrupedRetarget]:
    """Every figure of one clip (module docstring) and its retarget."""
    tool = retargeter(ROBOT)
    t0 = time.perf_counter()
    result = tool.retarget(dog)
    seconds = time.perf_counter() - t0
    robot = tool.robot
    joints = result.motion.joint_angles
    outside = (joints < robot.lower - 1e-9) | (joints > robot.upper + 1e-9)
    source_skate = foot_skating(dog.planted_toes(), dog.fps)
    robot_skate = foot_skating(result.toes_world, dog.fps)
    summary = result.summary()
    figures = {
        "frames": dog.num_frames,
        "fps": dog.fps,
        "keypoint_set": dog.keypoint_set,
        "scale": summary["scale"],
        "converged_fraction": summary["converged_fraction"],
        "frames_not_converged": summary["frames_not_converged"],
        "joint_values_outside_limits": int(outside.sum()),
        "velocity_limit_exceeded": summary["velocity_limit_exceeded"],
        "lowest_toe_mm": summary["lowest_toe_mm"],
        "toe_skating": {"robot": round(robot_skate, 4), "source": round(source_skate, 4)},
        "keypoint_error_mm": summary["keypoint_error_mm"],
        "frames_per_s": round(dog.num_frames / seconds, 1),
    }
    if with_offsets:
        figures["start_offset_max_deg"] = round(start_offset_deg(dog, result), 5)
    figures["physics"] = replay(robot, result.motion).summary()
    return figures, result


def amp_ranges(motion) -> dict:
    """Value ranges of an AMP motion (legs FL, FR, RL, RR): base height, joints per kind, toe heights in the base
    frame (m, rad)."""
    joints = motion.joint_angles.reshape(-1, 4, 3)
    toes = motion.toe_positions.reshape(-1, 4, 3)

    def span(values):
        return [round(float(np.min(values)), 3), round(float(np.max(values)), 3)]

    return {
        "frames": motion.num_frames,
        "fps": motion.fps,
        "base_height_m": span(motion.root_positions[:, 2]),
        "hip_rad": span(joints[..., 0]),
        "thigh_rad": span(joints[..., 1]),
        "calf_rad": span(joints[..., 2]),
        "toe_height_in_base_m": span(toes[..., 2]),
        "toe_forward_in_base_m": span(toes[..., 0]),
    }


def _rs_dog(store: HubStore, data: Path) -> DogKeypoints | None:
    from model_zoo.lifting.method import repo_id
    from model_zoo.lifting.pipeline import lift_file
    from model_zoo.registry import load_checkpoint

    if not (data / RS_DOG).is_file():
        return None
    try:
        model, _ = load_checkpoint(store, repo_id("stgnet"))
    except RepoNotFoundError as exc:
        log.info("the lifted rs_dog is skipped: %s", exc)
        return None
    lifted = lift_file(model, data / RS_DOG, (1280, 720), 30.0)
    return DogKeypoints.from_positions(lifted.names, lifted.joints_world, lifted.fps)


@register_suite("robot-retarget")
def robot_retarget_suite(store: HubStore) -> SuiteResult:
    """Dog motion onto AlienGo: limits, ground, skating, tracking, start offsets, physics, AMP layout."""
    data = shared_data_dir()
    if data is None:
        raise InputError("the dog clips and robot models are in ../shared/data, which is absent")
    clips, drawn, series, amp_motions = clip_figures(store, data)
    hku_physics = {
        path.stem: replay(retargeter(ROBOT).robot, read_amp_json(path, leg_order="FL_FR_RL_RR")).summary()
        for path in sorted((data / HKU_VIDEO_RETARGETS).glob("*.txt"))
    }
    results = {
        "robot": ROBOT,
        "urdf": ROBOTS[ROBOT].urdf,
        "config": retargeter(ROBOT).config.__dict__,
        "clips": clips,
        "physics_pass_share": round(float(np.mean([f["physics"]["passed"]["all"] for f in clips.values()])), 3),
        "amp_side_by_side": _amp_side_by_side(amp_motions, data),
        "physics_of_the_hku_files": hku_physics,
        "keypoints": list(KEYPOINT_NAMES),
        "evaluated_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    rows = _clip_rows(clips) + _hku_rows(hku_physics)
    rows.append(("physics smoke test: clips passing all three", results["physics_pass_share"], "share"))
    plot = Plot(
        "plots/toe_height",
        "toe heights: AlienGo against the dog",
        "m",
        "each toe's lowest point; the dog's paw tips lowered by their planted heights",
    )
    return SuiteResult(
        "robot-retarget",
        results,
        rows,
        skeletons=drawn,
        series=series,
        series_fps=60,
        checks=_checks(clips),
        plots=[plot],
    )


def clip_figures(store: HubStore, data: Path) -> tuple[dict, list, dict, dict]:
    """``retarget_figures`` of each held-out clip (its first 20 s), the walking segment and the lifted ``rs_dog``, one
    thread each; the segment's drawing and toe heights, and the motions written as AMP files."""
    from threadpoolctl import threadpool_limits

    from model_zoo.lifting.configuration import LiftingConfig

    clips, drawn, series, amp_motions = {}, [], {}, {}
    with threadpool_limits(1):
        pieces = {clip: (clip, 0, MAX_CLIP_FRAMES) for clip in LiftingConfig().test_clips} | SEGMENTS
        for name, (clip, start, stop) in pieces.items():
            motion = read_bvh(data / BVH_DIR / f"{clip}.bvh.gz")
            motion = motion.slice(start, min(motion.num_frames, stop))
            dog = DogKeypoints.from_positions(motion.skeleton.names, motion.positions(), motion.fps)
            clips[name], result = retarget_figures(dog)
            if name in AMP_CLIPS:
                amp_motions[name] = result.motion
            if name in SEGMENTS:
                _draw(drawn, series, motion, dog, result, data)
        rs_dog = _rs_dog(store, data)
        if rs_dog is not None:
            clips["badja_rs_dog_lifted"], _ = retarget_figures(rs_dog)
    return clips, drawn, series, amp_motions


def _clip_rows(clips: dict) -> list[tuple]:
    rows = []
    for name, f in clips.items():
        skating, physics = f["toe_skating"], f["physics"]
        rows += [
            (f"{name}: lowest toe", f["lowest_toe_mm"], "mm (negative: below the ground)"),
            (f"{name}: toe skating robot / source", f"{skating['robot']} / {skating['source']}", "fraction"),
            (f"{name}: keypoint error max", f["keypoint_error_mm"]["max"], "mm"),
            (f"{name}: velocity-limit frames", len(f["velocity_limit_exceeded"]["frames"]), "frames"),
            (f"{name}: start-offset difference", f.get("start_offset_max_deg", "-"), "deg"),
            (f"{name}: torque peak / limit", physics["torque_peak_over_limit"], "ratio"),
            (f"{name}: foot penetration", physics["penetration_mm"], "mm"),
            (f"{name}: physics pass", str(physics["passed"]["all"]), "torque, penetration, tracking"),
        ]
    return rows


def _hku_rows(hku_physics: dict) -> list[tuple]:
    return [
        (
            f"HKU video retarget {name} (the authors'): torque peak / limit, penetration, pass",
            f"{f['torque_peak_over_limit']}, {f['penetration_mm']} mm, {f['passed']['all']}",
            "for comparison",
        )
        for name, f in hku_physics.items()
    ]


def _checks(clips: dict) -> dict[str, bool]:
    checks = {}
    for name, f in clips.items():
        checks[f"{name}: joints within the URDF limits"] = f["joint_values_outside_limits"] == 0
        checks[f"{name}: lowest toe above -5 mm"] = f["lowest_toe_mm"] > -5.0
        checks[f"{name}: start offsets agree within 1 deg"] = f.get("start_offset_max_deg", 0.0) < 1.0
        checks[f"{name}: toe skating at most {SKATING_RATIO:g}x the source's"] = (
            f["toe_skating"]["robot"] <= SKATING_RATIO * f["toe_skating"]["source"] + 0.01
        )
    return checks


def _amp_side_by_side(motions: dict, data: Path) -> dict:
    """The retargeted ``motions`` written as AMP files and read back, beside the HKU AlienGo files' value ranges."""
    out = {"hku": {}, "ours": {}}
    for path in sorted((data / HKU_VIDEO_RETARGETS).glob("*.txt")):
        out["hku"][path.stem] = amp_ranges(read_amp_json(path, leg_order="FL_FR_RL_RR"))
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, motion) in enumerate(motions.items()):
            path = Path(tmp) / f"{k}.txt"
            write_motion(retargeter(ROBOT).robot, motion, path, leg_order="FL_FR_RL_RR")
            out["ours"][name] = amp_ranges(read_amp_json(path, leg_order="FL_FR_RL_RR"))
    return out


def aliengo_drawing(motion, label: str, data: Path, offset: np.ndarray) -> dict:
    """What a report draws of an AlienGo motion (``RobotMotion``, legs FL, FR, RL, RR): the robot with its meshes,
    moved by ``offset`` (m)."""
    spec = ROBOTS["aliengo"]
    return {
        "path": "world/aliengo",
        "label": label,
        "urdf": data / spec.urdf,
        "package_path": data / spec.package_path,
        "joints": list(JOINT_NAMES),
        "angles": motion.joint_angles,
        "base_positions": motion.root_positions + offset,
        "base_rotations": motion.root_rotations,
        "fps": motion.fps,
    }


def _draw(drawn: list, series: dict, motion, dog: DogKeypoints, result: QuadrupedRetarget, data: Path) -> None:
    """The source dog and AlienGo with its meshes side by side, and the toe heights of both."""
    beside = np.array([0.0, -1.0, 0.0])
    drawn.append(
        {
            "path": "world/dog",
            "label": "dog mocap (held out)",
            "skeleton": motion.skeleton,
            "positions": motion.positions()[: result.motion.num_frames],
            "fps": motion.fps,
        }
    )
    drawn.append(aliengo_drawing(result.motion, "AlienGo (retargeted)", data, beside))
    planted = dog.planted_toes()
    for k, name in enumerate(KEYPOINT_NAMES[4:]):
        series[f"plots/toe_height/aliengo {name}"] = result.toes_world[:, k, 2]
        series[f"plots/toe_height/dog {name}"] = planted[:, k, 2]
