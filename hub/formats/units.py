"""Length-unit detection for files that do not state their unit (BVH)."""

from __future__ import annotations

import numpy as np

from hub.io import UNITS

__all__ = ["detect_units", "CMU_JOINT_NAMES"]

# Joint names of the CMU BVH conversions (cgspeed, bvh11): their unit is CMU's 1/0.45 inch.
CMU_JOINT_NAMES = {"LHipJoint", "RHipJoint", "lowerback", "lhipjoint", "rhipjoint"}

# A real creature's size (largest distance between two of its joints) in metres.
_PLAUSIBLE_EXTENT_M = (0.3, 3.0)


def extent(points: np.ndarray) -> float:
    """Largest distance between two of the points (J, 3), in file units: the size of the figure."""
    return float(np.linalg.norm(points[:, None] - points[None], axis=-1).max())


def detect_units(points: np.ndarray, names: tuple[str, ...]) -> tuple[str, str]:
    """(unit, reason): the unit that makes the figure a plausible size.

    ``points`` are the joint positions of the first frame in file units, the root left out:
    unlike the rest pose, a posed figure does not carry trajectory offsets (Bandai Namco's Hips
    OFFSET is -452 cm in some clips, and its joint_Root stays at the origin while Hips moves). Rule: CMU joint names with an extent plausible in CMU units -> "cmu"; otherwise
    the first of m, cm, mm whose scaled extent lies in 0.3..3 m. Inches are never guessed (pass
    the unit explicitly).
    """
    size = extent(points[1:] if len(points) > 2 else points)  # not the root: Bandai's joint_Root stays at the origin
    lo, hi = _PLAUSIBLE_EXTENT_M
    if CMU_JOINT_NAMES & set(names) and lo <= size * UNITS["cmu"] <= hi:
        return "cmu", f"CMU joint names and a figure {size:.1f} units across ({size * UNITS['cmu']:.2f} m in CMU units)"
    for unit in ("m", "cm", "mm"):
        if lo <= size * UNITS[unit] <= hi:
            return unit, f"first frame {size:.3g} {unit} across = {size * UNITS[unit]:.2f} m"
    return "m", f"a figure {size:.3g} units across fits no unit; assuming metres"
