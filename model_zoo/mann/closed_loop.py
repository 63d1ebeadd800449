"""The generator's closed-loop check: a network driven from standing by held joypad sticks, and one score to rank
networks by.

A one-step figure cannot see what the generator does with a network: fed its own joints, the pose of a network
trained without dropout evolves by the network's own dynamics, which the commanded trajectory steers only weakly
(shuffling the future trajectory of training inputs changes the predicted joints by 0.05 std, shuffling the previous
joints by 1.3), so networks of the same one-step error (3.3 deg) walk forward at 0.01, 0.42 or 0.60 m/s depending on
the seed (``configuration``: the budget preset's input dropout and candidates). Each run
(``SCENARIOS``) starts from the checkpoint's standing state at the origin facing +x; its figures are over the last
``MEASURED_S``: the speed (m/s; along the asked direction where there is one, else the straight-line distance
covered over the time) and the yaw rate (deg/s).

``score``: lower is better. The speed error of the walks (m/s off ``SPEED``, the joypad's), the speed of the still
runs, 0.01 per deg/s of yaw rate where none is asked, 0.2 for each turn that does not turn its way by at least
``TURN_MIN_DEG_S``. Backward and sideways walking, which the training data barely holds, are measured
(``scenarios="all"``) but not scored.
"""

from __future__ import annotations

import numpy as np

from hub.robots.icub import ICub
from model_zoo.mann.features import DT
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import SPEED, WalkCommand
from model_zoo.mann.walk import generate

__all__ = ["SCENARIOS", "SCORED", "MEASURED_S", "closed_loop", "score"]

FORWARD, BACKWARD, LEFT, IDLE = (0.0, -1.0), (0.0, 1.0), (-1.0, 0.0), (0.0, 0.0)
RIGHT_FACING, LEFT_FACING = (1.0, 0.0), (-1.0, 0.0)
SCENARIOS = {  # name: (segments (seconds, motion stick, facing stick), the direction asked (forward, left) or None)
    "forward": ([(10.0, FORWARD, IDLE)], (1.0, 0.0)),
    "turn_right": ([(10.0, FORWARD, RIGHT_FACING)], None),
    "turn_left": ([(10.0, FORWARD, LEFT_FACING)], None),
    "idle": ([(10.0, IDLE, IDLE)], None),
    "stop": ([(6.0, FORWARD, IDLE), (6.0, IDLE, IDLE)], None),
    "restart": ([(5.0, FORWARD, IDLE), (4.0, IDLE, IDLE), (7.0, FORWARD, IDLE)], None),
    "backward": ([(10.0, BACKWARD, IDLE)], (-1.0, 0.0)),
    "left": ([(10.0, LEFT, IDLE)], (0.0, 1.0)),
}
SCORED = ("forward", "turn_right", "turn_left", "idle", "stop", "restart")
MEASURED_S = 4.0
WALKS, STILL, STRAIGHT = (
    ("forward", "turn_right", "turn_left", "restart"),
    ("idle", "stop"),
    ("forward", "idle", "stop"),
)
TURN_SIGNS = {"turn_right": -1.0, "turn_left": 1.0}
TURN_MIN_DEG_S = 5.0


def closed_loop(net: NumpyMANN, robot: ICub, scenarios: tuple[str, ...] | str = SCORED) -> dict:
    """{scenario: {"speed": m/s, "yaw_rate": deg/s}} of ``net`` (module docstring); ``"all"`` for every scenario."""
    names = tuple(SCENARIOS) if scenarios == "all" else scenarios
    out = {}
    for name in names:
        segments, direction = SCENARIOS[name]
        commands = [WalkCommand(m, f) for s, m, f in segments for _ in range(int(round(s / DT)))]
        walk = generate(net, robot, commands, len(commands) * DT)
        a = len(commands) - int(round(MEASURED_S / DT))
        moved = walk.base_position[-1, :2] - walk.base_position[a, :2]
        along = float(moved @ np.asarray(direction)) if direction else float(np.linalg.norm(moved))
        out[name] = {
            "speed": round(along / MEASURED_S, 3),
            "yaw_rate": round(float(np.degrees(walk.yaw[-1] - walk.yaw[a])) / MEASURED_S, 1),
        }
    return out


def score(figures: dict) -> float:
    """The closed-loop score of ``closed_loop``'s figures (module docstring; lower is better)."""
    speed = sum(abs(figures[k]["speed"] - SPEED) for k in WALKS) + sum(figures[k]["speed"] for k in STILL)
    spin = 0.01 * sum(abs(figures[k]["yaw_rate"]) for k in STRAIGHT)
    turns = sum(0.2 for k, sign in TURN_SIGNS.items() if sign * figures[k]["yaw_rate"] < TURN_MIN_DEG_S)
    return round(speed + spin + turns, 3)
