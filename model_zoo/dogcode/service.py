"""What Dog Code serves (``MethodService``): ``POST /v1/map/human-to-quadruped`` and the live ``WS /v1/map/stream``.

The service (``api/``) mounts these routes from the registration and runs them: the HTTP handler in a worker thread,
the live sessions' updates batched in its event loop (``LiveRoute.update``: the sessions due in one pass, one network
call). Request and response schemas are here, beside the code that reads and writes them.
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, Field

from hub.constants import DATASET_REPO_IDS
from hub.demo import demo_bvh
from hub.errors import MotionValueError
from hub.formats import BVH_MEDIA_TYPES
from hub.input_checks import FPS_RANGE, Limits, check_time
from hub.skeleton import Skeleton
from hub.store import HubStore
from model_zoo.registry import DemoCall, HttpRoute, LiveRoute, MethodService, Served, json_body_schema

__all__ = ["SERVICE", "TrackerSequence", "DogMotionResponse", "LiveMapping"]


class TrackerSequence(BaseModel):
    fps: float = Field(description="frames per second of the tracker samples", ge=FPS_RANGE[0], le=FPS_RANGE[1])
    trackers: list[list[list[float]]] = Field(
        description="frames x 6 devices (headset, left_controller, right_controller, pelvis, left_foot, right_foot) "
        "x [x, y, z (m, world, Z up), qx, qy, qz, qw]"
    )


class DogMotionResponse(BaseModel):
    fps: int = Field(description="frames per second of the dog motion (20: the model's rate)")
    names: list[str] = Field(description="pose vector names (dog-mocap's observation.state)")
    poses: list[list[float]] = Field(
        description="root-centric pose per frame: local 6D rotations, then the hips position (m)"
    )
    joint_positions: list[list[list[float]]] = Field(
        description="world positions of the 27 dog points per frame (m, Z up)"
    )
    root: list[list[float]] = Field(description="per frame: root x, y (m, world) and heading (rad)")
    sitting: list[float] = Field(
        description="limb-control state per frame: 0 the human's legs drive the front paws, 1 the arms (blended)"
    )
    planted: list[list[bool]] = Field(
        description="per frame, left and right front paw: on the ground because its human foot is"
    )
    model: str
    revision: str | None


def load_mapper(path):
    """The offline ``Mapper`` of the checkpoint at ``path`` (its skeleton from its config)."""
    from model_zoo.dogcode.inference import Mapper, load_model

    model = load_model(path)
    return Mapper(model, Skeleton.from_dict(model.skeleton))


def map_human_to_quadruped(served: Served, body: bytes, media_type: str, limits: Limits) -> DogMotionResponse:
    """A tracker sequence (JSON) or a full-body human BVH -> the dog motion at 20 fps (at most ``limits`` frames in
    and out, checked before mapping)."""
    from model_zoo.dogcode.inference import dog_document, dog_motion_to_motion
    from model_zoo.dogcode.inputs import trackers_from_array, trackers_from_bvh

    if media_type == "application/json":
        req = TrackerSequence.model_validate_json(body or b"null")  # a ValidationError is the service's 422
        positions, rotations, fps = trackers_from_array(req.trackers, req.fps)
    else:  # one of BVH_MEDIA_TYPES: the service answers 415 for any type the route does not declare
        positions, rotations, fps = trackers_from_bvh(body)
    mapper = served.model
    limits.check_frames(len(positions), "the tracker sequence")
    limits.check_frames_out(int(np.ceil(len(positions) * mapper.fps / fps)), f"the dog motion at {mapper.fps} fps")
    dog = mapper.map(positions, rotations, fps)
    world = dog_motion_to_motion(dog, mapper.retargeter.skeleton).positions()
    return DogMotionResponse.model_construct(
        **dog_document(dog), joint_positions=world.round(5).tolist(), model=served.repo_id, revision=served.revision
    )


class LiveMapping:
    """One ``WS /v1/map/stream`` session: an ``OnlineMapper`` updated by the service's batched updates."""

    def __init__(self, served: Served) -> None:
        from model_zoo.dogcode.inference import OnlineMapper

        self.batch_key = served.model  # sessions of one Mapper are updated in one batch
        self.online = OnlineMapper(served.model, background=False)
        self._t: float | None = None  # the last frame's time

    def push(self, message: dict) -> bool:
        from model_zoo.dogcode.inputs import tracker_quaternions

        if not isinstance(message, dict) or "t" not in message or "trackers" not in message:
            raise MotionValueError("a frame is {'t': seconds, 'trackers': [[x, y, z, qx, qy, qz, qw] x 6]}")
        t = check_time(message["t"], self._t)
        positions, quats = tracker_quaternions([message["trackers"]])
        made = self.online.push(t, positions[0], quats[0])
        self._t = t
        return made

    def reply(self, message: dict) -> dict:
        online = self.online
        pose = online.pose()
        return {
            "t": message["t"],
            "pose": None if pose is None else pose.round(5),
            "sitting": round(online.sitting, 4),
            "planted": list(online.planted),
            "updates": online.updates,
            "update_ms": round(1000 * online.update_seconds[-1], 3) if online.update_seconds else None,
        }

    def close(self) -> None:
        self.online.close()


