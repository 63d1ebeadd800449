"""An index of the repositories in the hub store, as the Hugging Face read API presents them, kept in step with it.

Each repository gets a commit sha (``hub.store.revision_of``: the revision that evaluation
reports and GMM configs record, so it changes exactly when the content does), its file list
with sizes and sha256 ETags, and its tags (``v3.0`` for LeRobot datasets). Only files inside the repository folder are indexed: symlinks that leave
it, hidden bookkeeping (``.cache``) and anything else are not served, so a request can only ever
name an indexed file.

The store changes while the service runs (a model trained, a card rewritten, a dataset rebuilt): ``current()``
re-reads it at most once per ``max_age_s``, by the files' stat (size, mtime, inode) alone, and hashes only what
changed. The store replaces files by renaming whole new ones into place, never by writing into them, so a file
opened and found with its indexed stat is the indexed content whatever happens to its path afterwards
(``open_indexed``).
"""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from hub.constants import CODEBASE_VERSION
from hub.store import HubStore, file_sha256, repo_paths, revision_of

__all__ = ["RepoFile", "Repo", "RepoIndex"]

KINDS = ("datasets", "models")


@dataclass(frozen=True)
class RepoFile:
    path: str  # relative, '/'-separated
    absolute: Path
    size: int
    sha256: str
    stat: tuple[int, int, int]  # size, mtime_ns, inode: what says the file is the one indexed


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


def _stat_key(st: os.stat_result) -> tuple[int, int, int]:
    return st.st_size, st.st_mtime_ns, st.st_ino


def _repo_stats(root: Path) -> dict[str, tuple[Path, tuple[int, int, int]]]:
    """The files of a repository folder (``hub.store.repo_paths``) by their stat: relative '/' path -> (path, stat key)."""
    return {rel: (path, _stat_key(path.stat())) for rel, path in repo_paths(root).items()}


def _index_repo(kind: str, repo_id: str, root: Path, previous: Repo | None = None) -> Repo:
    """Index a repository folder; the hashes of files whose stat is unchanged since ``previous`` are reused."""
    old = previous.files if previous is not None else {}
    files = {}
    for rel, (path, stat) in _repo_stats(root).items():
        known = old.get(rel)
        sha = known.sha256 if known is not None and known.stat == stat else file_sha256(path)
        files[rel] = RepoFile(rel, path, stat[0], sha, stat)
    tags: tuple[str, ...] = ()
    if kind == "datasets" and "meta/info.json" in files:
        version = json.loads(files["meta/info.json"].absolute.read_text()).get("codebase_version", CODEBASE_VERSION)
        tags = (version,)
    mtime = max((f.stat[1] / 1e9 for f in files.values()), default=0.0)
    modified = datetime.fromtimestamp(mtime, UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"  # the Hub's format
    sha = revision_of({rel: (f.absolute, f.size, f.sha256) for rel, f in files.items()})
    return Repo(kind, repo_id, root, sha, files, tags, modified)


class RepoIndex:
    """All dataset and model repositories of a store (``refresh`` indexes them; ``current`` keeps them in step)."""

    def __init__(self, store: HubStore, max_age_s: float = 1.0) -> None:
        self.store, self.max_age_s = store, max_age_s
        self.repos: dict[tuple[str, str], Repo] = {}
        self._checked = 0.0
        self._lock = threading.Lock()

    def _folders(self) -> dict[tuple[str, str], Path]:
        folders = {("datasets", r): self.store.dataset_dir(r) for r in self.store.list_datasets()}
        folders.update({("models", r): self.store.model_dir(r) for r in self.store.list_models()})
        return folders

    def refresh(self) -> RepoIndex:
        """Re-read the store: new and changed repositories indexed (unchanged files keep their hashes), gone ones dropped."""
        with self._lock:
            repos = {}
            for (kind, repo_id), root in self._folders().items():
                previous = self.repos.get((kind, repo_id))
                unchanged = previous is not None and {r: s for r, (_, s) in _repo_stats(root).items()} == {
                    r: f.stat for r, f in previous.files.items()
                }
                repos[(kind, repo_id)] = previous if unchanged else _index_repo(kind, repo_id, root, previous)
            self.repos, self._checked = repos, time.monotonic()
        return self

    def current(self) -> RepoIndex:
        """The index, re-read first if the last read is older than ``max_age_s``."""
        if time.monotonic() - self._checked > self.max_age_s:
            self.refresh()
        return self

    def get(self, kind: str, repo_id: str) -> Repo | None:
        return self.repos.get((kind, repo_id))

    def of_kind(self, kind: str) -> list[Repo]:
        return [r for (k, _), r in sorted(self.repos.items()) if k == kind]

    def open_indexed(self, kind: str, repo_id: str, path: str) -> tuple[Repo, RepoFile, int] | None:
        """The repository, the file and an open descriptor of exactly the indexed content of ``path``, or None when
        the repository or file is not there. A file replaced since it was indexed re-reads the store first."""
        for attempt in range(3):
            repo = self.get(kind, repo_id)
            f = repo.files.get(path) if repo is not None else None
            if f is None:
                return None
            try:
                fd = os.open(f.absolute, os.O_RDONLY)
            except FileNotFoundError:  # between the two renames that replace a repository
                fd = None
            if fd is not None:
                if _stat_key(os.fstat(fd)) == f.stat:
                    return repo, f, fd
                os.close(fd)
            time.sleep(0.01 * attempt)
            self.refresh()
        return None
