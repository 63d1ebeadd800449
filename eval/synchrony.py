"""Limb synchrony between a source and a target motion (Dog Code claims it; none of the papers measures it).

Step events of a limb are its lift-offs and touch-downs. A limb is "down" when it is within
``height`` m of its own baseline (the ground for feet and paws; the 5th percentile of its height
for a hand resting in the lap) and slower than ``speed`` m/s; states shorter than ``min_state_s``
are merged into their neighbours, so that noise does not make steps. Source events are matched
one-to-one to target events of the same kind within ``tolerance_s`` (default 100 ms) by the
Hungarian algorithm on |time difference|; precision = matched / target events, recall = matched /
source events, lag = target time - source time of the matched pairs (median reported).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from hub.errors import MotionValueError

__all__ = ["step_events", "limb_synchrony", "Synchrony"]


def _down_states(
    limb: np.ndarray, fps: float, height: float, speed: float, baseline: str, min_state_s: float
) -> np.ndarray:
    limb = np.asarray(limb, dtype=np.float64)
    if limb.ndim != 2 or limb.shape[1] != 3 or len(limb) < 3:
        raise MotionValueError(f"a limb trajectory must be (T >= 3, 3) metres, got {limb.shape}")
    if not np.isfinite(limb).all():
        raise MotionValueError("limb trajectory has NaN or infinite values")
    if baseline not in ("ground", "low"):
        raise MotionValueError(f"baseline must be 'ground' or 'low', got {baseline!r}")
    base = 0.0 if baseline == "ground" else float(np.percentile(limb[:, 2], 5))
    planar = np.linalg.norm(np.gradient(limb[:, :2], 1.0 / fps, axis=0), axis=-1)
    vertical = np.abs(np.gradient(limb[:, 2], 1.0 / fps))
    down = (limb[:, 2] - base < height) & (np.hypot(planar, vertical) < speed)
    shortest = max(int(round(min_state_s * fps)), 1)
    changed = True
    while changed:  # merge runs shorter than min_state_s into their neighbours
        changed = False
        edges = np.flatnonzero(np.diff(down.astype(int))) + 1
        bounds = np.r_[0, edges, len(down)]
        for a, b in zip(bounds[:-1], bounds[1:]):
            if b - a < shortest and 0 < a and b < len(down):
                down[a:b] = ~down[a]
                changed = True
                break
    return down


def step_events(
    limb: np.ndarray,
    fps: float,
    *,
    height: float = 0.05,
    speed: float = 0.5,
    baseline: str = "ground",
    min_state_s: float = 0.05,
) -> dict[str, np.ndarray]:
    """Times (s) of ``lift_off`` (down -> up) and ``touch_down`` (up -> down) of a limb trajectory (T, 3)."""
    down = _down_states(limb, fps, height, speed, baseline, min_state_s)
    change = np.diff(down.astype(int))
    return {"lift_off": (np.flatnonzero(change == -1) + 1) / fps, "touch_down": (np.flatnonzero(change == 1) + 1) / fps}


@dataclass(frozen=True)
class Synchrony:
    precision: float
    recall: float
    median_lag_s: float
    matched: int
    source_events: int
    target_events: int
    tolerance_s: float

    def as_dict(self) -> dict:
        return asdict(self)


def _match(source: np.ndarray, target: np.ndarray, tolerance: float) -> np.ndarray:
    """Lags (target - source) of the one-to-one matches within ``tolerance`` (inclusive: event times are whole frames,
    and 2 frames at 20 fps, 3.15 - 3.05 in floating point, are within 100 ms)."""
    tolerance = tolerance + 1e-9
    if len(source) == 0 or len(target) == 0:
        return np.zeros(0)
    cost = np.abs(target[None, :] - source[:, None])
    cost = np.where(cost <= tolerance, cost, 1e6)
    rows, cols = linear_sum_assignment(cost)
    ok = cost[rows, cols] <= tolerance
    return target[cols[ok]] - source[rows[ok]]


def limb_synchrony(
    source: np.ndarray,
    source_fps: float,
    target: np.ndarray,
    target_fps: float,
    *,
    tolerance_s: float = 0.1,
    source_baseline: str = "ground",
    target_baseline: str = "ground",
    target_scale: float = 1.0,
    **thresholds,
) -> Synchrony:
    """Precision, recall and median lag of the target limb's step events against the source limb's.

    ``target_scale``: the target limb's length over the source's; the target's height threshold is
    the source's times it (a dog's paw lifted 2.4 cm is what a human foot lifted 5 cm is, scale 0.48)."""
    s = step_events(source, source_fps, baseline=source_baseline, **thresholds)
    height = thresholds.pop("height", 0.05) * target_scale
    t = step_events(target, target_fps, baseline=target_baseline, height=height, **thresholds)
    lags = np.concatenate([_match(s[k], t[k], tolerance_s) for k in ("lift_off", "touch_down")])
    n_s = sum(len(v) for v in s.values())
    n_t = sum(len(v) for v in t.values())
    return Synchrony(
        precision=float(len(lags) / n_t) if n_t else float("nan"),
        recall=float(len(lags) / n_s) if n_s else float("nan"),
        median_lag_s=float(np.median(lags)) if len(lags) else float("nan"),
        matched=int(len(lags)),
        source_events=int(n_s),
        target_events=int(n_t),
        tolerance_s=tolerance_s,
    )
