"""Dog motion onto a quadruped robot: the constrained optimisation of Imitation from Videos, eqs. 24-25.

    q*_t = argmin_q  sum_i |x^_i(t) - x_i(q)|^2 + (q_bar - q)^T W (q_bar - q)            (24)
    lambda = alpha (L_r / L_b)^beta                                                      (25)

**Corresponding keypoints** (the paper: "hip and foot as corresponding joints; knee solved via inverse
kinematics and constraints"): per leg the hip (the robot's abduction axis, the dog's shoulder or hip joint; on the
video-dog set, which has neither, the withers for the front legs and the tail base for the rear ones) and the toe
(the robot's foot-sphere centre, the dog's paw tip). ``DogKeypoints.from_positions`` reads them by name from the
MANN dog skeleton (the dog mocap, its BVH) or from the 16 video-dog points that ``model_zoo.lifting`` lifts. A
planted paw tip of the MANN dog is not on the ground: its toe End Sites in contact (height < 5 cm, speed < 0.4 m/s)
have median heights of 2.3 cm (front) and 1.2 cm (rear), measured over every third clip of the dog mocap; these
``paw_height``s are taken off before scaling. The lifted video-dog paws stand on their fitted ground already.

**Scaling** (eq. 25): the dog's world positions are scaled by lambda about the world origin, so the ground stays
z = 0 and a planted paw stays planted. L_r is the robot's mean thigh + calf length (URDF), L_b the dog's mean
hip-to-toe chain length (the median over the clip's frames, a constant for mocap). Choice: alpha = 0.7, beta = 1,
which puts AlienGo's base at 0.30-0.35 m for a standing dog (the HKU video retargets hold 0.305-0.374 m); both are
in the config.

**Targets.** The robot's hips are rigid on its trunk, so their targets are the robot's own hip points placed in
the dog's body frame (origin: the scaled dog's hip centre; x: rear hips to front hips; y: the dog's left,
orthogonalised): at the exact fit of the hip term the base is that frame. A toe's target is the scaled paw moved
horizontally, in the dog's heading frame, by how far the robot's leg root (hip plus the thigh's lateral offset)
lies from the scaled dog's hip: the robot puts its paws where the dog puts them relative to its legs, not under
its own midline where a dog's narrow track would cross the robot's legs. The shift uses the heading only, so
pitching and rolling do not move a planted paw; toe targets stay at least one foot radius above the ground, and the
height of a toe whose target is on the ground weighs ``ground_weight`` times more than the rest (a toe that cannot
reach its target misses it sideways rather than into the ground).

**Solve.** Damped Gauss-Newton over the 18 velocity coordinates of the floating-base configuration (base twist
and 12 joints; pinocchio frame Jacobians, ``LOCAL_WORLD_ALIGNED``), the URDF limits as bounds (the projected
step of ``hub.robots.ik``), a step that raises the cost halved until it does not (so the iteration cannot cycle),
W diagonal over the joints with the nominal posture q_bar. The joints are
warm-started from the previous frame; the base starts each frame from the hip fit, so no frame depends on where the
clip started (knees are unique: the calf limits allow one bending direction). A frame whose step has not fallen
below ``tolerance`` after ``max_iterations`` is flagged as not converged and keeps the last (within-limits) iterate.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hub.errors import MotionValueError, SourceFormatError
from hub.formats.amp_json import RobotMotion
from hub.motion import normalize_fps
from hub.robots.ik import bounded_step
from hub.robots.quadruped import JOINT_NAMES, LEGS, Quadruped, continuous_quaternions, load_quadruped
from hub.rotations import matrix_to_quat

__all__ = [
    "DogKeypoints",
    "QuadrupedRetargetConfig",
    "QuadrupedRetarget",
    "QuadrupedRetargeter",
    "KEYPOINT_SETS",
    "read_dog_file",
    "retargeter",
    "robot_motion_document",
    "KEYPOINT_NAMES",
]

KEYPOINT_NAMES: tuple[str, ...] = (*(f"{leg}_hip" for leg in LEGS), *(f"{leg}_toe" for leg in LEGS))
_LOCAL = threading.local()
GROUND_BAND = 0.005  # m: a toe target this close to the ground is a planted one

# per leg (FL, FR, RL, RR): hip, the chain to the toe, and the points whose left-right difference is the body's left
KEYPOINT_SETS: dict[str, dict] = {
    "mann-dog": {
        "legs": (
            ("LeftArm", "LeftForeArm", "LeftHand", "LeftHand_end"),
            ("RightArm", "RightForeArm", "RightHand", "RightHand_end"),
            ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftFoot_end"),
            ("RightUpLeg", "RightLeg", "RightFoot", "RightFoot_end"),
        ),
        "left": ("LeftArm", "LeftUpLeg"),
        "right": ("RightArm", "RightUpLeg"),
        "paw_height": (0.023, 0.023, 0.012, 0.012),
    },
    "video-dog": {
        "legs": (
            ("withers", "front_left_elbow", "front_left_wrist", "front_left_paw"),
            ("withers", "front_right_elbow", "front_right_wrist", "front_right_paw"),
            ("tail_base", "rear_left_knee", "rear_left_hock", "rear_left_paw"),
            ("tail_base", "rear_right_knee", "rear_right_hock", "rear_right_paw"),
        ),
        "left": ("front_left_elbow", "rear_left_knee"),
        "right": ("front_right_elbow", "rear_right_knee"),
        "paw_height": (0.0, 0.0, 0.0, 0.0),
    },
}


@dataclass(frozen=True)
class DogKeypoints:
    """What the retargeter needs of a dog motion: per leg (FL, FR, RL, RR) the hip and toe, the body's left, the
    leg length. World frame, metres, Z up, ground z = 0."""

    fps: float
    hips: np.ndarray  # (T, 4, 3)
    toes: np.ndarray  # (T, 4, 3)
    left: np.ndarray  # (T, 3), not normalised
    leg_length: float  # L_b, m
    keypoint_set: str
    paw_height: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # each toe point's height when planted, m

    @property
    def num_frames(self) -> int:
        return len(self.hips)

    @classmethod
    def from_positions(cls, names: list[str] | tuple[str, ...], positions: np.ndarray, fps: float) -> DogKeypoints:
        """Read the keypoints by name from (T, J, 3) positions of the MANN dog skeleton or the video-dog set."""
        positions = np.asarray(positions, dtype=np.float64)
        if positions.ndim != 3 or positions.shape[1:] != (len(names), 3) or len(positions) < 2:
            raise MotionValueError(f"dog positions must be (T >= 2, {len(names)}, 3), got {positions.shape}")
        if not np.isfinite(positions).all():
            frame = int(np.argwhere(~np.isfinite(positions))[0][0])
            raise MotionValueError(f"the dog positions have NaN or infinite values (first at frame {frame})")
        index = {n: k for k, n in enumerate(names)}
        for set_name, spec in KEYPOINT_SETS.items():  # noqa: B007 (the set found is the one kept)
            if all(n in index for leg in spec["legs"] for n in leg):
                break
        else:
            raise MotionValueError(
                "not a dog motion the retargeter knows: expected the MANN dog skeleton (LeftArm ... RightFoot_end) "
                "or the 16 video-dog points (front_left_paw ...)"
            )
        chains = positions[:, [[index[n] for n in leg] for leg in spec["legs"]]]  # (T, 4, 4, 3)
        side = [np.mean(positions[:, [index[n] for n in spec[s]]], axis=1) for s in ("left", "right")]
        length = np.linalg.norm(np.diff(chains, axis=2), axis=-1).sum(axis=2).mean(axis=1)  # (T,)
        return cls(
            fps=float(fps),
            hips=chains[:, :, 0],
            toes=chains[:, :, -1],
            left=side[0] - side[1],
            leg_length=float(np.median(length)),
            keypoint_set=set_name,
            paw_height=spec["paw_height"],
        )

    def planted_toes(self) -> np.ndarray:
        """(T, 4, 3) the paw tips with their planted heights taken off: on the ground where the paw is planted."""
        toes = self.toes.copy()
        toes[..., 2] -= np.array(self.paw_height)
        return toes

    def slice(self, start: int, stop: int | None = None) -> DogKeypoints:
        """Frames [start, stop); the leg length stays the clip's."""
        cut = slice(start, stop)
        return replace(self, hips=self.hips[cut], toes=self.toes[cut], left=self.left[cut])


