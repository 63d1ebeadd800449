"""What the lifting method serves: ``POST /v1/lift``, a video's 2D dog keypoints to 3D and onto a robot.

The body is JSON: the keypoint file's text (a DeepLabCut CSV, a BADJA JSON, a T-LEAP CSV; its name's extension says
which) or base64 bytes (a DeepLabCut H5), or the keypoints themselves (video-dog names, frames x points x [x, y,
likelihood], NaN-free: a missing point is null), with the image size and the frame rate, which keypoint files do
not store. The answer: the raw and tracked 2D on video-dog, the lifted 3D (camera and ground frames), the tracking
and ground summary, and the robot's joint trajectory (``hub.robots``; AlienGo unless asked otherwise, none for
``robot: null``), with its AMP JSON on request.
"""

from __future__ import annotations

import base64
import binascii
import json
import tempfile
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, Field

from hub.errors import InputError
from hub.input_checks import FPS_RANGE, Limits
from hub.robots.quadruped import ROBOTS
from hub.robots.quadruped_retarget import DogKeypoints, retargeter, robot_motion_document
from model_zoo.lifting.modeling import load_model
from model_zoo.registry import DemoCall, HttpRoute, MethodService, Served, json_body_schema

__all__ = ["SERVICE", "LiftRequest", "LiftResponse", "lift"]

KEYPOINT_FILES = (".csv", ".json", ".h5", ".hdf5")


class LiftRequest(BaseModel):
    image_size: Annotated[
        list[Annotated[float, Field(gt=0, le=100_000, strict=True)]], Field(min_length=2, max_length=2)
    ] = Field(description="[width, height] of the video in pixels")
    fps: float = Field(ge=FPS_RANGE[0], le=FPS_RANGE[1], description="frame rate of the video")
    focal_px: float | None = Field(
        None,
        gt=0,
        lt=1e6,
        strict=True,
        allow_inf_nan=False,
        description="the camera's focal length in pixels (or fov_deg)",
    )
    fov_deg: float | None = Field(
        None,
        gt=0,
        lt=180,
        strict=True,
        allow_inf_nan=False,
        description="the camera's horizontal field of view (or focal_px)",
    )
    principal_point: (
        Annotated[
            list[Annotated[float, Field(ge=0, le=100_000, strict=True, allow_inf_nan=False)]],
            Field(min_length=2, max_length=2),
        ]
        | None
    ) = Field(None, description="[cx, cy] px (default: the image centre); neither focal_px nor fov_deg: 60 deg assumed")
    file_name: str | None = Field(
        None, max_length=255, description="the keypoint file's name: its extension says the format (.csv, .json, .h5)"
    )
    file_text: str | None = Field(None, description="the text of a DeepLabCut / T-LEAP CSV or a BADJA JSON")
    file_base64: str | None = Field(None, description="the bytes of a DeepLabCut H5, base64")
    keypoint_map: dict[str, str] | None = Field(
        None, description="video-dog name -> your body part name (default: the shipped map that covers the file)"
    )
    names: list[str] | None = Field(None, max_length=64, description="with keypoints: their video-dog names")
    keypoints: list[list[list[float | None]]] | None = Field(
        None, description="frames x points x [x, y, likelihood] in pixels (instead of a file); null for missing"
    )
    robot: Literal[tuple(sorted(ROBOTS))] | None = Field("aliengo", description="retarget onto this robot, or null")  # type: ignore[valid-type]
    leg_order: Literal["FL_FR_RL_RR", "FR_FL_RR_RL"] = "FL_FR_RL_RR"
    amp: bool = Field(False, strict=True, description="add the robot motion's AMP_for_hardware JSON")


class LiftResponse(BaseModel):
    names: list[str]
    fps: float
    frames: int
    keypoints_2d_raw: list = Field(description="frames x 16 x [x, y] px on video-dog, null where missing")
    keypoints_2d_tracked: list = Field(description="frames x 16 x [x, y] px after the Kalman / Hungarian tracking")
    joints_3d_camera: list = Field(description="frames x 16 x [x, y, z] m, camera frame (OpenCV)")
    root_camera: list
    joints_3d_world: list = Field(description="frames x 16 x [x, y, z] m, Z up, ground z = 0")
    confidence: list
    frame_confidence: list = Field(description="frames: in [0, 1], low where a frame rests on few keypoints")
    summary: dict
    robot: dict | None = Field(None, description="the robot motion (as POST /v1/map/quadruped-to-robot answers it)")


