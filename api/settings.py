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
        max_reports: scoring reports kept in memory for ``GET /v1/reports/{id}`` (oldest dropped).
    """

    home: Path | None = None
    max_body_bytes: int = 32 * 1024 * 1024
    max_score_frames: int = 100_000
    max_reports: int = 64

    def __post_init__(self) -> None:
        if self.max_body_bytes <= 0 or self.max_score_frames <= 0 or self.max_reports <= 0:
            raise ConfigError("max_body_bytes, max_score_frames and max_reports must be positive")
