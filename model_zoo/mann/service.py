"""What MANN serves: ``POST /v1/generate/humanoid-walk`` (a command script -> a walk) and the live
``WS /v1/generate/stream`` (command frames in, the generator stepped at 50 Hz of the session's clock).

A live session's clock starts at its first frame's ``t``; each frame runs the steps due up to its ``t`` (at most
``MAX_STEPS_PER_FRAME``: a client that falls silent longer does not make the server catch up for it, its clock
skips, and the reply says how many steps were skipped), with the command of that frame. The due steps of all
sessions of one checkpoint run together, one network call (``NumpyMANN.predict_batch``) per step for all of them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hub.errors import MotionValueError
from hub.input_checks import Limits, check_time
from hub.robots.icub import ICub, adherent_urdf
from model_zoo.mann.commands import Command, CommandScript
from model_zoo.mann.features import DT
from model_zoo.mann.generator import WalkGenerator, yaw_quaternion
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import WalkCommand
from model_zoo.mann.postural import CONTROLLER_HZ
from model_zoo.registry import DemoCall, HttpRoute, LiveRoute, MethodService, Served, json_body_schema

__all__ = ["SERVICE", "WalkModel", "WalkRequest", "WalkResponse", "LiveWalk", "load_walk_model"]

MAX_STEPS_PER_FRAME = 25  # 0.5 s of the session's clock per frame at most
MAX_HTTP_SECONDS = 60.0  # a request's walk: about 3,000 steps, a few seconds of one work thread


@dataclass(frozen=True)
class WalkModel:
    """A MANN checkpoint made servable: its numpy step and the iCub it drives."""

    net: NumpyMANN
    robot: ICub


def load_walk_model(path: Path) -> WalkModel:
    """The checkpoint and the iCub, and one step walked: the generator's compiled kernels (``kernels``) are
    compiled, or read from numba's cache, here rather than in a client's first request."""
    from model_zoo.mann.modeling import load_model

    model = WalkModel(NumpyMANN(load_model(path)), ICub(adherent_urdf()))
    WalkGenerator(model.net, model.robot).step(WalkCommand())
    return model


class WalkRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    commands: list[Command] = Field(min_length=1, max_length=10_000, description="the command script")
    seconds: float = Field(
        ge=DT,
        le=MAX_HTTP_SECONDS,
        allow_inf_nan=False,
        description=f"how long to walk (at most {MAX_HTTP_SECONDS:g} s a request: longer walks by the live stream or "
        "motionhub generate walk)",
    )
    stop_rule: bool = Field(
        True, strict=True, description="zero the yaw rate when the input stops changing (the paper's rule)"
    )


# forward at full stick for 3 s, then the stick released: the walk stops (the joypad's y is down: -1 is forward)
WALK_EXAMPLE = {"commands": [{"t": 0, "motion": [0, -1], "facing": [0, -1]}, {"t": 3, "motion": [0, 0]}], "seconds": 5}


class WalkResponse(BaseModel):
    model: str
    revision: str | None
    fps: int
    frames: int
    joint_names: list[str]
    joints: list = Field(description="frames x 32 joint angles (rad), joint_names' order")
    base_position: list = Field(description="frames x root_link position (m, world, Z up)")
    base_quaternion: list = Field(description="frames x root_link orientation (x y z w; its -x is forward)")
    yaw: list
    walking_type: list
    commands: list
    stopped: list
    expert_weights: list
    footsteps: list = Field(description="foot, activation, deactivation (s), position, yaw, rotation")
    postural: dict = Field(description="joints, base, link orientations and CoM at 100 Hz")
    zmp: dict = Field(description="LIP ZMP against the footsteps' support polygon: fraction inside, worst excursion")
    dcm_plan: dict = Field(description="footsteps and CoM / DCM at 100 Hz as a DCM planner takes them")
    conventions: str


def generate_walk(served: Served, body: bytes, media_type: str, limits: Limits) -> WalkResponse:
    """A command script (JSON) -> the walk document (``model_zoo.mann.walk``)."""
    from model_zoo.mann.walk import finite_walk, generate, walk_document

    req = WalkRequest.model_validate_json(body or b"null")  # a ValidationError is the service's 422
    script = CommandScript.model_validate({"commands": [c.model_dump(exclude_none=True) for c in req.commands]})
    steps = int(round(req.seconds / DT))
    limits.check_frames_out(int(round(req.seconds * CONTROLLER_HZ)) + 1, "the walk's postural at 100 Hz")
    walk = finite_walk(generate(served.model.net, served.model.robot, script, steps * DT, stop_rule=req.stop_rule))
    document = walk_document(served.model.robot, walk, model=served.repo_id, revision=served.revision)
    return WalkResponse.model_construct(**document)


class LiveWalk:
    """One ``WS /v1/generate/stream`` session: a ``WalkGenerator`` stepped by the service's batched updates."""

    def __init__(self, served: Served) -> None:
        self.batch_key = served.model
        self.generator = WalkGenerator(served.model.net, served.model.robot)
        self._t: float | None = None
        self._start: float | None = None
        self.due = 0
        self.skipped = 0
        self.command = None
        self.last = None
        self._new_footsteps: list = []

    def push(self, message: dict) -> bool:
        if not isinstance(message, dict) or "t" not in message:
            raise MotionValueError(
                "a frame is {'t': seconds, 'motion': [x, y], 'facing': [x, y]} or {'t', 'velocity', 'facing_deg'}"
            )
        t = check_time(message["t"], self._t)
        self.command = Command.model_validate({**message, "t": 0.0}).walk_command()  # a ValidationError names the field
        self._t = t
        if self._start is None:
            self._start = t
        target = int(np.floor((t - self._start) / DT + 1e-9))
        due = target - self.generator.steps - self.skipped
        self.skipped += max(0, due - MAX_STEPS_PER_FRAME)
        self.due = min(max(0, due), MAX_STEPS_PER_FRAME)
        return self.due > 0

    def step_input(self) -> np.ndarray:
        return self.generator.prepare(self.command)

    def step_output(self, y: np.ndarray, omega: np.ndarray) -> None:
        self.last = self.generator.apply(y, omega)
        self._new_footsteps += self.last.footsteps
        self.due -= 1

    def reply(self, message: dict) -> dict:
        g = self.generator
        new, self._new_footsteps = self._new_footsteps, []
        return {
            "t": message["t"],
            "steps": g.steps,
            "skipped": self.skipped,
            "joints": g.joints.round(5),
            "base_position": g.base_position.round(5),
            "base_quaternion": yaw_quaternion(g.yaw).round(6),
            "support_foot": "left" if g.support_vertex < 4 else "right",
            "walking_type": None if self.last is None else self.last.walking_type,
            "stopped": None if self.last is None else self.last.stopped,
            "expert_weights": None if self.last is None else self.last.omega.round(4),
            "footsteps": [s.document() for s in new],
        }

    def close(self) -> None:
        pass


