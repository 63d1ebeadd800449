"""Human motion onto iCub: Whole-Body Geometric Retargeting and a kinematically feasible base.

ADHERENT (paper sections II-B and III-B.1; ``../shared/notes/adherent-notes.md`` section 1):

**WBGR.** The human is the canonical human of ``hub.human_body`` (T-pose rest, joint frames
aligned with the world: x forward, y left, z up, as Xsens segment frames are), whose joints stand
for the Xsens segments (``SEGMENT_JOINTS``). The constant rotation of each human-robot pair,
``^H R_R`` in the paper, is what the URDF's ``data_<Segment>`` frames add to their links: they are
aligned with ``data_Pelvis`` when the iCub stands in the same T-pose (``WBGR.t_pose`` solves it;
the tests check that its arms point sideways), so the targets are the human segment orientations
relative to the pelvis, expressed in the robot's pelvis frame; ``data_Pelvis`` takes the pelvis
orientation exactly (the hard constraint; orientation targets do not depend on the base
position). As in the authors' code the feet targets keep only their yaw ("horizontal feet") and
the head takes its roll and pitch from T8 ("straight head").
The 12 orientation targets are met by damped Gauss-Newton on ``log3`` errors (pinocchio frame
Jacobians, ``Jlog3``) with the URDF joint limits as bounds (a projected step; joints pushed against
a bound are dropped from the step, then the step is clipped), warm-started from the previous
frame, with each step capped (``max_step``) so that a hard frame (a foot that cannot stay flat at
its ankle limit) does not jump to another branch of solutions. A frame whose step has not fallen below ``tolerance`` after ``max_iterations`` is counted
as not converged and flagged; it keeps the last (within-limits) iterate, so there is never a gap.

**Feasible base.** The base orientation comes from the mocap. The feet are rectangles
(``hub.robots.icub.FOOT_BOX``); the lowest of their 8 vertices is the contact point, held fixed in the
world while it stays the lowest; when another vertex becomes the lowest, its ground projection
(x, y, 0) becomes the new anchor. The base position follows from forward kinematics so that the
anchor stays put, so the feet neither slide nor sink while supporting.

Choices: the rate is 50 Hz (the rate of ADHERENT's features and generator; the human sources are
30-120 fps, resampled with slerp before retargeting); a foot is in contact when its lowest vertex
is within 5 mm of the ground (the authors' foot-lift threshold).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from hub.errors import MotionValueError
from hub.kinematics import forward_kinematics
from hub.motion import Motion
from hub.robots.icub import XSENS_FRAMES, ICub
from hub.robots.ik import bounded_step
from hub.rotations import matrix_to_quat

__all__ = [
    "SEGMENT_JOINTS",
    "TARGET_SEGMENTS",
    "RetargetConfig",
    "IcubMotion",
    "WBGR",
    "feasible_base",
    "LegOdometry",
    "wbgr",
    "retarget_human",
    "icub_motion_document",
    "icub_csv_text",
]

SEGMENT_JOINTS: dict[str, str] = {
    "Pelvis": "Hips",
    "T8": "Chest",
    "Head": "Head",
    "LeftUpperLeg": "LeftUpLeg",
    "LeftLowerLeg": "LeftLeg",
    "LeftFoot": "LeftFoot",
    "RightUpperLeg": "RightUpLeg",
    "RightLowerLeg": "RightLeg",
    "RightFoot": "RightFoot",
    "LeftUpperArm": "LeftArm",
    "LeftForeArm": "LeftForeArm",
    "RightUpperArm": "RightArm",
    "RightForeArm": "RightForeArm",
}
TARGET_SEGMENTS: tuple[str, ...] = tuple(s for s in XSENS_FRAMES if s != "Pelvis")


@dataclass(frozen=True)
class RetargetConfig:
    fps: int = 50
    max_iterations: int = 50
    tolerance: float = 1e-4  # rad, norm of the last step
    damping: float = 1e-4
    max_step: float = 0.1  # rad per joint and iteration: keeps the warm-started solution on its branch
    contact_height: float = 0.005  # m
    horizontal_feet: bool = True
    straight_head: bool = True


@dataclass
class IcubMotion:
    """A retargeted clip at ``fps``: ADHERENT-ordered joints, ``root_link`` pose, contacts, quality."""

    fps: int
    joints: np.ndarray  # (T, 32) rad
    base_position: np.ndarray  # (T, 3) root_link, m, world (Z up, ground z = 0)
    base_quaternion: np.ndarray  # (T, 4) root_link, x y z w
    contacts: np.ndarray  # (T, 2) left, right in {0, 1}
    support_vertex: np.ndarray  # (T,) index 0..7 of the lowest foot vertex (0-3 left, 4-7 right)
    vertices: np.ndarray  # (T, 8, 3) foot-rectangle corners, world
    orientation_error_deg: np.ndarray  # (T, 12) per TARGET_SEGMENTS
    converged: np.ndarray  # (T,) bool
    iterations: np.ndarray  # (T,) int


def _yaw(m: np.ndarray) -> np.ndarray:
    """The twist about world z of a swing-twist split R = Rz(yaw) S (S tilts about a horizontal axis).

    Unlike the heading of the x axis, it stays continuous when the segment points steeply down (a
    foot at toe-off)."""
    q = matrix_to_quat(m)
    return 2.0 * np.arctan2(q[..., 2], q[..., 3])


def _rot_z(angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((*np.shape(angle), 3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1], out[..., 2, 2] = c, -s, s, c, 1.0
    return out


class WBGR:
    """Whole-Body Geometric Retargeting of canonical-human motions onto ``robot`` (module docstring)."""

    def __init__(self, robot: ICub, config: RetargetConfig = RetargetConfig()) -> None:
        self.robot, self.config = robot, config
        self.target_ids = [robot.frame_ids[s] for s in TARGET_SEGMENTS]
        pelvis, self.root_link = robot.placements(np.zeros(32), [robot.frame_ids["Pelvis"], robot.base_id])
        self.pelvis = pelvis.rotation  # data_Pelvis in the URDF root (base_link) frame
        self.rest = np.clip(np.zeros(32), robot.lower, robot.upper)

    # -- targets ----------------------------------------------------------------------------------
    def targets(self, human: Motion) -> tuple[np.ndarray, np.ndarray]:
        """(T, 12, 3, 3) orientation targets in the URDF root frame, (T, 3, 3) data_Pelvis world rotation."""
        sk = _check_segments(human)
        _, world = forward_kinematics(sk, human.rotations, human.root_positions)
        seg = {s: world[:, sk.index(j)] for s, j in SEGMENT_JOINTS.items()}
        if self.config.horizontal_feet:
            for s in ("LeftFoot", "RightFoot"):
                seg[s] = _rot_z(_yaw(seg[s]))
        if self.config.straight_head:
            seg["Head"] = _rot_z(_yaw(seg["Head"]) - _yaw(seg["T8"])) @ seg["T8"]
        hips_t = np.swapaxes(seg["Pelvis"], -1, -2)
        relative = np.stack([hips_t @ seg[s] for s in TARGET_SEGMENTS], axis=1)  # G_i
        return self.pelvis @ relative, seg["Pelvis"]

    def t_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The reference configuration: joints (32) meeting identity targets (the canonical T-pose), and the errors (deg, 12)."""
        targets = np.broadcast_to(self.pelvis, (len(self.target_ids), 3, 3))
        joints = self.solve(targets, self.rest, max_iterations=200)[0]
        self.robot.placements(joints, [])
        return joints, np.degrees(
            [_log_angle(t.T @ self.robot.data.oMf[f].rotation) for t, f in zip(targets, self.target_ids)]
        )

    # -- inverse kinematics -------------------------------------------------------------------------
    def solve(
        self, targets: np.ndarray, joints: np.ndarray, max_iterations: int | None = None
    ) -> tuple[np.ndarray, bool, int]:
        """Joints (32) meeting the 12 ``targets`` within limits, from ``joints``; (joints, converged, iterations)."""
        import pinocchio as pin

        m, d, r, cfg = self.robot.model, self.robot.data, self.robot, self.config
        q = np.clip(joints, r.lower, r.upper)
        jac = np.empty((3 * len(self.target_ids), 32))
        err = np.empty(3 * len(self.target_ids))
        max_iterations = max_iterations or cfg.max_iterations
        for it in range(1, max_iterations + 1):
            pin.computeJointJacobians(m, d, r.to_q(q))
            pin.updateFramePlacements(m, d)
            for k, (fid, target) in enumerate(zip(self.target_ids, targets)):
                e_rot = target.T @ d.oMf[fid].rotation
                e = pin.log3(e_rot)
                err[3 * k : 3 * k + 3] = e
                jac[3 * k : 3 * k + 3] = pin.Jlog3(e_rot) @ pin.getFrameJacobian(m, d, fid, pin.LOCAL)[3:, r.q_index]
            step = bounded_step(jac, err, q, r.lower, r.upper, damping=cfg.damping, max_step=cfg.max_step)
            moved = np.clip(q + step, r.lower, r.upper)
            moved_by, q = np.linalg.norm(moved - q), moved
            if moved_by < cfg.tolerance:
                return q, True, it
        return q, False, max_iterations

    # -- a whole clip -------------------------------------------------------------------------------
    def retarget(self, human: Motion) -> IcubMotion:
        """Retarget a canonical-human motion (at the config rate) onto the robot."""
        _check_segments(human)
        if round(human.fps) != self.config.fps:
            raise MotionValueError(
                f"the human motion is at {human.fps} fps; resample it to {self.config.fps} first (hub.transforms.resample)"
            )
        targets, pelvis_world = self.targets(human)
        n = len(targets)
        joints = np.empty((n, 32))
        converged = np.empty(n, bool)
        iterations = np.empty(n, int)
        errors = np.empty((n, len(TARGET_SEGMENTS)))
        local_vertices = np.empty((n, 8, 3))
        q = self.rest
        for t in range(n):
            q, converged[t], iterations[t] = self.solve(targets[t], q, None if t else 4 * self.config.max_iterations)
            joints[t] = q
            local_vertices[t] = self.robot.foot_vertices(q)  # also leaves the frame placements at q
            for k, fid in enumerate(self.target_ids):
                errors[t, k] = np.linalg.norm(_log_angle(targets[t, k].T @ self.robot.data.oMf[fid].rotation))
        base_rot = pelvis_world @ self.pelvis.T  # URDF root frame (base_link) in the world
        offsets = np.einsum(
            "tij,tkj->tki", base_rot, local_vertices
        )  # vertices relative to the base origin, world axes
        start = np.array([human.root_positions[0, 0], human.root_positions[0, 1]])
        base_origin, support = feasible_base(offsets, start)
        vertices = offsets + base_origin[:, None]
        heights = vertices[..., 2].reshape(n, 2, 4).min(axis=2)
        root_rot = base_rot @ self.root_link.rotation
        return IcubMotion(
            fps=self.config.fps,
            joints=joints,
            base_position=base_origin + base_rot @ self.root_link.translation,
            base_quaternion=matrix_to_quat(root_rot),
            contacts=(heights < self.config.contact_height).astype(np.float64),
            support_vertex=support,
            vertices=vertices,
            orientation_error_deg=np.degrees(errors),
            converged=converged,
            iterations=iterations,
        )


