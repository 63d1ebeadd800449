"""The Unitree quadrupeds (AlienGo, A1, Go1) on pinocchio: one floating-base model read from each URDF, by name.

A robot is data, not code: ``ROBOTS`` names its URDF under ``../shared/data`` (``quadruped/SOURCES.md`` section 5),
its mesh package (AlienGo only; A1 and Go1 ship without meshes) and the position limits of joints that the URDF
declares ``continuous``. AlienGo's thighs are continuous in the URDF; their limits come from the same package's
``xacro/const.xacro`` (``thigh_position_min/max``: -120 and 240 deg), so that pinocchio models every joint as a
bounded revolute (one coordinate each, ``nq = nv``).

Everything is by name: legs in ``LEGS`` order (FL, FR, RL, RR, the order of ``hub.formats.amp_json``'s
``CANONICAL_LEG_ORDER``), each leg's joints ``<leg>_hip_joint``, ``<leg>_thigh_joint``, ``<leg>_calf_joint``
(abduction, hip flexion, knee), its hip at the ``<leg>_hip`` link (the abduction axis, fixed on the trunk) and its
toe at the centre of the ``<leg>_foot`` sphere (the point the AMP files' toe columns hold).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hub.errors import InputError, SourceFormatError
from hub.formats.amp_json import LegOrder, RobotMotion, write_amp_json
from hub.formats.isaaclab_npz import write_isaaclab_npz
from hub.io import read_text
from hub.paths import shared_data_dir
from hub.rotations import matrix_to_quat

__all__ = [
    "HKU_VIDEO_RETARGETS",
    "LEGS",
    "JOINT_NAMES",
    "BODY_LINKS",
    "RobotSpec",
    "ROBOTS",
    "Quadruped",
    "load_quadruped",
    "write_motion",
    "amp_ready",
    "continuous_quaternions",
]

LEGS: tuple[str, ...] = ("FL", "FR", "RL", "RR")
PARTS: tuple[str, ...] = ("hip", "thigh", "calf")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in PARTS)
BODY_LINKS: tuple[str, ...] = ("trunk", *(f"{leg}_{link}" for leg in LEGS for link in (*PARTS, "foot")))


@dataclass(frozen=True)
class RobotSpec:
    """Where a robot's description is (relative to the shared data folder) and what its URDF leaves out."""

    name: str
    urdf: str
    package_path: str | None = None  # the folder holding ``<name>_description/meshes`` for ``package://`` URIs
    continuous_limits: dict[str, tuple[float, float]] = field(default_factory=dict)  # joint-name suffix -> rad


_ROBOTS_DIR = "quadruped/unitree_ros/robots"
# the AlienGo motions the HKU authors retargeted from videos (Zhao, Luo et al. 2025), AMP JSON, legs FL_FR_RL_RR
HKU_VIDEO_RETARGETS = "quadruped/hku_imitation_from_video/datasets/video_motion_limp_aliengo"
ROBOTS: dict[str, RobotSpec] = {
    "aliengo": RobotSpec(
        "aliengo",
        f"{_ROBOTS_DIR}/aliengo_description/urdf/aliengo.urdf",
        package_path=_ROBOTS_DIR,
        continuous_limits={"thigh_joint": (np.deg2rad(-120.0), np.deg2rad(240.0))},
    ),
    "a1": RobotSpec("a1", f"{_ROBOTS_DIR}/a1_description/urdf/a1.urdf"),
    "go1": RobotSpec("go1", f"{_ROBOTS_DIR}/go1_description/urdf/go1.urdf"),
}


def bounded_urdf(path: Path, continuous_limits: dict[str, tuple[float, float]]) -> str:
    """The URDF text with every ``continuous`` joint made a ``revolute`` one with the limits given for it."""
    try:
        root = ET.fromstring(read_text(path))
    except ET.ParseError as exc:
        raise SourceFormatError(f"not a valid URDF: {exc}", path=path, line=exc.position[0]) from None
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        name = joint.get("name", "")
        bounds = next((b for suffix, b in continuous_limits.items() if name.endswith(suffix)), None)
        if bounds is None:
            raise SourceFormatError(
                f"joint {name!r} is continuous and the robot's spec gives no limits for it", path=path, field=name
            )
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
        limit.set("lower", repr(float(bounds[0])))
        limit.set("upper", repr(float(bounds[1])))
    return ET.tostring(root, encoding="unicode")


