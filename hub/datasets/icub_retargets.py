"""``motionhub/icub-retargets``: human walking retargeted onto the 32-DoF iCub, as ADHERENT's data.

Every walking clip of ``../shared/data/human`` (Bandai Namco walks in all styles with their extra
takes, turns left and right, backward and sideways walks; CMU 131 start-walk-stop; the upright
walking stretches of CMU 14 between its sitting phases; the DeepMimic walk; the standing of ReActIdle's two
genuine idle clips, 101 s, MIT, the stillness a walking generator stops into; and the walking bouts of Ponton's two
VR-locomotion takes, CC BY-NC-SA 4.0, with the only sustained side-stepping, slow backward walking, turns on the
spot and starts and stops from standing, each bout a clip of its own: ``walking_bouts``), each also mirrored
(left and right swapped, the base orientation mirrored), retargeted by ``hub.robots.icub_retarget``
(WBGR + kinematically feasible base) onto ``iCubGazeboSimpleCollisionsV2_5_xsens.urdf``.
Runs, jogs, hops and dashes are left out: their flight phases break the one-contact assumption
of the feasible-base step (paper section VI). The DeepMimic AMASS-derived idle-to-walk clips are
left out too, so that the dataset stays publishable.

| key | shape | what |
|---|---|---|
| observation.state | 32 | joint positions, rad, ADHERENT order (``hub.robots.icub.ADHERENT_JOINTS``) |
| observation.joint_velocities | 32 | rad/s, (s[i] - s[i-1]) * fps as in ADHERENT's features (frame 0 copies frame 1) |
| observation.base_position | 3 | ``root_link`` origin, m, world (Z up, ground z = 0) |
| observation.base_orientation | 4 | ``root_link`` orientation, quaternion x y z w (its +x points backwards) |
| observation.feet_contacts | 2 | left, right: 1 when the foot's lowest vertex is within 5 mm of the ground |
| reference.joint_positions | 78 | the source human on the canonical skeleton (26 points, m, world; ``meta/skeleton.json``) |
| retarget.orientation_error_deg | 12 | per matched link: angle between the robot link and its target |
| retarget.ik_converged | 1 | 0 where the IK had not converged (the frame is kept, flagged and counted) |

Tasks are the walking type (``forward``, ``turn-left``, ``turn-right``, ``backward``,
``sideways-left``, ``sideways-right``, ``start-walk-stop``, ``walk-about``, ``standing``); a mirrored copy
takes the mirrored type. ``meta/icub.urdf`` is the URDF it was retargeted to.
"""

from __future__ import annotations

import fnmatch
from functools import partial
from pathlib import Path

import numpy as np

from hub.constants import DATASET_REPO_IDS
from hub.datasets.human_sources import BANDAI_FOLDERS, Clip, ponton_clips, source_clips
from hub.datasets.human_sources import SOURCES as HUMAN_SOURCES
from hub.datasets.kind_checks import BuiltDataset, ValidationReport
from hub.datasets.lerobot_io import Episode, state_feature
from hub.datasets.pose_features import position_names
from hub.datasets.spec import DatasetKind, DatasetSpec, EpisodeMaker
from hub.demo import demo_human
from hub.errors import MotionhubError, SourceFormatError
from hub.human_body import SOURCE_MAPS, canonical_human, retarget_to_canonical
from hub.motion import Motion
from hub.robots.icub import ADHERENT_JOINTS, FOOT_BOX, ICub, adherent_urdf
from hub.robots.icub_retarget import TARGET_SEGMENTS, WBGR, IcubMotion, RetargetConfig
from hub.transforms import mirror, resample

__all__ = ["icub_retargets_spec", "icub_frames", "check_icub", "walking_clips", "URDF_FILE", "canonical_walk", "KIND"]

