"""The iCub humanoid as ADHERENT uses it: URDF kinematics on pinocchio, joint order, Xsens frames, feet.

``ICub(urdf)`` loads a fixed-base pinocchio model of the URDF (the floating base is handled
outside, by ``hub.robots.icub_retarget``). Everything is by name, never by URDF declaration order:

- ``ADHERENT_JOINTS``: the 32 joints in the order of every 32-vector of ADHERENT's data files
  (``../shared/data/icub/SOURCES.md`` section 2.1: left leg, right leg, torso, left arm, neck,
  right arm; a depth-first walk of the tree with siblings sorted by name).
- ``XSENS_FRAMES``: the ``data_*`` frames of ``iCubGazeboSimpleCollisionsV2_5_xsens.urdf``,
  each matched to the Xsens segment of the same name (``data_Pelvis`` is the base target).
- ``FOOT_BOX``: each foot as a 0.16 x 0.072 m rectangle centred at (0.03, 0.005, 0.014) m in its
  foot frame (z down), as in the authors' code; its 4 corners per foot are the 8 contact vertices.

The view uses the ``icub-models`` package's ``iCubGazeboV2_5`` (the same kinematics, with meshes).
"""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import numpy as np

from hub.errors import SourceFormatError
from hub.io import atomic_path
from hub.paths import shared_data_dir

log = logging.getLogger("motionhub.robots.icub")

__all__ = ["ADHERENT_JOINTS", "XSENS_FRAMES", "FOOT_FRAMES", "ICub", "adherent_urdf", "mesh_model"]

ADHERENT_JOINTS: tuple[str, ...] = (
    "l_hip_pitch",
    "l_hip_roll",
    "l_hip_yaw",
    "l_knee",
    "l_ankle_pitch",
    "l_ankle_roll",
    "r_hip_pitch",
    "r_hip_roll",
    "r_hip_yaw",
    "r_knee",
    "r_ankle_pitch",
    "r_ankle_roll",
    "torso_pitch",
    "torso_roll",
    "torso_yaw",
    "l_shoulder_pitch",
    "l_shoulder_roll",
    "l_shoulder_yaw",
    "l_elbow",
    "l_wrist_prosup",
    "l_wrist_pitch",
    "l_wrist_yaw",
    "neck_pitch",
    "neck_roll",
    "neck_yaw",
    "r_shoulder_pitch",
    "r_shoulder_roll",
    "r_shoulder_yaw",
    "r_elbow",
    "r_wrist_prosup",
    "r_wrist_pitch",
    "r_wrist_yaw",
)

# Xsens segment -> robot frame (orientation targets; data_Pelvis is the base).
XSENS_FRAMES: dict[str, str] = {
    "Pelvis": "data_Pelvis",
    "T8": "data_T8",
    "Head": "data_Head",
    "LeftUpperLeg": "data_LeftUpperLeg",
    "LeftLowerLeg": "data_LeftLowerLeg",
    "LeftFoot": "data_LeftFoot",
    "RightUpperLeg": "data_RightUpperLeg",
    "RightLowerLeg": "data_RightLowerLeg",
    "RightFoot": "data_RightFoot",
    "LeftUpperArm": "data_LeftUpperArm",
    "LeftForeArm": "data_LeftForeArm",
    "RightUpperArm": "data_RightUpperArm",
    "RightForeArm": "data_RightForeArm",
}
FOOT_FRAMES = {"left": "l_foot", "right": "r_foot"}
FOOT_BOX = {"size": (0.16, 0.072), "centre": (0.03, 0.005, 0.014)}  # metres, foot frame (x forward, z down)
BASE_FRAME = "root_link"  # ADHERENT's base: +x backwards, +z up
# The data_* frames of the ADHERENT URDF: (parent link, rpy in rad, as written there), for adding them to other iCub models.
DATA_FRAMES: dict[str, tuple[str, str]] = {
    "data_Pelvis": ("root_link", "0 0 3.14"),
    "data_T8": ("chest", "-1.57 -1.57 0"),
    "data_Head": ("head", "-1.57 -1.57 0"),
    "data_RightUpperLeg": ("r_upper_leg", "0 0 0"),
    "data_LeftUpperLeg": ("l_upper_leg", "0 0 0"),
    "data_RightLowerLeg": ("r_lower_leg", "0 0 0"),
    "data_LeftLowerLeg": ("l_lower_leg", "0 0 0"),
    "data_RightFoot": ("r_foot", "-3.14 0 0"),
    "data_LeftFoot": ("l_foot", "-3.14 0 0"),
    "data_RightUpperArm": ("r_upper_arm", "-1.57 0 0"),
    "data_LeftUpperArm": ("l_upper_arm", "1.57 0 0"),
    "data_RightForeArm": ("r_forearm", "-1.57 -1.57 0"),
    "data_LeftForeArm": ("l_forearm", "-1.57 -1.57 0"),
}


