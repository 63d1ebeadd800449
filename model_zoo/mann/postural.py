"""What a whole-body controller takes from a generated walk: the postural at 100 Hz, the CoM, and a ZMP check.

- **Postural** (ADHERENT section III-C5): the joints, the base pose, the orientations of ``LINKS`` and the centre of
  mass (pinocchio ``centerOfMass`` of the iCub model at the generated joints, placed by the base pose), from the
  50 Hz generator interpolated to ``CONTROLLER_HZ`` for a controller (joints, positions and CoM linearly, rotations
  by slerp).
- **Feasibility, beyond the paper**: the zero-moment point of the linear inverted pendulum on that CoM,
  zmp = c_xy - (c_z / g) c''_xy (c'' by central differences over the generator's 50 Hz samples), against the support polygon of the
  footsteps active at each instant (the convex hull of their foot boxes on the ground): the fraction of time it is
  inside, the worst excursion (cm) outside and its 95th percentile over time. A ZMP outside the polygon means the reference cannot be tracked with
  the feet flat, whatever the controller.
- **The controller-side figure** (``smooth_s``): the same check on the CoM a DCM planner would take, the postural's
  CoM through a zero-phase Gaussian low-pass of ``CONTROLLER_COM_SIGMA_S`` (0.08 s: -3 dB at 1.7 Hz, the lateral
  sway of walking at 0.8-1 Hz keeps 88-92 % of its amplitude); on the LIP the ZMP the DCM dynamics imply,
  xi - xi' / omega, is the same c - c'' / omega^2. The raw figure judges the reference as generated, where the leg
  odometry's millimetre re-anchoring of the base when the support vertex changes becomes metres of c''.
- **DCM plan inputs**: the footsteps (foot, 2-D position, yaw, activation and deactivation times) and the CoM with its
  divergent component of motion xi = c + c' / omega, omega = sqrt(g / c_z mean), as a DCM planner reads them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hub.robots.icub import ICub, foot_vertices
from hub.rotations import matrix_to_quat
from hub.transforms import slerp

__all__ = [
    "CONTROLLER_HZ",
    "CONTROLLER_COM_SIGMA_S",
    "LINKS",
    "GRAVITY",
    "Postural",
    "postural",
    "support_polygon",
    "zmp_check",
]

CONTROLLER_HZ = 100
GENERATOR_HZ = 50
GRAVITY = 9.81
CONTROLLER_COM_SIGMA_S = 0.08
LINKS = ("root_link", "chest", "head", "l_foot", "r_foot")


@dataclass(frozen=True)
class Postural:
    """A walk at ``fps``: joints (T, 32), root_link positions (T, 3) and quaternions (T, 4, xyzw), link quaternions
    {link: (T, 4)}, CoM (T, 3), all in the world."""

    fps: int
    joints: np.ndarray
    base_position: np.ndarray
    base_quaternion: np.ndarray
    links: dict
    com: np.ndarray


def postural(robot: ICub, joints: np.ndarray, base_position: np.ndarray, base_quaternion: np.ndarray, fps: int):
    """The postural of a walk given at ``fps`` (root_link poses), interpolated to CONTROLLER_HZ."""
    import pinocchio as pin

    ids = [robot.model.getFrameId(name) for name in LINKS]
    world, origin = robot.urdf_root_in_world(base_position, base_quaternion)
    n = len(joints)
    links = np.empty((len(LINKS), n, 4))
    com = np.empty((n, 3))
    for t, q in enumerate(joints):
        configuration = robot.to_q(q)
        com[t] = world[t] @ pin.centerOfMass(robot.model, robot.data, configuration) + origin[t]
        pin.updateFramePlacements(robot.model, robot.data)  # centerOfMass ran the forward kinematics
        for k, f in enumerate(ids):
            links[k, t] = matrix_to_quat(world[t] @ robot.data.oMf[f].rotation)
    return _upsample(
        Postural(
            fps,
            np.asarray(joints, dtype=np.float64),
            np.asarray(base_position, dtype=np.float64),
            np.asarray(base_quaternion, dtype=np.float64),
            dict(zip(LINKS, links)),
            com,
        ),
        CONTROLLER_HZ,
    )


def _upsample(p: Postural, rate: int) -> Postural:
    n = len(p.joints)
    times = np.arange(int(round((n - 1) * rate / p.fps)) + 1) / rate
    source = times * p.fps
    i0 = np.minimum(np.floor(source).astype(int), n - 1)
    i1 = np.minimum(i0 + 1, n - 1)
    w = (source - i0)[:, None]
    lerp = lambda a: (1 - w) * a[i0] + w * a[i1]  # noqa: E731
    rot = lambda q: slerp(q[i0], q[i1], w)  # noqa: E731
    return Postural(
        rate,
        lerp(p.joints),
        lerp(p.base_position),
        rot(p.base_quaternion),
        {k: rot(q) for k, q in p.links.items()},
        lerp(p.com),
    )


def _hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (counter-clockwise) of 2-D points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.round(points, 9)))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and np.cross(np.subtract(out[-1], out[-2]), np.subtract(p, out[-2])) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def support_polygon(footsteps: list, t: float) -> np.ndarray:
    """(M, 2) the convex hull of the foot boxes of the footsteps active at ``t`` (activation <= t <= deactivation)."""
    corners = foot_vertices()
    points = [
        (corners @ s.rotation.T + s.position)[:, :2]
        for s in footsteps
        if s.activation <= t + 1e-9 and (s.deactivation is None or t <= s.deactivation + 1e-9)
    ]
    return _hull(np.concatenate(points)) if points else np.zeros((0, 2))


def _outside_distance(point: np.ndarray, polygon: np.ndarray) -> float:
    """0 inside the convex counter-clockwise ``polygon``, else the distance to its boundary (inf without one)."""
    if len(polygon) < 3:
        return float("inf")
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = point - polygon
    if (np.cross(edges, rel) >= 0).all():
        return 0.0
    s = np.clip(np.einsum("ij,ij->i", rel, edges) / np.einsum("ij,ij->i", edges, edges), 0.0, 1.0)
    return float(np.min(np.linalg.norm(rel - s[:, None] * edges, axis=1)))


def _lip_zmp(c: np.ndarray, fps: int) -> np.ndarray:
    """(T, 2) the LIP ZMP c_xy - (c_z / g) c''_xy of a CoM at ``fps`` (c'' over the generator's samples)."""
    acc = np.zeros_like(c)
    h = max(1, int(round(fps / GENERATOR_HZ)))  # the generator's samples apart: the interpolation has no c''
    acc[h:-h] = (c[2 * h :] - 2 * c[h:-h] + c[: -2 * h]) * (fps / h) ** 2
    return c[:, :2] - c[:, 2:3] / GRAVITY * acc[:, :2]


def _inside_figures(outside: np.ndarray, dt: float) -> dict:
    finite = np.isfinite(outside)
    return {
        "fraction_inside": float(np.mean(outside == 0.0)),
        "worst_excursion_cm": float(100 * outside[finite].max()) if finite.any() else None,
        "p95_excursion_cm": float(100 * np.percentile(outside[finite], 95)) if finite.any() else None,
        "without_support_s": float(np.count_nonzero(~finite) * dt),
    }


def zmp_check(post: Postural, footsteps: list) -> dict:
    """The LIP ZMP of the postural's CoM against the footsteps' support polygon, and under ``controller`` the same
    figures for the low-passed CoM a controller would track (module docstring)."""
    from scipy.ndimage import gaussian_filter1d

    dt = 1.0 / post.fps
    c = post.com
    smooth = gaussian_filter1d(c, CONTROLLER_COM_SIGMA_S * post.fps, axis=0, mode="nearest")
    zmp, tracked = _lip_zmp(c, post.fps), _lip_zmp(smooth, post.fps)
    polygons = [support_polygon(footsteps, t) for t in np.arange(len(c)) * dt]
    outside = np.array([_outside_distance(z, p) for z, p in zip(zmp, polygons)])
    vel = np.gradient(c, dt, axis=0)
    omega = np.sqrt(GRAVITY / c[:, 2].mean())
    return {
        "zmp": zmp,
        "outside_m": outside,
        **_inside_figures(outside, dt),
        "controller": {
            "com_sigma_s": CONTROLLER_COM_SIGMA_S,
            **_inside_figures(np.array([_outside_distance(z, p) for z, p in zip(tracked, polygons)]), dt),
        },
        "controller_zmp": tracked,
        "dcm": c[:, :2] + vel[:, :2] / omega,
        "omega": float(omega),
    }
