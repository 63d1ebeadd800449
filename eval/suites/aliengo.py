"""The AlienGo in the reports: the video-lifted reference motion the HKU authors released (Zhao, Luo et al. 2025),
its toe skating, and the robot drawn with its meshes. The robot-retargeting suite of the AlienGo issue builds here."""

from __future__ import annotations

import logging

import numpy as np

from eval.metrics import foot_skating

__all__ = ["aliengo_figures", "ALIENGO_URDF", "ALIENGO_VIDEO_MOTION"]

log = logging.getLogger("motionhub.eval")

ALIENGO_VIDEO_MOTION = "quadruped/hku_imitation_from_video/datasets/video_motion_limp_aliengo/walk_turn.txt"
ALIENGO_URDF = "quadruped/unitree_ros/robots/aliengo_description/urdf/aliengo.urdf"


def aliengo_figures(results: dict, rows: list, drawn: list) -> None:
    """The AlienGo retarget of a video-lifted dog (Zhao, Luo et al. 2025): its toe skating, and the robot in the report."""
    from hub.formats import read_amp_json
    from hub.paths import shared_data_dir

    data = shared_data_dir()
    if data is None or not (data / ALIENGO_VIDEO_MOTION).exists():
        log.info("the AlienGo video motion is absent: its figures are skipped")
        return
    motion = read_amp_json(data / ALIENGO_VIDEO_MOTION, leg_order="FL_FR_RL_RR")
    toes = motion.toes_world()
    toes[..., 2] -= np.percentile(toes[..., 2], 1)  # the ground of the retarget: its toes' lowest level
    skate = foot_skating(toes, motion.fps)
    results["aliengo_video_foot_skating"] = {
        "fraction": skate,
        "height_m": 0.05,
        "speed_mps": 0.5,
        "motion": ALIENGO_VIDEO_MOTION,
    }
    rows.append(
        ("AlienGo retarget from video (HKU walk_turn) toe skating", round(skate, 4), "fraction of contact frames")
    )
    drawn.append(
        {
            "path": "world/aliengo",
            "label": "AlienGo retargeted from video (HKU walk_turn)",
            "urdf": data / ALIENGO_URDF,
            "package_path": data / "quadruped/unitree_ros/robots",
            "joints": [f"{leg}_{part}_joint" for leg in ("FL", "FR", "RL", "RR") for part in ("hip", "thigh", "calf")],
            "angles": motion.joint_angles,
            "base_positions": motion.root_positions + np.array([0.0, -1.0, 0.0]),
            "base_rotations": motion.root_rotations,
            "fps": motion.fps,
        }
    )
