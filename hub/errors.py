"""The whole motionhub error family. Other packages import it from here.

Every error is also the builtin a caller would catch (``ValueError``, ``FileNotFoundError``), and
its message reads what -> where -> value seen -> remedy, for example::

    SourceFormatError: walk_03.bvh:214: frame 87 has 66 channel values but HIERARCHY declares 69
    (23 joints). Is the file truncated?
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["MotionhubError", "SourceFormatError", "MotionValueError", "UnsupportedConversionError"]


class MotionhubError(Exception):
    """Base class of every error motionhub raises on purpose."""


class SourceFormatError(MotionhubError, ValueError):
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


class MotionValueError(MotionhubError, ValueError):
    """Arrays given to the motion core have the wrong shape, dtype or non-finite values."""


class UnsupportedConversionError(MotionhubError, ValueError):
    """A conversion between formats that cannot be done without more information (e.g. retargeting)."""
