"""Training a lifter on the dog mocap through virtual cameras: the loss of eqs. 20-23, Adam, read top to bottom.

``L = lambda_p L_pose + lambda_t L_trj + lambda_b L_bone``: L_pose the mean over joints of the error of the
root-relative joints (eq. 20), L_trj the error of the root divided by k = the root's true depth (eq. 21;
VideoPose3D weights its trajectory loss by 1 / depth the same way, so far dogs do not dominate), L_bone the mean
error of the 15 bone lengths (eq. 22). Metres throughout. The error is the Euclidean norm (VideoPose3D's MPJPE
loss), not the paper's square: with the square, 250 steps of the budget preset reached 120 mm held-out MPJPE, with
the norm 94 mm (``squared_loss=True`` gives the paper's). The learning rate decays exponentially,
``lr_decay`` per 1,000 steps (VideoPose3D: 0.95 an epoch); batch-norm momentum 0.1.

With a ``TrainingRun`` (``motionhub models train lifting [--resume] [--device cuda]``) the network trains on its
device (the batches are drawn on the CPU, as always, from the same generator) and the whole state (weights, Adam,
the schedule, the numpy and torch generators, the log) is written every ``save_every_s`` (3 minutes), so a run
stopped anywhere loses at most that, and at its end; ``resume`` continues it to the same weights as a run never
stopped (tested on a tiny run), also past its preset's steps (the schedule is a function of the step): a finished run
resumed with more ``steps`` trains on as if it had been given them from the start.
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

__all__ = ["TrainingLog", "loss_terms", "weighted_loss", "batch_loss", "views_mpjpe_mm", "train"]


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
    """The three terms of eq. 23 on one batch (moved to the model's device): strided forward for one output frame per
    window, else dense."""
    device = next(model.parameters()).device
    inputs, gt_pose, gt_root = (torch.from_numpy(a).to(device) for a in (batch.inputs, batch.pose, batch.root))
    pose, root = model(inputs, dense=batch.pose.shape[1] > 1)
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


def batch_loss(model: Lifter, batch: Batch, cfg: LiftingConfig) -> torch.Tensor:
    """Eq. 23 on one batch, under bfloat16 autocast on the model's device where ``cfg.bf16``."""
    device = next(model.parameters()).device.type
    with torch.autocast(device, dtype=torch.bfloat16, enabled=cfg.bf16):
        return weighted_loss(cfg, loss_terms(model, batch, cfg.squared_loss))


def views_mpjpe_mm(model: Lifter, views: list, flip: bool | None = None, focal_given: bool = True) -> float:
    """Root-relative MPJPE (mm) of ``model`` over test or validation views (``data.View``), the mean of the views';
    ``flip`` as ``inference.lift_pixels``, the focal length given or not."""
    r = video_dog().root
    lifted = lift_views(model, views, flip, focal_given)
    errors = [mpjpe(pose, v.camera_points, root=r) for (pose, _), v in zip(lifted, views)]
    return 1000 * float(np.mean(errors))


def _save_state(path: Path, cfg: LiftingConfig, step: int, model, opt, sched, rng, log, running, seconds) -> None:
    """The run's whole state after ``step``, written whole or not at all."""
    from hub.io import atomic_path

    state = {
        "config": cfg.to_dict(),
        "step": step,
        "model": {k: v.cpu() for k, v in model.state_dict().items()},
        "optimiser": opt.state_dict(),
        "schedule": sched.state_dict(),
        "numpy_rng": rng.bit_generator.state,
        "torch_rng": torch.get_rng_state(),
        "log": {"steps": log.steps, "loss": log.loss, "running": running, "seconds": seconds},
    }
    with atomic_path(path) as tmp:
        torch.save(state, tmp)


def _resumed(
    path: Path, cfg: LiftingConfig, model: Lifter, opt, sched, rng, log: TrainingLog
) -> tuple[int, list, float]:
    """Load the stopped run's state into the parts; (its last step, the running losses, its seconds so far)."""
    from hub.errors import ConfigError

    if not path.is_file():
        raise ConfigError(f"--resume: no stopped run to resume ({path} is not there); leave out --resume")
    state = torch.load(path, map_location="cpu", weights_only=True)
    now = cfg.to_dict()
    changed = sorted(k for k in state["config"] if k != "steps" and state["config"][k] != now.get(k))
    if changed:
        raise ConfigError(f"--resume: the stopped run had other settings ({', '.join(changed)}); give the same ones")
    if state["step"] > cfg.steps:
        raise ConfigError(f"--resume: the run is at step {state['step']}, past --steps {cfg.steps}; give more steps")
    model.load_state_dict(state["model"])
    opt.load_state_dict(state["optimiser"])
    sched.load_state_dict(state["schedule"])
    rng.bit_generator.state = state["numpy_rng"]
    torch.set_rng_state(state["torch_rng"])
    log.steps, log.loss = list(state["log"]["steps"]), list(state["log"]["loss"])
    return state["step"], list(state["log"]["running"]), float(state["log"]["seconds"])


def train(
    cfg: LiftingConfig, root: Path, progress: Callable[[int, int], None] | None = None, run=None
) -> tuple[Lifter, TrainingLog, dict]:
    """Train on ``root`` (a dog-mocap build); returns the model (eval mode, on the CPU), its log and what the card
    reports. ``run``: a ``model_zoo.registry.TrainingRun`` (device, state to write and resume; module docstring)."""
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    train_clips, test_clips = split(load_clips(root), cfg)
    clips = at_rate(train_clips, cfg.fps)  # the test views stay at 60 fps; the model resamples them
    model = Lifter(cfg.to_dict()).to(run.device if run else "cpu")
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, amsgrad=True)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: cfg.lr_decay ** (s / 1000))
    log, running, done, before = TrainingLog(), [], 0, 0.0
    if run is not None and run.resume:
        done, running, before = _resumed(run.state, cfg, model, opt, sched, rng, log)
    t0 = saved = time.perf_counter()
    model.train()
    for step in range(done + 1, cfg.steps + 1):
        loss = batch_loss(model, sample_batch(clips, rng, cfg, cfg.batch_size), cfg)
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
        if run is not None and (time.perf_counter() - saved >= run.save_every_s or step == cfg.steps):
            seconds = before + time.perf_counter() - t0
            _save_state(run.state, cfg, step, model, opt, sched, rng, log, running, seconds)
            saved = time.perf_counter()
        if progress:
            progress(step, cfg.steps, value)
    log.seconds = before + time.perf_counter() - t0
    log.samples_per_second = (cfg.steps - done) * cfg.batch_size * cfg.outputs / max(log.seconds - before, 1e-9)
    model.cpu().eval()
    info = {
        "train_clips": sorted({c.clip for c in train_clips}),
        "test_clips": sorted({c.clip for c in test_clips}),
        "train_frames": int(sum(len(c.points) for c in train_clips)),
        "parameters": sum(p.numel() for p in model.parameters()),
    }
    if test_clips:
        views = held_out_views(test_clips, cfg)
        info["test_mpjpe_mm"] = round(views_mpjpe_mm(model, views), 2)  # the focal length given (rays)
        if model.rays:
            info["test_mpjpe_focal_unknown_mm"] = round(views_mpjpe_mm(model, views, focal_given=False), 2)
    return model, log, info
