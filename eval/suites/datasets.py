"""``motionhub eval run datasets``: sanity figures of the built datasets and a check that the
GMM-Mahalanobis score orders motions as it should.
- Split: the dog clips sorted by name, every 5th held out (both the clip and its mirror), the
  GMMs fitted on the rest and stored in the hub store (``motionhub/dog-gmm-*``).
- Scores of the held-out clips: as captured; with noise on every joint rotation (each local
  rotation composed with a random rotation whose rotation vector is N(0, 0.1 rad) per axis,
  i.e. about 10 degrees); and "stiff": the front legs locked straight (ForeArm and Hand local
  rotations set to the rest pose, which is straight for the MANN skeleton) so that they swing
  only at the shoulder, as a naive IK animation would move them. Expected: real < noisy, stiff.
- Foot skating of the mocap (dog paws; human toe tips), synchrony of a motion with itself.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass

import numpy as np

from eval.gmm import fit_dog_gmms, score_plot
from eval.metrics import foot_skating
from eval.registry import SuiteResult, register_suite
from eval.suites.robot_retarget import aliengo_drawing
from eval.synchrony import limb_synchrony
from hub.constants import DATASET_REPO_IDS, MOTIONHUB_META_FILE
from hub.datasets.dog_mocap import world_positions as dog_world_positions
from hub.datasets.frames import episode_frames, read_frames
from hub.errors import MotionhubError, RepoNotFoundError
from hub.formats import read_amp_json
from hub.kinematics import pose_fk
from hub.paths import shared_data_dir
from hub.robots.quadruped import HKU_VIDEO_RETARGETS
from hub.rotations import axis_angle_to_matrix, matrix_to_rot6d, rot6d_to_matrix
from hub.skeleton import Skeleton
from hub.store import HubStore, content_revision

__all__ = ["datasets_suite", "DatasetsSuiteConfig", "perturb"]

log = logging.getLogger("motionhub.eval")


@dataclass
class DatasetsSuiteConfig:
    holdout_every: int = 5
    noise_rad: float = 0.1
    seed: int = 0
    max_samples: int = 50_000
    max_window_samples: int = 10_000
    max_iter: int = 100


def perturb(
    state: np.ndarray, names: list[str], *, noise_rad: float = 0.0, stiff: bool = False, seed: int = 0
) -> np.ndarray:
    """Dog Code poses (T, 129) with noise on every joint rotation and/or the front legs locked straight."""
    out = np.array(state, dtype=np.float64)
    joints = sorted({n.split(".")[0] for n in names if ".rot6d." in n}, key=lambda j: names.index(f"{j}.rot6d.0"))
    rng = np.random.default_rng(seed)
    for joint in joints:
        cols = [names.index(f"{joint}.rot6d.{k}") for k in range(6)]
        mats = rot6d_to_matrix(out[:, cols])
        if noise_rad:
            mats = mats @ axis_angle_to_matrix(rng.normal(0.0, noise_rad, size=(len(out), 3)))
        if stiff and any(joint == f"{side}{part}" for side in ("Left", "Right") for part in ("ForeArm", "Hand")):
            mats = np.tile(np.eye(3), (len(out), 1, 1))
        out[:, cols] = matrix_to_rot6d(mats)
    return out


@register_suite("datasets")
def datasets_suite(store: HubStore, cfg: DatasetsSuiteConfig | None = None) -> SuiteResult:
    """GMM-Mahalanobis fits of the dog mocap (**written into the store**: ``eval.gmm.fit_dog_gmms``) and their sanity
    checks, foot skating, synchrony, the HKU AlienGo retarget."""
    cfg = cfg or DatasetsSuiteConfig()
    dog_root = store.existing_dataset_dir(DATASET_REPO_IDS["dog-mocap"])
    meta = json.loads((dog_root / MOTIONHUB_META_FILE).read_text())
    info = json.loads((dog_root / "meta/info.json").read_text())
    names = info["features"]["observation.state"]["names"]
    skeleton = Skeleton.from_json(dog_root / "meta/skeleton.json")
    frames = read_frames(dog_root)
    revisions = {DATASET_REPO_IDS["dog-mocap"]: content_revision(dog_root)}
    held, train, test = held_out_split(meta, cfg.holdout_every)
    gmms = fit_dog_gmms(
        store,
        frames,
        names,
        train,
        revisions[DATASET_REPO_IDS["dog-mocap"]],
        seed=cfg.seed,
        max_iter=cfg.max_iter,
        max_samples=cfg.max_samples,
        max_window_samples=cfg.max_window_samples,
    )
    states = held_out_states(frames, test, names, cfg)
    results: dict = {
        "split": {"held_out_clips": sorted(held), "train_episodes": len(train), "test_episodes": len(test)},
        "gmm": {name: gmm_figures(gmm, states, names) for name, gmm in gmms.items()},
        "noise_rad": cfg.noise_rad,
    }
    rows = [
        (f"{g} score, held-out {v}", round(f[v], 3), "Mahalanobis") for g, f in results["gmm"].items() for v in states
    ]
    checks = {
        f"{g}: real < noisy and real < stiff": f["real"] < min(f["noisy"], f["stiff"])
        for g, f in results["gmm"].items()
    }
    world = [dog_world_positions(episode_frames(frames, e), skeleton) for e in test]
    mocap, mocap_rows, mocap_checks = dog_mocap_figures(world, skeleton, info["fps"])
    results |= mocap
    rows += mocap_rows
    checks |= mocap_checks
    series = {f"metrics/{g}/{v}": gmm.score_motion(states[v][0], names) for g, gmm in gmms.items() for v in states}
    plots = [score_plot(f"metrics/{g}", g) for g in gmms]
    stiff = {
        **episode_frames(frames, test[0]),
        "observation.joint_positions": _fk_positions(skeleton, states["stiff"][0]),
    }
    drawn = _drawn_dogs(skeleton, world[0], dog_world_positions(stiff, skeleton), info["fps"])
    _human_figures(store, results, rows, drawn, revisions)
    _hku_aliengo_figures(results, rows, drawn)
    return SuiteResult("datasets", results, rows, drawn, series, info["fps"], revisions, checks, plots=plots)


def held_out_split(meta: dict, every: int) -> tuple[set[str], list[int], list[int]]:
    """The dog clips sorted by name, every ``every``-th held out with its mirror: (held-out clips, train episodes,
    test episodes)."""
    clips = sorted({e["clip"] for e in meta["episodes"]})
    if len(clips) < 2:
        raise MotionhubError("the datasets suite needs a dog-mocap build with at least 2 clips (one is held out)")
    held = {c for i, c in enumerate(clips) if i % every == every - 1} or {clips[-1]}
    test = [e["episode_index"] for e in meta["episodes"] if e["clip"] in held]
    train = [e["episode_index"] for e in meta["episodes"] if e["clip"] not in held]
    return held, train, test


def held_out_states(frames: dict, test: list[int], names: list[str], cfg: DatasetsSuiteConfig) -> dict[str, list]:
    """The held-out episodes' poses as captured, noisy and stiffened (module docstring)."""
    states = {"real": [], "noisy": [], "stiff": []}
    for e in test:
        state = episode_frames(frames, e)["observation.state"]
        states["real"].append(state)
        states["noisy"].append(perturb(state, names, noise_rad=cfg.noise_rad, seed=cfg.seed + e))
        states["stiff"].append(perturb(state, names, stiff=True))
    return states


