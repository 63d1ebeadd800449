"""Request bodies that are motion files."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hub.errors import SourceFormatError
from hub.motion import Motion

__all__ = ["read_uploaded_bvh"]


def read_uploaded_bvh(data: bytes) -> Motion:
    """A BVH sent as a request body; its errors name the "uploaded BVH" and the line, not a temporary file."""
    from hub.formats import read_bvh

    with tempfile.NamedTemporaryFile(suffix=".bvh") as f:
        f.write(data)
        f.flush()
        try:
            return read_bvh(f.name)
        except SourceFormatError as exc:
            raise SourceFormatError(
                str(exc).replace(f.name, "uploaded BVH").replace(Path(f.name).name, "uploaded BVH")
            ) from None
