"""Where things are: the shared source data beside the checkout."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["shared_data_dir"]

REPO_ROOT = Path(__file__).resolve().parent.parent


def shared_data_dir() -> Path | None:
    """``$MOTIONHUB_SHARED_DATA``, else ``../shared/data`` beside the checkout, if it exists."""
    env = os.environ.get("MOTIONHUB_SHARED_DATA")
    path = Path(env) if env else REPO_ROOT.parent / "shared" / "data"
    return path if path.is_dir() else None