def _points(req: LiftRequest, tmp: Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """(T, 16, 2) pixels and (T, 16) likelihoods on video-dog from the request's file or keypoints."""
    from model_zoo.lifting.keypoints import video_dog
    from model_zoo.lifting.pipeline import MIN_FRAMES, read_mapped

    given = [k for k in ("file_text", "file_base64", "keypoints") if getattr(req, k) is not None]
    if len(given) != 1:
        raise InputError(f"give exactly one of file_text, file_base64 and keypoints (got {given or 'none'})")
    if req.keypoints is not None:
        names = video_dog().names
        if req.names is None or sorted(req.names) != sorted(names) or len(set(req.names)) != len(names):
            raise InputError(f"names: the keypoints need the 16 video-dog names, each once: {', '.join(names)}")
        try:
            values = np.array(req.keypoints, dtype=np.float64)
        except ValueError:
            raise InputError("keypoints: must be frames x 16 x [x, y, likelihood]") from None
        if values.ndim != 3 or values.shape[1:] != (16, 3) or len(values) < MIN_FRAMES:
            raise InputError(
                f"keypoints: must be (frames >= {MIN_FRAMES}) x 16 x [x, y, likelihood], got {values.shape}"
            )
        order = [req.names.index(n) for n in names]
        xy, likelihood = values[:, order, :2], np.nan_to_num(values[:, order, 2])
        return xy, likelihood, {"file": None, "keypoint_map": "video_dog", "image_size": req.image_size}
    name = Path(req.file_name or "").name
    if Path(name).suffix.lower() not in KEYPOINT_FILES:
        raise InputError(f"file_name: needs one of the extensions {', '.join(KEYPOINT_FILES)}, got {req.file_name!r}")
    path = tmp / name
    if req.file_text is not None:
        path.write_text(req.file_text)
    else:
        try:
            path.write_bytes(base64.b64decode(req.file_base64, validate=True))
        except (binascii.Error, ValueError):
            raise InputError("file_base64: not valid base64") from None
    kmap = None
    if req.keypoint_map is not None:
        kmap = tmp / "keypoint_map.json"
        kmap.write_text(json.dumps({"map": req.keypoint_map}))
    return read_mapped(path, tuple(req.image_size), req.fps, kmap)


def lift(served: Served, body: bytes, media_type: str, limits: Limits) -> LiftResponse:
    """A keypoint file or keypoints (JSON) -> tracked 2D, lifted 3D and the robot motion (module docstring)."""
    from model_zoo.lifting.cameras import user_camera
    from model_zoo.lifting.pipeline import lift_keypoints
    from model_zoo.lifting.tracking import TrackerConfig

    req = LiftRequest.model_validate_json(body or b"null")  # a ValidationError is the service's 422
    camera = user_camera(tuple(req.image_size), req.focal_px, req.fov_deg, req.principal_point)
    with tempfile.TemporaryDirectory() as tmp:
        xy, likelihood, source = _points(req, Path(tmp))
    limits.check_frames(len(xy), "the keypoints")
    lifted = lift_keypoints(served.model, xy, likelihood, tuple(req.image_size), req.fps, TrackerConfig(), camera)
    lifted.summary["source"] = source
    document = lifted.document()
    if req.robot is not None:
        dog = DogKeypoints.from_positions(lifted.names, lifted.joints_world, lifted.fps)
        document["robot"] = robot_motion_document(retargeter(req.robot).retarget(dog), req.leg_order, req.amp)
    known = set(LiftResponse.model_fields)
    summary = {k: v for k, v in document.items() if k not in known}  # tracking, bone lengths, ground, source, notes
    return LiftResponse.model_construct(**{k: v for k, v in document.items() if k in known}, summary=summary)


def draw_lifted(served: Served, reply: dict) -> list[dict]:
    """The lifted dog (the video-dog skeleton in the world frame) and, where retargeted, the robot 1 m beside it."""
    from hub.paths import shared_data_dir
    from model_zoo.lifting.keypoints import video_dog

    skeleton, order = video_dog().tree()
    points = np.asarray(reply["joints_3d_world"], dtype=np.float64)[:, order]
    drawn = [{"path": "world/dog", "label": "the dog, lifted from the video", "skeleton": skeleton,
              "positions": points, "fps": reply["fps"]}]  # fmt: skip
    robot, data = reply.get("robot"), shared_data_dir()
    if robot and data is not None:
        spec = ROBOTS[robot["robot"]]
        drawn.append({
            "path": f"world/{robot['robot']}", "label": f"{robot['robot']}, retargeted (1 m to the side)",
            "urdf": data / spec.urdf, "package_path": data / spec.package_path, "joints": robot["joint_names"],
            "angles": np.asarray(robot["joints"]), "fps": robot["fps"],
            "base_positions": np.asarray(robot["base_position"]) + np.array([0.0, -1.0, 0.0]),
            "base_rotations": np.asarray(robot["base_quaternion"]),
        })  # fmt: skip
    return drawn


def keypoints_example() -> dict:
    """One second of the procedural demo dog's walk seen from its side by a 1280 x 720 camera 4 m away (focal length
    1,000 px, given), as the 16 video-dog keypoints in pixels (works as it is, no data needed)."""
    from hub.demo import demo_dog
    from model_zoo.lifting.cameras import Cameras, look_at, project, to_camera
    from model_zoo.lifting.data import mann_to_video_dog
    from model_zoo.lifting.keypoints import video_dog

    walk = demo_dog("walk", seconds=1.0)
    points = walk.positions()[:, mann_to_video_dog(walk.skeleton)]
    target = points[:, 0].mean(axis=0)
    centre = target + np.array([0.0, -4.0, 0.3])
    K = np.array([[[1000.0, 0.0, 640.0], [0.0, 1000.0, 360.0], [0.0, 0.0, 1.0]]])
    camera = Cameras(K, look_at(centre[None], target[None], np.zeros(1)), centre[None], np.array([[1280.0, 720.0]]))
    pixels = project(to_camera(points[None], camera), camera)[0]
    keypoints = np.concatenate([pixels, np.full((*pixels.shape[:2], 1), 0.9)], axis=-1)
    return {"image_size": [1280, 720], "fps": walk.fps, "focal_px": 1000.0, "names": list(video_dog().names),
            "keypoints": keypoints.round(2).tolist()}  # fmt: skip


def demo_call(store) -> DemoCall | None:
    """BADJA's ``rs_dog`` keypoints lifted to 3D and retargeted onto AlienGo, its AMP file written (``motionhub
    demo``); None without the shared data."""
    from hub.paths import shared_data_dir

    data = shared_data_dir()
    clip = None if data is None else data / "video2d/badja/joint_annotations/rs_dog.json"
    if clip is None or not clip.is_file():
        return None
    body = {"image_size": [1280, 720], "fps": 30, "file_name": clip.name, "file_text": clip.read_text(),
            "robot": "aliengo", "amp": True}  # fmt: skip

    def describe(status: int, reply: dict) -> str:
        if status != 200:
            return f"{status} {reply}"[:200]
        return (
            f"{reply['frames']} frames lifted to 3D (bone-length CV {reply['summary']['bone_length_cv_mean']:.3f}), "
            f"onto AlienGo: {reply['robot']['summary']}"[:300]
        )

    def write(reply: dict, folder: Path) -> list[Path]:
        from hub.io import atomic_write_text

        atomic_write_text(folder / "rs_dog_lifted.json", json.dumps(reply) + "\n")
        atomic_write_text(folder / "rs_dog_aliengo_amp.json", json.dumps(reply["robot"]["amp"], indent=1) + "\n")
        return [folder / "rs_dog_lifted.json", folder / "rs_dog_aliengo_amp.json"]

    return DemoCall("/v1/lift", body, "BADJA rs_dog's 2D keypoints, onto AlienGo", describe, write)


SERVICE = MethodService(
    repo_id="motionhub/lifting-stgnet",
    load=load_model,
    http=(
        HttpRoute(
            "/v1/lift",
            "Track and lift a video's 2D dog keypoints (DeepLabCut CSV / H5, BADJA JSON, T-LEAP CSV, or JSON keypoints) "
            "to 3D with STGNet, and retarget them onto a robot (AlienGo by default).",
            LiftResponse,
            lift,
            {
                "content": {
                    "application/json": {"schema": json_body_schema(LiftRequest), "example": keypoints_example()}
                },
                "required": True,
            },
            ("application/json",),
            draw=draw_lifted,
            upload_replaces=("names", "keypoints"),
        ),
    ),
    demo=demo_call,
)
