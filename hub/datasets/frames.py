"""A built dataset's frames as numpy columns, and one episode's rows in frame order.

Every layer reads datasets through these two functions: the validator, the dataset views, the
model's training data, the evaluation suites and the service.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["read_frames", "episode_frames"]


def read_frames(root: Path, files: list[Path] | None = None) -> dict[str, np.ndarray]:
    """All frames of the dataset at ``root`` (or of its data ``files``) as columns: (N,) for scalars, (N, D) for vectors."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = files if files is not None else sorted((Path(root) / "data").glob("chunk-*/file-*.parquet"))
    if not files:
        return {}
    table = pa.concat_tables([pq.read_table(f) for f in files])
    out: dict[str, np.ndarray] = {}
    for name in table.column_names:
        col = table.column(name).combine_chunks()
        if pa.types.is_fixed_size_list(col.type) or pa.types.is_list(col.type):
            out[name] = col.flatten().to_numpy(zero_copy_only=False).reshape(len(col), -1)
        else:
            out[name] = col.to_numpy(zero_copy_only=False)
    return out


def episode_frames(frames: dict[str, np.ndarray], episode: int) -> dict[str, np.ndarray]:
    """The rows of episode ``episode``, ordered by ``frame_index``."""
    rows = np.flatnonzero(frames["episode_index"] == episode)
    rows = rows[np.argsort(frames["frame_index"][rows], kind="stable")]
    return {k: v[rows] for k, v in frames.items()}
