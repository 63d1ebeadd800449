"""The MuJoCo smoke test of robot motions and the robot-retarget suite, on real clips (short pieces)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from eval.physics import replay, weight_shares
from eval.reports import write_report
from eval.suites import robot_retarget
from hub.formats import read_amp_json
from hub.rerun_views import layout_problems
from hub.robots.quadruped import load_quadruped
from tests.conftest import shared_path

HKU_WALK = "quadruped/hku_imitation_from_video/datasets/video_motion_limp_aliengo/walk_turn.txt"


@pytest.fixture(scope="module")
def hku_walk():
    return read_amp_json(shared_path(HKU_WALK), leg_order="FL_FR_RL_RR")


def test_weight_shares_balance_the_weight_about_the_centre_of_mass():
    square = np.array([[0.3, 0.2, 0.0], [0.3, -0.2, 0.0], [-0.3, 0.2, 0.0], [-0.3, -0.2, 0.0]])
    assert weight_shares(square, np.zeros(3), 200.0) == pytest.approx([50.0] * 4)
    two = np.array([[0.2, 0.0, 0.0], [-0.2, 0.0, 0.0]])
    assert weight_shares(two, np.array([0.1, 0.0, 0.3]), 200.0) == pytest.approx([150.0, 50.0])
    assert weight_shares(np.zeros((0, 3)), np.zeros(3), 200.0).shape == (0,)


def test_the_authors_walk_replays_and_a_sunk_copy_is_caught(hku_walk):
    robot = load_quadruped("aliengo")
    piece = replace(
        hku_walk,
        root_positions=hku_walk.root_positions[:60],
        root_rotations=hku_walk.root_rotations[:60],
        joint_angles=hku_walk.joint_angles[:60],
        toe_positions=hku_walk.toe_positions[:60],
    )
    good = replay(robot, piece)
    assert good.tracking_rmse_deg < 2.0 and good.penetration < 0.01
    assert 10.0 < good.torque_peak.max() < 120.0  # it carries the robot: tens of N m at the knees
    sunk = replay(robot, replace(piece, root_positions=piece.root_positions - [0.0, 0.0, 0.04]))
    assert sunk.penetration > good.penetration + 0.015 and not sunk.passed["penetration"]


def test_the_suite_on_short_pieces_writes_its_figures_and_report(real_store, monkeypatch, tmp_path):
    monkeypatch.setattr(robot_retarget, "MAX_CLIP_FRAMES", 90)
    monkeypatch.setattr(robot_retarget, "SEGMENTS", {"walk 420-510": ("D1_008_KAN01_002", 420, 510)})
    monkeypatch.setattr(robot_retarget, "AMP_CLIPS", ("walk 420-510",))
    result = robot_retarget.robot_retarget_suite(real_store)
    clips = result.results["clips"]
    assert {"D1_008_KAN01_002", "D1_010_KAN01_003", "D1_005_KAN01_001", "walk 420-510"} <= set(clips)
    walk = clips["walk 420-510"]
    assert walk["joint_values_outside_limits"] == 0 and walk["start_offset_max_deg"] < 1.0
    assert set(walk["keypoint_error_mm"]["mean"]) == set(robot_retarget.KEYPOINT_NAMES)
    assert set(walk["physics"]["passed"]) == {"torque", "penetration", "tracking", "all"}
    amp = result.results["amp_side_by_side"]
    assert set(amp["hku"]) == {"walk_turn", "19limp1_1"} and set(amp["ours"]) == {"walk 420-510"}
    ours, hku = amp["ours"]["walk 420-510"], amp["hku"]["walk_turn"]
    assert abs(np.mean(ours["base_height_m"]) - np.mean(hku["base_height_m"])) < 0.06
    assert all(result.checks.values()), [k for k, v in result.checks.items() if not v]
    paths = write_report(result, tmp_path, command="motionhub eval run robot-retarget")
    assert json.loads(paths["json"].read_text())["results"]["robot"] == "aliengo"
    robots = {d["path"]: (d["urdf"], d["package_path"]) for d in result.skeletons if "urdf" in d}
    assert layout_problems(paths["rrd"], robots) == []
