"""The generator's closed-loop check: a network driven from standing by held joypad sticks, and one score to rank
networks by.

A one-step figure cannot see what the generator does with a network: fed its own joints, the pose of a network
trained without dropout evolves by the network's own dynamics, which the commanded trajectory steers only weakly
(shuffling the future trajectory of training inputs changes the predicted joints by 0.05 std, shuffling the previous
joints by 1.3), so networks of the same one-step error (3.3 deg) walk forward at 0.01, 0.42 or 0.60 m/s depending on
the seed (``configuration``: the budget preset's input dropout and candidates). Each run (``SCENARIOS``) starts from
the checkpoint's standing state at the origin facing +x; its figures are over the last ``MEASURED_S``: the speed
(m/s; for a directed walk the step-by-step displacement along the asked direction turned with the robot's yaw, else
the straight-line distance covered over the time) and the yaw rate (deg/s).

``score``: lower is better. For each directed walk (forward, backward, sideways both ways, both forward diagonals,
the restart, forward after a sideways walk) its shortfall from ``SPEED``, the joypad's, along the asked direction (m/s; a walk faster than asked
is not penalised); for the turns while walking the speed error and 0.2 each when it does not turn its way by at least
``TURN_MIN_DEG_S``; for turning in place 0.01 per deg/s off ``TURN_IN_PLACE_DEG_S`` and its speed; for the still
runs (idle from the start, after a stop) the speed, and 0.01 per deg/s of yaw rate where none is asked.
"""

from __future__ import annotations

import math

import numpy as np

from hub.robots.icub import ICub
from model_zoo.mann.features import DT
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import SPEED, TURN_IN_PLACE_CAP, WalkCommand, desired_trajectory
from model_zoo.mann.walk import generate

__all__ = ["SCENARIOS", "SCORED", "MEASURED_S", "closed_loop", "score", "TURN_IN_PLACE_DEG_S"]

D = math.sqrt(0.5)
FORWARD, BACKWARD, LEFT, RIGHT, IDLE = (0.0, -1.0), (0.0, 1.0), (-1.0, 0.0), (1.0, 0.0), (0.0, 0.0)
RIGHT_FACING, LEFT_FACING = (1.0, 0.0), (-1.0, 0.0)
SCENARIOS = {  # name: segments (seconds, motion stick, facing stick)
    "forward": [(10.0, FORWARD, IDLE)],
    "turn_right": [(10.0, FORWARD, RIGHT_FACING)],
    "turn_left": [(10.0, FORWARD, LEFT_FACING)],
    "idle": [(10.0, IDLE, IDLE)],
    "stop": [(6.0, FORWARD, IDLE), (6.0, IDLE, IDLE)],
    "restart": [(5.0, FORWARD, IDLE), (4.0, IDLE, IDLE), (7.0, FORWARD, IDLE)],
    "backward": [(10.0, BACKWARD, IDLE)],
    "left": [(10.0, LEFT, IDLE)],
    "right": [(10.0, RIGHT, IDLE)],
    "diagonal_left": [(10.0, (-D, -D), IDLE)],
    "diagonal_right": [(10.0, (D, -D), IDLE)],
    "turn_in_place_left": [(10.0, IDLE, LEFT_FACING)],
    "turn_in_place_right": [(10.0, IDLE, RIGHT_FACING)],
    "left_then_forward": [(5.0, LEFT, IDLE), (7.0, FORWARD, IDLE)],  # a change of direction without a stop
}
SCORED = tuple(SCENARIOS)
MEASURED_S = 4.0
DIRECTED = ("forward", "restart", "backward", "left", "right", "diagonal_left", "diagonal_right", "left_then_forward")
TURNS = {"turn_right": -1.0, "turn_left": 1.0}
IN_PLACE = {"turn_in_place_right": -1.0, "turn_in_place_left": 1.0}
STILL = ("idle", "stop")
TURN_MIN_DEG_S = 5.0
TURN_IN_PLACE_DEG_S = math.degrees(TURN_IN_PLACE_CAP) / 1.2  # the facing asked at the 1.2 s horizon, per second


def _direction(command: WalkCommand) -> np.ndarray | None:
    """The unit direction (forward, left) a directed walk asks for: towards its desired trajectory's last knot."""
    end = desired_trajectory(command).positions[-1]
    norm = float(np.linalg.norm(end))
    return end / norm if norm > 1e-9 else None


def closed_loop(net: NumpyMANN, robot: ICub, scenarios: tuple[str, ...] | str = SCORED) -> dict:
    """{scenario: {"speed": m/s, "yaw_rate": deg/s}} of ``net`` (module docstring); ``"all"`` for every scenario."""
    names = tuple(SCENARIOS) if scenarios == "all" else scenarios
    out = {}
    for name in names:
        commands = [WalkCommand(m, f) for s, m, f in SCENARIOS[name] for _ in range(int(round(s / DT)))]
        walk = generate(net, robot, commands, len(commands) * DT)
        a = len(commands) - int(round(MEASURED_S / DT))
        direction = _direction(commands[-1]) if name in DIRECTED else None
        if direction is None:
            along = float(np.linalg.norm(walk.base_position[-1, :2] - walk.base_position[a, :2]))
        else:
            step = np.diff(walk.base_position[a:, :2], axis=0)
            yaw = walk.yaw[a:-1]
            c, s = np.cos(yaw), np.sin(yaw)
            asked = np.stack([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1]], axis=1)
            along = float((step * asked).sum())
        out[name] = {
            "speed": round(along / MEASURED_S, 3),
            "yaw_rate": round(float(np.degrees(walk.yaw[-1] - walk.yaw[a])) / MEASURED_S, 1),
        }
    return out


def score(figures: dict) -> float:
    """The closed-loop score of ``closed_loop``'s figures (module docstring; lower is better)."""
    got = lambda names: [figures[k] for k in names if k in figures]  # noqa: E731
    total = sum(max(0.0, SPEED - f["speed"]) for f in got(DIRECTED))
    total += sum(abs(f["speed"] - SPEED) for f in got(TURNS))
    total += sum(0.2 for k, sign in TURNS.items() if k in figures and sign * figures[k]["yaw_rate"] < TURN_MIN_DEG_S)
    total += sum(
        0.01 * abs(sign * figures[k]["yaw_rate"] - TURN_IN_PLACE_DEG_S) + figures[k]["speed"]
        for k, sign in IN_PLACE.items()
        if k in figures
    )
    total += sum(f["speed"] + 0.01 * abs(f["yaw_rate"]) for f in got(STILL))
    total += 0.01 * sum(abs(figures[k]["yaw_rate"]) for k in ("forward",) if k in figures)
    return round(total, 3)
