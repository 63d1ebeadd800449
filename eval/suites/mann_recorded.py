"""``motionhub eval run mann``: ADHERENT's MANN on held-out iCub walking, measured like the paper and beyond it.

- One-step joint-position RMSE (deg) on the checkpoint's own test samples (ground-truth x in, the joint block of y
  compared; pooled over samples and the 32 joints, as the notes read the paper's 3.09 deg), per joint group (legs,
  torso, arms, neck); and the same for the tail-split checkpoint ``motionhub/mann-icub-tail`` on its tail and for the
  residual network ``motionhub/mann-icub-residual`` on the same held-out episodes, where trained. The rollouts and the
  report are the default checkpoint's (the generator's).
  Beside them two predictors without a network, on the same samples: the previous frame's joints (x's joint block)
  and the previous frame's joints moved on by their velocity for one 0.02 s step; a one-step figure is only worth
  what it adds to these.
- Autoregressive rollouts (``model_zoo.mann.inference.rollout_along``: the network's joints fed back, the future
  trajectory from the recording) on the first original episode of each held-out clip, for up to 10 s: joint RMSE
  against the retarget over time; the base by leg odometry (the support-vertex rule of the feasible base, on the
  generated joints and the integrated yaw) against the recorded base (drift, m); foot skating of the generated feet
  beside the retarget's (a foot's lowest vertex within SKATE_HEIGHT_M of the ground and sliding faster than
  SKATE_SPEED_MPS: the robot's feet stay low while they swing, so the 5 cm / 0.5 m/s of human motion would count its
  swing as skating); support-foot changes per second against the recording's.
- The blending coefficients of the K experts over each rollout (the paper's Fig. 8), plotted; the iCub (icub-models
  meshes) replaying the generated motion beside the retarget it follows.
"""

from __future__ import annotations

import datetime
import logging

import numpy as np

from eval.metrics import foot_skating
from eval.registry import SuiteResult, register_suite
from hub.constants import DATASET_REPO_IDS
from hub.datasets.icub_retargets import URDF_FILE, world_vertices
from hub.errors import RepoNotFoundError
from hub.rerun_views import Plot
from hub.robots.icub import ADHERENT_JOINTS, ICub, mesh_model
from hub.robots.icub_retarget import feasible_base
from hub.rotations import quat_to_matrix
from hub.store import HubStore, content_revision
from model_zoo.mann.configuration import MannConfig
from model_zoo.mann.data import load_episodes, split_samples
from model_zoo.mann.features import DT, X_SLICES, Y_SLICES
from model_zoo.mann.generator import yaw_quaternion
from model_zoo.mann.inference import NumpyMANN, rollout_along
from model_zoo.mann.method import repo_id
from model_zoo.registry import load_checkpoint

__all__ = ["mann_suite", "JOINT_GROUPS", "joint_rmse_deg", "one_step_rmse", "lowest_foot_vertices"]

log = logging.getLogger("motionhub.eval")
JOINT_GROUPS = {
    "legs": list(range(0, 12)),
    "torso": [12, 13, 14],
    "arms": list(range(15, 22)) + list(range(25, 32)),
    "neck": [22, 23, 24],
}
ROLLOUT_S = 10.0
SKATE_HEIGHT_M, SKATE_SPEED_MPS = 0.01, 0.1
BESIDE = np.array([0.0, 1.2, 0.0])  # the retarget is drawn 1.2 m to the generated robot's left


