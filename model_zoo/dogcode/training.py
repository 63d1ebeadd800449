"""Training Dog Code (paper section 4): the joint autoencoders, then D^Qrear with them frozen.

Losses per generator step, for both directions (I -> Q shown; Q -> I is symmetric):
reconstruction of rotations (normalised) and of FK positions (eq. 3), front-paw end-effector
positions of m^I against m^{I->Q} (eq. 4), latent consistency ||E^I(m^I) - E^Q(m^{I->Q})||_1 (eq. 5),
and the adversarial loss of the per-frame discriminator (eq. 6); the discriminators are updated on
the alternate steps (eq. 7). Then D^Qrear decodes E^Q's codes of real dog windows into the rear body
(reconstruction) and, from E^I's codes, full poses that C^Qrear judges (adversarial).

FK positions are of each front-leg chain (Arm, ForeArm, Hand, paw tip) relative to its scapula joint,
with the rest of the dog in its neutral pose; for NoR the intermediate domain's chain is the human's
leg or arm on the canonical skeleton, scaled by R's size ratio, so the end-effector loss compares
lengths of the same order. Choice: loss weights ``DogCodeConfig.weights`` (the paper gives none).

Ours beside the paper (``weights["ground"]``, 0 turns it off; ``weights["rear_ground"]``, its weight in D^Qrear's
steps, the same unless given; the variants with R only): the *ground* term, the
squared difference between the front paw tips' heights above the lowest of the four paw tips in the mapped whole
dog (FK of the full pose) and in R's (its front legs on the neutral body). A paw is down when it is within 2.4 cm of
the ground, so the step timing a user sees rests on that height, which the end-effector loss (3D, relative to the
scapula, with the rest of the body neutral) weighs little and D^Qrear, which pitches and lifts the body under the
front legs, never saw. In the autoencoder steps the mapped front legs stand on the neutral body; in D^Qrear's steps
on D^Qrear's own rear body (D^Q frozen), so that it learns to carry the front paws' contacts.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from hub.dog import PAW_TIPS
from hub.human_body import canonical_human
from hub.kinematics_torch import forward_kinematics_rot6d
from hub.rotations_torch import rot6d_to_matrix as rot6d_to_matrix_t
from hub.skeleton import Skeleton
from model_zoo.dogcode.configuration import DogCodeConfig
from model_zoo.dogcode.data import (
    HUMAN_LEGS,
    DogData,
    front_columns,
    intermediate_windows,
    load_dog,
    load_human,
    rear_columns,
)
from model_zoo.dogcode.modeling import DogCode
from model_zoo.dogcode.retargeter import FRONT_CHAINS, Retargeter

__all__ = ["ChainFK", "PawHeights", "Trainer", "TrainingLog", "prepare", "train"]

log = logging.getLogger("motionhub.dogcode")


class ChainFK:
    """Positions (..., 2, 4, 3) of both chains' joints below their root, from (..., 48) 6D rotations."""

    def __init__(self, parent_world: np.ndarray, offsets: np.ndarray) -> None:
        self.parent = torch.as_tensor(parent_world, dtype=torch.float32)  # (2, 3, 3)
        self.offsets = torch.as_tensor(offsets, dtype=torch.float32)  # (2, 4, 3): the child offsets of the 4 joints

    def __call__(self, rot6d: torch.Tensor) -> torch.Tensor:
        mats = rot6d_to_matrix_t(rot6d.reshape(*rot6d.shape[:-1], 2, 4, 6))
        world = self.parent.expand(*mats.shape[:-3], 3, 3)
        pos = torch.zeros(*mats.shape[:-3], 3, dtype=rot6d.dtype)
        out = []
        for k in range(4):
            world = world @ mats[..., k, :, :]
            pos = pos + (world @ self.offsets[:, k, :, None])[..., 0]
            out.append(pos)
        return torch.stack(out, dim=-2)


