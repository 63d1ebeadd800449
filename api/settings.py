"""Service settings, validated once at start-up."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hub.errors import ConfigError

__all__ = ["Settings"]


@dataclass(frozen=True)
class Settings:
    """
    Attributes:
        home: the hub store served (``MOTIONHUB_HOME`` when None).
        max_body_bytes: request bodies above this get 413 (default 32 MiB: a BVH of 10 minutes).
        max_score_frames: longest motion the scoring endpoint accepts.
        max_reports: scoring reports kept for ``GET /v1/reports/{id}``, in the store's ``reports/`` folder where every
            worker finds them (least recently requested dropped first).
        max_report_bytes: disk the kept reports may take (their motions and rendered recordings), default 1 GiB.
    """

    home: Path | None = None
    max_body_bytes: int = 32 * 1024 * 1024
    max_score_frames: int = 100_000
    max_reports: int = 64
    max_report_bytes: int = 1 << 30

    def __post_init__(self) -> None:
        if min(self.max_body_bytes, self.max_score_frames, self.max_reports, self.max_report_bytes) <= 0:
            raise ConfigError("max_body_bytes, max_score_frames, max_reports and max_report_bytes must be positive")
