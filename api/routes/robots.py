"""``POST /v1/map/quadruped-to-robot``: a dog motion retargeted onto a quadruped robot (``hub.robots``), and
``POST /v1/map/human-to-humanoid``: a human motion (a BVH) onto iCub by WBGR and the feasible base.

The robot, the leg order and whether to add the AMP JSON are query parameters; the body is the motion: JSON
positions of named points (the MANN dog skeleton's 27 or the 16 video-dog points) or a BVH of the dog skeleton.
The work (decoding, retargeting, the answer's JSON) runs in the service's worker pool.
"""

from __future__ import annotations

from enum import Enum
from typing import Annotated, Literal

from fastapi import APIRouter, HTTPException, Query, Request
from fastapi.responses import Response
from pydantic import BaseModel, Field, ValidationError

from api.errors import unprocessable
from api.schemas import errors
from hub.demo import demo_bvh
from hub.formats import BVH_MEDIA_TYPES, read_bvh_bytes
from hub.input_checks import FPS_RANGE, Limits, count_numbers, float_array
from hub.robots.icub_retarget import icub_csv_text, icub_motion_document, retarget_human
from hub.robots.quadruped import ROBOTS
from hub.robots.quadruped_retarget import DogKeypoints, retargeter, robot_motion_document
from model_zoo.registry import json_body_schema

__all__ = ["router", "DogPositions", "RobotMotionResponse", "HumanoidMotionResponse"]

router = APIRouter(prefix="/v1", tags=["robots"])
LegOrderName = Literal["FL_FR_RL_RR", "FR_FL_RR_RL"]
RobotName = Enum("RobotName", {name: name for name in sorted(ROBOTS)}, type=str)


Point = Annotated[list[float], Field(min_length=3, max_length=3)]


class DogPositions(BaseModel):
    fps: float = Field(ge=FPS_RANGE[0], le=FPS_RANGE[1], description="frames per second")
    names: list[str] = Field(
        min_length=1, max_length=64, description="point names: the MANN dog skeleton's or the 16 video-dog points"
    )
    positions: list[list[Point]] = Field(
        min_length=2, description="frames x points x [x, y, z] (m, world, Z up, ground z = 0)"
    )


class RobotMotionResponse(BaseModel):
    robot: str
    fps: float
    leg_order: str
    joint_names: list[str] = Field(description="the 12 joints in the leg order")
    joints: list[list[float]] = Field(description="frames x 12 joint angles (rad)")
    base_position: list[list[float]] = Field(description="frames x [x, y, z] of the URDF root link (m, world)")
    base_quaternion: list[list[float]] = Field(description="frames x [qx, qy, qz, qw] of the base in the world")
    toes_base: list[list[list[float]]] = Field(description="frames x 4 toes (leg order) x [x, y, z] in the base frame")
    summary: dict = Field(description="convergence, velocity limits, lowest toe (mm), keypoint tracking error (mm)")
    amp: dict | None = Field(None, description="the AMP_for_hardware JSON (61 values a frame), when amp=true")


def _dog(body: bytes, media: str, limits: Limits) -> DogKeypoints:
    limits.check_values(count_numbers(body, media))
    if media == "application/json":
        try:
            req = DogPositions.model_validate_json(body or b"null")
        except ValidationError as exc:
            raise unprocessable(exc) from None
        limits.check_frames(len(req.positions), "positions")
        points = float_array(req.positions, "positions", f"(frames, {len(req.names)}, 3)")
        return DogKeypoints.from_positions(req.names, points, req.fps)
    motion = read_bvh_bytes(body, "the uploaded BVH")
    limits.check_frames(motion.num_frames, "the BVH")
    return DogKeypoints.from_positions(motion.skeleton.names, motion.positions(), motion.fps)


def map_to_robot(body: bytes, media: str, limits: Limits, robot: str, leg_order: str, amp: bool) -> str:
    """The answer's JSON (in a worker thread)."""
    dog = _dog(body, media, limits)
    document = robot_motion_document(retargeter(robot).retarget(dog), leg_order, amp)
    return RobotMotionResponse.model_construct(**document).model_dump_json()


def _dog_positions_example() -> dict:
    """Half a second of the procedural demo dog's walk as joint positions (works as it is, no data needed)."""
    from hub.demo import demo_dog

    walk = demo_dog("walk", seconds=0.5)
    return {"names": walk.skeleton.names, "fps": walk.fps, "positions": walk.positions().round(4).tolist()}