class PawHeights:
    """The paw tips' heights (..., 4) above the lowest of them, of whole dog poses assembled from front legs (..., 48)
    and the rear body (..., 69) on the neutral pose (neck and head), by differentiable FK."""

    def __init__(self, skeleton: Skeleton, names: list[str], neutral: np.ndarray) -> None:
        self.skeleton = skeleton
        self.front, self.rear = (torch.as_tensor(c(names)) for c in (front_columns, rear_columns))
        self.neutral = torch.as_tensor(neutral, dtype=torch.float32)
        self.rotating = torch.as_tensor(np.flatnonzero(skeleton.rotating))
        self.identity = torch.tensor([1.0, 0.0, 0.0, 0.0, 1.0, 0.0])  # the 6D of no rotation, for the end sites
        self.tips = [skeleton.index(n) for n in PAW_TIPS]

    def __call__(self, front: torch.Tensor, rear: torch.Tensor | None = None) -> torch.Tensor:
        """``rear`` None: the neutral rear body."""
        pose = self.neutral.expand(*front.shape[:-1], -1).index_copy(-1, self.front, front)
        if rear is not None:
            pose = pose.index_copy(-1, self.rear, rear)
        rot6d = self.identity.expand(*pose.shape[:-1], self.skeleton.num_joints, 6)
        rot6d = rot6d.index_copy(-2, self.rotating, pose[..., :-3].reshape(*pose.shape[:-1], -1, 6))
        z = forward_kinematics_rot6d(self.skeleton, rot6d, pose[..., -3:])[0][..., self.tips, 2]
        return z - z.min(-1, keepdim=True).values


def dog_chain_fk(retargeter: Retargeter) -> ChainFK:
    sk = retargeter.skeleton
    parents = np.stack([retargeter.world0[sk.parents[sk.index(FRONT_CHAINS[s][0])]] for s in ("left", "right")])
    offsets = np.stack(
        [
            [sk.offsets[sk.index(c)] for c in (*FRONT_CHAINS[s][1:], FRONT_CHAINS[s][3] + "_end")]
            for s in ("left", "right")
        ]
    )
    return ChainFK(parents, offsets)


def human_chain_fk(scale: float) -> ChainFK:
    canon = canonical_human()
    offsets = (
        np.stack(
            [
                [canon.offsets[canon.index(f"{side}{p}")] for p in (*HUMAN_LEGS[1:], "Toe_end")]
                for side in ("Left", "Right")
            ]
        )
        * scale
    )
    return ChainFK(np.stack([np.eye(3)] * 2), offsets)


@dataclass
class TrainingLog:
    steps: list[int] = field(default_factory=list)
    losses: list[dict] = field(default_factory=list)
    seconds: float = 0.0

    def summary(self) -> dict:
        """What ``training.json`` keeps: the losses of the first and the last generator step."""
        return {"first_losses": self.losses[0], "last_losses": _last_generator_losses(self)}


