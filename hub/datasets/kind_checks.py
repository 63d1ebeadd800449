"""What validation reports, the checks every kind shares, and what a kind's own checks read.

``hub.datasets.validate`` runs the generic checks, then the kind's ``check`` hook (``DatasetKind.check``) with the
``BuiltDataset`` it read; the kinds' modules build on ``check_kinematics``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hub.kinematics import pose_fk
from hub.skeleton import Skeleton

__all__ = ["ValidationReport", "BuiltDataset", "check_kinematics", "FK_TOLERANCE_M"]

FK_TOLERANCE_M = 1e-4


@dataclass
class ValidationReport:
    """The checks run on one dataset folder, each (name, passed, detail)."""

    path: Path
    checks: list[tuple[str, bool, str]] = field(default_factory=list)

    def add(self, name: str, ok: bool, detail: str = "") -> bool:
        self.checks.append((name, bool(ok), detail))
        return bool(ok)

    @property
    def ok(self) -> bool:
        return all(ok for _, ok, _ in self.checks)

    def text(self) -> str:
        lines = [f"validate {self.path}"]
        lines += [
            f"  {'PASS' if ok else 'FAIL'}  {name}" + (f": {detail}" if detail else "")
            for name, ok, detail in self.checks
        ]
        lines.append(
            "OK" if self.ok else f"FAILED ({sum(not ok for _, ok, _ in self.checks)} of {len(self.checks)} checks)"
        )
        return "\n".join(lines)


@dataclass(frozen=True)
class BuiltDataset:
    """A dataset folder as validation read it: ``meta/info.json``, ``meta/motionhub.json``, the skeleton, all frames."""

    root: Path
    info: dict
    meta: dict
    skeleton: Skeleton
    frames: dict[str, np.ndarray]

    @property
    def features(self) -> dict:
        return self.info.get("features", {})

    def names(self, feature: str) -> list[str] | None:
        return self.features.get(feature, {}).get("names")


def check_kinematics(
    report: ValidationReport, skeleton: Skeleton, poses: np.ndarray, positions: np.ndarray, what: str
) -> None:
    """Stored positions (N, J*3) against FK of stored pose vectors (N, D), and bone lengths equal to the skeleton's."""
    stored = positions.reshape(len(positions), skeleton.num_joints, 3).astype(np.float64)
    fk = pose_fk(skeleton, poses)[0]
    err = float(np.abs(fk - stored).max()) if len(stored) else 0.0
    report.add(
        f"{what}: FK of the stored rotations reproduces the stored joint positions",
        err < FK_TOLERANCE_M,
        f"max error {err:.2e} m (tolerance {FK_TOLERANCE_M:g})",
    )
    bones = np.linalg.norm(stored[:, 1:] - stored[:, list(skeleton.parents[1:])], axis=-1)
    drift = float(np.abs(bones - skeleton.bone_lengths()[1:]).max()) if len(stored) else 0.0
    report.add(
        f"{what}: bone lengths constant and equal to meta/skeleton.json",
        drift < FK_TOLERANCE_M,
        f"max deviation {drift:.2e} m",
    )