BODY_DOC = {
    "requestBody": {
        "content": {
            "application/json": {"schema": json_body_schema(DogPositions), "example": _dog_positions_example()},
            "text/plain": {
                "schema": {"type": "string"},
                "description": "a BVH of the MANN dog skeleton",
                "example": demo_bvh("dog", "walk"),
            },
        },
        "required": True,
    }
}


@router.post(
    "/map/quadruped-to-robot",
    response_model=RobotMotionResponse,
    openapi_extra=BODY_DOC,
    responses=errors(413, 415, 422, 503),
)
async def map_quadruped_to_robot(
    request: Request,
    robot: Annotated[RobotName, Query(description="the robot")],
    leg_order: Annotated[LegOrderName, Query(description="leg order of the joints and toes")] = "FL_FR_RL_RR",
    amp: Annotated[bool, Query(description="add the AMP_for_hardware JSON")] = False,
) -> Response:
    """Retarget a dog motion (JSON positions or a dog BVH) onto AlienGo, A1 or Go1 (Imitation from Videos eqs. 24-25)."""
    media = request.headers.get("content-type", "application/json").split(";")[0].strip().lower()
    if media not in ("application/json", *BVH_MEDIA_TYPES):
        raise HTTPException(415, detail=f"content-type {media!r}: send application/json or text/plain (a dog BVH)")
    body = await request.body()
    app = request.app
    limits = app.state.settings.limits
    answer = await app.state.work.run(map_to_robot, body, media, limits, robot.value, leg_order, amp)
    return Response(content=answer, media_type="application/json")


class HumanoidMotionResponse(BaseModel):
    robot: str
    fps: float
    joint_names: list[str] = Field(description="the 32 joints, ADHERENT's order")
    joints: list[list[float]] = Field(description="frames x 32 joint angles (rad)")
    base_position: list[list[float]] = Field(description="frames x root_link position (m, world, Z up, ground z = 0)")
    base_quaternion: list[list[float]] = Field(description="frames x root_link [qx, qy, qz, qw] (its -x is forward)")
    contacts: list[list[int]] = Field(description="frames x [left, right] foot on the ground")
    summary: dict = Field(description="frames, convergence, orientation errors (deg), lowest foot vertex (m)")
    csv: str | None = Field(None, description="the CSV of motionhub retarget --robot icub, when csv=true")


def map_to_humanoid(body: bytes, limits: Limits, csv: bool) -> str:
    """The answer's JSON (in a worker thread)."""
    limits.check_values(count_numbers(body, "text/plain"))
    human = read_bvh_bytes(body, "the uploaded BVH")
    limits.check_frames(human.num_frames, "the BVH")
    limits.check_frames_out(int(round(human.num_frames * 50 / human.fps)) + 1, "the iCub motion at 50 Hz")
    result = retarget_human(human)
    document = icub_motion_document(result)
    return HumanoidMotionResponse.model_construct(
        **document, csv=icub_csv_text(result) if csv else None
    ).model_dump_json()


@router.post(
    "/map/human-to-humanoid",
    response_model=HumanoidMotionResponse,
    openapi_extra={
        "requestBody": {
            "content": {
                "text/plain": {
                    "schema": {"type": "string"},
                    "description": "a full-body human BVH",
                    "example": demo_bvh("human", "walk"),
                }
            },
            "required": True,
        }
    },
    responses=errors(413, 415, 422, 503),
)
async def map_human_to_humanoid(
    request: Request, csv: Annotated[bool, Query(description="add the CSV (one row per frame)")] = False
) -> Response:
    """Retarget a full-body human motion (a BVH on a skeleton motionhub maps) onto iCub at 50 Hz (ADHERENT's WBGR and
    kinematically feasible base), as motionhub/icub-retargets is built."""
    media = request.headers.get("content-type", "text/plain").split(";")[0].strip().lower()
    if media not in BVH_MEDIA_TYPES:
        raise HTTPException(415, detail=f"content-type {media!r}: send a BVH as text/plain")
    body = await request.body()
    app = request.app
    answer = await app.state.work.run(map_to_humanoid, body, app.state.settings.limits, csv)
    return Response(content=answer, media_type="application/json")