class Trainer:
    """One Dog Code model and its data; ``step_autoencoders`` / ``step_rear`` run single updates."""

    def __init__(self, cfg: DogCodeConfig, dog: DogData, intermediate: np.ndarray, retargeter: Retargeter) -> None:
        torch.manual_seed(cfg.seed)
        self.cfg, self.rng = cfg, np.random.default_rng(cfg.seed)
        self.q = torch.as_tensor(dog.front, dtype=torch.float32)
        self.rear = torch.as_tensor(dog.rear, dtype=torch.float32)
        self.i = torch.as_tensor(intermediate, dtype=torch.float32)
        self.model = DogCode(cfg.to_dict(), dog.skeleton.to_dict(), input_dim=self.i.shape[-1])
        self.model.set_normalisation(
            self.i.reshape(-1, self.i.shape[-1]),
            self.q.reshape(-1, 48),
            self.rear.reshape(-1, cfg.rear_dim),
            torch.as_tensor(dog.neutral, dtype=torch.float32),
        )
        self.fk_q = dog_chain_fk(retargeter)
        self.fk_i = self.fk_q if cfg.uses_retargeter else human_chain_fk(retargeter.scale)
        self.ground = cfg.weights.get("ground", 0.0) if cfg.uses_retargeter else 0.0
        self.rear_ground = cfg.weights.get("rear_ground", self.ground) if cfg.uses_retargeter else 0.0
        self.heights = PawHeights(dog.skeleton, dog.names, dog.neutral)
        m = self.model
        ae = [
            *m.intermediate.encoders.parameters(),
            *m.intermediate.decoder.parameters(),
            *m.dog.encoders.parameters(),
            *m.dog.decoder.parameters(),
        ]
        self.opt_ae = torch.optim.Adam(ae, lr=cfg.learning_rate)
        self.opt_disc = torch.optim.Adam(
            [*m.intermediate.discriminator.parameters(), *m.dog.discriminator.parameters()], lr=cfg.learning_rate
        )
        self.opt_rear = torch.optim.Adam(m.rear_decoder.parameters(), lr=cfg.learning_rate)
        self.opt_rear_disc = torch.optim.Adam(m.rear_discriminator.parameters(), lr=cfg.learning_rate)

    def _batch(self, data: torch.Tensor) -> torch.Tensor:
        return data[torch.as_tensor(self.rng.integers(0, len(data), self.cfg.batch_size))]

    def _norm(self, x: torch.Tensor, key: str) -> torch.Tensor:
        return (x - getattr(self.model, f"{key}_mean")) / getattr(self.model, f"{key}_std")

    def _denorm(self, x: torch.Tensor, key: str) -> torch.Tensor:
        return x * getattr(self.model, f"{key}_std") + getattr(self.model, f"{key}_mean")

    def _forward(self, mi: torch.Tensor, mq: torch.Tensor) -> dict:
        m = self.model
        xi, xq = self._norm(mi, "i"), self._norm(mq, "q")
        zi, zq = m.intermediate.encode(xi), m.dog.encode(xq)
        return {
            "xi": xi,
            "xq": xq,
            "zi": zi,
            "zq": zq,
            "xi_hat": m.intermediate.decode(zi),
            "xq_hat": m.dog.decode(zq),
            "xiq": m.dog.decode(zi),
            "xqi": m.intermediate.decode(zq),
        }

    def autoencoder_losses(self, mi: torch.Tensor, mq: torch.Tensor) -> dict:
        m, w, o = self.model, self.cfg.weights, self._forward(mi, mq)
        miq, mqi = self._denorm(o["xiq"], "q"), self._denorm(o["xqi"], "i")
        fk_i, fk_q = self.fk_i(mi), self.fk_q(mq)
        losses = {
            "rec": F.mse_loss(o["xi_hat"], o["xi"]) + F.mse_loss(o["xq_hat"], o["xq"]),
            "fk": F.mse_loss(self.fk_i(self._denorm(o["xi_hat"], "i")), fk_i)
            + F.mse_loss(self.fk_q(self._denorm(o["xq_hat"], "q")), fk_q),
            "ee": F.mse_loss(self.fk_q(miq)[..., 3, :], fk_i[..., 3, :])
            + F.mse_loss(self.fk_i(mqi)[..., 3, :], fk_q[..., 3, :]),
            "lc": F.l1_loss(m.dog.encode(o["xiq"]), o["zi"]) + F.l1_loss(m.intermediate.encode(o["xqi"]), o["zq"]),
            "adv": _bce(m.dog.discriminator(o["xiq"]), 1.0) + _bce(m.intermediate.discriminator(o["xqi"]), 1.0),
        }
        if self.ground:
            losses["ground"] = self._ground_loss(miq, mi)
        losses["total"] = sum(w[k] * v for k, v in losses.items())
        return losses

    def _ground_loss(self, front: torch.Tensor, intermediate: torch.Tensor, rear: torch.Tensor | None = None):
        """The front paws' heights above the lowest paw, mapped (``rear`` None: on the neutral body) against R's."""
        with torch.no_grad():
            target = self.heights(intermediate)[..., :2]
        return F.mse_loss(self.heights(front, rear)[..., :2], target)

    def discriminator_loss(self, mi: torch.Tensor, mq: torch.Tensor) -> torch.Tensor:
        m = self.model
        with torch.no_grad():
            o = self._forward(mi, mq)
        return (
            _bce(m.dog.discriminator(o["xq"]), 1.0)
            + _bce(m.dog.discriminator(o["xiq"]), 0.0)
            + _bce(m.intermediate.discriminator(o["xi"]), 1.0)
            + _bce(m.intermediate.discriminator(o["xqi"]), 0.0)
        )

    def step_autoencoders(self, step: int) -> dict:
        mi, mq = self._batch(self.i), self._batch(self.q)
        if step % 2 == 0:
            losses = self.autoencoder_losses(mi, mq)
            self.opt_ae.zero_grad()
            losses["total"].backward()
            self.opt_ae.step()
            return {k: float(v.detach()) for k, v in losses.items()}
        loss = self.discriminator_loss(mi, mq)
        self.opt_disc.zero_grad()
        loss.backward()
        self.opt_disc.step()
        return {"disc": float(loss.detach())}

    def rear_losses(self, mi: torch.Tensor, mq: torch.Tensor, rear: torch.Tensor) -> dict:
        m = self.model
        with torch.no_grad():
            zq, zi = m.dog.encode(self._norm(mq, "q")), m.intermediate.encode(self._norm(mi, "i"))
            front_iq = m.dog.decode(zi)
        rec = F.mse_loss(m.rear_decoder(zq).transpose(1, 2), self._norm(rear, "rear"))
        rear_iq = m.rear_decoder(zi).transpose(1, 2)
        fake = torch.cat([front_iq, rear_iq], dim=-1)
        adv = _bce(m.rear_discriminator(fake), 1.0)
        losses = {"rear_rec": rec, "rear_adv": adv, "total": rec + self.cfg.weights["adv"] * adv, "fake": fake.detach()}
        if self.rear_ground:
            losses["rear_ground"] = self._ground_loss(self._denorm(front_iq, "q"), mi, self._denorm(rear_iq, "rear"))
            losses["total"] = losses["total"] + self.rear_ground * losses["rear_ground"]
        return losses

    def step_rear(self, step: int) -> dict:
        idx = torch.as_tensor(self.rng.integers(0, len(self.q), self.cfg.batch_size))
        mq, rear, mi = self.q[idx], self.rear[idx], self._batch(self.i)
        losses = self.rear_losses(mi, mq, rear)
        if step % 2 == 0:
            self.opt_rear.zero_grad()
            losses["total"].backward()
            self.opt_rear.step()
            return {k: float(v.detach()) for k, v in losses.items() if k != "fake"}
        real = torch.cat([self._norm(mq, "q"), self._norm(rear, "rear")], dim=-1)
        loss = _bce(self.model.rear_discriminator(real), 1.0) + _bce(self.model.rear_discriminator(losses["fake"]), 0.0)
        self.opt_rear_disc.zero_grad()
        loss.backward()
        self.opt_rear_disc.step()
        return {"rear_disc": float(loss.detach())}

    def fit(self, progress=None) -> TrainingLog:
        record, start = TrainingLog(), time.perf_counter()
        total = self.cfg.steps + self.cfg.rear_steps
        for step in range(total):
            losses = self.step_autoencoders(step) if step < self.cfg.steps else self.step_rear(step - self.cfg.steps)
            if step % 100 == 0 or step == total - 1:
                record.steps.append(step)
                record.losses.append(losses)
                log.info("step %d/%d %s", step, total, " ".join(f"{k} {v:.4f}" for k, v in losses.items()))
            if progress is not None:
                progress(step + 1, total, losses.get("total"))
        record.seconds = time.perf_counter() - start
        return record


