"""Training MANN on icub-retargets (notes section 6): MSE on the normalised y, AdamWR, batch 32.

AdamWR (Loshchilov and Hutter 2019): AdamW whose learning rate and weight decay follow one cosine multiplier
eta(t) that restarts after T_e epochs, then 2 T_e, 4 T_e, ... (T_mult = 2); the weight decay is normalised,
lambda_i = lambda_norm * sqrt(1 / (batches per epoch * T_i)) for a period of T_i epochs. torch's AdamW decays by
lr * weight_decay, so its weight_decay is set to lambda_i / lr_0 and its lr to lr_0 * eta(t). The statistics of the
z-scores come from the training split alone and are stored in the checkpoint.

Ours, beyond the paper: batches may weigh the walking types (``MannConfig.type_balance``, ``data.balanced_weights``);
each trained network's standing start is chosen among a few real starts by what its generator does from them
(``choose_start``), and with ``candidates`` > 1 the network of the best closed-loop score is kept
(``closed_loop``). Neither choice reads recorded data: the test split touches neither.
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
from model_zoo.mann.data import URDF_FILE, Samples, balanced_weights, load_episodes, sample_types, split_samples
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


START_CANDIDATES = 4  # starts tried in closed loop (``choose_start``)
START_SCENARIOS = ("forward", "idle", "stop", "backward", "left")  # what each is tried on (``closed_loop.SCENARIOS``)


def _start_group(x: np.ndarray) -> np.ndarray:
    """The samples a start is chosen from: the first non-empty group of the forward starts (the base within
    STILL_M over the past 1 s, beyond it within the next 1.2 s and walking forward, ``data.sample_types``: a person
    about to walk off), the starts in any direction, the samples still over the whole window, those with a still
    past; else all."""
    past = np.abs(x[:, X_SLICES["past_positions"]]).max(axis=1) < STILL_M
    future = np.abs(x[:, X_SLICES["future_positions"]]).max(axis=1) < STILL_M
    forward = sample_types(x) == "forward"
    return next((g for g in (past & ~future & forward, past & ~future, past & future, past) if g.any()), past | True)


def start_candidates(samples: Samples, count: int = START_CANDIDATES) -> list[tuple[np.ndarray, np.ndarray]]:
    """(joints, joint velocities) of up to ``count`` starts of ``_start_group`` from different episodes, nearest
    the group's median posture first."""
    x = samples.x
    idx = np.flatnonzero(_start_group(x))
    joints = x[idx][:, X_SLICES["joints"]]
    order = idx[np.argsort(np.linalg.norm(joints - np.median(joints, axis=0), axis=1), kind="stable")]
    chosen, episodes = [], set()
    for k in order:
        if samples.episode[k] not in episodes:
            episodes.add(samples.episode[k])
            chosen.append((x[k, X_SLICES["joints"]], x[k, X_SLICES["joint_velocities"]]))
        if len(chosen) == count:
            break
    return chosen


def start_state(samples: Samples) -> tuple[np.ndarray, np.ndarray]:
    """The standing start before training: the first of ``start_candidates`` (``choose_start`` picks among them
    once the network is trained). A still history with the mean posture and zero joint velocities is no state the
    data holds (standing people sway): from it the network does not start to walk; nor from an idling person's
    posture (0.00 m/s under a held forward stick)."""
    return start_candidates(samples, 1)[0]


def choose_start(model: MANN, samples: Samples, robot) -> dict:
    """Set ``model``'s start to the one of ``start_candidates`` whose generator scores best on ``START_SCENARIOS``
    (closed loop: held sticks, no recorded data); returns the scores. The median start of all directions is no
    good once Ponton's bent-knee starts are in the data: from it one network stood under every stick (0.00 m/s
    forward), from a Bandai Namco forward start the same network walked at 0.45-0.49 m/s."""
    from model_zoo.mann.closed_loop import closed_loop, score
    from model_zoo.mann.inference import NumpyMANN

    net, scores = NumpyMANN(model), []
    candidates = start_candidates(samples)
    for joints, velocities in candidates:
        net.start_joints, net.start_joint_velocities = joints.astype(np.float32), velocities.astype(np.float32)
        scores.append(score(closed_loop(net, robot, START_SCENARIOS)))
    best = int(np.argmin(scores))
    model.set_start(*candidates[best])
    return {"start_scores": scores, "start_chosen": best}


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
    draw = balanced_weights(sample_types(train_set.x), cfg.type_balance) if cfg.type_balance else None
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.learning_rate, fused=True)
    log, start, seen = TrainingLog(), time.perf_counter(), 0
    model.train()
    for epoch in range(cfg.epochs):
        order = torch.as_tensor(rng.permutation(len(x)) if draw is None else rng.choice(len(x), len(x), p=draw))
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
        "sources": _source_licences(root),
        "train_samples": len(train_set),
        "test_samples": len(test_set),
        "test_episodes": sorted({int(e) for e in test_set.episode}),
        "test_clips": sorted({e.clip for e in episodes if e.index in set(test_set.episode.tolist())}),
    }
    from hub.robots.icub import ICub

    robot = ICub(root / URDF_FILE)
    starts = [choose_start(model, train_set, robot) for model, _ in runs]
    info["start"] = starts[0]
    if cfg.candidates == 1:
        return *runs[0], info
    checks = [{**_closed_loop_check(model, robot), **start} for (model, _), start in zip(runs, starts)]
    best = int(np.argmin([c["closed_loop_score"] for c in checks]))
    info["candidates"] = [{"seed": cfg.seed + k, **c} for k, c in enumerate(checks)]
    info["chosen_seed"], info["start"] = cfg.seed + best, starts[best]
    return *runs[best], info


def _source_licences(root: Path) -> dict[str, str]:
    """{source name: licence} of the dataset at ``root``, for the card."""
    import json

    from hub.constants import MOTIONHUB_META_FILE

    meta = json.loads((root / MOTIONHUB_META_FILE).read_text())
    return {s["key"]: s["licence"] for s in meta.get("sources", {}).values()}


def _candidate_progress(progress: Callable | None, k: int, candidates: int) -> Callable | None:
    """Candidate ``k``'s steps as part of all the candidates' (``model_zoo.registry.Progress``)."""
    if progress is None:
        return None
    return lambda done, total, loss=None: progress(k * total + done, candidates * total, loss)


def _closed_loop_check(model: MANN, robot) -> dict:
    from model_zoo.mann.closed_loop import closed_loop, score
    from model_zoo.mann.inference import NumpyMANN

    figures = closed_loop(NumpyMANN(model), robot)
    return {"closed_loop_score": score(figures), "closed_loop": figures}