def _foot_radius(urdf: str, leg: str) -> float:
    """The radius of the collision sphere of ``<leg>_foot`` (its lowest point is the toe's contact with the ground)."""
    for link in ET.fromstring(urdf).iter("link"):
        if link.get("name") == f"{leg}_foot":
            sphere = link.find("collision/geometry/sphere")
            if sphere is not None:
                return float(sphere.get("radius"))
    raise SourceFormatError(f"the URDF has no collision sphere on {leg}_foot", field=f"{leg}_foot")


class Quadruped:
    """A floating-base pinocchio model of a Unitree quadruped, its 12 joints in ``JOINT_NAMES`` order.

    Configurations are split as the formats keep them: base position (3, world), base quaternion (4, x y z w, the
    URDF root link ``base`` in the world) and joints (12, rad).
    """

    def __init__(self, spec: RobotSpec, data_dir: Path) -> None:
        import pinocchio as pin

        self.spec, self.urdf_path = spec, data_dir / spec.urdf
        if not self.urdf_path.is_file():
            raise InputError(f"the {spec.name} URDF is not at {self.urdf_path}")
        self.urdf = bounded_urdf(self.urdf_path, spec.continuous_limits)
        self.model = pin.buildModelFromXML(self.urdf, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        m = self.model
        missing = [n for n in JOINT_NAMES if not m.existJointName(n)]
        if missing:
            raise SourceFormatError(f"the URDF lacks the joints {missing}", path=self.urdf_path)
        ids = [m.getJointId(n) for n in JOINT_NAMES]
        self.q_index = np.array([m.joints[i].idx_q for i in ids])
        self.v_index = np.array([m.joints[i].idx_v for i in ids])
        self.lower = m.lowerPositionLimit[self.q_index].copy()
        self.upper = m.upperPositionLimit[self.q_index].copy()
        self.velocity_limit = m.velocityLimit[self.v_index].copy()
        self.effort_limit = m.effortLimit[self.v_index].copy()
        self.hip_ids = [m.getFrameId(f"{leg}_hip") for leg in LEGS]
        self.toe_ids = [m.getFrameId(f"{leg}_foot") for leg in LEGS]
        self.foot_radius = _foot_radius(self.urdf, LEGS[0])
        placements = self.frame_positions(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(12))
        self.hips = placements[:4]  # (4, 3) in the base frame (they do not move with the joints)
        upper_leg = np.array([m.jointPlacements[m.getJointId(f"{leg}_calf_joint")].translation for leg in LEGS])
        lower_leg = np.array([m.frames[f].placement.translation for f in self.toe_ids])
        thigh = np.array([m.jointPlacements[m.getJointId(f"{leg}_thigh_joint")].translation for leg in LEGS])
        self.thigh_offsets = thigh  # (4, 3): hip axis to thigh axis, in the hip frame (the lateral offset of a leg)
        self.leg_length = float(np.mean(np.linalg.norm(upper_leg, axis=1) + np.linalg.norm(lower_leg, axis=1)))

    @property
    def name(self) -> str:
        return self.spec.name

    def to_q(self, base_position: np.ndarray, base_quaternion: np.ndarray, joints: np.ndarray) -> np.ndarray:
        q = np.zeros(self.model.nq)
        q[:3], q[3:7], q[self.q_index] = base_position, base_quaternion, joints
        return q

    def frame_positions(self, base_position, base_quaternion, joints) -> np.ndarray:
        """(8, 3) world positions of the 4 hips, then the 4 toes (sphere centres)."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, self.to_q(base_position, base_quaternion, joints))
        return np.array([self.data.oMf[f].translation for f in (*self.hip_ids, *self.toe_ids)])

    def link_poses(self, motion: RobotMotion) -> tuple[list[str], np.ndarray, np.ndarray]:
        """``BODY_LINKS``, their world positions (T, B, 3) and x y z w rotations (T, B, 4) along a motion."""
        import pinocchio as pin

        ids = [self.model.getFrameId(n) for n in BODY_LINKS]
        positions = np.empty((motion.num_frames, len(ids), 3))
        rotations = np.empty((motion.num_frames, len(ids), 3, 3))
        for t in range(motion.num_frames):
            q = self.to_q(motion.root_positions[t], motion.root_rotations[t], motion.joint_angles[t])
            pin.framesForwardKinematics(self.model, self.data, q)
            for k, f in enumerate(ids):
                positions[t, k] = self.data.oMf[f].translation
                rotations[t, k] = self.data.oMf[f].rotation
        return list(BODY_LINKS), positions, continuous_quaternions(matrix_to_quat(rotations))

    def toes_in_base(self, joints: np.ndarray) -> np.ndarray:
        """(T, 4, 3) toe positions in the base frame for joint trajectories (T, 12)."""
        identity = np.array([0.0, 0.0, 0.0, 1.0])
        return np.stack([self.frame_positions(np.zeros(3), identity, q)[4:] for q in np.atleast_2d(joints)])


def continuous_quaternions(quats: np.ndarray) -> np.ndarray:
    """The same rotations (T, ..., 4) with w >= 0 at the first frame and no sign flip between neighbouring frames."""
    flips = np.sign(np.sum(quats[1:] * quats[:-1], axis=-1))
    first = np.where(quats[:1, ..., 3] >= 0, 1.0, -1.0)
    signs = np.cumprod(np.concatenate([first, np.where(flips == 0, 1.0, flips)]), axis=0)
    return quats * signs[..., None]


def write_motion(
    robot: Quadruped, motion: RobotMotion, path: str | Path, *, leg_order: LegOrder, loop_mode: str = "Clamp"
) -> None:
    """Write a robot motion for imitation learning: ``.npz`` as IsaacLab's AMP motion (``BODY_LINKS``, joints in
    ``leg_order``), anything else as the AMP_for_hardware / motion_imitation JSON (61 values a frame). As in the AMP
    sources, the base starts over the world origin (its x, y at frame 0 are subtracted)."""
    path = Path(path)
    motion = amp_ready(motion, loop_mode)
    if path.suffix.lower() == ".npz":
        names, positions, rotations = robot.link_poses(motion)
        order = [JOINT_NAMES.index(f"{leg}_{part}_joint") for leg in leg_order.split("_") for part in PARTS]
        write_isaaclab_npz(
            path,
            fps=motion.fps,
            dof_names=[JOINT_NAMES[k] for k in order],
            dof_positions=motion.joint_angles[:, order],
            body_names=names,
            body_positions=positions,
            body_rotations=rotations,
        )
        return
    write_amp_json(motion, path, leg_order=leg_order)


def amp_ready(motion: RobotMotion, loop_mode: str = "Clamp") -> RobotMotion:
    """The motion as the AMP sources keep one: its base over the world origin at frame 0, its ``LoopMode`` set."""
    if loop_mode not in ("Wrap", "Clamp"):
        raise InputError(f"loop mode must be Wrap or Clamp, got {loop_mode!r}")
    start = np.array([*motion.root_positions[0, :2], 0.0])
    return replace(motion, root_positions=motion.root_positions - start, meta={**motion.meta, "LoopMode": loop_mode})


def load_quadruped(name: str, data_dir: Path | None = None) -> Quadruped:
    """The robot named ``name`` (a key of ``ROBOTS``) from the shared data folder."""
    key = name.lower()
    if key not in ROBOTS:
        raise InputError(f"unknown robot {name!r}; choose one of {sorted(ROBOTS)}")
    data_dir = data_dir or shared_data_dir()
    if data_dir is None:
        raise InputError("the robot descriptions are in ../shared/data, which is absent (set MOTIONHUB_SHARED_DATA)")
    return Quadruped(ROBOTS[key], data_dir)