def _check_segments(human: Motion):
    missing = [j for j in SEGMENT_JOINTS.values() if j not in human.skeleton.names]
    if missing:
        raise MotionValueError(
            f"the human motion lacks the segments {missing} (expected the canonical human of hub.human_body)"
        )
    return human.skeleton


def _log_angle(m: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(m) - 1.0) / 2.0, -1.0, 1.0)))


class LegOdometry:
    """The support-vertex rule one frame at a time: ``step(offsets)`` -> (base position (3,), support vertex).

    ``offsets`` (V, 3) are the vertices relative to the base origin in world axes. At the first frame the base is
    put over ``start_xy`` with its lowest vertex on the ground; afterwards the anchor (the contact point) stays where
    it is while its vertex stays the lowest, and moves to the ground projection of the new lowest vertex when that
    changes."""

    def __init__(self, start_xy) -> None:
        self.start_xy = np.asarray(start_xy, dtype=np.float64)
        self.anchor: np.ndarray | None = None
        self.support = -1

    def step(self, offsets: np.ndarray) -> tuple[np.ndarray, int]:
        k = int(np.argmin(offsets[:, 2]))
        if self.anchor is None:
            self.anchor = np.array([*(self.start_xy + offsets[k, :2]), 0.0])
        elif k != self.support:
            point = self.anchor - offsets[self.support] + offsets[k]  # the new lowest vertex, the old anchor held
            self.anchor = np.array([point[0], point[1], 0.0])
        self.support = k
        return self.anchor - offsets[k], k