def _bce(logits: torch.Tensor, target: float) -> torch.Tensor:
    return F.binary_cross_entropy_with_logits(logits, torch.full_like(logits, target))


def prepare(cfg: DogCodeConfig, dog_root: Path, human_root: Path) -> tuple[Trainer, dict]:
    """Load the data and build the trainer; also what it trains on."""
    dog = load_dog(dog_root, cfg)
    retargeter = Retargeter(dog.skeleton, dog.neutral)
    clips = load_human(human_root, cfg)
    intermediate = intermediate_windows(clips, retargeter, cfg)
    info = {
        "dog_windows": len(dog.front),
        "intermediate_windows": len(intermediate),
        "human_clips": [c.clip for c in clips],
    }
    return Trainer(cfg, dog, intermediate, retargeter), info


def train(cfg: DogCodeConfig, dog_root: Path, human_root: Path, progress=None) -> tuple[DogCode, TrainingLog, dict]:
    """Load the data, train, and return the model, its loss log and what it was trained on."""
    trainer, info = prepare(cfg, dog_root, human_root)
    record = trainer.fit(progress)
    return trainer.model, record, {**info, "seconds": record.seconds}


def _last_generator_losses(record: TrainingLog) -> dict:
    for losses in reversed(record.losses):
        if "rec" in losses:
            return losses
    return record.losses[-1]
