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

``prepare`` (1-2) and ``apply`` (3) are separate so that live sessions run one network call for all of them.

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
from model_zoo.mann.features import DT, PAST, WINDOW, X_DIM, X_SLICES, Y_SLICES, trajectory_length
from model_zoo.mann.footsteps import FootstepExtractor
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import BLOCKS, KNOTS, TAU, WalkCommand, desired_trajectory

__all__ = ["STOP_NORM", "HISTORY", "WalkGenerator", "StepResult", "yaw_quaternion"]

STOP_NORM = 0.05
RESTING_M = 0.05  # the start rule's rest: the base within this of the present over the past 1 s (training.STILL_M)
HISTORY = -WINDOW[0] + 1  # 51 samples: 1 s at 50 Hz, the present included
HISTORY_SPARE = 500  # rows appended before the history buffer is compacted
PAST_ROWS = slice(0, HISTORY, 10)  # of the last HISTORY rows: the window's past samples, -1 s ... 0
TRAJECTORY_X = X_SLICES["future_velocities"].stop  # x[:72]: the trajectory blocks
FUTURE_Y = slice(Y_SLICES["future_positions"].start, Y_SLICES["future_velocities"].stop)  # the 3 blocks, in order
CHEST_FRAME = "chest"
# the network's knot 0 (the present) of positions, facings, velocities: the released code's
NETWORK_KNOT0 = np.array([[[0.0, 0.0]], [[1.0, 0.0]], [[0.4, 0.0]]])
BLEND_WEIGHTS = np.stack([KNOTS ** TAU[b] for b in BLOCKS])[:, :, None]  # joypad.blend's t^tau, (3, 7, 1)


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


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
        self._previous_xn: np.ndarray | None = None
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
    def urdf_root_rotation(self) -> np.ndarray:
        """The URDF root frame's rotation in the world for the present yaw (root_link yaw-only, forward at yaw)."""
        return _rot_z(self.yaw + np.pi) @ self._root_rotation.T

    def _place(self) -> tuple[np.ndarray, np.ndarray, int, list]:
        """(root_link position, facing, support vertex, foot frames (position, rotation) in the world) of the present
        joints and yaw; the leg odometry moved on by one step."""
        chest, left, right = self._frame_placements()
        rot = self.urdf_root_rotation()
        rotations = rot @ np.stack([left.rotation, right.rotation])  # the feet in world axes
        translations = np.stack([left.translation, right.translation]) @ rot.T  # from the URDF root, world axes
        offsets = np.einsum("kij,vj->kvi", rotations, self._corners) + translations[:, None]  # the 8 foot vertices
        origin, support = self.odometry.step(offsets.reshape(-1, 3))
        feet = [(origin + translations[k], rotations[k]) for k in (0, 1)]
        cx, cy = rot[:2] @ chest.rotation[:, 2]
        norm = math.hypot(cx, cy)
        fx, fy = math.cos(self.yaw) + cx / norm, math.sin(self.yaw) + cy / norm
        norm = math.hypot(fx, fy)
        return origin + rot @ self._root_translation, np.array([fx / norm, fy / norm]), support, feet

    def _frame_placements(self) -> list:
        """The chest and foot frames in the URDF root frame at the present joints (joint FK and only these three
        frames: the URDF has a hundred)."""
        import pinocchio as pin

        model, data = self.robot.model, self.robot.data
        pin.forwardKinematics(model, data, self.robot.to_q(self.joints))
        return [pin.updateFramePlacement(model, data, f) for f in self._frames]

    # -- one step ---------------------------------------------------------------------------------------------------
    def prepare(self, command: WalkCommand) -> np.ndarray:
        """The network input x (137) of the next step, and the stop rule's decision for it."""
        f0, f1 = self.facing
        to_local_frame = np.array([[f0, -f1], [f1, f0]])  # v @ it = (v . f, v . left(f)): features.to_local
        past = self._history[self._end - HISTORY : self._end][PAST_ROWS].copy()
        past[:, :2] -= past[-1, :2]
        past = (past.reshape(-1, 2) @ to_local_frame).reshape(PAST, 3, 2)  # (positions, facings, velocities) a row
        desired = desired_trajectory(command)
        resting = self._still or np.abs(past[:, 0]).max() < RESTING_M  # as the training's starts: a still past 1 s
        if self.start_rule and resting and desired.walking_type not in (self._type, "idle"):
            self.joint_velocities = np.asarray(self.net.start_joint_velocities, dtype=np.float64).copy()
        self._type = desired.walking_type
        self._walked = self._walked or self._type != "idle"
        if self._prediction is None:
            future = desired.stacked[:, 1:]
        else:
            network = np.concatenate([NETWORK_KNOT0, self._prediction[FUTURE_Y].reshape(3, 6, 2)], axis=1)
            future = ((1 - BLEND_WEIGHTS) * network + BLEND_WEIGHTS * desired.stacked)[:, 1:]
            future[1] /= np.linalg.norm(future[1], axis=1, keepdims=True)
        window = np.concatenate([past.transpose(1, 0, 2), future], axis=1)  # (3 blocks, 12 samples, 2)
        x = np.empty(X_DIM)
        x[:TRAJECTORY_X] = window.ravel()  # x's layout: per block its 6 past samples then its 6 future ones
        x[X_SLICES["trajectory_length"]] = trajectory_length(window[:1])[0]
        x[X_SLICES["joints"]] = self.joints
        x[X_SLICES["joint_velocities"]] = self.joint_velocities
        xn = (x - self.net.x_mean) / self.net.x_std
        self._still = self._previous_xn is not None and np.linalg.norm(xn - self._previous_xn) < STOP_NORM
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
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        forward, left = y[Y_SLICES["base_velocity"]]
        self._append_history([*self.base_position[:2], *self.facing, c * forward - s * left, s * forward + c * left])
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

    def _append_history(self, row) -> None:
        if self._end == len(self._history):
            self._history[: HISTORY - 1] = self._history[self._end - HISTORY + 1 : self._end]
            self._end = HISTORY - 1
        self._history[self._end] = row
        self._end += 1

    def step(self, command: WalkCommand) -> StepResult:
        return self.apply(*self.net.predict(self.prepare(command)))
