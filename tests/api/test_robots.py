"""Dog motion onto the quadruped robots over HTTP (a real uvicorn) and from the command line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import httpx
import numpy as np
import pytest

from hub.formats import read_amp_json, read_bvh, write_bvh
from hub.formats.isaaclab_npz import read_isaaclab_npz
from model_zoo.lifting.data import mann_to_video_dog
from model_zoo.lifting.keypoints import video_dog
from tests.conftest import shared_path

WALK = "quadruped/ai4animation_mann_dog_bvh/D1_008_KAN01_002.bvh.gz"
MOTIONHUB = str(Path(sys.executable).with_name("motionhub"))


@pytest.fixture(scope="module")
def walk():
    return read_bvh(shared_path(WALK)).slice(420, 540)  # the walking part of a clip held out of lifting


def test_lifted_points_map_onto_aliengo_with_the_amp_file(server, walk, tmp_path):
    points = walk.positions()[:, mann_to_video_dog(walk.skeleton)]
    body = {"fps": walk.fps, "names": list(video_dog().names), "positions": points.round(5).tolist()}
    r = httpx.post(f"{server}/v1/map/quadruped-to-robot?robot=aliengo&amp=true", json=body, timeout=60)
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["joint_names"][:3] == ["FL_hip_joint", "FL_thigh_joint", "FL_calf_joint"]
    assert np.shape(doc["joints"]) == (120, 12) and np.shape(doc["toes_base"]) == (120, 4, 3)
    assert doc["summary"]["converged_fraction"] == 1.0 and doc["summary"]["lowest_toe_mm"] > -5.0
    (tmp_path / "walk.txt").write_text(json.dumps(doc["amp"]))
    back = read_amp_json(tmp_path / "walk.txt", leg_order="FL_FR_RL_RR")
    assert np.abs(back.joint_angles - np.array(doc["joints"])).max() < 1e-4
    assert np.abs(back.root_positions[0, :2]).max() < 1e-9  # the base starts over the origin, as in the AMP sources


def test_a_dog_bvh_maps_onto_go1_in_the_other_leg_order(server, walk, tmp_path):
    write_bvh(walk, tmp_path / "walk.bvh")
    r = httpx.post(
        f"{server}/v1/map/quadruped-to-robot?robot=go1&leg_order=FR_FL_RR_RL",
        content=(tmp_path / "walk.bvh").read_bytes(),
        headers={"content-type": "text/plain"},
        timeout=60,
    )
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["robot"] == "go1" and doc["joint_names"][0] == "FR_hip_joint" and doc["amp"] is None
    toes = np.array(doc["toes_base"])
    assert np.median(toes[:, 0, 1]) < 0 < np.median(toes[:, 1, 1]), "FR then FL: right toe first"


@pytest.mark.parametrize(
    "query, body, status, reason",
    [
        ("robot=spot", {"fps": 30, "names": ["a"], "positions": [[[0, 0, 0]]]}, 422, "robot"),
        ("robot=a1", {"fps": 30, "names": ["a", "b"], "positions": [[[0, 0, 0], [1, 1, 1]]] * 3}, 422, "MANN dog"),
        ("robot=a1", {"fps": 30, "names": ["a"], "positions": [[[0, 0]], [[0, 0, 0]]]}, 422, "positions"),
        ("robot=a1", {"fps": 0, "names": ["a"], "positions": [[[0, 0, 0]]]}, 422, "fps"),
        ("robot=a1&leg_order=LF", {"fps": 30, "names": ["a"], "positions": [[[0, 0, 0]]]}, 422, "leg_order"),
    ],
)
def test_bad_robot_requests_are_422_with_the_field(server, query, body, status, reason):
    r = httpx.post(f"{server}/v1/map/quadruped-to-robot?{query}", json=body, timeout=60)
    assert r.status_code == status, r.text
    assert reason in r.text


def test_other_media_types_are_415(server):
    r = httpx.post(
        f"{server}/v1/map/quadruped-to-robot?robot=a1", content=b"x", headers={"content-type": "image/png"}, timeout=60
    )
    assert r.status_code == 415


def test_retarget_command_writes_amp_json_and_isaaclab_npz(tmp_path):
    for out in (tmp_path / "walk.txt", tmp_path / "walk.npz"):
        result = subprocess.run(
            [MOTIONHUB, "retarget", str(shared_path(WALK)), "--robot", "aliengo", "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert result.returncode == 0, result.stderr
        summary = json.loads(result.stdout)
        assert summary["frames"] == 911 and summary["converged_fraction"] == 1.0
    motion = read_amp_json(tmp_path / "walk.txt", leg_order="FL_FR_RL_RR")
    npz = read_isaaclab_npz(tmp_path / "walk.npz")
    assert npz["dof_names"][0] == "FL_hip_joint" and npz["body_names"][0] == "trunk" and npz["fps"] == 60.0
    assert np.abs(npz["dof_positions"] - motion.joint_angles).max() < 1e-4
    assert np.abs(npz["body_positions"][:, 0] - motion.root_positions).max() < 1e-4
    assert np.allclose(np.linalg.norm(npz["body_rotations"], axis=-1), 1.0, atol=1e-5)
    bad = subprocess.run(
        [MOTIONHUB, "retarget", str(tmp_path / "walk.npz"), "--robot", "a1", "--out", "x.txt"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 1 and "error:" in bad.stderr and "Traceback" not in bad.stderr


HUMAN_WALK = "human/bandai_namco/dataset-2/dataset-2_walk_normal_001.bvh"


def test_a_human_bvh_maps_onto_icub_with_its_csv(server):
    body = shared_path(HUMAN_WALK).read_text()
    r = httpx.post(
        f"{server}/v1/map/human-to-humanoid?csv=true", content=body, headers={"content-type": "text/plain"}, timeout=180
    )
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["robot"] == "icub" and doc["fps"] == 50 and np.shape(doc["joints"]) == (454, 32)
    assert doc["summary"]["converged_fraction"] > 0.99 and doc["summary"]["lowest_vertex_m"] > -0.01
    assert doc["csv"].splitlines()[0].startswith("frame,time_s,base_x") and len(doc["csv"].splitlines()) == 455
    bad = httpx.post(
        f"{server}/v1/map/human-to-humanoid",
        content="HIERARCHY\nROOT",
        headers={"content-type": "text/plain"},
        timeout=60,
    )
    assert bad.status_code == 422 and "BVH" in bad.text
    dog = httpx.post(
        f"{server}/v1/map/human-to-humanoid",
        content=shared_path(WALK).read_bytes(),
        headers={"content-type": "text/plain"},
        timeout=60,
    )
    assert dog.status_code == 422 and "none of the human skeletons" in dog.text  # the dog's BVH (gzip) is no human
    assert httpx.post(f"{server}/v1/map/human-to-humanoid", json={}, timeout=60).status_code == 415


def test_retarget_command_onto_icub_writes_the_csv(tmp_path):
    out = tmp_path / "walk.csv"
    result = subprocess.run(
        [MOTIONHUB, "retarget", str(shared_path(HUMAN_WALK)), "--robot", "icub", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["frames"] == 454 and len(out.read_text().splitlines()) == 455
