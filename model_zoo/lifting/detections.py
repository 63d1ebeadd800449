"""A detector noise model, to turn clean 2D keypoints into what a DeepLabCut-style detector gives.

Modelled on what real detector output shows (the Auburn horse tracks, T-LEAP cows, SOURCES.md): small jitter on
every point; dropouts (single frames and short occlusions) with low confidence; left/right swaps of a leg's points
that last a few frames and come with high confidence (DeepLabCut is confidently wrong there); bursts of large
errors while a joint moves fast (motion blur). Magnitudes are relative to the body scale ``s`` (median bounding-box
diagonal), so the same model serves a dog 200 or 1,500 px tall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from model_zoo.lifting.tracking import body_scale

__all__ = ["DetectorNoise", "Corrupted", "corrupt"]


@dataclass(frozen=True)
class DetectorNoise:
    jitter: float = 0.01  # std, body scales
    dropout: float = 0.03  # per joint and frame
    occlusion: float = 0.004  # per joint and frame: start of a 3-12 frame gap
    swap: float = 0.01  # per left/right pair and frame: start of a 2-10 frame swap
    blur_speed: float = 0.9  # quantile of joint speed above which bursts may start
    blur: float = 0.05  # per joint and fast frame: start of a 2-6 frame burst
    blur_error: float = 0.15  # burst offset std, body scales


@dataclass(frozen=True)
class Corrupted:
    """Detections (T, J, 2) px (NaN where dropped), confidences (T, J) and what was done: masks (T, J)."""

    xy: np.ndarray
    confidence: np.ndarray
    dropped: np.ndarray
    swapped: np.ndarray
    burst: np.ndarray


def _runs(rng: np.random.Generator, starts: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """Extend (T, K) start events into runs of lo..hi frames."""
    T = len(starts)
    out = np.zeros_like(starts)
    for f, k in zip(*np.nonzero(starts)):
        out[f : min(T, f + int(rng.integers(lo, hi + 1))), k] = True
    return out


def corrupt(
    xy: np.ndarray,
    mirror_pairs: tuple[tuple[int, int], ...],
    rng: np.random.Generator,
    noise: DetectorNoise = DetectorNoise(),
) -> Corrupted:
    """Corrupt clean (T, J, 2) keypoints (NaN = not labelled, stays missing) as a detector would."""
    T, J, _ = xy.shape
    s = body_scale(xy)
    out = xy + rng.normal(0.0, noise.jitter * s, xy.shape)
    conf = np.clip(rng.beta(12, 1.5, (T, J)), 0, 1)  # mostly 0.8-1
    speed = np.zeros((T, J))
    speed[1:] = np.linalg.norm(np.diff(xy, axis=0), axis=-1)
    fast = speed > np.nanquantile(speed, noise.blur_speed)
    burst = _runs(rng, fast & (rng.random((T, J)) < noise.blur), 2, 6)
    out[burst] += rng.normal(0.0, noise.blur_error * s, (int(burst.sum()), 2))
    conf[burst] = rng.uniform(0.2, 0.7, int(burst.sum()))
    swapped = np.zeros((T, J), dtype=bool)
    if mirror_pairs:
        pairs = np.array(mirror_pairs)
        on = _runs(rng, rng.random((T, len(pairs))) < noise.swap, 2, 10)
        for k, (a, b) in enumerate(pairs):
            f = on[:, k]
            out[f, a], out[f, b] = out[f, b].copy(), out[f, a].copy()
            swapped[f, a] = swapped[f, b] = True
        conf[swapped] = rng.uniform(0.6, 1.0, int(swapped.sum()))
    dropped = (rng.random((T, J)) < noise.dropout) | _runs(rng, rng.random((T, J)) < noise.occlusion, 3, 12)
    out[dropped] = np.nan
    conf[dropped] = rng.uniform(0.0, 0.1, int(dropped.sum()))
    return Corrupted(out, conf, dropped, swapped & ~dropped, burst & ~dropped)
