"""An iCub motion as a BVH, for Blender and any BVH viewer.

The skeleton is the URDF's joint tree (pinocchio's joints, parents first), rooted at the URDF root frame with its
floating base; BVH rest frames are aligned with the world, so each joint's offset is its rest position relative to
its parent's in the world (all joint angles zero) and its rotation per frame is the rotation of its frame away
from its rest orientation, relative to its parent's. Every leaf joint gets an End Site 3 cm below it so that the
file is valid BVH. Read back, the joint positions are those of pinocchio's forward kinematics (tested).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hub.motion import Motion
from hub.robots.icub import ICub
from hub.rotations import matrix_to_quat
from hub.skeleton import Skeleton

__all__ = ["icub_skeleton", "icub_bvh_motion", "write_icub_bvh"]

END_SITE = np.array([0.0, 0.0, -0.03])


def _world_frames(robot: ICub, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3, 3) rotations and (N, 3) positions of pinocchio's joints 1.. in the URDF root frame at ``joints``."""
    import pinocchio as pin

    pin.forwardKinematics(robot.model, robot.data, robot.to_q(joints))
    frames = robot.data.oMi[1:]
    return np.array([m.rotation for m in frames]), np.array([m.translation for m in frames])


def icub_skeleton(robot: ICub) -> Skeleton:
    """The BVH skeleton of ``robot`` (module docstring): ``root`` then pinocchio's joints, then End Sites."""
    model = robot.model
    _, rest = _world_frames(robot, np.zeros(32))
    names = ["root", *model.names[1:]]
    parents = [-1, *(int(p) for p in model.parents[1:])]  # pinocchio's universe (0) is our root (0)
    positions = np.vstack([np.zeros(3), rest])
    offsets = [np.zeros(3)] + [positions[j] - positions[parents[j]] for j in range(1, len(names))]
    end_sites = [False] * len(names)
    leaves = [j for j in range(1, len(names)) if j not in parents]
    for j in leaves:
        names.append(f"{names[j]}_end")
        parents.append(j)
        offsets.append(END_SITE)
        end_sites.append(True)
    return Skeleton(tuple(names), tuple(parents), np.array(offsets), tuple(end_sites))


def icub_bvh_motion(
    robot: ICub, joints: np.ndarray, base_position: np.ndarray, base_quaternion: np.ndarray, fps: float
) -> Motion:
    """A motion on ``icub_skeleton`` from ADHERENT-ordered joints (T, 32) and root_link poses (world, x y z w)."""
    skeleton = icub_skeleton(robot)
    urdf_root, origin = robot.urdf_root_in_world(base_position, base_quaternion)
    rest, _ = _world_frames(robot, np.zeros(32))
    n, count = len(joints), len(skeleton.names)
    rotations = np.zeros((n, count, 4))
    rotations[..., 3] = 1.0
    articulated = len(rest) + 1
    for t in range(n):
        frames, _ = _world_frames(robot, joints[t])
        world = np.concatenate([urdf_root[t][None], urdf_root[t] @ frames @ np.swapaxes(rest, 1, 2)])
        parents = np.array(skeleton.parents[1:articulated])
        local = np.swapaxes(world[parents], 1, 2) @ world[1:]
        rotations[t, 0] = matrix_to_quat(world[0])
        rotations[t, 1:articulated] = matrix_to_quat(local)
    return Motion(skeleton, fps, origin, rotations, meta={"source_format": "icub"})


def write_icub_bvh(robot: ICub, joints, base_position, base_quaternion, fps: float, path: Path) -> Path:
    from hub.formats import write_bvh

    write_bvh(icub_bvh_motion(robot, joints, base_position, base_quaternion, fps), path)
    return Path(path)
