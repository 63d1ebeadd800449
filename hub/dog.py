"""The named parts of the MANN dog skeleton (``hub.demo.dog_skeleton``, the dog mocap's BVH): one place for every layer.

Left and right are the dog's own (SOURCES.md); the front legs are the BVH's arms.
"""

from __future__ import annotations

from typing import Final

__all__ = ["PAW_TIPS", "FRONT_PAW_TIPS", "FRONT_LEGS", "REAR_LEGS"]

# front left, front right, rear left, rear right: the End Sites below the paws
PAW_TIPS: Final = ("LeftHand_end", "RightHand_end", "LeftFoot_end", "RightFoot_end")
FRONT_PAW_TIPS: Final = PAW_TIPS[:2]
# each front leg from the shoulder to its paw tip
FRONT_LEGS: Final = {
    "left": ("LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftHand_end"),
    "right": ("RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightHand_end"),
}
# each rear leg from the hip (its parent is Hips) to its paw tip: hip, knee, hock, paw tip
REAR_LEGS: Final = {
    "left": ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftFoot_end"),
    "right": ("RightUpLeg", "RightLeg", "RightFoot", "RightFoot_end"),
}
