"""Small I/O helpers shared by the format readers and writers: gzip-aware reading, atomic writes,
axis conventions and length units."""

from __future__ import annotations

import gzip
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from hub.errors import InputError, SourceFormatError

__all__ = [
    "read_text",
    "atomic_path",
    "atomic_write_text",
    "Y_UP_TO_Z_UP",
    "UNITS",
    "unit_scale",
]

# Y-up sources (BVH, Human3.6M, CMU) -> DESIGN.md frame (X forward, Y left, Z up):
# the source's +Z (where the performers face or walk) becomes +X, its +X (their left) +Y, +Y up +Z.
# A proper rotation (det +1): (x, y, z) -> (z, x, y).
Y_UP_TO_Z_UP = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

# Length units met in our sources, in metres per unit.
UNITS: dict[str, float] = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "inch": 0.0254,
    "cmu": 0.0254 / 0.45,  # CMU ASF "length 0.45": one unit is 1/0.45 inch = 0.05644 m
}


def unit_scale(units: str | float) -> float:
    """Metres per unit for a unit name of ``UNITS`` or a number."""
    if isinstance(units, (int, float)):
        return float(units)
    try:
        return UNITS[units]
    except KeyError:
        raise InputError(
            f"unknown length unit {units!r}; use one of {sorted(UNITS)} or metres per unit as a number"
        ) from None


def read_text(path: str | Path) -> str:
    """The text of a file, transparently gunzipped (by content, not by extension)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SourceFormatError("file not found", path=path) from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise SourceFormatError(f"truncated or corrupt gzip data ({exc})", path=path) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a failure leaves no partial file."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
