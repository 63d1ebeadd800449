"""A physics smoke test of a retargeted quadruped motion in MuJoCo: is the reference worth training on?

The robot is the URDF of ``hub.robots.quadruped`` (its collision primitives; the visual meshes are dropped, MuJoCo
reads no ``.dae``) with a free joint on its root and a ground plane; robot geoms collide with the ground only.
Replay at 500 Hz: at each step the base is put on the reference (position linearly interpolated, orientation
slerped between frames; its velocity the reference's), the 12 joints are PD-tracked towards the reference
(kp, kd in the config) with the torques clipped at the URDF's effort limits, and MuJoCo integrates the legs and
their contacts.

The base is driven, so the trunk's weight is not on the legs; the torque figure therefore adds, for each foot the
reference has planted (``hub.contacts.foot_contacts``: below 5 cm, slower than 0.4 m/s), its share of the robot's weight as a
static ground force (``weight_shares``: no moment about the centre of mass; tau = -J^T f with the foot's
translational Jacobian): the torque the leg would need to carry the robot, beside what PD needed to move it.

Per clip: the largest |torque| per joint as a fraction of its limit (and in N m), the deepest foot penetration of
the ground (m), the joint tracking RMSE (deg). A clip passes when its torques stay within the limits, no foot sinks
deeper than ``max_penetration`` and the tracking RMSE is under ``max_tracking_deg``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from hub.formats.amp_json import RobotMotion
from hub.robots.quadruped import JOINT_NAMES, LEGS, Quadruped

__all__ = ["PhysicsConfig", "PhysicsResult", "mujoco_model", "replay"]


@dataclass(frozen=True)
class PhysicsConfig:
    timestep: float = 0.002  # s (500 Hz)
    kp: float = 80.0  # N m / rad (legged_gym's AlienGo / A1 stiffness is 20-80)
    kd: float = 2.0  # N m s / rad
    max_penetration: float = 0.005  # m
    max_tracking_deg: float = 5.0


@dataclass(frozen=True)
class PhysicsResult:
    torque_peak: np.ndarray  # (12,) N m, the largest |PD + weight-share torque| per joint
    torque_limit: np.ndarray  # (12,) N m
    penetration: float  # m, the deepest foot-ground penetration
    tracking_rmse_deg: float
    config: PhysicsConfig

    @property
    def torque_ratio(self) -> float:
        return float(np.max(self.torque_peak / self.torque_limit))

    @property
    def passed(self) -> dict[str, bool]:
        return {
            "torque": self.torque_ratio <= 1.0,
            "penetration": self.penetration <= self.config.max_penetration,
            "tracking": self.tracking_rmse_deg <= self.config.max_tracking_deg,
        }

    def summary(self) -> dict:
        return {
            "torque_peak_nm": dict(zip(JOINT_NAMES, np.round(self.torque_peak, 2).tolist())),
            "torque_peak_over_limit": round(self.torque_ratio, 3),
            "penetration_mm": round(self.penetration * 1000.0, 2),
            "tracking_rmse_deg": round(self.tracking_rmse_deg, 3),
            "passed": {**self.passed, "all": all(self.passed.values())},
        }


def mujoco_model(robot: Quadruped, timestep: float = 0.002):
    """The robot in MuJoCo: collision primitives, a free root joint, a ground plane (module docstring)."""
    import tempfile

    import mujoco

    root = ET.fromstring(robot.urdf)
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            if collision.find("geometry/mesh") is not None:
                link.remove(collision)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", discardvisual="true", fusestatic="false", balanceinertia="true")
    fixed = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    with tempfile.TemporaryDirectory() as tmp:
        mujoco.mj_saveLastXML(f"{tmp}/robot.xml", fixed)
        mjcf = ET.parse(f"{tmp}/robot.xml").getroot()
    world = mjcf.find("worldbody")
    base = world.find("body")
    base.insert(0, ET.Element("freejoint", name="root"))
    if base.find("inertial") is None:  # the URDF's massless root link; the trunk below carries the mass
        base.insert(1, ET.Element("inertial", pos="0 0 0", mass="0.001", diaginertia="1e-6 1e-6 1e-6"))
    for geom in base.iter("geom"):
        geom.set("contype", "1")
        geom.set("conaffinity", "0")  # robot geoms touch the ground only
    world.insert(0, ET.Element("geom", name="ground", type="plane", size="0 0 1", contype="1", conaffinity="1"))
    option = mjcf.find("option")
    option = ET.SubElement(mjcf, "option") if option is None else option
    option.set("timestep", repr(timestep))
    return mujoco.MjModel.from_xml_string(ET.tostring(mjcf, encoding="unicode"))


def _reference(motion: RobotMotion, times: np.ndarray):
    """Base positions, x y z w rotations, joints and their velocities at ``times`` (s)."""
    frame_times = np.arange(motion.num_frames) / motion.fps
    times = np.clip(times, 0.0, frame_times[-1])
    position = np.stack([np.interp(times, frame_times, motion.root_positions[:, k]) for k in range(3)], axis=1)
    rotation = Slerp(frame_times, Rotation.from_quat(motion.root_rotations))(times)
    joints = np.stack([np.interp(times, frame_times, motion.joint_angles[:, k]) for k in range(12)], axis=1)
    dt = 1.0 / motion.fps
    velocity = np.gradient(motion.joint_angles, dt, axis=0)
    joint_velocity = np.stack([np.interp(times, frame_times, velocity[:, k]) for k in range(12)], axis=1)
    base_velocity = np.gradient(position, times, axis=0) if len(times) > 1 else np.zeros_like(position)
    base_rate = rotation[1:] * rotation[:-1].inv()
    angular = np.zeros_like(position)
    angular[:-1] = base_rate.as_rotvec() / np.diff(times)[:, None].clip(1e-9)
    return position, rotation.as_quat(), joints, joint_velocity, base_velocity, angular


def replay(robot: Quadruped, motion: RobotMotion, config: PhysicsConfig = PhysicsConfig()) -> PhysicsResult:
    """Replay ``motion`` (legs FL, FR, RL, RR, as retargeted) on ``robot`` in MuJoCo (module docstring)."""
    import mujoco

    model = mujoco_model(robot, config.timestep)
    data = mujoco.MjData(model)
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in JOINT_NAMES])
    dadr = np.array([model.jnt_dofadr[model.joint(n).id] for n in JOINT_NAMES])
    feet = [model.body(f"{leg}_foot").id for leg in LEGS]
    foot_geoms = {g for g in range(model.ngeom) if model.geom_bodyid[g] in feet}
    ground = model.geom("ground").id
    base_id = model.body("base").id
    weight = float(model.body_subtreemass[base_id]) * 9.81
    times = np.arange(0.0, (motion.num_frames - 1) / motion.fps + 1e-9, config.timestep)
    base_p, base_q, ref_q, ref_qd, base_v, base_w = _reference(motion, times)
    planted = _stance(robot, motion, times)
    limit = robot.effort_limit
    peak, depth, errors = np.zeros(12), 0.0, np.empty((len(times), 12))
    jac = np.zeros((3, model.nv))
    for k in range(len(times)):
        data.qpos[:3], data.qpos[3:7] = base_p[k], np.roll(base_q[k], 1)  # MuJoCo quaternions are w x y z
        data.qvel[:3] = base_v[k]
        data.qvel[3:6] = Rotation.from_quat(base_q[k]).inv().apply(base_w[k])  # free-joint angular velocity: local
        if k == 0:
            data.qpos[qadr], data.qvel[dadr] = ref_q[0], ref_qd[0]
        mujoco.mj_forward(model, data)
        q, qd = data.qpos[qadr], data.qvel[dadr]
        errors[k] = q - ref_q[k]
        pd = config.kp * (ref_q[k] - q) + config.kd * (ref_qd[k] - qd)
        stance = np.nonzero(planted[k])[0]
        shares = weight_shares(data.xpos[feet][stance], data.subtree_com[base_id], weight)
        load = np.zeros(12)
        for leg, share in zip(stance, shares):
            mujoco.mj_jacBody(model, data, jac, None, feet[leg])
            load -= jac[:, dadr].T @ np.array([0.0, 0.0, share])
        peak = np.maximum(peak, np.abs(pd + load))
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[dadr] = np.clip(pd, -limit, limit)
        mujoco.mj_step(model, data)
        for c in data.contact[: data.ncon]:
            if ground in (c.geom1, c.geom2) and (c.geom1 in foot_geoms or c.geom2 in foot_geoms):
                depth = max(depth, -float(c.dist))
    return PhysicsResult(
        torque_peak=peak,
        torque_limit=limit,
        penetration=depth,
        tracking_rmse_deg=float(np.degrees(np.sqrt(np.mean(errors**2)))),
        config=config,
    )


def weight_shares(feet: np.ndarray, com: np.ndarray, weight: float) -> np.ndarray:
    """Vertical ground forces (n,) on the ``feet`` (n, 3) in contact that carry ``weight`` with no moment about the
    centre of mass (the least-norm solution, negative shares dropped and the rest rescaled); one foot carries all."""
    if len(feet) == 0:
        return np.zeros(0)
    a = np.vstack([np.ones(len(feet)), (feet[:, :2] - com[:2]).T])
    f = np.clip(np.linalg.pinv(a) @ np.array([weight, 0.0, 0.0]), 0.0, None)
    return f * (weight / f.sum()) if f.sum() > 0 else np.full(len(feet), weight / len(feet))


def _stance(robot: Quadruped, motion: RobotMotion, times: np.ndarray) -> np.ndarray:
    """(len(times), 4) bool: the reference toe is planted (``hub.contacts.foot_contacts`` on its lowest point) in the
    frame nearest each time."""
    from hub.contacts import foot_contacts

    world = motion.toes_world()
    world[..., 2] -= robot.foot_radius
    planted = foot_contacts(world, motion.fps, [0, 1, 2, 3])
    return planted[np.clip(np.rint(times * motion.fps).astype(int), 0, motion.num_frames - 1)]
