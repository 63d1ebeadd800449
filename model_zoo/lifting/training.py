"""Training a lifter on the dog mocap through virtual cameras: the loss of eqs. 20-23, Adam, read top to bottom.

``L = lambda_p L_pose + lambda_t L_trj + lambda_b L_bone``: L_pose the mean over joints of the error of the
root-relative joints (eq. 20), L_trj the error of the root divided by k = the root's true depth (eq. 21;
VideoPose3D weights its trajectory loss by 1 / depth the same way, so far dogs do not dominate), L_bone the mean
error of the 15 bone lengths (eq. 22). Metres throughout. The error is the Euclidean norm (VideoPose3D's MPJPE
loss), not the paper's square: with the square, 250 steps of the budget preset reached 120 mm held-out MPJPE, with
the norm 94 mm (``squared_loss=True`` gives the paper's). The learning rate decays exponentially,
``lr_decay`` per 1,000 steps (VideoPose3D: 0.95 an epoch); batch-norm momentum 0.1.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from hub.metrics import mpjpe
from model_zoo.lifting.configuration import LiftingConfig
from model_zoo.lifting.data import Batch, at_rate, held_out_views, load_clips, sample_batch, split
from model_zoo.lifting.inference import lift_views
from model_zoo.lifting.keypoints import video_dog
from model_zoo.lifting.modeling import Lifter

__all__ = ["TrainingLog", "loss_terms", "weighted_loss", "views_mpjpe_mm", "train"]


@dataclass
class TrainingLog:
    steps: list[int] = field(default_factory=list)
    loss: list[float] = field(default_factory=list)
    seconds: float = 0.0
    samples_per_second: float = 0.0

    def summary(self) -> dict:
        """What ``training.json`` keeps: the throughput and the loss every 100 steps."""
        return {
            "samples_per_second": round(self.samples_per_second),
            "loss": [[s, round(v, 6)] for s, v in zip(self.steps, self.loss)],
        }


def _bones(pose: torch.Tensor) -> torch.Tensor:
    i, j = torch.tensor(video_dog().edges).T
    return (pose[..., i, :] - pose[..., j, :]).norm(dim=-1)


def loss_terms(model: Lifter, batch: Batch, squared: bool = False) -> dict[str, torch.Tensor]:
    """The three terms of eq. 23 on one batch: strided forward for one output frame per window, else dense."""
    pose, root = model(torch.from_numpy(batch.inputs), dense=batch.pose.shape[1] > 1)
    gt_pose, gt_root = torch.from_numpy(batch.pose), torch.from_numpy(batch.root)
    error = (lambda d: (d**2).sum(-1)) if squared else (lambda d: d.norm(dim=-1))
    return {
        "pose": error(pose - gt_pose).mean(),
        "trajectory": (error(root - gt_root) / gt_root[..., 2].clamp(min=0.5)).mean(),
        "bone": (error((_bones(pose) - _bones(gt_pose))[..., None])).mean(),
    }


def weighted_loss(cfg: LiftingConfig, terms: dict[str, torch.Tensor]) -> torch.Tensor:
    """Eq. 23: lambda_p L_pose + lambda_t L_trj + lambda_b L_bone."""
    w_p, w_t, w_b = cfg.weights
    return w_p * terms["pose"] + w_t * terms["trajectory"] + w_b * terms["bone"]


def views_mpjpe_mm(model: Lifter, views: list, flip: bool | None = None) -> float:
    """Root-relative MPJPE (mm) of ``model`` over test or validation views (``data.View``), the mean of the views';
    ``flip`` as ``inference.lift_pixels``."""
    r = video_dog().root
    errors = [mpjpe(p, v.camera_points, root=r) for p, v in zip(lift_views(model, views, flip), views)]
    return 1000 * float(np.mean(errors))


def train(
    cfg: LiftingConfig, root: Path, progress: Callable[[int, int], None] | None = None
) -> tuple[Lifter, TrainingLog, dict]:
    """Train on ``root`` (a dog-mocap build); returns the model (eval mode), its log and what the card reports."""
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    train_clips, test_clips = split(load_clips(root), cfg)
    clips = at_rate(train_clips, cfg.fps)  # the test views stay at 60 fps; the model resamples them
    model = Lifter(cfg.to_dict())
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, amsgrad=True)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: cfg.lr_decay ** (s / 1000))
    log, running, t0 = TrainingLog(), [], time.perf_counter()
    model.train()
    for step in range(1, cfg.steps + 1):
        terms = loss_terms(model, sample_batch(clips, rng, cfg, cfg.batch_size), cfg.squared_loss)
        loss = weighted_loss(cfg, terms)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        value = loss.item()
        running.append(value)
        if step % 100 == 0 or step == cfg.steps:
            log.steps.append(step)
            log.loss.append(float(np.mean(running)))
            running = []
        if progress:
            progress(step, cfg.steps, value)
    log.seconds = time.perf_counter() - t0
    log.samples_per_second = cfg.steps * cfg.batch_size * cfg.outputs / log.seconds  # supervised frames
    model.eval()
    info = {
        "train_clips": sorted({c.clip for c in train_clips}),
        "test_clips": sorted({c.clip for c in test_clips}),
        "train_frames": int(sum(len(c.points) for c in train_clips)),
        "parameters": sum(p.numel() for p in model.parameters()),
    }
    if test_clips:
        info["test_mpjpe_mm"] = round(views_mpjpe_mm(model, held_out_views(test_clips, cfg)), 2)
    return model, log, info