def gmm_figures(gmm, states: dict[str, list], names: list[str]) -> dict:
    """The mean score of each kind of held-out pose under ``gmm``, and what the fit was."""
    scores = {v: float(np.mean(np.concatenate([gmm.score_motion(s, names) for s in states[v]]))) for v in states}
    return {
        **scores,
        "window_fps": gmm.config.window_fps if gmm.config.window > 1 else None,
        "fitted_samples": gmm.config.fitted_samples,
    }


def dog_mocap_figures(world: list[np.ndarray], skeleton: Skeleton, fps: float) -> tuple[dict, list, dict]:
    """Paw skating of the held-out mocap (its world positions, per episode) and a paw's synchrony with itself."""
    feet = [skeleton.index(n) for n in ("LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end")]
    skate = foot_skating(np.concatenate([w[:, feet] for w in world]), fps)
    sync = limb_synchrony(world[0][:, feet[0]], fps, world[0][:, feet[0]], fps)
    results = {
        "dog_foot_skating": {"fraction": skate, "height_m": 0.05, "speed_mps": 0.5},
        "dog_self_synchrony": sync.as_dict(),
    }
    rows = [
        ("dog paw skating (held-out mocap; < 5 cm and > 0.5 m/s)", round(skate, 4), "fraction of contact frames"),
        (
            "dog front-left paw synchrony with itself: precision / recall",
            f"{sync.precision:.2f} / {sync.recall:.2f}",
            "",
        ),
        ("dog front-left paw synchrony with itself: median lag", sync.median_lag_s, "s"),
    ]
    perfect = sync.precision == 1.0 and sync.recall == 1.0 and sync.median_lag_s == 0.0
    return results, rows, {"self-synchrony is perfect": perfect}