def update_live(sessions: list[LiveMapping]) -> None:
    """One batched update of the due sessions (of one Mapper): R of their new frames together, one network call."""
    from model_zoo.dogcode.inference import update_sessions

    update_sessions([s.online for s in sessions])


def draw_dog(served: Served, reply: dict) -> list[dict]:
    """The mapped dog (the try-it form's recording): its skeleton moved by the answered joint positions."""
    return [
        {
            "path": "world/dog",
            "label": "the dog, mapped from the human by Dog Code",
            "skeleton": served.model.retargeter.skeleton,
            "positions": np.asarray(reply["joint_positions"], dtype=np.float64),
            "fps": reply["fps"],
        }
    ]


def trackers_example() -> dict:
    """One second of the procedural demo human's walk as its six trackers at 30 fps (works as it is, no data)."""
    from hub.datasets.human_vr import body_frames
    from hub.demo import demo_human
    from hub.rotations import matrix_to_quat, rot6d_to_matrix
    from hub.transforms import resample

    tracks = body_frames(resample(demo_human("walk", seconds=1.0), 30))["observation.trackers"].reshape(-1, 6, 9)
    trackers = np.concatenate([tracks[..., :3], matrix_to_quat(rot6d_to_matrix(tracks[..., 3:]))], axis=-1)
    return {"fps": 30, "trackers": trackers.round(5).tolist()}


BODY_DOC = {
    "content": {
        "application/json": {"schema": json_body_schema(TrackerSequence), "example": trackers_example()},
        "text/plain": {
            "schema": {"type": "string"},
            "description": "a full-body human BVH (a skeleton motionhub maps)",
            "example": demo_bvh("human", "walk"),
        },
    },
    "required": True,
}


def demo_call(store: HubStore) -> DemoCall:
    """The first human-vr-tracks episode's six trackers, mapped to the dog (``motionhub demo``)."""
    from hub.datasets.frames import read_frames
    from hub.rotations import matrix_to_quat, rot6d_to_matrix

    human = read_frames(store.dataset_dir(DATASET_REPO_IDS["human-vr-tracks"]))
    tracks = human["observation.trackers"][human["episode_index"] == 0].reshape(-1, 6, 9).astype(np.float64)
    trackers = np.concatenate([tracks[..., :3], matrix_to_quat(rot6d_to_matrix(tracks[..., 3:]))], axis=-1)

    def describe(status: int, reply: dict) -> str:
        if status != 200:
            return f"{status} {reply}"[:200]
        return (
            f"{len(reply['poses'])} dog poses at {reply['fps']} fps, arms "
            f"driving the paws in {100 * np.mean(reply['sitting']):.0f} % of them, front paws planted with the human "
            f"feet in {100 * np.mean(reply['planted']):.0f} %; live: WS /v1/map/stream"
        )

    body = {"fps": 30, "trackers": trackers.round(5).tolist()}
    return DemoCall("/v1/map/human-to-quadruped", body, f"{len(tracks)} tracker frames at 30 fps", describe)


SERVICE = MethodService(
    repo_id="motionhub/dogcode",
    load=load_mapper,
    http=(
        HttpRoute(
            "/v1/map/human-to-quadruped",
            "Map a tracker sequence (JSON) or a full-body human BVH to dog motion (Dog Code).",
            DogMotionResponse,
            map_human_to_quadruped,
            BODY_DOC,
            ("application/json", *BVH_MEDIA_TYPES),
            draw=draw_dog,
        ),
    ),
    live=(
        LiveRoute(
            "/v1/map/stream",
            "One live session per connection: send {'t': s, 'trackers': [[x, y, z, qx, qy, qz, qw] x 6]} at any rate, "
            "receive {'t', 'pose' (129 or null before the first 20 Hz update), 'sitting', 'planted', 'updates' (network "
            "updates so far, one per 20 fps frame of the session's clock), 'update_ms' (the last one's time)} per frame; "
            "a frame that cannot be used gets {'error': ...} and the session goes on.",
            LiveMapping,
            update_live,
        ),
    ),
    demo=demo_call,
)
