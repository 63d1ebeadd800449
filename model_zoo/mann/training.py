"""Training MANN on icub-retargets (notes section 6): MSE on the normalised y, AdamWR, batch 32.

AdamWR (Loshchilov and Hutter 2019): AdamW whose learning rate and weight decay follow one cosine multiplier
eta(t) that restarts after T_e epochs, then 2 T_e, 4 T_e, ... (T_mult = 2); the weight decay is normalised,
lambda_i = lambda_norm * sqrt(1 / (batches per epoch * T_i)) for a period of T_i epochs. torch's AdamW decays by
lr * weight_decay, so its weight_decay is set to lambda_i / lr_0 and its lr to lr_0 * eta(t). The statistics of the
z-scores come from the training split alone and are stored in the checkpoint.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from model_zoo.mann.configuration import MannConfig
from model_zoo.mann.data import Samples, load_episodes, split_samples
from model_zoo.mann.features import X_SLICES
from model_zoo.mann.modeling import MANN, MIN_STD

__all__ = ["TrainingLog", "restart_schedule", "train", "fit", "normalisation", "start_state", "augmented"]


@dataclass
class TrainingLog:
    epochs: list[int] = field(default_factory=list)
    train_loss: list[float] = field(default_factory=list)
    test_loss: list[float] = field(default_factory=list)
    seconds: float = 0.0
    samples_per_second: float = 0.0

    def summary(self) -> dict:
        """What ``training.json`` keeps: the throughput and the train and test losses per epoch."""
        return {
            "samples_per_second": round(self.samples_per_second),
            "train_loss": [round(v, 5) for v in self.train_loss],
            "test_loss": [round(v, 5) for v in self.test_loss],
        }


def restart_schedule(epoch: float, first: int, mult: int) -> tuple[float, int]:
    """(cosine multiplier eta in [0, 1], the current period's length T_i in epochs) at a (fractional) epoch."""
    start, period = 0.0, first
    while epoch >= start + period:
        start, period = start + period, period * mult
    return 0.5 * (1.0 + math.cos(math.pi * (epoch - start) / period)), period


def normalisation(samples: Samples) -> tuple[np.ndarray, ...]:
    """(x mean, x std, y mean, y std) of the training samples; a std of 0 (the present base position and facing)
    becomes 1."""
    xs, ys = samples.x.std(axis=0), samples.y.std(axis=0)
    return (
        samples.x.mean(axis=0),
        np.where(xs > MIN_STD, xs, 1.0),
        samples.y.mean(axis=0),
        np.where(ys > MIN_STD, ys, 1.0),
    )


STILL_M = 0.05  # a standing sample's base stays within this of the present


def start_state(samples: Samples) -> tuple[np.ndarray, np.ndarray]:
    """The generator's standing start: the joints and joint velocities of the training sample whose joints are
    nearest the median of the first non-empty group of: the starts (the base within STILL_M over the past 1 s and
    beyond it within the next 1.2 s: a person about to walk off), the samples still over the whole window, those
    with a still past. A still history with the mean posture and zero joint velocities is no state the data holds
    (standing people sway): from it the network does not start to walk; nor from an idling person's posture, where
    idle standing is in the data (measured: 0.00 m/s under a held forward stick)."""
    x = samples.x
    past = np.abs(x[:, X_SLICES["past_positions"]]).max(axis=1) < STILL_M
    future = np.abs(x[:, X_SLICES["future_positions"]]).max(axis=1) < STILL_M
    for group in (past & ~future, past & future, past):
        if group.any():
            joints = x[group][:, X_SLICES["joints"]]
            k = int(np.argmin(np.linalg.norm(joints - np.median(joints, axis=0), axis=1)))
            return joints[k], x[group][k, X_SLICES["joint_velocities"]]
    return x[:, X_SLICES["joints"]].mean(axis=0), np.zeros(x[:, X_SLICES["joints"]].shape[1])


def augmented(xb: torch.Tensor, cfg: MannConfig, noise: torch.Tensor) -> torch.Tensor:
    """A normalised training batch as the network sees it: Gaussian noise of std ``noise`` (z-scores) on the
    previous-frame joints where ``joint_noise_deg`` asks for it. The targets stay the recorded frames."""
    if not cfg.joint_noise_deg:
        return xb
    xb = xb.clone()
    xb[:, X_SLICES["joints"]] += torch.randn(len(xb), noise.numel()) * noise
    return xb


def _mse(model: MANN, x: torch.Tensor, y: torch.Tensor, batch: int = 4096) -> float:
    model.eval()
    with torch.no_grad():
        total = sum(
            float(((model(x[i : i + batch])[0] - y[i : i + batch]) ** 2).sum()) for i in range(0, len(x), batch)
        )
    model.train()
    return total / max(1, y.numel())


def fit(
    cfg: MannConfig, train_set: Samples, test_set: Samples, progress: Callable | None = None
) -> tuple[MANN, TrainingLog]:
    """Train a MANN on ``train_set``; the test loss is logged per epoch (it does not steer anything)."""
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    model = MANN(cfg.to_dict())
    model.set_normalisation(*normalisation(train_set))
    model.set_start(*start_state(train_set))
    norm = lambda s: (  # noqa: E731
        model.normalise_x(torch.as_tensor(s.x, dtype=torch.float32)),
        (torch.as_tensor(s.y, dtype=torch.float32) - model.y_mean) / model.y_std,
    )
    (x, y), (tx, ty) = norm(train_set), norm(test_set)
    noise = math.radians(cfg.joint_noise_deg) / model.x_std[X_SLICES["joints"]]  # the noise's std in x's z-scores
    batches = max(1, len(x) // cfg.batch_size)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.learning_rate, fused=True)
    log, start, seen = TrainingLog(), time.perf_counter(), 0
    model.train()
    for epoch in range(cfg.epochs):
        order = torch.as_tensor(rng.permutation(len(x)))
        losses = []
        for b in range(batches):
            eta, period = restart_schedule(epoch + b / batches, cfg.restart_epochs, cfg.restart_mult)
            for group in opt.param_groups:
                group["lr"] = cfg.learning_rate * eta
                group["weight_decay"] = cfg.weight_decay * math.sqrt(1.0 / (batches * period)) / cfg.learning_rate
            idx = order[b * cfg.batch_size : (b + 1) * cfg.batch_size]
            loss = ((model(augmented(x[idx], cfg, noise))[0] - y[idx]) ** 2).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append(loss.item())
            seen += len(idx)
            if progress is not None:
                progress(epoch * batches + b + 1, cfg.epochs * batches, losses[-1])
        log.epochs.append(epoch)
        log.train_loss.append(float(np.mean(losses)))
        log.test_loss.append(_mse(model, tx, ty) if len(tx) else float("nan"))
    log.seconds = time.perf_counter() - start
    log.samples_per_second = seen / log.seconds
    return model.eval(), log


def train(cfg: MannConfig, root: Path, progress: Callable | None = None) -> tuple[MANN, TrainingLog, dict]:
    """Load icub-retargets at ``root``, split, train ``cfg.candidates`` networks and keep the one of the best
    closed-loop score (``closed_loop``; with one candidate, that one unchecked); returns the model, its log and what
    it was trained on. The test split touches neither training nor the choice: the check drives the generator with
    joypad commands alone."""
    episodes = load_episodes(root)
    train_set, test_set = split_samples(episodes, cfg)
    runs = [
        fit(replace(cfg, seed=cfg.seed + k), train_set, test_set, _candidate_progress(progress, k, cfg.candidates))
        for k in range(cfg.candidates)
    ]
    info = {
        "train_samples": len(train_set),
        "test_samples": len(test_set),
        "test_episodes": sorted({int(e) for e in test_set.episode}),
        "test_clips": sorted({e.clip for e in episodes if e.index in set(test_set.episode.tolist())}),
    }
    if cfg.candidates == 1:
        return *runs[0], info
    checks = [_closed_loop_check(model, root) for model, _ in runs]
    best = int(np.argmin([c["closed_loop_score"] for c in checks]))
    info["candidates"] = [{"seed": cfg.seed + k, **c} for k, c in enumerate(checks)]
    info["chosen_seed"] = cfg.seed + best
    return *runs[best], info


def _candidate_progress(progress: Callable | None, k: int, candidates: int) -> Callable | None:
    """Candidate ``k``'s steps as part of all the candidates' (``model_zoo.registry.Progress``)."""
    if progress is None:
        return None
    return lambda done, total, loss=None: progress(k * total + done, candidates * total, loss)


def _closed_loop_check(model: MANN, root: Path) -> dict:
    from hub.robots.icub import ICub
    from model_zoo.mann.closed_loop import closed_loop, score
    from model_zoo.mann.data import URDF_FILE
    from model_zoo.mann.inference import NumpyMANN

    figures = closed_loop(NumpyMANN(model), ICub(root / URDF_FILE))
    return {"closed_loop_score": score(figures), "closed_loop": figures}
