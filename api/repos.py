"""An index of the repositories in the hub store, as the Hugging Face read API presents them.

Each repository gets a commit sha (``hub.store.revision_of``: the revision that evaluation
reports and GMM configs record, so it changes exactly when the content does), its file list
with sizes and sha256 ETags, and its tags (``v3.0`` for LeRobot datasets). Only files inside the repository folder are indexed: symlinks that leave
it, hidden bookkeeping (``.cache``) and anything else are not served, so a request can only ever
name an indexed file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from hub.constants import CODEBASE_VERSION
from hub.store import HubStore, repo_files, revision_of

__all__ = ["RepoFile", "Repo", "RepoIndex"]

KINDS = ("datasets", "models")


@dataclass(frozen=True)
class RepoFile:
    path: str  # relative, '/'-separated
    absolute: Path
    size: int
    sha256: str


@dataclass(frozen=True)
class Repo:
    kind: str  # "datasets" | "models"
    repo_id: str
    root: Path
    sha: str
    files: dict[str, RepoFile]
    tags: tuple[str, ...]
    last_modified: str

    def resolves(self, revision: str) -> bool:
        """main, refs/heads/main, the sha, or a tag (refs/tags/...) name this repository's only revision."""
        revision = revision.removeprefix("refs/heads/").removeprefix("refs/tags/")
        return revision in ("main", self.sha, *self.tags)

    def card(self) -> str:
        readme = self.files.get("README.md")
        return readme.absolute.read_text() if readme else ""


def _index_repo(kind: str, repo_id: str, root: Path) -> Repo:
    raw = repo_files(root)
    files = {rel: RepoFile(rel, path, size, sha) for rel, (path, size, sha) in raw.items()}
    tags: tuple[str, ...] = ()
    if kind == "datasets" and "meta/info.json" in files:
        version = json.loads(files["meta/info.json"].absolute.read_text()).get("codebase_version", CODEBASE_VERSION)
        tags = (version,)
    mtime = max((f.absolute.stat().st_mtime for f in files.values()), default=0.0)
    modified = datetime.fromtimestamp(mtime, UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"  # the Hub's format
    return Repo(kind, repo_id, root, revision_of(raw), files, tags, modified)


class RepoIndex:
    """All dataset and model repositories of a store, indexed once (``refresh`` re-reads the store)."""

    def __init__(self, store: HubStore) -> None:
        self.store = store
        self.repos: dict[tuple[str, str], Repo] = {}

    def refresh(self) -> RepoIndex:
        repos = {}
        for repo_id in self.store.list_datasets():
            repos[("datasets", repo_id)] = _index_repo("datasets", repo_id, self.store.dataset_dir(repo_id))
        for repo_id in self.store.list_models():
            repos[("models", repo_id)] = _index_repo("models", repo_id, self.store.model_dir(repo_id))
        self.repos = repos
        return self

    def get(self, kind: str, repo_id: str) -> Repo | None:
        return self.repos.get((kind, repo_id))

    def of_kind(self, kind: str) -> list[Repo]:
        return [r for (k, _), r in sorted(self.repos.items()) if k == kind]