def joint_rmse_deg(predicted: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """RMSE in degrees pooled over samples and the joints of each group (and ``all``); (N, 32) radians in."""
    err = np.degrees(np.asarray(predicted) - np.asarray(target))
    out = {"all": float(np.sqrt(np.mean(err**2)))}
    out.update({g: float(np.sqrt(np.mean(err[:, j] ** 2))) for g, j in JOINT_GROUPS.items()})
    return out


def one_step_rmse(model, samples) -> dict[str, float]:
    import torch

    with torch.no_grad():
        y, _ = model.predict(torch.as_tensor(samples.x, dtype=torch.float32))
    return joint_rmse_deg(y.numpy()[:, Y_SLICES["joints"]], samples.y[:, Y_SLICES["joints"]])


def _yaw_of(quaternions: np.ndarray) -> np.ndarray:
    """The heading of the robot's forward (root_link -x) in the world, rad."""
    forward = -quat_to_matrix(quaternions)[:, :, 0]
    return np.arctan2(forward[:, 1], forward[:, 0])


def lowest_foot_vertices(vertices: np.ndarray) -> np.ndarray:
    """(T, 2, 3) the lowest vertex of each foot (left, right)."""
    per_foot = vertices.reshape(len(vertices), 2, 4, 3)
    lowest = np.argmin(per_foot[..., 2], axis=2)
    return np.take_along_axis(per_foot, lowest[..., None, None], axis=2)[:, :, 0]


def _rollout_figures(robot: ICub, net: NumpyMANN, episode) -> tuple[dict, dict]:
    """Figures of one rollout, and what the report draws of it."""
    steps = min(int(round(ROLLOUT_S / DT)), len(episode.x))
    roll = rollout_along(net, episode.x, steps)
    frames = episode.rows[:steps]  # the frame i each step generates
    recorded_joints = episode.frames.joints[frames]
    rec_quat = episode.base_quaternions[frames]
    yaw = _yaw_of(rec_quat[:1])[0] + np.concatenate([[0.0], np.cumsum(roll.yaw_rate[1:] * DT)])
    quat = yaw_quaternion(yaw)
    offsets = world_vertices(robot, roll.joints, np.zeros((steps, 3)), quat)
    base, support = feasible_base(offsets, episode.frames.base_positions[frames[0], :2])
    recorded_vertices = world_vertices(robot, recorded_joints, episode.frames.base_positions[frames], rec_quat)
    recorded_support = np.argmin(recorded_vertices[..., 2], axis=1)
    drift = np.linalg.norm(base[:, :2] - episode.frames.base_positions[frames, :2], axis=1)
    seconds = steps * DT
    figures = {
        "clip": episode.clip,
        "task": episode.task,
        "seconds": seconds,
        "joint_rmse_deg": joint_rmse_deg(roll.joints, recorded_joints),
        "joint_rmse_deg_over_time": [
            float(np.sqrt(np.mean(np.degrees(roll.joints[s] - recorded_joints[s]) ** 2))) for s in range(0, steps, 50)
        ],
        "base_drift_m": {"final": float(drift[-1]), "mean": float(drift.mean()), "max": float(drift.max())},
        "foot_skating": {
            "generated": foot_skating(
                lowest_foot_vertices(base[:, None] + offsets), 1 / DT, height=SKATE_HEIGHT_M, speed=SKATE_SPEED_MPS
            ),
            "retarget": foot_skating(
                lowest_foot_vertices(recorded_vertices), 1 / DT, height=SKATE_HEIGHT_M, speed=SKATE_SPEED_MPS
            ),
        },
        "support_foot_changes_per_s": {
            "generated": float(np.count_nonzero(np.diff(support // 4)) / seconds),
            "retarget": float(np.count_nonzero(np.diff(recorded_support // 4)) / seconds),
        },
        "expert_weights_mean": roll.omega.mean(axis=0).round(4).tolist(),
    }
    return figures, {
        "joints": roll.joints,
        "base": base,
        "quat": quat,
        "omega": roll.omega,
        "frames": frames,
        "rec_quat": rec_quat,
    }


@register_suite("mann")
def mann_suite(store: HubStore) -> SuiteResult:
    """ADHERENT's MANN: one-step joint RMSE (deg, per group, tail split beside), rollouts, expert weights, iCub replay."""
    root = store.existing_dataset_dir(DATASET_REPO_IDS["icub-retargets"])
    model, revision = load_checkpoint(store, repo_id("episodes"))
    cfg = MannConfig.from_dict(model.config)
    episodes = load_episodes(root)
    revisions = {DATASET_REPO_IDS["icub-retargets"]: content_revision(root), repo_id("episodes"): revision}
    results = {**one_step_figures(model, episodes, cfg), "test_clips": sorted(cfg.test_clips)}
    for variant, key in (("tail", "rmse_deg_tail_split"), ("residual", "rmse_deg_residual")):
        results[key] = _other_variant(store, variant, episodes, revisions)
    robot = ICub(root / URDF_FILE)
    results["rollouts"], drawn, series, plots = rollouts(robot, NumpyMANN(model), episodes, cfg)
    best = min(v["all"] for v in (results["rmse_deg"], results["rmse_deg_residual"]) if v)
    checks = {"held-out one-step RMSE <= 3.09 deg (the paper's), by one of the networks": best <= 3.09}
    return SuiteResult(
        "mann",
        results,
        _one_step_rows(results) + _rollout_rows(results["rollouts"]),
        drawn,
        series,
        int(round(1 / DT)),
        revisions,
        checks,
        _evaluations(results),
        plots=plots,
    )


def one_step_figures(model, episodes: list, cfg: MannConfig) -> dict:
    """The one-step RMSE of ``model`` on its test samples, beside the two predictors without a network."""
    _, test = split_samples(episodes, cfg)
    previous, target = test.x[:, X_SLICES["joints"]], test.y[:, Y_SLICES["joints"]]
    moved_on = previous + DT * test.x[:, X_SLICES["joint_velocities"]]
    return {
        "rmse_deg": one_step_rmse(model, test),
        "test_samples": len(test),
        "rmse_deg_without_network": {
            "previous_frame": joint_rmse_deg(previous, target),
            "previous_frame_plus_velocity": joint_rmse_deg(moved_on, target),
        },
    }


def _other_variant(store: HubStore, variant: str, episodes: list, revisions: dict) -> dict | None:
    """The one-step RMSE of the ``variant`` checkpoint on its own split's test samples, None where not trained."""
    try:
        other, other_revision = load_checkpoint(store, repo_id(variant))
    except RepoNotFoundError as exc:
        log.info("%s", exc)
        return None
    _, samples = split_samples(episodes, MannConfig.from_dict(other.config))
    revisions[repo_id(variant)] = other_revision
    return {**one_step_rmse(other, samples), "test_samples": len(samples)}


def rollouts(robot: ICub, net: NumpyMANN, episodes: list, cfg: MannConfig) -> tuple[dict, list, dict, list]:
    """A rollout of each held-out clip's first original episode: its figures, the robots drawn (the first clip's),
    the expert weights as series and their plots."""
    figures, drawn, series, plots = {}, [], {}, []
    for k, clip in enumerate(sorted(cfg.test_clips)):
        episode = next(e for e in episodes if e.clip == clip and not e.mirrored)
        figures[clip], draw = _rollout_figures(robot, net, episode)
        short = clip.rsplit("/", 1)[-1]
        series.update({f"experts/{short}/expert_{j}": w for j, w in enumerate(draw["omega"].T)})
        plots.append(Plot(f"experts/{short}", f"gating weights, {clip}", "share", "which expert drives the step"))
        if k == 0:
            drawn += _robots(robot, draw, episode)
    return figures, drawn, series, plots


def _one_step_rows(results: dict) -> list[tuple]:
    rows = [
        (f"one-step joint RMSE, {g} (held-out episodes)", round(v, 3), "deg") for g, v in results["rmse_deg"].items()
    ]
    rows += [
        (f"one-step joint RMSE, all, without a network: {k.replace('_', ' ')}", round(v["all"], 3), "deg")
        for k, v in results["rmse_deg_without_network"].items()
    ]
    if results["rmse_deg_tail_split"]:
        rows.append(
            ("one-step joint RMSE, all (paper's tail split)", round(results["rmse_deg_tail_split"]["all"], 3), "deg")
        )
    if results["rmse_deg_residual"]:
        rows += [
            (f"one-step joint RMSE, {g}, residual network (held-out episodes)", round(v, 3), "deg")
            for g, v in results["rmse_deg_residual"].items()
            if g != "test_samples"
        ]
    return rows


def _rollout_rows(rollouts: dict) -> list[tuple]:
    rows = []
    for clip, f in rollouts.items():
        skating, changes = f["foot_skating"], f["support_foot_changes_per_s"]
        rows += [
            (f"rollout {clip}: joint RMSE over {f['seconds']:.1f} s", round(f["joint_rmse_deg"]["all"], 2), "deg"),
            (f"rollout {clip}: base drift at the end", round(f["base_drift_m"]["final"], 3), "m"),
            (
                f"rollout {clip}: foot skating generated / retarget",
                f"{skating['generated']:.3f} / {skating['retarget']:.3f}",
                "fraction",
            ),
            (
                f"rollout {clip}: support-foot changes generated / retarget",
                f"{changes['generated']:.2f} / {changes['retarget']:.2f}",
                "per s",
            ),
        ]
    return rows


def _evaluations(results: dict) -> dict:
    """What each scored checkpoint's card gets (``eval run --write-cards``)."""
    return {
        repo_id(variant): {
            "rmse_deg": {g: v for g, v in figures.items() if g != "test_samples"},
            "test_clips": results["test_clips"],
            "date": datetime.date.today().isoformat(),
        }
        for variant, figures in (("episodes", results["rmse_deg"]), ("residual", results["rmse_deg_residual"]))
        if figures
    }


def _robots(robot: ICub, draw: dict, episode) -> list[dict]:
    """The generated iCub and, beside it, the retarget it follows (icub-models' meshes; joints kept 1e-5 rad inside
    the limits, which the mesh model writes with fewer digits)."""
    urdf, package = mesh_model()
    frames = draw["frames"]
    common = {"urdf": urdf, "package_path": package, "joints": list(ADHERENT_JOINTS), "fps": int(round(1 / DT))}
    clip = lambda q: np.clip(q, robot.lower + 1e-5, robot.upper - 1e-5)  # noqa: E731
    return [
        {
            "path": "world/icub_generated",
            "label": "iCub generated by MANN (held-out clip)",
            **common,
            "angles": clip(draw["joints"]),
            "base_positions": draw["base"],
            "base_rotations": draw["quat"],
        },
        {
            "path": "world/icub_retarget",
            "label": "iCub retarget it follows (1.2 m to its left)",
            **common,
            "angles": clip(episode.frames.joints[frames]),
            "base_positions": episode.frames.base_positions[frames] + BESIDE,
            "base_rotations": draw["rec_quat"],
        },
    ]