def feasible_base(offsets: np.ndarray, start_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Base positions (T, 3) that keep the lowest foot vertex fixed (``LegOdometry``), and that vertex per frame (T,)."""
    odometry = LegOdometry(start_xy)
    steps = [odometry.step(o) for o in offsets]
    return np.array([b for b, _ in steps]).reshape(len(offsets), 3), np.array([k for _, k in steps], dtype=int)


_LOCAL = threading.local()
CSV_BASE_COLUMNS = ("base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw")


def wbgr(config: RetargetConfig = RetargetConfig()) -> WBGR:
    """WBGR onto ADHERENT's iCub (``hub.robots.icub.adherent_urdf``), one per thread and config (pinocchio's data
    is a scratch buffer that two threads must not share)."""
    from hub.robots.icub import adherent_urdf

    cache = _LOCAL.__dict__.setdefault("wbgr", {})
    if config not in cache:
        cache[config] = WBGR(ICub(adherent_urdf()), config)
    return cache[config]


def retarget_human(human: Motion, config: RetargetConfig = RetargetConfig()) -> IcubMotion:
    """A full-body human motion (any skeleton ``hub.human_body`` maps, any rate) onto iCub: put on the canonical
    human, resampled to the config rate, WBGR and the feasible base, as ``motionhub/icub-retargets`` is built."""
    from hub.human_body import to_canonical
    from hub.transforms import resample

    body = to_canonical(human)
    if round(body.fps) != config.fps:
        body = resample(body, config.fps)
    if body.num_frames < 2:
        raise MotionValueError(f"the human motion has {body.num_frames} frame at {config.fps} fps; give at least 2")
    return wbgr(config).retarget(body)


def icub_summary(result: IcubMotion) -> dict:
    return {
        "frames": len(result.joints),
        "fps": result.fps,
        "converged_fraction": float(result.converged.mean()),
        "orientation_error_deg_median": float(np.median(result.orientation_error_deg)),
        "orientation_error_deg_p95": float(np.percentile(result.orientation_error_deg, 95)),
        "lowest_vertex_m": float(result.vertices[..., 2].min()),
    }


def icub_motion_document(result: IcubMotion) -> dict:
    """The retargeted motion as the service answers it (joints in ``ADHERENT_JOINTS`` order)."""
    from hub.robots.icub import ADHERENT_JOINTS

    return {
        "robot": "icub",
        "fps": result.fps,
        "joint_names": list(ADHERENT_JOINTS),
        "joints": result.joints.round(6).tolist(),
        "base_position": result.base_position.round(6).tolist(),
        "base_quaternion": result.base_quaternion.round(6).tolist(),
        "contacts": result.contacts.astype(int).tolist(),
        "summary": icub_summary(result),
    }


def icub_csv_text(result: IcubMotion) -> str:
    """One row per frame: time, root_link position (m) and quaternion (x y z w), then the 32 joint angles (rad) in
    ``ADHERENT_JOINTS`` order, as humanoid imitation-learning pipelines read a reference motion."""
    from hub.robots.icub import ADHERENT_JOINTS

    header = ",".join(("frame", "time_s", *CSV_BASE_COLUMNS, *ADHERENT_JOINTS))
    rows = np.column_stack(
        [np.arange(len(result.joints)) / result.fps, result.base_position, result.base_quaternion, result.joints]
    )
    lines = [f"{k}," + ",".join(f"{v:.6f}" for v in row) for k, row in enumerate(rows)]
    return "\n".join([header, *lines]) + "\n"
