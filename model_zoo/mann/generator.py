"""ADHERENT's generator: MANN stepped at 50 Hz from joypad commands (``../shared/notes/adherent-notes.md`` section 7).

Each step (``WalkGenerator``):

1. the input x: the past 1 s of the base trajectory (a 51-sample history of world ground positions, facings and
   velocities, every 10th sample) re-expressed in the present local frame; the future 6 knots blended from the
   network's last prediction and the command's desired trajectory (``joypad``); the trajectory length through the
   12 window positions (``features.trajectory_length``, the training's definition); the joints and joint velocities
   the network gave last;
2. the stop rule: when the normalised x differs from the previous step's by a norm under ``STOP_NORM`` the yaw rate
   of this step is forced to zero (no spurious rotation on the spot);
3. the network's y: the joints, the yaw integrated (yaw += y[102] dt), the base position by the support-vertex leg
   odometry on the feet boxes (``hub.robots.icub_retarget.LegOdometry``), the facing recomputed from the base and
   the chest (pinocchio FK of the new joints), the newest history velocity from y[100:102] turned by the yaw.

``prepare`` (1-2) and ``apply`` (3) are separate so that live sessions run one network call for all of them.

Choices: the walk starts from the checkpoint's standing state (``training.start_state``: the joints and joint
velocities of a standing training sample; it needs no dataset), with a still history at the start position, facing
its start yaw; at the first step, with no previous prediction, the future is the command's alone. The robot's forward is root_link's -x, so its yaw is the heading of
that axis (the released code's initial base yaw pi is root_link's own).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hub.robots.icub import ICub, foot_vertices
from hub.robots.icub_retarget import LegOdometry
from model_zoo.mann.features import DT, PAST, WINDOW, X_DIM, X_SLICES, Y_SLICES, to_local, trajectory_length
from model_zoo.mann.footsteps import FootstepExtractor
from model_zoo.mann.inference import NumpyMANN
from model_zoo.mann.joypad import TAU, WalkCommand, blend, desired_trajectory

__all__ = ["STOP_NORM", "HISTORY", "WalkGenerator", "StepResult", "yaw_quaternion"]

STOP_NORM = 0.05
HISTORY = -WINDOW[0] + 1  # 51 samples: 1 s at 50 Hz, the present included
CHEST_FRAME = "chest"
NETWORK_PRESENT = {"positions": (0.0, 0.0), "facings": (1.0, 0.0), "velocities": (0.4, 0.0)}  # the released code's


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    """root_link orientations (x y z w) of a yaw-only base whose forward (-x) heads at ``yaw``: yaw + pi about z."""
    half = 0.5 * (np.asarray(yaw, dtype=np.float64) + np.pi)
    zero = np.zeros_like(half)
    return np.stack([zero, zero, np.sin(half), np.cos(half)], axis=-1)


def _local(vectors: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """(K, 2) world ground vectors in the local frame whose x is ``facing`` (``features.to_local`` of one frame)."""
    return to_local(vectors[None], facing[None])[0]


def _world(vectors: np.ndarray, facing: np.ndarray) -> np.ndarray:
    return vectors @ np.array([[facing[0], facing[1]], [-facing[1], facing[0]]])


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
    ) -> None:
        self.net, self.robot, self.stop_rule = net, robot, stop_rule
        self._frames = [robot.model.getFrameId(CHEST_FRAME), robot.foot_ids["left"], robot.foot_ids["right"]]
        self._corners = foot_vertices()
        root = robot.placements(np.zeros(32), [robot.base_id])[0]
        self._root_rotation, self._root_translation = root.rotation.copy(), root.translation.copy()
        self.joints = np.asarray(net.start_joints, dtype=np.float64).copy()
        self.joint_velocities = np.asarray(net.start_joint_velocities, dtype=np.float64).copy()
        self.yaw = float(start_yaw)
        self.odometry = LegOdometry(np.asarray(start_xy, dtype=np.float64))
        self.footsteps = FootstepExtractor()
        self.steps = 0
        self._prediction: np.ndarray | None = None
        self._previous_xn: np.ndarray | None = None
        self._stopped = False
        self._type = "idle"
        self.base_position, self.facing, support, feet = self._place()
        self.footsteps.update(0.0, support, feet)
        self.support_vertex = support
        p = self.base_position[:2]
        self._positions = np.tile(p, (HISTORY, 1))
        self._facings = np.tile(self.facing, (HISTORY, 1))
        self._velocities = np.zeros((HISTORY, 2))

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
        local = np.concatenate([self._corners @ m.rotation.T + m.translation for m in (left, right)])
        offsets = local @ rot.T  # the 8 foot vertices relative to the URDF root, world axes
        origin, support = self.odometry.step(offsets)
        feet = [(origin + rot @ m.translation, rot @ m.rotation) for m in (left, right)]
        chest_dir = (rot @ chest.rotation[:, 2])[:2]
        base_dir = np.array([np.cos(self.yaw), np.sin(self.yaw)])
        s = base_dir + chest_dir / np.linalg.norm(chest_dir)
        return origin + rot @ self._root_translation, s / np.linalg.norm(s), support, feet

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
        facing, present = self.facing, self._positions[-1]
        past = slice(HISTORY - 1 - (PAST - 1) * 10, HISTORY, 10)
        past_pos = _local(self._positions[past] - present, facing)
        past_fac = _local(self._facings[past], facing)
        past_vel = _local(self._velocities[past], facing)
        desired = desired_trajectory(command)
        self._type = desired.walking_type
        future = {}
        for block, user in (
            ("positions", desired.positions),
            ("facings", desired.facings),
            ("velocities", desired.velocities),
        ):
            if self._prediction is None:
                future[block] = user[1:]
                continue
            net = np.vstack([NETWORK_PRESENT[block], self._prediction[Y_SLICES[f"future_{block}"]].reshape(6, 2)])
            future[block] = blend(net, user, TAU[block])[1:]
        f = future["facings"]
        future["facings"] = f / np.linalg.norm(f, axis=1, keepdims=True)
        x = np.empty(X_DIM)
        x[X_SLICES["past_positions"]] = past_pos.ravel()
        x[X_SLICES["future_positions"]] = future["positions"].ravel()
        x[X_SLICES["past_facings"]] = past_fac.ravel()
        x[X_SLICES["future_facings"]] = future["facings"].ravel()
        x[X_SLICES["past_velocities"]] = past_vel.ravel()
        x[X_SLICES["future_velocities"]] = future["velocities"].ravel()
        x[X_SLICES["trajectory_length"]] = trajectory_length(np.vstack([past_pos, future["positions"]])[None])[0]
        x[X_SLICES["joints"]] = self.joints
        x[X_SLICES["joint_velocities"]] = self.joint_velocities
        xn = (x - self.net.x_mean) / self.net.x_std
        self._stopped = (
            self.stop_rule and self._previous_xn is not None and np.linalg.norm(xn - self._previous_xn) < STOP_NORM
        )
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
        velocity = _world(y[Y_SLICES["base_velocity"]][None], np.array([np.cos(self.yaw), np.sin(self.yaw)]))[0]
        self._positions = np.vstack([self._positions[1:], self.base_position[:2]])
        self._facings = np.vstack([self._facings[1:], self.facing])
        self._velocities = np.vstack([self._velocities[1:], velocity])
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

    def step(self, command: WalkCommand) -> StepResult:
        return self.apply(*self.net.predict(self.prepare(command)))
