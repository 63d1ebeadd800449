"""The metric registry: every motion metric of the hub once, with its unit, which way is better and the fewest frames
it needs; scoring (``eval.scoring``), the service's schemas and the suites read it. The pure functions are
``hub.metrics`` (below ``model_zoo``, so a method reuses them: the lifting loss and CLI call the one MPJPE), re-exported
here.

``uploads``: the metrics ``POST /v1/eval/score`` computes of an uploaded motion alone (no reference motion): the
GMM-Mahalanobis scores of the morphology's fits (``eval.gmm.DOG_GMMS``; their function is ``PoseGMM.score_motion``,
per frame) and jitter.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import hub.metrics
from eval.gmm import DOG_GMMS, PoseGMM
from hub.errors import UnknownNameError
from hub.metrics import check_pair as check_pair  # re-exported, so that a user finds every metric here
from hub.metrics import foot_skating as foot_skating
from hub.metrics import jitter as jitter
from hub.metrics import joint_rmse_deg as joint_rmse_deg
from hub.metrics import mpjpe as mpjpe
from hub.metrics import mpjve as mpjve
from hub.metrics import n_mpjpe as n_mpjpe
from hub.metrics import p_mpjpe as p_mpjpe
from hub.metrics import per_joint_mpjpe as per_joint_mpjpe

__all__ = ["Metric", "METRICS", "metric", "upload_metrics", *hub.metrics.__all__]


@dataclass(frozen=True)
class Metric:
    """One metric: ``function`` computes it (SI units in, ``unit`` out), ``better`` is ``lower`` or ``higher``,
    ``min_frames`` the fewest frames it is defined on; ``gmm`` names the fit a GMM score is scored by (its
    ``motionhub/<gmm>``), ``upload`` says whether ``POST /v1/eval/score`` computes it."""

    name: str
    function: Callable
    unit: str
    better: str
    min_frames: int
    about: str
    gmm: str | None = None
    upload: bool = False


def _gmm_metric(row: str, name: str) -> Metric:
    """``gmm_half_pose``, ``gmm_half_window``, ... of Table 1's row ``row`` (a window: 5 frames of the 60 fps mocap)."""
    window = row.endswith("_window")
    return Metric(
        f"gmm_{row.replace('_pose_window', '_window')}",
        PoseGMM.score_motion,
        "Mahalanobis",
        "lower",
        5 if window else 1,
        f"GMM-Mahalanobis distance of each {'5-pose window' if window else 'pose'} to the dog mocap's fit ({name})",
        gmm=name,
        upload=True,
    )


METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        Metric("mpjpe", mpjpe, "m", "lower", 1, "mean per-joint position error, root-relative (Protocol #1)"),
        Metric("p_mpjpe", p_mpjpe, "m", "lower", 1, "MPJPE after a rigid alignment with scale (Protocol #2)"),
        Metric("n_mpjpe", n_mpjpe, "m", "lower", 1, "MPJPE after a scale alignment (Protocol #3)"),
        Metric("mpjve", mpjve, "m/s", "lower", 2, "mean per-joint velocity error"),
        Metric("joint_rmse_deg", joint_rmse_deg, "deg", "lower", 1, "joint-angle RMSE"),
        Metric("foot_skating", foot_skating, "fraction of contact frames", "lower", 2, "feet sliding in contact"),
        *(_gmm_metric(row, name) for row, name in DOG_GMMS.items()),
        Metric("jitter", jitter, "m/s^3", "lower", 4, "mean jerk of the joint positions", upload=True),
    )
}


def metric(name: str) -> Metric:
    """The registered metric ``name``."""
    if name not in METRICS:
        raise UnknownNameError(f"unknown metric {name!r}; the metrics are: {', '.join(METRICS)}")
    return METRICS[name]


def upload_metrics() -> tuple[str, ...]:
    """The metrics ``POST /v1/eval/score`` computes of an uploaded motion, in order."""
    return tuple(m.name for m in METRICS.values() if m.upload)