def adherent_urdf() -> Path:
    """``../shared/data/icub/adherent/iCubGazeboSimpleCollisionsV2_5_xsens.urdf``, the model ADHERENT retargets to;
    without the shared data, ``icub-models``' iCubGazeboV2_5 (same kinematics) with the same data_* frames added."""
    shared = shared_data_dir()
    path = None if shared is None else shared / "icub" / "adherent" / "iCubGazeboSimpleCollisionsV2_5_xsens.urdf"
    if path is not None and path.exists():
        return path
    log.warning("no ../shared/data/icub: using icub-models' iCubGazeboV2_5 with ADHERENT's data_* frames added")
    return with_data_frames(
        mesh_model()[0], Path(tempfile.gettempdir()) / "motionhub-icub" / "iCubGazeboV2_5_xsens.urdf"
    )


def with_data_frames(urdf: Path, out: Path) -> Path:
    """Write ``urdf`` with ADHERENT's ``data_*`` frames (fixed joints, zero translation) added, to ``out``."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(urdf)
    robot = tree.getroot()
    for name, (parent, rpy) in DATA_FRAMES.items():
        ET.SubElement(robot, "link", name=name)
        joint = ET.SubElement(robot, "joint", name=f"j{name}", type="fixed")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=name)
        ET.SubElement(joint, "origin", xyz="0 0 0", rpy=rpy)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        tree.write(tmp, encoding="unicode")
    return out


def mesh_model() -> tuple[Path, Path]:
    """(URDF, ROS package path) of ``icub-models``' iCubGazeboV2_5, whose meshes resolve as ``package://iCub/...``."""
    import icub_models

    urdf = Path(icub_models.get_model_file("iCubGazeboV2_5"))
    return urdf, urdf.parents[2].parent  # .../share/iCub/robots/iCubGazeboV2_5/model.urdf -> .../share


def foot_vertices() -> np.ndarray:
    """(4, 3) corners of a foot rectangle in its foot frame."""
    (lx, ly), (cx, cy, cz) = FOOT_BOX["size"], FOOT_BOX["centre"]
    return np.array([[cx + sx * lx / 2, cy + sy * ly / 2, cz] for sx in (1, -1) for sy in (1, -1)])


class ICub:
    """A fixed-base pinocchio model of an iCub URDF with ADHERENT's joint order and frames."""

    def __init__(self, urdf: str | Path) -> None:
        import pinocchio as pin

        self.urdf = Path(urdf)
        try:
            self.model = pin.buildModelFromUrdf(str(self.urdf))
        except (ValueError, RuntimeError, OSError) as exc:
            raise SourceFormatError(
                f"not a readable URDF ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})", path=self.urdf
            ) from None
        missing = [j for j in ADHERENT_JOINTS if not self.model.existJointName(j)]
        missing += [
            f for f in (*XSENS_FRAMES.values(), *FOOT_FRAMES.values(), BASE_FRAME) if not self.model.existFrame(f)
        ]
        if missing:
            raise SourceFormatError(
                f"the URDF lacks the joints or frames {missing} that the ADHERENT retargeting needs", path=self.urdf
            )
        self.data = self.model.createData()
        # q index of each ADHERENT joint (all 32 are revolute, one coordinate each)
        self.q_index = np.array([self.model.joints[self.model.getJointId(j)].idx_q for j in ADHERENT_JOINTS])
        self.lower = self.model.lowerPositionLimit[self.q_index].copy()
        self.upper = self.model.upperPositionLimit[self.q_index].copy()
        self.frame_ids = {seg: self.model.getFrameId(f) for seg, f in XSENS_FRAMES.items()}
        self.foot_ids = {side: self.model.getFrameId(f) for side, f in FOOT_FRAMES.items()}
        self.base_id = self.model.getFrameId(BASE_FRAME)

    def to_q(self, joints: np.ndarray) -> np.ndarray:
        """ADHERENT-ordered joint angles -> pinocchio configuration."""
        q = np.zeros(self.model.nq)
        q[self.q_index] = joints
        return q

    def placements(self, joints: np.ndarray, frames: list[int]) -> list:
        """Placements (pinocchio SE3, in the URDF root frame) of ``frames`` at ``joints``."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, self.to_q(joints))
        return [self.data.oMf[f] for f in frames]

    def urdf_root_in_world(self, base_position, base_quaternion) -> tuple[np.ndarray, np.ndarray]:
        """(rotations (T, 3, 3), origins (T, 3)) of the URDF root frame in the world, from root_link poses (positions
        (T, 3), quaternions x y z w (T, 4)): what turns this model's FK into world coordinates."""
        from hub.rotations import quat_to_matrix

        root = self.placements(np.zeros(32), [self.base_id])[0]
        rot = quat_to_matrix(np.asarray(base_quaternion, dtype=np.float64)) @ root.rotation.T
        return rot, np.asarray(base_position, dtype=np.float64) - rot @ root.translation

    def foot_vertices(self, joints: np.ndarray) -> np.ndarray:
        """(8, 3) foot-rectangle corners (left 4, right 4) in the URDF root frame at ``joints``."""
        corners = foot_vertices()
        out = []
        for m in self.placements(joints, [self.foot_ids["left"], self.foot_ids["right"]]):
            out.append(corners @ m.rotation.T + m.translation)
        return np.concatenate(out)