NAME = "icub-retargets"
URDF_FILE = "meta/icub.urdf"
CONFIG = RetargetConfig()
# (source, source task) -> walking type; ReActIdle's genuine standing idle, so that a generator trained on it has
# standing to stop into (the walking clips hold almost none: no 2.2 s window whose base stays within 5 cm)
WALKING = {
    ("bandai-namco", "walk"): "forward",
    ("bandai-namco", "walk-turn-left"): "turn-left",
    ("bandai-namco", "walk-turn-right"): "turn-right",
    ("bandai-namco", "walk-back"): "backward",
    ("bandai-namco", "walk-left"): "sideways-left",
    ("bandai-namco", "walk-right"): "sideways-right",
    ("cmu-131", "start-walk-stop"): "start-walk-stop",
    ("cmu-14", "sit"): "walk-about",
    ("deepmimic", "walk"): "forward",
    ("reactidle", "idle"): "standing",
    ("ponton", "locomotion"): "start-walk-stop",
    ("ponton", "run-stop"): "start-walk-stop",
}
# Ponton's takes are minutes of mixed locomotion: cut into bouts (``walking_bouts``), each its own clip id
MIRRORED = {
    "turn-left": "turn-right",
    "turn-right": "turn-left",
    "sideways-left": "sideways-right",
    "sideways-right": "sideways-left",
}
UPRIGHT = 0.9  # CMU 14: upright = hips above 90 % of the clip's standing height (95th percentile)
# The episode's task, measured on the retargeted base (the card repeats these): the base velocity by central
# differences smoothed over SMOOTH_S; a frame is still below STILL_MPS; a moving frame's travel direction against the
# robot's facing (root_link -x) is forward < 22.5 deg, diagonal 22.5-67.5 or 112.5-157.5, sideways 67.5-112.5, backward
# >= 157.5. An episode is standing when it moves for less than MOVING_S, start-stop when at least START_STOP of its
# frames are still, a turn when its heading changes by TURN_DEG or more, else the direction most of its moving frames
# have.
SMOOTH_S, STILL_MPS, MOVING_S, START_STOP, TURN_DEG = 0.5, 0.15, 1.0, 0.2, 45.0
# walking_bouts: a take is cut in the middle of each still run of at least BOUT_CUT_S (hips speed, smoothed as above);
# a bout faster than RUN_MPS anywhere (running: its flight phases break the feasible-base step) or shorter than
# BOUT_MIN_S is left out
BOUT_CUT_S, RUN_MPS, BOUT_MIN_S = 1.0, 1.5, 2.0
BOUTS = ("ponton",)
DIRECTION_BINS = ((22.5, "forward"), (67.5, "diagonal"), (112.5, "sideways"), (157.5, "diagonal"), (180.1, "backward"))
MIN_STRETCH_S = 1.0


def walking_clips(source: Path, patterns: list[str] | None = None) -> list[Clip]:
    """The walking clips of the human folder ``source`` (optionally those matching ``patterns``), task = walking type."""
    every = source_clips(source, (*BANDAI_FOLDERS, "dataset-1-takes")) + ponton_clips(source)
    clips = [c for c in every if (c.source, c.task) in WALKING]
    for c in clips:
        c.task = WALKING[(c.source, c.task)]
    if patterns:
        clips = [c for c in clips if any(fnmatch.fnmatch(c.id, p) for p in patterns)]
    if not clips:
        raise SourceFormatError(
            f"no walking clips found{' matching ' + ', '.join(patterns) if patterns else ''}", path=source
        )
    return clips


def upright_stretches(human: Motion) -> list[tuple[int, int]]:
    """[start, stop) frame ranges of at least ``MIN_STRETCH_S`` where the hips are upright."""
    z = human.root_positions[:, 2]
    up = np.r_[False, z > UPRIGHT * np.percentile(z, 95), False]
    edges = np.flatnonzero(np.diff(up.astype(int)))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2]) if b - a >= MIN_STRETCH_S * human.fps]


def _ground_velocity(positions: np.ndarray, fps: float) -> np.ndarray:
    """(T, 2) ground velocity of ``positions`` (T, 3) by central differences, box-smoothed over ``SMOOTH_S``."""
    velocity = np.gradient(np.asarray(positions, dtype=np.float64)[:, :2], 1.0 / fps, axis=0)
    width = max(1, int(round(SMOOTH_S * fps)))
    kernel = np.ones(width) / width
    return np.column_stack([np.convolve(velocity[:, k], kernel, mode="same") for k in (0, 1)])