def update_live(sessions: list[LiveWalk]) -> None:
    """The due steps of these sessions (of one checkpoint): each step one network call for every session due."""
    while True:
        due = [s for s in sessions if s.due > 0]
        if not due:
            return
        x = np.stack([s.step_input() for s in due])
        y, omega = due[0].generator.net.predict_batch(x)
        for s, yi, wi in zip(due, y, omega):
            s.step_output(yi, wi)


def draw_walk(served: Served, reply: dict) -> list[dict]:
    """The generated walk (the try-it form's recording): the iCub with its meshes moved by the answered joints and
    base (joints kept within the mesh model's limits, which it writes with fewer digits)."""
    from hub.robots.icub import ICub, adherent_urdf, mesh_model

    robot, (urdf, package) = ICub(adherent_urdf()), mesh_model()
    angles = np.clip(np.asarray(reply["joints"], dtype=np.float64), robot.lower + 1e-5, robot.upper - 1e-5)
    return [
        {
            "path": "world/icub",
            "label": "iCub, generated by MANN from the command script",
            "urdf": urdf,
            "package_path": package,
            "joints": reply["joint_names"],  # ADHERENT's order, as the limits
            "angles": angles,
            "fps": reply["fps"],
            "base_positions": np.asarray(reply["base_position"], dtype=np.float64),
            "base_rotations": np.asarray(reply["base_quaternion"], dtype=np.float64),
        }
    ]


def demo_call(store) -> DemoCall:
    """A joypad script (forward, a turn to the left while walking, the stick released) turned into an iCub walk,
    written as JSON and as BVH (``motionhub demo``)."""
    script = {
        "commands": [
            {"t": 0, "motion": [0, -1]},
            {"t": 4, "motion": [0, -1], "facing": [-1, 0]},
            {"t": 7, "motion": [0, 0]},
        ],
        "seconds": 10,
    }

    def describe(status: int, reply: dict) -> str:
        if status != 200:
            return f"{status} {reply}"[:200]
        travel = np.linalg.norm(np.subtract(reply["base_position"][-1], reply["base_position"][0])[:2])
        return f"{reply['frames']} frames at {reply['fps']} Hz, the base {travel:.2f} m from where it started"

    def write(reply: dict, folder: Path) -> list[Path]:
        from hub.io import atomic_write_text
        from hub.robots.icub import ICub, adherent_urdf
        from hub.robots.icub_bvh import write_icub_bvh

        joints, base = (np.asarray(reply[k], dtype=np.float64) for k in ("joints", "base_position"))
        quats = np.asarray(reply["base_quaternion"], dtype=np.float64)
        bvh = write_icub_bvh(ICub(adherent_urdf()), joints, base, quats, reply["fps"], folder / "icub_walk.bvh")
        atomic_write_text(folder / "icub_walk.json", json.dumps(reply) + "\n")
        return [folder / "icub_walk.json", bvh]

    return DemoCall("/v1/generate/humanoid-walk", script, "a 10 s joypad script", describe, write)


SERVICE = MethodService(
    repo_id="motionhub/mann-icub",
    load=load_walk_model,
    http=(
        HttpRoute(
            "/v1/generate/humanoid-walk",
            "Generate iCub walking (ADHERENT's MANN at 50 Hz) from a command script: joints, base, footsteps, the "
            "postural and CoM at 100 Hz, the ZMP check and the DCM plan inputs.",
            WalkResponse,
            generate_walk,
            {
                "content": {"application/json": {"schema": json_body_schema(WalkRequest), "example": WALK_EXAMPLE}},
                "required": True,
            },
            ("application/json",),
            draw=draw_walk,
        ),
    ),
    demo=demo_call,
    live=(
        LiveRoute(
            "/v1/generate/stream",
            "One live walking session per connection: send {'t': s, 'motion': [x, y], 'facing': [x, y]} (joypad "
            "sticks, x right, y down, in [-1, 1]) or {'t', 'velocity': [forward, left], 'facing_deg'} at any rate; "
            "the generator steps at 50 Hz of the session's clock (from the first frame's t) and each reply gives "
            "{'t', 'steps', 'skipped', 'joints' (32), 'base_position', 'base_quaternion', 'support_foot', "
            "'walking_type', 'stopped', 'expert_weights', 'footsteps' (those started since the last reply)}; a frame "
            "that cannot be used gets {'error': ...} and the session goes on.",
            LiveWalk,
            update_live,
        ),
    ),
)
