"""Length-unit detection for files that do not state their unit (BVH)."""

from __future__ import annotations

import numpy as np

from hub.io import UNITS

__all__ = ["detect_units", "CMU_JOINT_NAMES"]

# Joint names of the CMU BVH conversions (cgspeed, bvh11): their unit is CMU's 1/0.45 inch.
CMU_JOINT_NAMES = {"LHipJoint", "RHipJoint", "lowerback", "lhipjoint", "rhipjoint"}

# A real creature's rest-pose extent (largest distance between two of its joints) in metres.
_PLAUSIBLE_EXTENT_M = (0.3, 3.0)


def rest_extent(offsets: np.ndarray, parents: tuple[int, ...]) -> float:
    """Largest distance between two joints of the rest pose (all rotations identity), file units."""
    pos = np.zeros_like(offsets)
    for j in range(1, len(parents)):
        pos[j] = pos[parents[j]] + offsets[j]
    return float(np.linalg.norm(pos[:, None] - pos[None], axis=-1).max())


def detect_units(offsets: np.ndarray, parents: tuple[int, ...], names: tuple[str, ...]) -> tuple[str, str]:
    """(unit, reason): the unit that makes the skeleton a plausible size.

    Rule: CMU joint names with an extent that is plausible in CMU units -> "cmu"; otherwise the
    first of m, cm, mm whose scaled extent lies in 0.3..3 m. Inches are never guessed (pass the
    unit explicitly).
    """
    extent = rest_extent(offsets, parents)
    lo, hi = _PLAUSIBLE_EXTENT_M
    if CMU_JOINT_NAMES & set(names) and lo <= extent * UNITS["cmu"] <= hi:
        return "cmu", f"CMU joint names and a rest extent of {extent:.1f} units ({extent * UNITS['cmu']:.2f} m in CMU units)"
    for unit in ("m", "cm", "mm"):
        if lo <= extent * UNITS[unit] <= hi:
            return unit, f"rest extent {extent:.3g} {unit} = {extent * UNITS[unit]:.2f} m"
    return "m", f"rest extent {extent:.3g} fits no unit; assuming metres"
