"""The generator's per-step arithmetic, compiled (numba, cached on disk): the small-array work of
``generator.WalkGenerator`` done in a few loops instead of some 60 numpy calls of a few elements each, which cost
more than the network (``benchmarks/bench_generate.py``). Each kernel writes into arrays the generator owns.

- ``local_past``: the past 1 s of the trajectory history into the present local frame;
- ``future_knots``: the network's predicted future blended with the joypad's (``joypad.blend``, PFNN's eq. 9);
- ``input_vector``: the network input x, its z-scores and their change from the previous step (the stop rule);
- ``place_feet``: the feet boxes' vertices and frames in the world and the facing from the chest.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from model_zoo.mann.features import PAST, WINDOW

__all__ = ["local_past", "future_knots", "input_vector", "place_feet"]

# the window's layout as literals: numba freezes globals into its on-disk cache, which it renews when this file
# changes, not when features.py does; the assertion ties them to features.py in every process
_HISTORY, _EVERY, _PAST = 51, 10, 6  # history rows, every 10th of them a past sample: 6 samples
assert (_HISTORY, _EVERY, _PAST) == (1 - WINDOW[0], WINDOW[1] - WINDOW[0], PAST), "kernels.py: the window changed"
_FACINGS = 1  # the facings block of the window


@njit(cache=True)
def local_past(history: np.ndarray, end: int, facing: np.ndarray, window: np.ndarray) -> float:
    """``window[b, :6]`` = block b (positions, facings, velocities) of the history rows end - 51, end - 41, ...,
    end - 1 (row: position, facing, velocity; world), positions relative to the present one, all turned into the
    frame whose x is ``facing`` (``features.to_local``); returns the largest |coordinate| of the past positions."""
    f0, f1 = facing[0], facing[1]
    px, py = history[end - 1, 0], history[end - 1, 1]
    most = 0.0
    for i in range(_PAST):
        row = end - _HISTORY + _EVERY * i
        for b in range(3):
            vx, vy = history[row, 2 * b], history[row, 2 * b + 1]
            if b == 0:
                vx, vy = vx - px, vy - py
            lx, ly = vx * f0 + vy * f1, vy * f0 - vx * f1
            window[b, i, 0], window[b, i, 1] = lx, ly
            if b == 0:
                most = max(most, abs(lx), abs(ly))
    return most


@njit(cache=True)
def future_knots(prediction: np.ndarray, desired: np.ndarray, weights: np.ndarray, window: np.ndarray) -> None:
    """``window[b, 6:]`` = knots 1..6 of block b: (1 - w) x the network's ``prediction`` (3, 6, 2: y's future
    blocks, knots 1..6) + w x the ``desired`` knots (3, 7, 2), ``weights`` (3, 7) the t^tau of each knot; the facings
    made unit again. An empty ``prediction`` (the first step) gives the desired knots."""
    for b in range(3):
        for i in range(1, 7):
            w = weights[b, i] if len(prediction) else 1.0
            for c in range(2):
                network = prediction[b, i - 1, c] if len(prediction) else 0.0
                window[b, _PAST - 1 + i, c] = (1.0 - w) * network + w * desired[b, i, c]
            if b == _FACINGS:
                norm = math.hypot(window[b, _PAST - 1 + i, 0], window[b, _PAST - 1 + i, 1])
                window[b, _PAST - 1 + i, 0] /= norm
                window[b, _PAST - 1 + i, 1] /= norm


@njit(cache=True)
def input_vector(
    window: np.ndarray,
    joints: np.ndarray,
    joint_velocities: np.ndarray,
    x_mean: np.ndarray,
    x_std: np.ndarray,
    previous_xn: np.ndarray,
    x: np.ndarray,
    xn: np.ndarray,
) -> float:
    """Fill x (``features.X_SLICES``: the window's 72 values block by block, the trajectory length through its 12
    positions, the joints, the joint velocities) and its z-scores ``xn``; returns |xn - previous_xn| (``previous_xn``
    empty: infinity)."""
    k = 0
    for b in range(3):
        for i in range(12):
            for c in range(2):
                x[k] = window[b, i, c]
                k += 1
    length = 0.0
    for i in range(11):
        length += math.hypot(window[0, i + 1, 0] - window[0, i, 0], window[0, i + 1, 1] - window[0, i, 1])
    x[k] = length
    k += 1
    for j in range(len(joints)):
        x[k + j] = joints[j]
        x[k + len(joints) + j] = joint_velocities[j]
    change = 0.0
    for i in range(len(x)):
        xn[i] = (x[i] - x_mean[i]) / x_std[i]
        if len(previous_xn):
            change += (xn[i] - previous_xn[i]) ** 2
    return math.sqrt(change) if len(previous_xn) else math.inf


@njit(cache=True)
def place_feet(
    yaw: float,
    root_rotation: np.ndarray,
    root_translation: np.ndarray,
    chest: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    corners: np.ndarray,
    out: np.ndarray,
) -> None:
    """The feet in the world for a yaw-only root_link heading at ``yaw`` (forward -x: root_link turned yaw + pi),
    ``root_rotation``, ``root_translation`` root_link's placement in the URDF root frame and the frames ``chest``,
    ``left``, ``right`` (4 x 4 homogeneous) in the URDF root frame; ``corners`` (4, 3) the foot box in a foot frame.
    Writes ``out`` (21, 3): rows 0-7 the 8 vertices from the URDF root in world axes (left 4, right 4), 8-13 the
    feet's rotations in the world, 14-15 their translations from the root, 16 root_link's offset from the URDF root,
    17 the facing (x, y, 0): the unit bisector of the yaw's heading and the chest's z axis on the ground; 18-20 the
    URDF root's rotation in the world."""
    c, s = math.cos(yaw + math.pi), math.sin(yaw + math.pi)
    rot = out[18:21]
    for j in range(3):  # rot_z(yaw + pi) @ root_rotation.T
        a, b = root_rotation[j, 0], root_rotation[j, 1]
        rot[0, j], rot[1, j], rot[2, j] = c * a - s * b, s * a + c * b, root_rotation[j, 2]
    for k in range(2):
        foot = left if k == 0 else right
        for i in range(3):
            t = 0.0
            for j in range(3):
                t += rot[i, j] * foot[j, 3]
                r = 0.0
                for m in range(3):
                    r += rot[i, m] * foot[m, j]
                out[8 + 3 * k + i, j] = r
            out[14 + k, i] = t
        for v in range(4):
            for i in range(3):
                o = out[14 + k, i]
                for j in range(3):
                    o += out[8 + 3 * k + i, j] * corners[v, j]
                out[4 * k + v, i] = o
    for i in range(3):
        out[16, i] = rot[i, 0] * root_translation[0] + rot[i, 1] * root_translation[1] + rot[i, 2] * root_translation[2]
    cx = rot[0, 0] * chest[0, 2] + rot[0, 1] * chest[1, 2] + rot[0, 2] * chest[2, 2]
    cy = rot[1, 0] * chest[0, 2] + rot[1, 1] * chest[1, 2] + rot[1, 2] * chest[2, 2]
    norm = math.hypot(cx, cy)
    fx, fy = math.cos(yaw) + cx / norm, math.sin(yaw) + cy / norm
    norm = math.hypot(fx, fy)
    out[17, 0], out[17, 1], out[17, 2] = fx / norm, fy / norm, 0.0
