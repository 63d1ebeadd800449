"""ADHERENT's generator: MANN stepped at 50 Hz from joypad commands (``../shared/notes/adherent-notes.md`` section 7).

Each step (``WalkGenerator``):

1. the input x: the past 1 s of the base trajectory (a 51-sample history of world ground positions, facings and
   velocities, every 10th sample) re-expressed in the present local frame; the future 6 knots blended from the
   network's last prediction and the command's desired trajectory (``joypad``); the trajectory length through the
   12 window positions (``features.trajectory_length``, the training's definition); the joints and joint velocities
   the network gave last;
2. the stop rule: when the normalised x differs from the previous step's by a norm under ``STOP_NORM`` the yaw rate
   of this step is forced to zero (no spurious rotation on the spot); the start rule (ours, a departure from the
   released code): when the command's walking type changes (the motion stick leaves idle, or a stalled robot is
   asked another way) while the robot stands still (the same test at the step before, or its base within
   ``RESTING_M`` over the past 1 s, the training starts' rest), the previous joint
   velocities the network reads are the checkpoint's start velocities, those of a person about to walk off
   (``training.choose_start``); the joint positions stay as they are (with the idle stick alone as the trigger, a
   robot that had stalled under a sideways stick stood through every later command, the restart included); the
   idle rule (ours): from the start until the sticks first leave idle the yaw rate is zero too (the stop rule alone
   let the robot turn about 30 deg while it settled from the start); not after a stop: held at zero while the robot
   decelerates, the network's facing no longer follows and it walks on (measured: 0.35 m/s 4 s after the release
   against 0.00 without), so there the stop rule holds it once the input is still;
3. the network's y: the joints, the yaw integrated (yaw += y[102] dt), the base position by the support-vertex leg
   odometry on the feet boxes (``hub.robots.icub_retarget.LegOdometry``), the facing recomputed from the base and
   the chest (pinocchio FK of the new joints), the newest history velocity from y[100:102] turned by the yaw.

``prepare`` (1-2) and ``apply`` (3) are separate so that live sessions run one network call for all of them. The
arithmetic of 1 and of the placement in 3 runs in compiled kernels (``kernels``); the rules stay here.

Choices: the walk starts from the checkpoint's standing state (``training.choose_start``: the joints and joint
velocities of a training sample about to walk off; it needs no dataset), with a still history at the start position,
facing its start yaw, standing: its joint velocities zero until the sticks leave idle, when the start rule gives it the
start's (with the start's velocities from the first step, a robot held idle walked off at 0.33 m/s); without the start
rule it has the start's velocities from the first step. At the first step, with no previous prediction, the future
is the command's alone. The robot's forward is root_link's -x, so its yaw is the heading of
that axis (the released code's initial base yaw pi is root_link's own).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hub.robots.icub import ICub, foot_vertices
from hub.robots.icub_retarget import LegOdometry
from model_zoo.mann import kernels
from model_zoo.mann.features import DT, WINDOW, X_DIM, Y_SLICES
from model_zoo.mann.footsteps import FootstepExtractor
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import BLOCKS, KNOTS, TAU, WalkCommand, desired_trajectory

__all__ = ["STOP_NORM", "HISTORY", "WalkGenerator", "StepResult", "yaw_quaternion"]

STOP_NORM = 0.05
RESTING_M = 0.05  # the start rule's rest: the base within this of the present over the past 1 s (training.STILL_M)
HISTORY = -WINDOW[0] + 1  # 51 samples: 1 s at 50 Hz, the present included
HISTORY_SPARE = 500  # rows appended before the history buffer is compacted
FUTURE_Y = slice(Y_SLICES["future_positions"].start, Y_SLICES["future_velocities"].stop)  # the 3 blocks, in order
CHEST_FRAME = "chest"
BLEND_WEIGHTS = np.stack([KNOTS ** TAU[b] for b in BLOCKS])  # joypad.blend's t^tau, (3, 7)
NO_PREDICTION, NO_PREVIOUS = np.empty((0, 6, 2)), np.empty(0)  # the first step's: the kernels' empty arrays


def yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    """root_link orientations (x y z w) of a yaw-only base whose forward (-x) heads at ``yaw``: yaw + pi about z."""
    half = 0.5 * (np.asarray(yaw, dtype=np.float64) + np.pi)
    zero = np.zeros_like(half)
    return np.stack([zero, zero, np.sin(half), np.cos(half)], axis=-1)


@dataclass
class StepResult:
    """What one step made: the joints (32, rad), root_link position (3) and yaw, the facing, the expert weights, the
    support vertex, the walking type commanded, whether the stop rule held the yaw, and the footsteps it started."""

    t: float
    joints: np.ndarray
    base_position: np.ndarray
    yaw: float
    facing: np.ndarray
    omega: np.ndarray
    support_vertex: int
    walking_type: str
    stopped: bool
    footsteps: list = field(default_factory=list)


class WalkGenerator:
    """One walking robot driven by ``WalkCommand``s at 50 Hz (module docstring)."""

    def __init__(
        self,
        net: NumpyMANN,
        robot: ICub,
        *,
        start_xy=(0.0, 0.0),
        start_yaw: float = 0.0,
        stop_rule: bool = True,
        start_rule: bool = True,
        idle_rule: bool = True,
    ) -> None:
        self.net, self.robot, self.stop_rule, self.start_rule = net, robot, stop_rule, start_rule
        self.idle_rule = idle_rule
        self._frames = [robot.model.getFrameId(CHEST_FRAME), robot.foot_ids["left"], robot.foot_ids["right"]]
        self._corners = foot_vertices()
        # the kernels' work arrays: what place_feet writes, the window of x's trajectory blocks
        self._placed, self._window = np.empty((21, 3)), np.empty((3, 12, 2))
        root = robot.placements(np.zeros(32), [robot.base_id])[0]
        self._root_rotation, self._root_translation = root.rotation.copy(), root.translation.copy()
        self.joints = np.asarray(net.start_joints, dtype=np.float64).copy()
        self.joint_velocities = (
            np.zeros_like(self.joints)
            if start_rule
            else np.asarray(net.start_joint_velocities, dtype=np.float64).copy()
        )
        self.yaw = float(start_yaw)
        self.odometry = LegOdometry(np.asarray(start_xy, dtype=np.float64))
        self.footsteps = FootstepExtractor()
        self.steps = 0
        self._prediction: np.ndarray | None = None
        self._previous_xn = NO_PREVIOUS
        self._stopped = self._walked = False
        self._still = start_rule  # the start stands: the start rule gives it the start's velocities when it leaves
        self._type = "idle"
        self.base_position, self.facing, support, feet = self._place()
        self.footsteps.update(0.0, support, feet)
        self.support_vertex = support
        # the trajectory history, a row (position, facing, velocity) a step, the newest at row _end - 1; rows are
        # appended in place and the last HISTORY moved to the front when the buffer is full
        self._history = np.zeros((HISTORY + HISTORY_SPARE, 6))
        self._history[:HISTORY] = [*self.base_position[:2], *self.facing, 0.0, 0.0]
        self._end = HISTORY

    @property
    def t(self) -> float:
        return self.steps * DT

    # -- kinematics -------------------------------------------------------------------------------------------------
    def _place(self) -> tuple[np.ndarray, np.ndarray, int, list]:
        """(root_link position, facing, support vertex, foot frames (position, rotation) in the world) of the present
        joints and yaw; the leg odometry moved on by one step."""
        placed = self._placed
        kernels.place_feet(self.yaw, self._root_rotation, self._root_translation, *self._frame_placements(),
                           self._corners, placed)  # fmt: skip
        origin, support = self.odometry.step(placed[:8])
        feet = [(origin + placed[14], placed[8:11]), (origin + placed[15], placed[11:14])]
        return origin + placed[16], placed[17, :2].copy(), support, feet

    def _frame_placements(self) -> list[np.ndarray]:
        """The chest and foot frames (4 x 4) in the URDF root frame at the present joints (joint FK and only these
        three frames: the URDF has a hundred)."""
        import pinocchio as pin

        model, data = self.robot.model, self.robot.data
        pin.forwardKinematics(model, data, self.robot.to_q(self.joints))
        return [pin.updateFramePlacement(model, data, f).homogeneous for f in self._frames]

    # -- one step ---------------------------------------------------------------------------------------------------
    def prepare(self, command: WalkCommand) -> np.ndarray:
        """The network input x (137) of the next step, and the stop rule's decision for it."""
        most = kernels.local_past(self._history, self._end, self.facing, self._window)
        desired = desired_trajectory(command)
        resting = self._still or most < RESTING_M  # as the training's starts: a still past 1 s
        if self.start_rule and resting and desired.walking_type not in (self._type, "idle"):
            self.joint_velocities = np.asarray(self.net.start_joint_velocities, dtype=np.float64).copy()
        self._type = desired.walking_type
        self._walked = self._walked or self._type != "idle"
        network = NO_PREDICTION if self._prediction is None else self._prediction[FUTURE_Y].reshape(3, 6, 2)
        kernels.future_knots(network, desired.stacked, BLEND_WEIGHTS, self._window)
        x, xn = np.empty(X_DIM), np.empty(X_DIM)
        change = kernels.input_vector(
            self._window, self.joints, self.joint_velocities, self.net.x_mean, self.net.x_std, self._previous_xn, x, xn
        )
        self._still = change < STOP_NORM
        self._stopped = (self.stop_rule and self._still) or (self.idle_rule and not self._walked)
        self._previous_xn = xn
        return x

    def apply(self, y: np.ndarray, omega: np.ndarray) -> StepResult:
        """Move the robot by the network's output ``y`` (103) for the input ``prepare`` made."""
        y = np.asarray(y, dtype=np.float64)
        self.joints = y[Y_SLICES["joints"]].copy()
        self.joint_velocities = y[Y_SLICES["joint_velocities"]].copy()
        yaw_rate = 0.0 if self._stopped else float(y[Y_SLICES["yaw_rate"]][0])
        self.yaw += yaw_rate * DT
        self.steps += 1
        self.base_position, self.facing, self.support_vertex, feet = self._place()
        new = self.footsteps.update(self.t, self.support_vertex, feet)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        forward, left = y[Y_SLICES["base_velocity"]]
        self._append_history(self.base_position, self.facing, c * forward - s * left, s * forward + c * left)
        self._prediction = y
        return StepResult(
            self.t,
            self.joints,
            self.base_position,
            self.yaw,
            self.facing,
            np.asarray(omega, dtype=np.float64),
            self.support_vertex,
            self._type,
            self._stopped,
            new,
        )

    def _append_history(self, position: np.ndarray, facing: np.ndarray, vx: float, vy: float) -> None:
        if self._end == len(self._history):
            self._history[: HISTORY - 1] = self._history[self._end - HISTORY + 1 : self._end]
            self._end = HISTORY - 1
        row = self._history[self._end]
        row[:2], row[2:4], row[4], row[5] = position[:2], facing, vx, vy
        self._end += 1

    def step(self, command: WalkCommand) -> StepResult:
        return self.apply(*self.net.predict(self.prepare(command)))
