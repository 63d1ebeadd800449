"""From a joypad command to ADHERENT's desired future trajectory, and its blending with the network's prediction.

After the released code's joypad (``../shared/notes/adherent-notes.md`` section 7). Everything here is in the
feature frame of ``features.py`` (x forward, y left, metres), the 7 knots t = 0, 1/6, ..., 1 spanning the 1.2 s
horizon; the joypad's own "plot" frame (+x right, +y forward) only appears in the conversion.

- The **motion stick** (x right, y down: pushing it forward gives y = -1, as a joypad reports it) is normalised to
  unit length; its direction picks the end point of a quadratic Bezier curve on the composite ellipse (0.40 m
  ahead, 0.24 m behind, 0.36 m sideways) with its control point straight ahead, so the curve leaves along the
  current heading and bends towards the command.
- **Velocities** of the knots: 0.4 m/s along the curve. Choice: the velocity of knot i is along knot i -> i + 1 (the
  features' convention, a forward difference), the last repeats the one before (the notes: "the last knot repeats
  the previous value").
- The **facing stick** gives the commanded facing, clamped to a cone about forward whose half-angle depends on the
  walking type (forward 20 deg, backward 6, sideways 15 with the sticks' x of opposite signs, 10 with the same);
  the 7 facings go linearly in angle from straight ahead to it. An idle facing stick means straight ahead.
- **Turning in place** (ours; the released code forces the facing forward under an idle motion stick, so its robot
  never turns on the spot): an idle motion stick with a facing stick is ``turn-in-place``, all knots at the origin
  with zero velocity and the facings turning to the stick's angle clamped to ``TURN_IN_PLACE_CAP`` (20 deg over the
  1.2 s horizon, 16.7 deg/s: people turn on the spot at 10-18 deg/s in Ponton's takes, ``SOURCES.md`` section 11).
- **Idle** (choice: a motion stick shorter than ``DEADZONE``): the "stand still, face forward" trajectory, all
  knots at the origin with zero velocity, which the released code sends when no message comes.
- **Blending** (PFNN's eq. 9 as ADHERENT uses it): b_i = (1 - t_i^tau) network_i + t_i^tau user_i, tau 1.5 for
  positions and 1.3 for facings and velocities; the first knot is the network's, the last the user's, and a larger
  tau keeps the knots in between closer to the network (the released code's comment says the opposite). Choice:
  the blended facings are normalised again (a blend of unit vectors is shorter than one).

A desired planar velocity and facing (``sticks_from_velocity``) is the same command: its direction is the motion
stick's, its magnitude does not matter (the released joypad walks at its one speed, 0.4 m/s), and below
``IDLE_SPEED`` it is a stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

__all__ = [
    "KNOTS",
    "SPEED",
    "DEADZONE",
    "TAU",
    "BLOCKS",
    "FACING_CAPS",
    "WalkCommand",
    "DesiredTrajectory",
    "walking_type",
    "desired_trajectory",
    "blend",
    "sticks_from_velocity",
]

KNOTS = np.linspace(0.0, 1.0, 7)  # t_i = i / 6 over the 1.2 s horizon
SPEED = 0.4  # m/s at every knot, the s of the ellipse
AHEAD, BEHIND, SIDEWAYS = 1.0, 0.6, 0.9  # the ellipse's semi-axes in units of SPEED (0.40, 0.24, 0.36 m)
CONTROL_OFFSET = 0.04  # the control point's offset, 0.1 s
DEADZONE = 0.1  # a motion stick shorter than this is idle
IDLE_SPEED = 0.02  # m/s: a commanded velocity below it is a stop
TAU = {"positions": 1.5, "facings": 1.3, "velocities": 1.3}
BLOCKS = ("positions", "facings", "velocities")  # the trajectory blocks, in the order of x's and y's features
FACING_CAPS = {  # half-angles of the facing cone (rad) per walking type
    "forward": math.pi / 9,
    "backward": math.pi / 30,
    "sideways_opposite": math.pi / 12,
    "sideways_same": math.pi / 18,
}
TURN_IN_PLACE_CAP = math.pi / 9


@dataclass(frozen=True)
class WalkCommand:
    """The two sticks in the joypad's convention (x right, y down), each in [-1, 1]."""

    motion: tuple[float, float] = (0.0, 0.0)
    facing: tuple[float, float] = (0.0, 0.0)

    @property
    def idle(self) -> bool:
        return math.hypot(*self.motion) < DEADZONE


@dataclass(frozen=True)
class DesiredTrajectory:
    """The 7 knots (the present first) in the feature frame: positions (m), unit facings, velocities (m/s)."""

    positions: np.ndarray  # (7, 2)
    facings: np.ndarray  # (7, 2)
    velocities: np.ndarray  # (7, 2)
    walking_type: str  # forward, backward, sideways, turn-in-place or idle
    stacked: np.ndarray = field(init=False, repr=False)  # (3, 7, 2): positions, facings, velocities

    def __post_init__(self) -> None:
        object.__setattr__(self, "stacked", np.stack([self.positions, self.facings, self.velocities]))


