"""``POST /v1/map/human-to-quadruped`` and ``WS /v1/map/stream``: Dog Code over HTTP and WebSocket."""

from __future__ import annotations

import asyncio
import json
from typing import Annotated

import numpy as np
import orjson
from fastapi import APIRouter, Depends, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.concurrency import run_in_threadpool
from pydantic import BaseModel, Field, ValidationError

from api.mapping_service import MappingService
from api.schemas import errors
from api.uploads import read_uploaded_bvh
from hub.errors import MotionhubError, MotionValueError

router = APIRouter(prefix="/v1/map", tags=["mapping"])


class TrackerSequence(BaseModel):
    fps: float = Field(description="frames per second of the tracker samples", gt=0, le=1000)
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


def get_mapping(request: Request) -> MappingService:
    return request.app.state.mapping


MappingDep = Annotated[MappingService, Depends(get_mapping)]
BODY_DOC = {
    "requestBody": {
        "content": {
            "application/json": {
                "schema": TrackerSequence.model_json_schema(ref_template="#/components/schemas/{model}")
            },
            "text/plain": {
                "schema": {"type": "string"},
                "description": "a full-body human BVH (a skeleton motionhub maps)",
            },
        },
        "required": True,
    }
}


def _trackers_of_bvh(body: bytes):
    from model_zoo.dogcode.inputs import trackers_from_motion

    return trackers_from_motion(read_uploaded_bvh(body))


@router.post(
    "/human-to-quadruped",
    response_model=DogMotionResponse,
    openapi_extra=BODY_DOC,
    responses=errors(409, 413, 415, 422),
)
async def map_human_to_quadruped(request: Request, mapping: MappingDep):
    """Map a tracker sequence (JSON) or a full-body human BVH to dog motion (Dog Code)."""
    from model_zoo.dogcode.inference import dog_motion_to_motion
    from model_zoo.dogcode.inputs import trackers_from_array

    mapper = mapping.require()
    body = await request.body()
    kind = request.headers.get("content-type", "application/json").split(";")[0].strip().lower()
    if kind == "application/json":
        try:
            req = TrackerSequence.model_validate_json(body or b"null")
        except ValidationError as exc:
            raise HTTPException(
                422, detail=[{"loc": ["body", *e["loc"]], "msg": e["msg"], "type": e["type"]} for e in exc.errors()]
            ) from None
        positions, rotations, fps = trackers_from_array(req.trackers, req.fps)
    elif kind in ("text/plain", "application/x-bvh", "text/x-bvh"):
        positions, rotations, fps = await run_in_threadpool(_trackers_of_bvh, body)
    else:
        raise HTTPException(415, detail=f"content-type {kind!r}: send application/json (trackers) or text/plain (BVH)")
    dog = await run_in_threadpool(mapper.map, positions, rotations, fps)
    world = dog_motion_to_motion(dog, mapper.retargeter.skeleton).positions()
    payload = {
        "fps": dog.fps,
        "names": dog.names,
        "poses": dog.poses.round(6).tolist(),
        "joint_positions": world.round(5).tolist(),
        "root": np.column_stack([dog.root_xy, dog.heading]).round(6).tolist(),
        "sitting": dog.sitting.round(4).tolist(),
        "planted": dog.planted.tolist(),
        "model": mapping.repo_id,
        "revision": mapping.revision,
    }
    return DogMotionResponse.model_construct(**payload)


@router.websocket("/stream")
async def map_stream(websocket: WebSocket) -> None:
    """One live session per connection: send ``{"t": s, "trackers": [[x, y, z, qx, qy, qz, qw] x 6]}``
    at any rate, receive ``{"t", "pose" (129 or null before the first 20 Hz update), "sitting", "planted", "updates"
    (network updates so far, one per 20 fps frame of the session's clock), "update_ms" (the last one's time)}`` per frame; a frame that cannot be used
    gets ``{"error": ...}`` and the session goes on."""
    from model_zoo.dogcode.inference import OnlineMapper
    from model_zoo.dogcode.inputs import tracker_quaternions

    await websocket.accept()
    service = websocket.app.state.mapping
    try:
        mapper = service.require()
    except MotionhubError as exc:
        await websocket.send_json({"error": str(exc)})
        await websocket.close(code=1011)
        return
    online = OnlineMapper(mapper, background=False)  # updated by the worker's LiveUpdates, in this event loop
    try:
        while True:
            text = await websocket.receive_text()
            try:
                message = json.loads(text)
                if not isinstance(message, dict) or "t" not in message or "trackers" not in message:
                    raise MotionValueError("a frame is {'t': seconds, 'trackers': [[x, y, z, qx, qy, qz, qw] x 6]}")
                positions, quats = tracker_quaternions([message["trackers"]])
                if online.push(float(message["t"]), positions[0], quats[0]):
                    await service.live.update(online)
            except (json.JSONDecodeError, MotionValueError, TypeError, ValueError) as exc:
                await websocket.send_json({"error": str(exc)})
                continue
            pose = online.pose()
            reply = {
                "t": message["t"],
                "pose": None if pose is None else pose.round(5),
                "sitting": round(online.sitting, 4),
                "planted": list(online.planted),
                "updates": online.updates,
                "update_ms": round(1000 * online.update_seconds[-1], 3) if online.update_seconds else None,
            }
            await websocket.send_text(
                orjson.dumps(reply, option=orjson.OPT_SERIALIZE_NUMPY).decode()
            )  # json.dumps: 62 us a reply, orjson 7
            await asyncio.sleep(0)
    except WebSocketDisconnect:
        pass
    finally:
        online.close()
