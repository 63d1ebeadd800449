"""The whole motionhub error family. Every other package raises these, never a bare builtin for a user's mistake.

Each error is also the builtin it refines (``ValueError``, ``FileNotFoundError``, ``KeyError``, ...), so a caller
that catches the builtin still catches it, and its message reads what -> where -> value seen -> remedy::

    SourceFormatError: walk_03.bvh:214: frame 87 has 66 channel values but HIERARCHY declares 69
    (23 joints). Is the file truncated?

The service answers 422 for the errors of the input (``InputError`` and its subclasses), 404 for an unknown name or
id the client asked for (``NotFoundError``), 409 for a store that lacks what a route needs (``RepoNotFoundError``,
``CheckpointError``).
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "MotionhubError",
    "InputError",
    "SourceFormatError",
    "SourceNotFoundError",
    "MotionValueError",
    "LimitExceededError",
    "UnsupportedConversionError",
    "ConfigError",
    "UnknownNameError",
    "NotFoundError",
    "InvalidRepoIdError",
    "RepoNotFoundError",
    "CheckpointError",
    "BuildError",
    "PublishRefusedError",
]


class MotionhubError(Exception):
    """Base class of every error motionhub raises on purpose."""


class InputError(MotionhubError, ValueError):
    """What the user gave (a file, a request, an option) is wrong; the message names the field and the fix."""


class SourceFormatError(InputError):
    """A source file is malformed. Carries ``path``, ``line`` (1-based) and ``field`` where known."""

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.path = None if path is None else str(path)
        self.line = line
        self.field = field
        where = ""
        if self.path is not None:
            where = Path(self.path).name if line is None else f"{Path(self.path).name}:{line}"
            where += ": "
        if field is not None and field not in message:
            message = f"{message} (field {field!r})"
        super().__init__(f"{where}{message}")


class SourceNotFoundError(MotionhubError, FileNotFoundError):
    """A file or source folder the user named does not exist."""


class MotionValueError(InputError):
    """Arrays given to the motion core have the wrong shape, dtype or non-finite values."""


class LimitExceededError(InputError):
    """A request asks more than a limit of the service allows (frames in or out, numbers in a body): 413."""


class UnsupportedConversionError(InputError):
    """A conversion between formats that cannot be done without more information (e.g. retargeting)."""


class ConfigError(InputError):
    """A configuration (a model's, a preset override, the service's settings) has an unknown key or a value out of range."""


class UnknownNameError(MotionhubError, KeyError):
    """A name that is not registered: a dataset, method, variant, preset, suite or metric. The message lists the known ones."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class NotFoundError(MotionhubError, LookupError):
    """Something asked for by index or id does not exist (an episode, a report)."""


class InvalidRepoIdError(InputError):
    """A repository id is not ``org/name``."""


class RepoNotFoundError(MotionhubError, FileNotFoundError):
    """A repository is not in the store. Carries ``repo_id``; the message says the command that makes it."""

    def __init__(self, repo_id: str, kind: str, store: Path, remedy: str | None = None) -> None:
        self.repo_id = repo_id
        remedy = remedy or f"motionhub {kind}s build {repo_id.split('/')[-1]}"
        super().__init__(f"{kind} {repo_id!r} is not in the hub store {store}; make it with: {remedy}")


class CheckpointError(MotionhubError, RuntimeError):
    """A checkpoint in the store cannot be loaded (broken, or written by another version); the message says how to remake it."""


class BuildError(MotionhubError, RuntimeError):
    """A build failed; nothing was written to the store."""


class PublishRefusedError(MotionhubError, PermissionError):
    """A dataset holds sources whose licence forbids publishing it."""