def walking_type(command: WalkCommand) -> str:
    """idle, turn-in-place (an idle motion stick, the facing stick pushed), backward (stick y > 0.2), sideways
    (y <= 0.2 and |x| > 0.2) or forward, on the normalised motion stick."""
    if command.idle:
        return "idle" if math.hypot(*command.facing) < DEADZONE else "turn-in-place"
    x, y = np.asarray(command.motion, dtype=np.float64) / math.hypot(*command.motion)
    if y > 0.2:
        return "backward"
    if abs(x) > 0.2:
        return "sideways"
    return "forward"


def _facing_cap(kind: str, command: WalkCommand) -> float:
    if kind != "sideways":
        return FACING_CAPS[kind]
    same = np.sign(command.motion[0]) == np.sign(command.facing[0])
    return FACING_CAPS["sideways_same" if same else "sideways_opposite"]


def _bezier(p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """(7, 2) knots of the quadratic Bezier curve from the origin through control ``p1`` to ``p2``."""
    t = KNOTS[:, None]
    return 2 * (1 - t) * t * p1 + t**2 * p2


def _knot_velocities(positions: np.ndarray) -> np.ndarray:
    """SPEED along each knot's step to the next (zero where there is no displacement); the last repeats."""
    step = np.diff(positions, axis=0)
    norm = np.linalg.norm(step, axis=1, keepdims=True)
    v = np.where(norm > 1e-9, SPEED * step / np.maximum(norm, 1e-12), 0.0)
    return np.vstack([v, v[-1:]])


@lru_cache(maxsize=4096)
def desired_trajectory(command: WalkCommand) -> DesiredTrajectory:
    """The joypad's desired future trajectory of ``command`` (module docstring); cached per command (a held stick
    asks the same every step), so its arrays are read-only."""
    kind = walking_type(command)
    if kind in ("idle", "turn-in-place"):
        zeros = np.zeros((7, 2))
        angle = np.clip(_stick_angle(command.facing), -TURN_IN_PLACE_CAP, TURN_IN_PLACE_CAP) * KNOTS
        facings = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        return _frozen(DesiredTrajectory(zeros, facings, zeros.copy(), kind))
    x, y = np.asarray(command.motion, dtype=np.float64) / math.hypot(*command.motion)
    backward = y > 0
    a = BEHIND if backward else AHEAD
    c = max(-BEHIND, -y - CONTROL_OFFSET) if backward else min(1.0, -y + CONTROL_OFFSET)
    # plot frame (right, forward) -> feature frame (forward, left): (x_p, y_p) -> (y_p, -x_p)
    p1 = np.array([SPEED * c, 0.0])
    p2 = np.array([-a * SPEED * y, -SIDEWAYS * SPEED * x])
    positions = _bezier(p1, p2)
    cap = _facing_cap(kind, command)
    angle = float(np.clip(_stick_angle(command.facing), -cap, cap)) * KNOTS
    facings = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return _frozen(DesiredTrajectory(positions, facings, _knot_velocities(positions), kind))


def _stick_angle(facing: tuple[float, float]) -> float:
    """The facing stick's angle in the feature frame (rad, to the left), 0 when idle."""
    fx, fy = facing
    return 0.0 if math.hypot(fx, fy) < DEADZONE else math.atan2(-fx, -fy)


def _frozen(d: DesiredTrajectory) -> DesiredTrajectory:
    for a in (d.positions, d.facings, d.velocities, d.stacked):
        a.flags.writeable = False
    return d


def blend(network: np.ndarray, user: np.ndarray, tau: float) -> np.ndarray:
    """(7, 2) knots: (1 - t^tau) network + t^tau user, t = i / 6."""
    w = (KNOTS**tau)[:, None]
    return (1 - w) * np.asarray(network) + w * np.asarray(user)


def sticks_from_velocity(velocity: tuple[float, float], facing_deg: float = 0.0) -> WalkCommand:
    """The joypad command of a desired planar velocity (forward, left; m/s, the robot's frame) and facing (deg, to
    the left of the current one): the motion stick along the velocity, the facing stick at the angle."""
    forward, left = velocity
    speed = math.hypot(forward, left)
    motion = (0.0, 0.0) if speed < IDLE_SPEED else (-left / speed, -forward / speed)
    a = math.radians(facing_deg)
    facing = (0.0, 0.0) if abs(facing_deg) < 1e-9 else (-math.sin(a), -math.cos(a))
    return WalkCommand(motion, facing)
