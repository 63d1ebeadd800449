"""The local hub store: ``MOTIONHUB_HOME`` (default ``~/.cache/motionhub``).

Layout::

    $MOTIONHUB_HOME/
      datasets/<org>/<name>/      a LeRobot v3.0 dataset root (meta/, data/, README.md)
      models/<org>/<name>/        a model repository (config.json, model.safetensors, README.md)
      tmp/                        builds in progress (renamed into place when complete)

A built dataset loads with ``LeRobotDataset(repo_id, root=store.dataset_dir(repo_id))`` and no network.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import re
import shutil
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from hub.constants import DEFAULT_HOME, ENV_HOME
from hub.errors import InvalidRepoIdError, RepoNotFoundError

__all__ = [
    "file_sha256",
    "repo_paths",
    "HubStore",
    "hub_home",
    "validate_repo_id",
    "content_revision",
    "repo_files",
    "revision_of",
]

_REPO_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,95}/[A-Za-z0-9][A-Za-z0-9_.-]{0,95}$")


def validate_repo_id(repo_id: str) -> str:
    """``org/name`` with letters, digits, ``-``, ``_`` and ``.``, no ``..``; raise ``InvalidRepoIdError`` otherwise."""
    if not isinstance(repo_id, str) or not _REPO_ID.match(repo_id) or ".." in repo_id:
        raise InvalidRepoIdError(f"invalid repo id {repo_id!r}: expected 'org/name' (letters, digits, '-', '_', '.')")
    return repo_id


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def repo_paths(root: Path) -> dict[str, Path]:
    """The files of a repository folder: relative '/' path -> path, sorted.

    Hidden entries (``.cache``) and symlinks that leave the folder are not part of a repository.
    """
    real_root = root.resolve()
    paths = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root)
        if (
            any(part.startswith(".") for part in rel.parts)
            or not path.is_file()
            or not path.resolve().is_relative_to(real_root)
        ):
            continue
        paths[rel.as_posix()] = path
    return paths


def repo_files(root: Path) -> dict[str, tuple[Path, int, str]]:
    """The files of a repository folder (``repo_paths``): relative '/' path -> (path, size, sha256)."""
    return {rel: (path, path.stat().st_size, file_sha256(path)) for rel, path in repo_paths(root).items()}


def revision_of(files: dict[str, tuple[Path, int, str]]) -> str:
    """A repository's revision: 40 hex digits of the sha256 over its files' paths and hashes."""
    return hashlib.sha256("".join(f"{p}\0{sha}\n" for p, (_, _, sha) in files.items()).encode()).hexdigest()[:40]


def content_revision(root: Path) -> str:
    """The revision of a repository folder (``revision_of(repo_files(root))``); the service reports the same sha."""
    return revision_of(repo_files(root))


def hub_home() -> Path:
    """``$MOTIONHUB_HOME`` or ``~/.cache/motionhub``."""
    return Path(os.environ.get(ENV_HOME) or DEFAULT_HOME).expanduser()


class HubStore:
    """Dataset and model repositories on disk."""

    def __init__(self, root: str | Path | None = None) -> None:
        self.root = Path(root).expanduser() if root else hub_home()

    def dataset_dir(self, repo_id: str) -> Path:
        return self.root / "datasets" / validate_repo_id(repo_id)

    def model_dir(self, repo_id: str) -> Path:
        return self.root / "models" / validate_repo_id(repo_id)

    def existing_dataset_dir(self, repo_id: str) -> Path:
        path = self.dataset_dir(repo_id)
        if not (path / "meta" / "info.json").exists():
            raise RepoNotFoundError(repo_id, "dataset", self.root)
        return path

    def list_datasets(self) -> list[str]:
        base = self.root / "datasets"
        return sorted(f"{p.parent.name}/{p.name}" for p in base.glob("*/*") if (p / "meta" / "info.json").exists())

    def list_models(self) -> list[str]:
        base = self.root / "models"
        return sorted(f"{p.parent.name}/{p.name}" for p in base.glob("*/*") if (p / "config.json").exists())

    @contextmanager
    def staging(self, final: Path) -> Iterator[Path]:
        """A fresh folder to build in; moved onto ``final`` only if the block succeeds.

        The old content of ``final`` (if any) is swapped with the new in one atomic exchange (``renameat2``
        ``RENAME_EXCHANGE``), so readers see the old or the new repository, never a half-written one and never
        none, even if the process is killed at any point: before the exchange the old version is still served,
        after it the new one is, and what is left in ``tmp/`` (a build of a killed process, an old version not yet
        deleted) is removed by the next ``staging`` call. A failed block leaves nothing behind.
        """
        work = self.root / "tmp"
        work.mkdir(parents=True, exist_ok=True)
        _remove_orphans(work)
        tmp = work / f"{final.name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        try:
            yield tmp
            final.parent.mkdir(parents=True, exist_ok=True)
            if final.exists():
                _exchange(tmp, final)  # tmp now holds the old version
            else:
                tmp.rename(final)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp)


def _exchange(a: Path, b: Path) -> None:
    """Swap two folders atomically (Linux ``renameat2(RENAME_EXCHANGE)``); elsewhere two renames."""
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is not None:
        at_fdcwd, rename_exchange = -100, 2
        if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
            return
        errno = ctypes.get_errno()
        if errno not in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: the file system cannot exchange
            raise OSError(errno, os.strerror(errno), str(b))
    old = a.with_name(a.name + ".old")
    b.rename(old)
    a.rename(b)
    old.rename(a)


def _remove_orphans(work: Path) -> None:
    """Remove the folders in ``tmp/`` whose building process is gone (named ``NAME-PID-HEX``)."""
    for entry in work.iterdir():
        parts = entry.name.rsplit("-", 2)
        if len(parts) == 3 and parts[1].isdigit() and not _alive(int(parts[1])):
            shutil.rmtree(entry, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
