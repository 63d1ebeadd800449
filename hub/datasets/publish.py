"""Publishing datasets with ``huggingface_hub`` as it is (``HF_ENDPOINT`` and ``HF_TOKEN`` honoured).

``push`` creates the dataset repo, uploads the folder and tags it ``v3.0`` (what
``LeRobotDataset`` looks for). A dataset built from sources that must not be published
(Human3.6M, the AMASS-derived DeepMimic clips) is refused unless ``allow_unpublishable`` is
given, and then a warning names them. ``pull`` downloads a dataset repo into the hub store,
atomically.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from pathlib import Path

import httpx

from hub.constants import CODEBASE_VERSION, MOTIONHUB_META_FILE
from hub.errors import MotionhubError, PublishRefusedError
from hub.store import HubStore, validate_repo_id

__all__ = ["push_dataset", "pull_dataset", "unpublishable_sources"]

log = logging.getLogger("motionhub.datasets")


def unpublishable_sources(root: Path) -> list[str]:
    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    return [f"{s['name']} ({s['licence']})" for s in meta.get("sources", {}).values() if not s.get("publishable", True)]


def push_dataset(root: Path, repo_id: str, *, allow_unpublishable: bool = False, private: bool = False) -> str:
    """Upload the dataset folder ``root`` to ``repo_id``; returns the commit URL."""
    from huggingface_hub import HfApi

    validate_repo_id(repo_id)
    blocked = unpublishable_sources(root)
    if blocked and not allow_unpublishable:
        raise PublishRefusedError(
            f"{root.name} contains data that must not be published: {'; '.join(blocked)}. Rebuild without those clips "
            "(motionhub datasets build ... --clips ...), or pass --allow-unpublishable if you have the right to publish it."
        )
    for name in blocked:
        log.warning("publishing data whose licence forbids redistribution: %s", name)
    api = HfApi(endpoint=os.environ.get("HF_ENDPOINT"), token=os.environ.get("HF_TOKEN"))
    try:
        api.create_repo(repo_id, repo_type="dataset", exist_ok=True, private=private)
        commit = api.upload_folder(
            folder_path=root, repo_id=repo_id, repo_type="dataset", commit_message=f"motionhub: upload {root.name}"
        )
        api.create_tag(repo_id, tag=CODEBASE_VERSION, repo_type="dataset", exist_ok=True)
    except (OSError, httpx.HTTPError) as exc:  # huggingface_hub's HTTP errors, and httpx's connection errors
        raise MotionhubError(f"push to {api.endpoint} failed: {exc}. Check HF_ENDPOINT and HF_TOKEN.") from exc
    return str(getattr(commit, "commit_url", commit))


def pull_dataset(repo_id: str, store: HubStore, *, revision: str | None = None) -> Path:
    """Download dataset ``repo_id`` into the store (replacing an earlier copy); returns its folder."""
    from huggingface_hub import snapshot_download

    final = store.dataset_dir(repo_id)
    try:
        with store.staging(final) as tmp:
            snapshot_download(repo_id, repo_type="dataset", revision=revision, local_dir=tmp)
            for leftover in tmp.glob(".cache"):  # huggingface_hub's download bookkeeping
                shutil.rmtree(leftover)
    except (OSError, httpx.HTTPError) as exc:
        raise MotionhubError(f"pull of {repo_id} failed: {exc}. Check the repo id, HF_ENDPOINT and HF_TOKEN.") from exc
    return final