@dataclass(frozen=True)
class QuadrupedRetargetConfig:
    alpha: float = 0.7  # eq. 25, kinematic fidelity
    beta: float = 1.0  # eq. 25, torque compensation
    nominal: tuple[float, float, float] = (0.0, 0.9, -1.8)  # q_bar per leg (hip, thigh, calf), rad
    posture_weight: tuple[float, float, float] = (3e-4, 1e-4, 1e-4)  # W diagonal per leg, m^2 / rad^2
    hip_weight: float = 1.0  # weight of the hip keypoints against the toes'
    ground_weight: float = 10.0  # weight of a toe's height when its target is on the ground: planted toes stay up
    max_iterations: int = 50
    tolerance: float = 1e-5  # norm of the last step (rad, m)
    damping: float = 1e-4  # m^2: also keeps the near-singular directions of an unreachable toe from oscillating
    max_step: float = 0.25  # rad (or m) per iteration


@dataclass
class QuadrupedRetarget:
    """A retargeted clip: the robot motion (AMP-ready), what it aimed at and how well it got there."""

    robot: str
    motion: RobotMotion  # legs FL, FR, RL, RR; toe positions in the base frame
    scale: float  # lambda of eq. 25
    targets: np.ndarray  # (T, 8, 3) hips then toes, world
    achieved: np.ndarray  # (T, 8, 3)
    toes_world: np.ndarray  # (T, 4, 3) the toes' lowest points (sphere bottoms), world
    source_toes: np.ndarray  # (T, 4, 3) the dog's paws, world, unscaled
    converged: np.ndarray  # (T,) bool
    iterations: np.ndarray  # (T,) int
    velocity_limit: np.ndarray = field(repr=False)  # (12,) rad/s

    @property
    def keypoint_error(self) -> np.ndarray:
        """(T, 8) distance from each keypoint to its target, m (the first term of eq. 24, per keypoint)."""
        return np.linalg.norm(self.achieved - self.targets, axis=-1)

    def joint_velocities(self) -> np.ndarray:
        """(T - 1, 12) rad/s, forward differences."""
        return np.diff(self.motion.joint_angles, axis=0) * self.motion.fps

    def velocity_exceedances(self) -> list[tuple[int, str, float]]:
        """(frame, joint, rad/s) for every joint velocity beyond the URDF's limit."""
        vel = np.abs(self.joint_velocities())
        return [(int(t), JOINT_NAMES[j], float(vel[t, j])) for t, j in np.argwhere(vel > self.velocity_limit)]

    def summary(self) -> dict:
        """What a user checks before training on the motion: convergence, limits, ground, tracking (mm)."""
        err = self.keypoint_error * 1000.0
        exceed = self.velocity_exceedances()
        return {
            "robot": self.robot,
            "frames": int(len(self.converged)),
            "fps": self.motion.fps,
            "scale": round(self.scale, 4),
            "frames_not_converged": np.nonzero(~self.converged)[0].tolist()[:100],
            "converged_fraction": round(float(self.converged.mean()), 4),
            "velocity_limit_exceeded": {
                "count": len(exceed),
                "frames": sorted({t for t, _, _ in exceed})[:100],
                "joints": sorted({j for _, j, _ in exceed}),
            },
            "lowest_toe_mm": round(float(self.toes_world[..., 2].min() * 1000.0), 2),
            "keypoint_error_mm": {
                "mean": dict(zip(KEYPOINT_NAMES, np.round(err.mean(axis=0), 2).tolist())),
                "max": round(float(err.max()), 2),
            },
        }


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def body_frames(hips: np.ndarray, left: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations whose columns are the body's forward (rear hips to front hips), left and up axes."""
    forward = _unit(hips[:, :2].mean(axis=1) - hips[:, 2:].mean(axis=1))
    lateral = _unit(left - np.sum(left * forward, axis=-1, keepdims=True) * forward)
    return np.stack([forward, lateral, np.cross(forward, lateral)], axis=-1)


def _yaw_matrices(rotations: np.ndarray) -> np.ndarray:
    heading = np.arctan2(rotations[:, 1, 0], rotations[:, 0, 0])
    c, s = np.cos(heading), np.sin(heading)
    out = np.zeros((len(heading), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out


class QuadrupedRetargeter:
    """Eq. 24-25 onto ``robot`` (module docstring)."""

    def __init__(self, robot: Quadruped, config: QuadrupedRetargetConfig = QuadrupedRetargetConfig()) -> None:
        self.robot, self.config = robot, config
        self.nominal = np.clip(np.tile(config.nominal, 4), robot.lower, robot.upper)
        self.sqrt_w = np.sqrt(np.tile(config.posture_weight, 4))
        nv = robot.model.nv
        self.lower_v, self.upper_v = np.full(nv, -np.inf), np.full(nv, np.inf)
        self.lower_v[robot.v_index], self.upper_v[robot.v_index] = robot.lower, robot.upper
        self.frame_ids = [*robot.hip_ids, *robot.toe_ids]
        self.weights = np.repeat([config.hip_weight] * 4 + [1.0] * 4, 3)

    def scale(self, dog: DogKeypoints) -> float:
        """lambda of eq. 25."""
        return self.config.alpha * (self.robot.leg_length / dog.leg_length) ** self.config.beta

    def targets(self, dog: DogKeypoints, scale: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(T, 8, 3) hip and toe targets, (T, 3) base positions and (T, 3, 3) base rotations of the hip fit."""
        r = self.robot
        hips, toes = (
            scale * dog.hips,
            scale * (dog.toes - np.array([0.0, 0.0, 1.0]) * np.array(dog.paw_height)[:, None]),
        )
        rot = body_frames(hips, dog.left)
        centre = hips.mean(axis=1)
        base = centre - rot @ r.hips.mean(axis=0)
        hip_targets = base[:, None] + np.einsum("tij,kj->tki", rot, r.hips)
        yaw = _yaw_matrices(rot)
        dog_hips = np.einsum("tji,tkj->tki", yaw, hips - centre[:, None])  # heading frame
        shift = (r.hips + r.thigh_offsets - r.hips.mean(axis=0))[None] - dog_hips
        shift[..., 2] = 0.0
        toe_targets = toes + np.einsum("tij,tkj->tki", yaw, shift)
        toe_targets[..., 2] = np.maximum(toe_targets[..., 2], 0.0) + r.foot_radius
        return np.concatenate([hip_targets, toe_targets], axis=1), base, rot

    def solve(
        self, base: np.ndarray, base_quaternion: np.ndarray, targets: np.ndarray, joints: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool, int]:
        """(configuration q, achieved (8, 3), converged, iterations) for one frame's targets, from ``joints``."""
        import pinocchio as pin

        r, cfg, m, d = self.robot, self.config, self.robot.model, self.robot.data
        q = r.to_q(base, base_quaternion, np.clip(joints, r.lower, r.upper))
        n_points = len(self.frame_ids)
        jac = np.zeros((3 * n_points + 12, m.nv))
        jac[3 * n_points + np.arange(12), r.v_index] = self.sqrt_w
        err = np.empty(3 * n_points + 12)
        position = np.zeros(m.nv)
        target = targets.reshape(-1)
        weights = self.weights.copy()
        on_ground = targets[4:, 2] <= r.foot_radius + GROUND_BAND
        weights[3 * 4 + 3 * np.nonzero(on_ground)[0] + 2] = cfg.ground_weight
        last_q, last_cost, step = q, np.inf, np.zeros(m.nv)
        for it in range(1, cfg.max_iterations + 1):
            pin.computeJointJacobians(m, d, q)
            pin.updateFramePlacements(m, d)
            for k, fid in enumerate(self.frame_ids):
                jac[3 * k : 3 * k + 3] = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
                err[3 * k : 3 * k + 3] = d.oMf[fid].translation
            err[: 3 * n_points] -= target
            jac[: 3 * n_points] *= weights[:, None]
            err[: 3 * n_points] *= weights
            err[3 * n_points :] = self.sqrt_w * (q[r.q_index] - self.nominal)
            cost = float(err @ err)
            if cost > last_cost:  # the step overshot: go half as far from where it started
                step = 0.5 * step
                q = self._moved(last_q, step)
            else:
                position[r.v_index] = q[r.q_index]
                step = bounded_step(
                    jac, err, position, self.lower_v, self.upper_v, damping=cfg.damping, max_step=cfg.max_step
                )
                last_q, last_cost = q, cost
                q = self._moved(q, step)
            if np.linalg.norm(step) < cfg.tolerance:
                return q, self._achieved(q), True, it
        return q, self._achieved(q), False, cfg.max_iterations

    def _moved(self, q: np.ndarray, step: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        moved = pin.integrate(self.robot.model, q, step)
        moved[self.robot.q_index] = np.clip(moved[self.robot.q_index], self.robot.lower, self.robot.upper)
        return moved

    def _achieved(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        pin.framesForwardKinematics(self.robot.model, self.robot.data, q)
        return np.array([self.robot.data.oMf[f].translation for f in self.frame_ids])

    def retarget(self, dog: DogKeypoints) -> QuadrupedRetarget:
        """Retarget a whole clip, frame by frame, joints warm-started."""
        r = self.robot
        scale = self.scale(dog)
        targets, base, rot = self.targets(dog, scale)
        quats = matrix_to_quat(rot)
        n = dog.num_frames
        configs = np.empty((n, r.model.nq))
        achieved = np.empty((n, 8, 3))
        converged = np.empty(n, bool)
        iterations = np.empty(n, int)
        joints = self.nominal
        for t in range(n):
            configs[t], achieved[t], converged[t], iterations[t] = self.solve(base[t], quats[t], targets[t], joints)
            joints = configs[t, r.q_index]
        joint_angles = configs[:, r.q_index]
        base_quaternions = continuous_quaternions(configs[:, 3:7])
        toes_world = achieved[:, 4:].copy()
        toes_world[..., 2] -= r.foot_radius
        motion = RobotMotion(
            fps=dog.fps,
            root_positions=configs[:, :3],
            root_rotations=base_quaternions,
            joint_angles=joint_angles,
            toe_positions=r.toes_in_base(joint_angles).reshape(n, 12),
            meta={"robot": r.name, "LoopMode": "Clamp", "retarget_scale": scale},
        )
        return QuadrupedRetarget(
            robot=r.name,
            motion=motion,
            scale=scale,
            targets=targets,
            achieved=achieved,
            toes_world=toes_world,
            source_toes=dog.toes,
            converged=converged,
            iterations=iterations,
            velocity_limit=r.velocity_limit,
        )


def read_dog_file(path: str | Path) -> DogKeypoints:
    """A dog motion from a file: a BVH of the MANN dog skeleton (or any skeleton format ``hub.formats`` reads), the
    JSON that ``motionhub lift`` writes (``names``, ``fps``, ``joints_3d_world``) or its positions CSV."""
    import json

    from hub.formats import read_motion
    from hub.formats.positions_csv import read_positions_csv
    from hub.io import read_text
    from hub.motion import Motion

    path = Path(path)
    if path.suffix.lower() == ".csv":
        names, times, positions = read_positions_csv(path)
        if len(times) < 2 or not np.all(np.diff(times) > 0):
            raise SourceFormatError("the time_s column must hold at least two increasing times", path=path)
        return DogKeypoints.from_positions(names, positions, normalize_fps(1.0 / np.median(np.diff(times))))
    head = read_text(path)[:4096].lstrip()
    if head.startswith("{") and '"joints_3d_world"' in read_text(path):
        try:
            doc = json.loads(read_text(path))
        except json.JSONDecodeError as exc:
            raise SourceFormatError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None
        for key in ("names", "fps", "joints_3d_world"):
            if key not in doc:
                raise SourceFormatError(f"missing key {key!r}", path=path, field=key)
        points = np.array(doc["joints_3d_world"], dtype=np.float64)  # null -> nan, refused below
        return DogKeypoints.from_positions(doc["names"], points, float(doc["fps"]))
    motion = read_motion(path)
    if not isinstance(motion, Motion):
        raise SourceFormatError(
            f"a {type(motion).__name__} is not a dog motion; give a BVH of the dog skeleton or a lifted JSON", path=path
        )
    return DogKeypoints.from_positions(motion.skeleton.names, motion.positions(), motion.fps)


def retargeter(robot: str, config: QuadrupedRetargetConfig = QuadrupedRetargetConfig()) -> QuadrupedRetargeter:
    """A retargeter onto the named robot (``hub.robots.quadruped.ROBOTS``), one per thread and config: pinocchio's
    model data is a scratch buffer that two threads must not share."""
    cache = _LOCAL.__dict__.setdefault("retargeters", {})
    key = (robot.lower(), config)
    if key not in cache:
        cache[key] = QuadrupedRetargeter(load_quadruped(robot), config)
    return cache[key]


def robot_motion_document(result: QuadrupedRetarget, leg_order: str, amp: bool = False) -> dict:
    """The retargeted motion as the service answers it: joints, base, toes (legs in ``leg_order``), the summary and,
    if ``amp``, the AMP_for_hardware JSON document."""
    import json

    from hub.formats.amp_json import amp_json_text
    from hub.robots.quadruped import PARTS, amp_ready

    motion = result.motion
    order = [JOINT_NAMES.index(f"{leg}_{part}_joint") for leg in leg_order.split("_") for part in PARTS]
    legs = [k // 3 for k in order[::3]]
    return {
        "robot": result.robot,
        "fps": motion.fps,
        "leg_order": leg_order,
        "joint_names": [JOINT_NAMES[k] for k in order],
        "joints": motion.joint_angles[:, order].round(6).tolist(),
        "base_position": motion.root_positions.round(6).tolist(),
        "base_quaternion": motion.root_rotations.round(6).tolist(),
        "toes_base": motion.toe_positions.reshape(-1, 4, 3)[:, legs].round(6).tolist(),
        "summary": result.summary(),
        "amp": json.loads(amp_json_text(amp_ready(motion), leg_order=leg_order)) if amp else None,
    }
