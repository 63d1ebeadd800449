"""Service settings, validated once at start-up (``motionhub serve`` sets them; README "Limits" lists them)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from hub.errors import ConfigError
from hub.input_checks import Limits

__all__ = ["Settings"]


@dataclass(frozen=True)
class Settings:
    """
    Attributes:
        home: the hub store served (``MOTIONHUB_HOME`` when None).
        max_body_bytes: request bodies above this get 413 before they are read (default 32 MiB: a BVH of 10 minutes).
        limits: frames in and out and numbers per request (``hub.input_checks.Limits``; 413 above them).
        work_threads: CPU-heavy steps (decoding and scoring, mapping, report rendering) run at once, in work threads
            of this worker process; 1, because a second thread contends with the event loop for the interpreter lock
            (the crowd run of benchmarks/README.md: live updates p99 28-34 ms with 2, 16-19 ms with 1); more CPU
            comes from more worker processes.
        work_queue: requests that may wait for a worker thread; more get 503 with ``Retry-After``.
        max_reports: scoring reports kept for ``GET /v1/reports/{id}``, in the store's ``reports/`` folder where every
            worker finds them (least recently requested dropped first).
        max_report_bytes: disk the kept reports may take (their motions and rendered recordings), default 1 GiB.
        request_timeout_s: a request's headers and body must have arrived this long after its first byte (or after
            the connection opened); the connection is closed otherwise.
        keep_alive_s: an idle keep-alive connection is closed after this.
        max_connections: open connections and requests at once, per worker process; more get 503.
        live_rate_hz: frames a live session takes in per second; frames that arrive faster are coalesced (the newest
            is kept, the reply says how many were dropped).
        live_idle_s: a live session that sends nothing for this long is closed (code 1001).
        live_max_frame_bytes: larger WebSocket messages close the session (code 1009).
    """

    home: Path | None = None
    max_body_bytes: int = 32 * 1024 * 1024
    limits: Limits = field(default_factory=Limits)
    work_threads: int = 1
    work_queue: int = 64
    max_reports: int = 64
    max_report_bytes: int = 1 << 30
    request_timeout_s: float = 30.0
    keep_alive_s: float = 5.0
    max_connections: int = 512
    live_rate_hz: float = 200.0
    live_idle_s: float = 60.0
    live_max_frame_bytes: int = 64 * 1024

    def __post_init__(self) -> None:
        numbers = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("home", "limits")}
        numbers |= {f"limits.{k}": v for k, v in asdict(self.limits).items()}
        bad = [k for k, v in numbers.items() if not v > 0]
        if bad:
            raise ConfigError(f"settings {', '.join(bad)} must be positive")

    def describe(self) -> str:
        """The limits as the OpenAPI description lists them (markdown)."""
        lim = self.limits
        return "\n".join(
            [
                "Limits of this service (413 above a size, 422 for a value out of range, 503 with Retry-After when busy):",
                "",
                f"- request body: {self.max_body_bytes} bytes; numbers in a body: {lim.max_values}",
                f"- frames of a motion in: {lim.max_frames}; out, after resampling: {lim.max_frames_out}",
                "- fps: 1 to 1000; positions within 1 km; quaternions finite and not zero",
                f"- CPU-heavy steps at once: {self.work_threads} per worker, {self.work_queue} waiting",
                f"- a request's headers and body must arrive within {self.request_timeout_s:g} s; "
                f"{self.max_connections} connections per worker",
                f"- live sessions: {self.live_rate_hz:g} frames/s taken in (newer ones coalesced), closed after "
                f"{self.live_idle_s:g} s of silence, frames up to {self.live_max_frame_bytes} bytes",
            ]
        )

    def to_json(self) -> str:
        """The settings as JSON, for the worker processes of ``serve --workers N`` (``from_json``)."""
        return json.dumps({**asdict(self), "home": None if self.home is None else str(self.home)})

    @classmethod
    def from_json(cls, text: str) -> Settings:
        values = json.loads(text)
        return cls(**{**values, "limits": Limits(**values["limits"])})