def walking_bouts(human: Motion) -> list[tuple[int, int]]:
    """[start, stop) frame ranges of a long take's walking bouts: cut in the middle of its still runs, runs left out
    (``BOUT_CUT_S``, ``RUN_MPS``, ``BOUT_MIN_S``); so each bout starts and ends standing where the take does."""
    speed = np.linalg.norm(_ground_velocity(human.root_positions, human.fps), axis=1)
    still = np.r_[False, speed < STILL_MPS, False]
    edges = np.flatnonzero(np.diff(still.astype(int)))
    cuts = [(a + b) // 2 for a, b in zip(edges[::2], edges[1::2]) if b - a >= BOUT_CUT_S * human.fps]
    bounds = sorted({0, *cuts, human.num_frames})
    return [
        (int(a), int(b))
        for a, b in zip(bounds[:-1], bounds[1:])
        if b - a >= BOUT_MIN_S * human.fps and speed[a:b].max() < RUN_MPS and speed[a:b].max() >= STILL_MPS
    ]


def travel_labels(base_positions: np.ndarray, base_quaternions: np.ndarray, fps: float) -> tuple[np.ndarray, ...]:
    """Per frame of a base trajectory: whether it moves (the smoothed speed at least ``STILL_MPS``), its travel
    direction against the robot's facing (a ``DIRECTION_BINS`` name) and the heading (rad, unwrapped)."""
    from hub.rotations import quat_to_matrix

    forward = -quat_to_matrix(np.asarray(base_quaternions, dtype=np.float64))[:, :2, 0]
    velocity = _ground_velocity(base_positions, fps)
    moving = np.linalg.norm(velocity, axis=1) >= STILL_MPS
    angle = np.degrees(np.abs(np.arctan2(np.cross(forward, velocity), (forward * velocity).sum(axis=1))))
    labels = np.array([next(name for edge, name in DIRECTION_BINS if a < edge) for a in angle])
    return moving, labels, np.unwrap(np.arctan2(forward[:, 1], forward[:, 0]))


def travel(base_positions: np.ndarray, base_quaternions: np.ndarray, fps: float) -> dict:
    """Seconds of each travel direction, still seconds and the heading change (deg) of a base trajectory."""
    moving, labels, heading = travel_labels(base_positions, base_quaternions, fps)
    seconds = {name: float(np.count_nonzero(moving & (labels == name)) / fps) for _, name in DIRECTION_BINS}
    return {
        "seconds": seconds,
        "still_s": float(np.count_nonzero(~moving) / fps),
        "heading_change_deg": float(np.degrees(heading[-1] - heading[0])),
    }


def measured_task(figures: dict, frames: int, fps: float) -> str:
    """forward, diagonal, sideways, backward, turn, start-stop or standing from ``travel``'s figures (thresholds above)."""
    if sum(figures["seconds"].values()) < MOVING_S:
        return "standing"
    if figures["still_s"] * fps / frames >= START_STOP:
        return "start-stop"
    if abs(figures["heading_change_deg"]) >= TURN_DEG:
        return "turn"
    return max(figures["seconds"], key=figures["seconds"].get)


def icub_frames(result: IcubMotion, human: Motion) -> dict[str, np.ndarray]:
    n = len(result.joints)
    velocities = np.diff(result.joints, axis=0, prepend=result.joints[:1]) * result.fps
    if n > 1:
        velocities[0] = velocities[1]
    return {
        "observation.state": result.joints,
        "observation.joint_velocities": velocities,
        "observation.base_position": result.base_position,
        "observation.base_orientation": result.base_quaternion,
        "observation.feet_contacts": result.contacts,
        "reference.joint_positions": human.positions().reshape(n, -1),
        "retarget.orientation_error_deg": result.orientation_error_deg,
        "retarget.ik_converged": result.converged.astype(np.float64)[:, None],
    }


def features() -> dict:
    return {
        "observation.state": state_feature(list(ADHERENT_JOINTS)),
        "observation.joint_velocities": state_feature([f"{j}.vel" for j in ADHERENT_JOINTS]),
        "observation.base_position": state_feature(["x", "y", "z"]),
        "observation.base_orientation": state_feature(["qx", "qy", "qz", "qw"]),
        "observation.feet_contacts": state_feature(["left", "right"]),
        "reference.joint_positions": state_feature(position_names(canonical_human())),
        "retarget.orientation_error_deg": state_feature(list(TARGET_SEGMENTS)),
        "retarget.ik_converged": state_feature(["converged"]),
    }


def quality(result: IcubMotion, human: Motion) -> dict:
    """Per-episode figures stored in ``meta/motionhub.json`` and quoted by the card."""
    path = np.linalg.norm(np.diff(result.base_position[:, :2], axis=0), axis=1).sum()
    human_path = np.linalg.norm(np.diff(human.root_positions[:, :2], axis=0), axis=1).sum()
    duration = (len(result.joints) - 1) / result.fps
    return {
        "ik_failed_frames": int((~result.converged).sum()),
        "ik_iterations_median": float(np.median(result.iterations)),
        "orientation_error_deg_median": float(np.median(result.orientation_error_deg)),
        "orientation_error_deg_p95": float(np.percentile(result.orientation_error_deg, 95)),
        "base_height_m": float(np.median(result.base_position[:, 2])),
        "walking_speed_mps": float(path / duration),
        "human_speed_mps": float(human_path / duration),
        "lowest_vertex_m": float(result.vertices[..., 2].min()),
    }


def canonical_walk(motion: Motion, mapping: str | None) -> Motion:
    """A source motion on the canonical human at the dataset rate."""
    body = motion if mapping is None else retarget_to_canonical(motion, SOURCE_MAPS[mapping])
    return resample(body, CONFIG.fps) if round(body.fps) != CONFIG.fps else body


def icub_retargets_spec(
    source: Path | None, *, clips: list[str] | None = None, urdf: Path | None = None
) -> DatasetSpec:
    """The dataset from the human folder ``source`` (all walking clips, or those matching ``clips``), or the demo walk."""
    urdf = Path(urdf) if urdf else adherent_urdf()
    if source is None:
        items = [Clip("demo/walk", "demo", "forward", lambda: demo_human("walk"), None, file="hub/demo.py")]
    else:
        items = walking_clips(source, clips)
    used = {c.source for c in items}
    spec = DatasetSpec(
        name=NAME,
        repo_id=DATASET_REPO_IDS[NAME],
        kind=NAME,
        robot_type="icub",
        fps=CONFIG.fps,
        features=features(),
        skeleton=canonical_human(),
        units=items,
        make_episodes=partial(clip_retargeter, urdf),
        sources={k: HUMAN_SOURCES[k] for k in HUMAN_SOURCES if k in used},
        from_demo=source is None,
        extra_meta={
            "joint_names": list(ADHERENT_JOINTS),
            "urdf": URDF_FILE,
            "urdf_source": urdf.name,
            "base_frame": "root_link (+x backwards, +z up)",
            "world": "Z up, ground z = 0, metres",
            "foot_box": FOOT_BOX,
            "orientation_targets": list(TARGET_SEGMENTS),
            "retarget_config": CONFIG.__dict__,
            "robot_licence": "BSD-3-Clause (ami-iit/paper_viceconte_2021_ral_adherent @ a06d4ba)",
        },
        extra_files={URDF_FILE: urdf},
    )

    return spec


def clip_retargeter(urdf: Path) -> EpisodeMaker:
    """What each worker of a build makes once: WBGR on the robot of ``urdf``, turning a clip into its episodes."""
    return partial(clip_episodes, WBGR(ICub(urdf), CONFIG))


def clip_episodes(wbgr: WBGR, clip: Clip) -> list[tuple[dict, Episode]]:
    """A walking clip (CMU 14: each upright stretch) and its mirror retargeted, the task measured on the result."""
    try:
        body = canonical_walk(clip.load(), clip.mapping)
    except MotionhubError as exc:
        raise SourceFormatError(
            f"cannot retarget this clip onto the canonical human: {exc}", path=clip.info.get("file", clip.id)
        ) from None
    if clip.source == "cmu-14":
        stretches = upright_stretches(body)
    elif clip.source in BOUTS:
        stretches = walking_bouts(body)
    else:
        stretches = [(0, body.num_frames)]
    made = []
    for start, stop in stretches:
        part = body.slice(start, stop)
        clip_id = f"{clip.id}/{start / body.fps:05.1f}-{stop / body.fps:05.1f}s" if clip.source in BOUTS else clip.id
        for mirrored in (False, True):
            human = mirror(part) if mirrored else part
            result = wbgr.retarget(human)
            source_task = MIRRORED.get(clip.task, clip.task) if mirrored else clip.task
            moved = travel(result.base_position, result.base_quaternion, result.fps)
            task = measured_task(moved, len(result.joints), result.fps)
            info = {
                "clip": clip_id,
                "source": clip.source,
                "task": task,
                "source_task": source_task,
                "travel_s": moved["seconds"],
                "still_s": moved["still_s"],
                "heading_change_deg": moved["heading_change_deg"],
                "mirrored": mirrored,
                "licence": HUMAN_SOURCES[clip.source].licence,
                "frames": len(result.joints),
                "clip_frames_50hz": [start, stop],
                **clip.info,
                **quality(result, human),
            }
            made.append((info, Episode(task=task, frames=icub_frames(result, human))))
    return made


def check_icub(report: ValidationReport, dataset: BuiltDataset) -> None:
    """Validation of the icub-retargets kind: names, limits, feet on the ground, a fixed contact point."""
    frames, root = dataset.frames, dataset.root
    names_ok = dataset.names("observation.state") == list(ADHERENT_JOINTS)
    report.add("joint names are ADHERENT's 32 in order", names_ok, "")
    try:
        robot = ICub(root / URDF_FILE)
    except SourceFormatError as exc:
        report.add(f"{URDF_FILE} loads", False, str(exc))
        return
    order = np.argsort(frames["index"], kind="stable")
    frames = {k: v[order] for k, v in frames.items()}
    joints = frames["observation.state"].astype(np.float64)
    outside = (joints < robot.lower - 1e-6) | (joints > robot.upper + 1e-6)
    report.add(
        "every joint within its URDF limits in every frame",
        not outside.any(),
        f"{int(outside.any(axis=1).sum())} frames outside, first joint {ADHERENT_JOINTS[int(np.argwhere(outside)[0][1])]}"
        if outside.any()
        else f"{len(joints)} frames",
    )
    vertices = world_vertices(
        robot, joints, frames["observation.base_position"], frames["observation.base_orientation"]
    )
    lowest = float(vertices[..., 2].min())
    report.add(
        "no foot below the ground by more than 1 cm", lowest > -0.01, f"lowest foot vertex {lowest * 1000:.1f} mm"
    )
    held, switched = support_motion(vertices, frames["episode_index"], frames["observation.feet_contacts"])
    worst = float(held.max()) if len(held) else 0.0
    rise = (
        f"; where another vertex of the foot takes over, the robot rises by p99 {np.percentile(switched, 99) * 1000:.1f} mm, max {switched.max() * 1000:.1f} mm"
        if len(switched)
        else ""
    )
    report.add(
        "in single support the contact point moves < 5 mm per frame",
        worst < 0.005,
        f"max {worst * 1000:.2g} mm over {len(held)} frames{rise}",
    )


def world_vertices(
    robot: ICub, joints: np.ndarray, base_position: np.ndarray, base_quaternion: np.ndarray
) -> np.ndarray:
    """(T, 8, 3) foot-rectangle corners in the world from stored joints and root_link poses (pinocchio FK)."""

    rot, origin = robot.urdf_root_in_world(base_position, base_quaternion)
    local = np.stack([robot.foot_vertices(q) for q in joints])
    return np.einsum("tij,tkj->tki", rot, local) + origin[:, None]


def support_motion(vertices: np.ndarray, episode: np.ndarray, contacts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Motion (m) of the previous frame's contact point in single support on the same foot, split into
    frames where it stays the contact point (held: zero by construction) and frames where another vertex
    of that foot becomes the lowest (re-anchoring: the robot rises by the new vertex's depth below ground)."""
    support = np.argmin(vertices[..., 2], axis=1)
    t = np.arange(1, len(vertices))
    single = (contacts[1:].sum(axis=1) == 1) & (contacts[:-1].sum(axis=1) == 1)
    same_foot = (episode[1:] == episode[:-1]) & (support[1:] // 4 == support[:-1] // 4) & single
    moved = np.linalg.norm(vertices[t, support[:-1]] - vertices[t - 1, support[:-1]], axis=-1)
    held = support[1:] == support[:-1]
    return moved[same_foot & held], moved[same_foot & ~held]


def world_positions(frames: dict[str, np.ndarray], skeleton) -> np.ndarray:
    """(T, J, 3) world positions of the source human (the canonical skeleton) that the iCub follows."""
    return frames["reference.joint_positions"].reshape(-1, skeleton.num_joints, 3).astype(np.float64)


def view_robot(rec, root: Path, frames: dict[str, np.ndarray], fps: int) -> list[tuple[str, np.ndarray, str]]:
    """The iCub with its meshes (``icub-models``' iCubGazeboV2_5, joints by name) moved by the stored joints and base."""
    from hub.rerun_robot import log_urdf_robot
    from hub.robots.icub import mesh_model

    robot, (urdf, package_path) = ICub(root / URDF_FILE), mesh_model()
    # the mesh model writes its limits with fewer digits, and float32 storage rounds: keep inside by 1e-5 rad
    angles = np.clip(frames["observation.state"].astype(np.float64), robot.lower + 1e-5, robot.upper - 1e-5)
    base = (
        frames["observation.base_position"].astype(np.float64),
        frames["observation.base_orientation"].astype(np.float64),
    )
    log_urdf_robot(rec, "world/icub", urdf, list(ADHERENT_JOINTS), angles, *base, fps, package_path=package_path)
    return [("world/icub", base[0], "iCub, retargeted from the human")]


# the source human is drawn 1 m to the robot's left
KIND = DatasetKind(
    NAME,
    "human",
    icub_retargets_spec,
    check_icub,
    world_positions,
    view_robot,
    (0.0, 1.0, 0.0),
    "the source human (1 m to the iCub's left)",
)
