"""A walk generated offline from a command script, and the document ``motionhub generate walk`` and
``POST /v1/generate/humanoid-walk`` write: joints, base, footsteps, postural at 100 Hz with the CoM, the ZMP check
and the DCM plan inputs (``postural``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hub.errors import CheckpointError, InputError
from hub.robots.icub import ADHERENT_JOINTS, ICub
from model_zoo.mann.commands import CommandScript, commands_at
from model_zoo.mann.features import DT
from model_zoo.mann.footsteps import Footstep
from model_zoo.mann.generator import WalkGenerator, yaw_quaternion
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import WalkCommand
from model_zoo.mann.postural import postural, zmp_check

__all__ = ["GeneratedWalk", "generate", "walk_document", "FPS"]

FPS = int(round(1 / DT))


@dataclass(frozen=True)
class GeneratedWalk:
    """A walk at 50 Hz: per step the joints (T, 32), root_link positions (T, 3) and yaws (T,), facings (T, 2),
    expert weights (T, K), support vertices (T,), commanded walking types and sticks, the stop rule's holds; the
    footsteps as saved (``footsteps.FootstepExtractor.finish``). Row 0 is the standing start."""

    joints: np.ndarray
    base_position: np.ndarray
    yaw: np.ndarray
    facing: np.ndarray
    omega: np.ndarray
    support_vertex: np.ndarray
    walking_type: list
    commands: list
    stopped: np.ndarray
    footsteps: list[Footstep]

    @property
    def base_quaternion(self) -> np.ndarray:
        return yaw_quaternion(self.yaw)

    @property
    def times(self) -> np.ndarray:
        return np.arange(len(self.joints)) * DT


def finite_walk(walk: GeneratedWalk) -> GeneratedWalk:
    """``walk``, or ``CheckpointError`` where it left the finite numbers (a MANN trained on too little data diverges:
    what the service and the CLI answer then, instead of failing on its NaN quaternions)."""
    bad = ~(np.isfinite(walk.joints).all(axis=1) & np.isfinite(walk.base_position).all(axis=1))
    if bad.any():
        raise CheckpointError(
            f"the checkpoint's walk diverged after {np.argmax(bad) * DT:.2f} s (its joints left the finite numbers): a "
            "MANN trained on too little data (the procedural demo walk?); retrain it with: motionhub models train mann"
        )
    return walk


def generate(
    net: NumpyMANN,
    robot: ICub,
    commands: CommandScript | list[WalkCommand],
    seconds: float,
    *,
    stop_rule: bool = True,
    idle_rule: bool = True,
) -> GeneratedWalk:
    """``seconds`` of walking at 50 Hz under ``commands`` (a script, or one command per step); the rules that hold
    the yaw (``generator``) can be turned off to see what they do."""
    steps = int(round(seconds / DT))
    if steps < 1:
        raise InputError(f"seconds: walk at least one step of {DT} s, got {seconds}")
    if isinstance(commands, CommandScript):
        commands = commands_at(commands, np.arange(steps) * DT)
    g = WalkGenerator(net, robot, stop_rule=stop_rule, idle_rule=idle_rule)
    rows = [(g.joints, g.base_position, g.yaw, g.facing, np.full(net.experts, np.nan), g.support_vertex)]
    kinds, stopped = ["idle"], [False]
    for command in commands[:steps]:
        r = g.step(command)
        rows.append((r.joints, r.base_position, r.yaw, r.facing, r.omega, r.support_vertex))
        kinds.append(r.walking_type)
        stopped.append(r.stopped)
    cols = list(zip(*rows))
    return GeneratedWalk(
        np.array(cols[0]),
        np.array(cols[1]),
        np.array(cols[2]),
        np.array(cols[3]),
        np.array(cols[4]),
        np.array(cols[5], dtype=int),
        kinds,
        [WalkCommand(), *commands[:steps]],
        np.array(stopped),
        g.footsteps.finish(steps * DT),
    )


def walk_document(robot: ICub, walk: GeneratedWalk, *, model: str, revision: str | None) -> dict:
    """The JSON document of a generated walk (module docstring)."""
    post = postural(robot, walk.joints, walk.base_position, walk.base_quaternion, FPS)
    check = zmp_check(post, walk.footsteps)
    r = lambda a, d=5: np.round(a, d).tolist()  # noqa: E731
    return {
        "model": model,
        "revision": revision,
        "fps": FPS,
        "frames": len(walk.joints),
        "joint_names": list(ADHERENT_JOINTS),
        "joints": r(walk.joints),
        "base_position": r(walk.base_position),
        "base_quaternion": r(walk.base_quaternion, 6),
        "yaw": r(walk.yaw),
        "walking_type": walk.walking_type,
        "commands": [{"motion": list(c.motion), "facing": list(c.facing)} for c in walk.commands],
        "stopped": walk.stopped.tolist(),
        "expert_weights": [None if np.isnan(w).any() else r(w, 4) for w in walk.omega],
        "footsteps": [s.document() for s in walk.footsteps],
        "postural": {
            "fps": post.fps,
            "joints": r(post.joints),
            "base_position": r(post.base_position),
            "base_quaternion": r(post.base_quaternion, 6),
            "links": {k: r(q, 6) for k, q in post.links.items()},
            "com": r(post.com),
        },
        "zmp": {
            "fraction_inside": round(check["fraction_inside"], 4),
            "worst_excursion_cm": None
            if check["worst_excursion_cm"] is None
            else round(check["worst_excursion_cm"], 2),
            "without_support_s": check["without_support_s"],
            "zmp": r(check["zmp"]),
            "controller": {k: v if v is None else round(v, 4) for k, v in check["controller"].items()},
        },
        "dcm_plan": {
            "footsteps": [
                {k: s.document()[k] for k in ("foot", "position_2d", "yaw", "activation", "deactivation")}
                for s in walk.footsteps
            ],
            "com": r(post.com),
            "dcm": r(check["dcm"]),
            "omega": round(check["omega"], 5),
            "fps": post.fps,
        },
        "conventions": "world Z up, metres, radians; quaternions x y z w; root_link's -x is the robot's forward; "
        "commands are joypad sticks (x right, y down)",
    }