def _drawn_dogs(skeleton: Skeleton, real: np.ndarray, stiff: np.ndarray, fps: float) -> list[dict]:
    return [
        {
            "path": "world/dog/real",
            "label": "dog mocap, held-out clip (real)",
            "skeleton": skeleton,
            "positions": real,
            "fps": fps,
        },
        {
            "path": "world/dog/stiff",
            "label": "the same clip stiffened (front legs frozen)",
            "skeleton": skeleton,
            "positions": stiff + np.array([0.0, 1.0, 0.0]),
            "fps": fps,
        },
    ]


def _fk_positions(skeleton: Skeleton, state: np.ndarray) -> np.ndarray:
    return pose_fk(skeleton, state)[0].reshape(len(state), -1)


def _human_figures(store: HubStore, results: dict, rows: list, drawn: list, revisions: dict) -> None:
    try:
        root = store.existing_dataset_dir(DATASET_REPO_IDS["human-vr-tracks"])
    except RepoNotFoundError:
        log.info("human-vr-tracks is not built: its figures are skipped")
        return
    skeleton = Skeleton.from_json(root / "meta/skeleton.json")
    frames = read_frames(root)
    revisions[DATASET_REPO_IDS["human-vr-tracks"]] = content_revision(root)
    body = frames["reference.mask"].reshape(-1) > 0.5
    toes = [skeleton.index("LeftToe_end"), skeleton.index("RightToe_end")]
    skates = []
    for e in np.unique(frames["episode_index"][body]):
        ep = episode_frames(frames, e)
        if len(ep["frame_index"]) > 2:
            skates.append(
                (
                    len(ep["frame_index"]),
                    foot_skating(ep["reference.joint_positions"].reshape(-1, skeleton.num_joints, 3)[:, toes], 30),
                )
            )
    frac = float(np.average([s for _, s in skates], weights=[n for n, _ in skates]))
    mask = frames["observation.tracker_mask"][~body]
    results["human_foot_skating"] = {"fraction": frac, "height_m": 0.05, "speed_mps": 0.5}
    results["human_vr_tracker_coverage"] = mask.mean(axis=0).tolist() if len(mask) else []
    rows.append(("human toe skating (retargeted mocap)", round(frac, 4), "fraction of contact frames"))
    ep = episode_frames(frames, int(frames["episode_index"][body][0]))
    drawn.append(
        {
            "path": "world/human",
            "label": "human mocap retargeted (VR trackers green)",
            "skeleton": skeleton,
            "positions": ep["reference.joint_positions"].reshape(-1, skeleton.num_joints, 3),
            "fps": 30,
            "trackers": ep["observation.trackers"].reshape(-1, 6, 9)[:, :, :3],
        }
    )


def _hku_aliengo_figures(results: dict, rows: list, drawn: list) -> None:
    """The AlienGo motion the HKU authors retargeted from a video (Zhao, Luo et al. 2025): its toe skating, and the
    robot with its meshes in the report."""
    data = shared_data_dir()
    motion_file = f"{HKU_VIDEO_RETARGETS}/walk_turn.txt"
    if data is None or not (data / motion_file).exists():
        log.info("the AlienGo video motion is absent: its figures are skipped")
        return
    motion = read_amp_json(data / motion_file, leg_order="FL_FR_RL_RR")
    toes = motion.toes_world()
    toes[..., 2] -= np.percentile(toes[..., 2], 1)  # the ground of the retarget: its toes' lowest level
    skate = foot_skating(toes, motion.fps)
    results["aliengo_video_foot_skating"] = {
        "fraction": skate,
        "height_m": 0.05,
        "speed_mps": 0.5,
        "motion": motion_file,
    }
    rows.append(
        ("AlienGo retarget from video (HKU walk_turn) toe skating", round(skate, 4), "fraction of contact frames")
    )
    label = "AlienGo retargeted from video (HKU walk_turn)"
    drawn.append(aliengo_drawing(motion, label, data, np.array([0.0, -1.0, 0.0])))
