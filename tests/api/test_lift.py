"""``POST /v1/lift`` on a real uvicorn: a real BADJA file, a DeepLabCut CSV, JSON keypoints and the bad-input cases."""

from __future__ import annotations

import base64

import httpx
import numpy as np
import pytest

from eval.suites.lifting import write_dlc_csv
from hub.formats import read_amp_json
from model_zoo.lifting.keypoints import load_map, to_video_dog, video_dog
from model_zoo.lifting.pipeline import read_keypoints
from tests.conftest import shared_path

RS_DOG = "video2d/badja/joint_annotations/rs_dog.json"


def _lift(server: str, body: dict) -> httpx.Response:
    return httpx.post(f"{server}/v1/lift", json=body, timeout=120)


@pytest.fixture(scope="module")
def rs_dog_points():
    xy, likelihood = to_video_dog(read_keypoints(shared_path(RS_DOG)), load_map("badja"))
    return xy, likelihood


def test_a_badja_file_is_tracked_lifted_and_put_on_aliengo(server, tmp_path):
    body = {"image_size": [1280, 720], "fps": 30, "file_name": "rs_dog.json", "amp": True}
    body["file_text"] = shared_path(RS_DOG).read_text()
    r = _lift(server, body)
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["frames"] == 201 and doc["names"] == list(video_dog().names)
    camera = doc["summary"]["camera"]  # none given: the default field of view, said to be a guess
    assert camera["focal_given"] is False and camera["horizontal_fov_deg"] == 60.0
    assert np.shape(doc["frame_confidence"]) == (201,) and 0 <= min(doc["frame_confidence"]) <= 1
    wide = _lift(server, {**body, "fov_deg": 90, "robot": None}).json()
    assert wide["summary"]["camera"] == {**camera, "focal_px": 640.0, "horizontal_fov_deg": 90.0, "focal_given": True}
    assert wide["joints_3d_camera"] != doc["joints_3d_camera"]  # the camera reaches the lifter
    assert np.shape(doc["joints_3d_world"]) == (201, 16, 3) and np.shape(doc["keypoints_2d_tracked"]) == (201, 16, 2)
    assert doc["summary"]["source"]["keypoint_map"] == "badja" and "tracking" in doc["summary"]
    robot = doc["robot"]
    assert robot["robot"] == "aliengo" and np.shape(robot["joints"]) == (201, 12)
    assert robot["summary"]["frames"] == 201 and "lowest_toe_mm" in robot["summary"]  # a 3-step model: no accuracy
    (tmp_path / "amp.txt").write_text(__import__("json").dumps(robot["amp"]))
    assert read_amp_json(tmp_path / "amp.txt", leg_order="FL_FR_RL_RR").num_frames == 201


def test_a_deeplabcut_csv_with_a_users_map_and_json_keypoints(server, rs_dog_points, tmp_path):
    xy, likelihood = rs_dog_points
    names = [f"my_{n}" for n in video_dog().names]
    write_dlc_csv(
        np.nan_to_num(xy, nan=-1.0), np.where(np.isfinite(xy[..., 0]), likelihood, 0.0), names, tmp_path / "d.csv"
    )
    body = {
        "image_size": [1280, 720],
        "fps": 30,
        "file_name": "dog_DLC.csv",
        "file_text": (tmp_path / "d.csv").read_text(),
        "keypoint_map": {n: f"my_{n}" for n in video_dog().names},
        "robot": "go1",
    }
    r = _lift(server, body)
    assert r.status_code == 200, r.text
    assert r.json()["robot"]["robot"] == "go1" and r.json()["frames"] == len(xy)
    points = np.concatenate([xy, likelihood[..., None]], axis=-1)[:40]
    keypoints = np.where(np.isfinite(points), points, None).tolist()
    r = _lift(
        server,
        {"image_size": [1280, 720], "fps": 30, "names": list(video_dog().names), "keypoints": keypoints, "robot": None},
    )
    assert r.status_code == 200, r.text
    assert r.json()["robot"] is None and r.json()["frames"] == 40


NAMES = list(video_dog().names)


@pytest.mark.parametrize(
    "change, reason",
    [
        ({"image_size": [0, 720]}, "image_size"),
        ({"fps": -1}, "fps"),
        ({"file_name": "rs_dog.txt"}, "file_name"),
        ({"file_text": None}, "exactly one of"),
        ({"file_text": "{not json"}, "JSON"),
        ({"file_text": None, "file_name": "x.h5", "file_base64": "%%%"}, "base64"),
        ({"robot": "spot"}, "robot"),
        ({"keypoint_map": {"nose": "no_such_part"}}, "no_such_part"),
        ({"file_text": None, "names": ["nose"], "keypoints": [[[1, 2, 1]]] * 5}, "16 video-dog names"),
        # keypoints of the wrong shape: 2 numbers a point, 15 points, ragged frames, too few frames
        ({"file_text": None, "names": NAMES, "keypoints": [[[1, 2]] * 16] * 20}, "got (20, 16, 2)"),
        ({"file_text": None, "names": NAMES, "keypoints": [[[1, 2, 1]] * 15] * 20}, "got (20, 15, 3)"),
        ({"file_text": None, "names": NAMES, "keypoints": [[[1, 2, 1]] * 16, [[1, 2, 1]] * 15]}, "frames x 16"),
        ({"file_text": None, "names": NAMES, "keypoints": [[[1, 2, 1]] * 16]}, "got (1, 16, 3)"),
        # the camera: a focal length or a field of view, positive and finite, not both; a principal point in the image
        ({"focal_px": 0}, "focal_px"),
        ({"focal_px": -900}, "focal_px"),
        ({"focal_px": 1e-9}, "field of view of"),
        ({"fov_deg": 180}, "fov_deg"),
        ({"focal_px": 900, "fov_deg": 60}, "not both"),
        ({"principal_point": [640]}, "principal_point"),
        ({"principal_point": [2000, 300]}, "principal_point"),
    ],
)
def test_bad_lift_requests_are_422_with_the_field(server, change, reason):
    body = {
        "image_size": [1280, 720],
        "fps": 30,
        "file_name": "rs_dog.json",
        "file_text": shared_path(RS_DOG).read_text(),
    }
    r = _lift(server, {**body, **change})
    assert r.status_code == 422, r.text
    assert reason in r.text, r.text


def test_a_lift_body_over_the_limit_is_413(server):
    big = base64.b64encode(b"x" * (40 * 1024 * 1024)).decode()  # over the 32 MiB body limit
    r = httpx.post(f"{server}/v1/lift", content=big.encode(), headers={"content-type": "application/json"}, timeout=120)
    assert r.status_code == 413
