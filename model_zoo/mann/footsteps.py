"""Footsteps of a generated walk: ADHERENT's support-vertex rule (``../shared/notes/adherent-notes.md`` section 8).

Every step the lowest of the 8 foot-box vertices is the support vertex and its foot the support foot. When the
support moves to the other foot, a footstep of that foot starts (its pose: the foot frame's); the other foot's last
footstep is then pending, and ends when the two foot frames' heights differ by more than ``LIFT_M`` (that foot has
lifted). At the end the last footstep of each foot lasts to the final time, a footstep still pending ends at the
other foot's next activation plus a nominal double support of ``DOUBLE_SUPPORT_S``, and consecutive footsteps of one
foot closer than ``MERGE_M`` are merged (the first lasts to the second's end: no stepping on the spot).

Choice (the notes do not say how a walk starts): at the first step both feet stand, each with a footstep from
t = 0; the foot that is not the support is pending.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

__all__ = ["LIFT_M", "DOUBLE_SUPPORT_S", "MERGE_M", "Footstep", "FootstepExtractor", "FEET"]

LIFT_M = 0.005
DOUBLE_SUPPORT_S = 0.04
MERGE_M = 0.04
FEET = ("left", "right")


@dataclass(frozen=True)
class Footstep:
    """One foot on the ground from ``activation`` to ``deactivation`` (s; None while it lasts), at the foot frame's
    world ``position`` (3) and ``rotation`` (3 x 3); ``yaw`` (rad) is its heading on the ground."""

    foot: str
    activation: float
    deactivation: float | None
    position: np.ndarray
    rotation: np.ndarray

    @property
    def yaw(self) -> float:
        return float(np.arctan2(self.rotation[1, 0], self.rotation[0, 0]))

    def document(self) -> dict:
        return {
            "foot": self.foot,
            "activation": round(self.activation, 4),
            "deactivation": None if self.deactivation is None else round(self.deactivation, 4),
            "position": self.position.round(5).tolist(),
            "position_2d": self.position[:2].round(5).tolist(),
            "yaw": round(self.yaw, 5),
            "rotation": self.rotation.round(6).tolist(),
        }


class FootstepExtractor:
    """The rule of the module docstring, one step at a time: ``update(t, support_vertex, feet)`` with the support
    vertex index (0-3 left, 4-7 right) and the two foot frames' (position (3), rotation (3, 3)); ``finish(t)`` the
    footsteps as saved."""

    def __init__(self) -> None:
        self.footsteps: list[Footstep] = []
        self.pending: int | None = None  # the index of the footstep waiting for its foot to lift
        self.support: int | None = None  # 0 left, 1 right

    def update(self, t: float, support_vertex: int, feet: list[tuple[np.ndarray, np.ndarray]]) -> list[Footstep]:
        """The footsteps this step starts."""
        foot = int(support_vertex) // 4
        new = []
        if self.support is None:  # both feet stand at the start; the other one is pending
            for side in (1 - foot, foot):
                new.append(Footstep(FEET[side], t, None, *(np.array(v, dtype=np.float64) for v in feet[side])))
            self.pending = 0
        elif foot != self.support:
            self.pending = self._last(1 - foot)
            new.append(Footstep(FEET[foot], t, None, *(np.array(v, dtype=np.float64) for v in feet[foot])))
        self.footsteps += new
        self.support = foot
        if self.pending is not None and abs(feet[0][0][2] - feet[1][0][2]) > LIFT_M:
            self.footsteps[self.pending] = replace(self.footsteps[self.pending], deactivation=t)
            self.pending = None
        return new

    def _last(self, side: int) -> int | None:
        return next((i for i in range(len(self.footsteps) - 1, -1, -1) if self.footsteps[i].foot == FEET[side]), None)

    def finish(self, t_end: float) -> list[Footstep]:
        """The footsteps as saved at ``t_end`` (module docstring); the extractor itself is left as it was."""
        steps = list(self.footsteps)
        for side in (0, 1):
            last = self._last(side)
            if last is not None:
                steps[last] = replace(steps[last], deactivation=t_end)
        for i, s in enumerate(steps):
            if s.deactivation is None:
                nxt = next((o.activation for o in steps[i + 1 :] if o.foot != s.foot), None)
                steps[i] = replace(s, deactivation=t_end if nxt is None else min(t_end, nxt + DOUBLE_SUPPORT_S))
        return merge_close(steps)


def merge_close(steps: list[Footstep]) -> list[Footstep]:
    """Consecutive footsteps of one foot closer than MERGE_M (on the ground) become the first, lasting to the last's end."""
    out: list[Footstep] = []
    last_of: dict[str, int] = {}
    for s in steps:
        k = last_of.get(s.foot)
        if k is not None and np.linalg.norm(out[k].position[:2] - s.position[:2]) < MERGE_M:
            out[k] = replace(out[k], deactivation=s.deactivation)
            continue
        last_of[s.foot] = len(out)
        out.append(s)
    return out
