"""Keys, file names and repo ids shared across motionhub (DESIGN.md)."""

from __future__ import annotations

from typing import Final

ORG: Final = "motionhub"
DATASET_REPO_IDS: Final = {
    "dog-mocap": f"{ORG}/dog-mocap",
    "human-vr-tracks": f"{ORG}/human-vr-tracks",
    "icub-retargets": f"{ORG}/icub-retargets",
    "video-lifted-animal": f"{ORG}/video-lifted-animal",
}
SKELETON_FILE: Final = "meta/skeleton.json"
MOTIONHUB_META_FILE: Final = "meta/motionhub.json"
CARD_FILE: Final = "README.md"
CODEBASE_VERSION: Final = "v3.0"
ENV_HOME: Final = "MOTIONHUB_HOME"
DEFAULT_HOME: Final = "~/.cache/motionhub"
