"""MANN configurations: the paper's (ADHERENT section III-C and its released code, notes section 6) and a CPU budget one.

``split``: ``episodes`` (whole episodes held out with their mirrors, ``test_clips``: a forward walk, a turn and a
start-stop) or ``tail`` (the paper's: the last ``tail_fraction`` of the concatenated samples, which leaks the
neighbouring frames of the same take into the test set; kept for comparison).

The budget preset keeps the architecture and the optimiser, trains 10 epochs (the first AdamWR period) instead of
150, keeps the paper's dropout 0.3 on the input x but none on the hidden layers, and trains ``candidates`` = 3
networks (seeds 23456, 23457, 23458), keeping the one whose generator does best on the closed-loop check
(``closed_loop``: held joypad sticks from standing; no recorded data, so the test clips stay out of the choice). All
chosen on a validation split of training clips (``benchmarks/tune_mann.py``; the test clips touched neither training
nor the choice), by what the generator does, not by the one-step error:

- one-step joint RMSE: 9.20 deg with dropout 0.3 everywhere, 5.54 on the hidden layers only, 3.29 with none; the
  network without dropout carries the previous frame's joints through (shuffling the future trajectory of training
  inputs moves its predicted joints by 0.05 std, shuffling the previous joints by 1.3), so it walks by its own
  dynamics: by seed alone, 0.01, 0.42 or 0.60 m/s under a held forward stick (closed-loop scores 1.65, 0.44, 1.49);
- with input dropout 0.3 the commands steer it (both seeds tried walk at 0.36-0.44 m/s and turn both ways) but,
  without standing in the data, it never stands still (0.29-0.45 m/s held idle); with ReActIdle's standing in
  icub-retargets and the start state a real start (``training.start_state``) it walks at 0.41, turns at -11 / +12
  deg/s, stands still (0.000 m/s) and stops (0.001 m/s), but does not walk off again once it has stopped (0.001
  m/s on the restart): score 0.48, one-step 9.15 deg, the checkpoint's recipe;
- not taken: 1 deg of noise on the previous joints (0.95, 1.99), the previous joint velocities dropped for half the
  samples (2.02), a rollout fine-tuning on windows of 8 frames fed their own joints (froze: 0.01 m/s forward).

Variants: ``episodes`` (the default, the generator's checkpoint), ``tail`` (the paper's split) and ``residual``: the
joint positions predicted as a change from the previous frame's (``residual="positions"``, a departure from the
paper) with the paper's dropout 0.3, chosen on the same validation split (1.45 deg one-step against 1.60 without
dropout and 3.29 for the plain network) but a poor generator (model_zoo/mann/README.md), hence not the default.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from hub.errors import ConfigError, UnknownNameError
from model_zoo.configs import config_from_dict, from_preset

__all__ = ["MannConfig", "PRESETS", "RESIDUALS", "SPLITS", "VARIANTS", "preset", "repo_id", "variant_of"]

SPLITS = ("episodes", "tail")
# variant -> what it sets over the preset: the default (episodes held out), the paper's tail split, and the residual
# network that meets the paper's one-step figure but generates worse (module docstring)
VARIANT_SETTINGS = {
    "episodes": {},
    "tail": {"split": "tail"},
    "residual": {"residual": "positions", "dropout": 0.3},
}
VARIANTS = tuple(VARIANT_SETTINGS)
RESIDUALS = {  # the blocks (of y, of x: features.Y_SLICES / X_SLICES names) carried over from the previous frame
    "none": (),
    "positions": (("joints", "joints"),),
    "positions+velocities": (("joints", "joints"), ("joint_velocities", "joint_velocities")),
}


@dataclass(frozen=True)
class MannConfig:
    """Attributes:
    split: ``episodes`` or ``tail`` (module docstring).
    experts: K, the expert weight sets blended by the gating network.
    gating_hidden: units of the gating network's two hidden layers.
    hidden: units of the motion prediction network's two hidden layers.
    dropout: on the input and hidden activations of both networks (keep probability 0.7 in the paper).
    input_dropout: on the input x alone, where it differs from ``dropout`` (None: the same).
    joint_noise_deg: the std (deg) of Gaussian noise on x's previous-frame joints in training (the target stays the
        recorded frame), so that the network learns to pull a drifting joint back rather than carry it on.
    type_balance: how training batches weigh the walking types of ``data.sample_types`` (standing, turning in place,
        forward, diagonal, sideways, backward): each sample is drawn with probability proportional to its type's
        count to the power ``-type_balance``; 0 (the paper) draws every sample alike, 1 every type alike (a
        departure, ours: sideways walking is under 2 % of the samples).
    residual: blocks of y predicted as a change from x's previous frame (``modeling.RESIDUALS``): ``none`` (the
        paper), ``positions`` (joint positions), ``positions+velocities`` (and joint velocities).
    candidates: networks trained from the seeds ``seed``, ``seed + 1``, ...; the one whose generator scores best on
        the closed-loop check (``closed_loop``: held joypad sticks, no recorded data) is kept; 1: one network, no
        check (a departure from the paper where > 1, ``training.train``).
    learning_rate: AdamW's initial rate, cosine-annealed with warm restarts.
    weight_decay: AdamWR's normalised weight decay (scaled by sqrt(1 / (batches per epoch x T_i))).
    restart_epochs: T_e, the first period (epochs); restart_mult: T_mult.
    batch_size, epochs, seed: the training run.
    test_clips: held-out clips (with their mirrors) for ``split="episodes"``: a forward walk, a turn, a start-stop,
        a backward walk, a diagonal one and Ponton's left side-step bout (its mirror steps right; the right bout and
        its mirror stay in training, the only other sustained side-stepping there is).
    tail_fraction: the test share for ``split="tail"``.
    """

    split: str = "episodes"
    experts: int = 4
    gating_hidden: int = 32
    hidden: int = 512
    dropout: float = 0.3
    input_dropout: float | None = None
    residual: str = "none"
    joint_noise_deg: float = 0.0
    type_balance: float = 0.0
    candidates: int = 1
    learning_rate: float = 1e-4
    weight_decay: float = 2.5e-3
    restart_epochs: int = 10
    restart_mult: int = 2
    batch_size: int = 32
    epochs: int = 150
    seed: int = 23456
    test_clips: tuple[str, ...] = (
        "bandai_namco/dataset-2/dataset-2_walk_normal_001",
        "bandai_namco/dataset-2/dataset-2_walk-turn-left_normal_001",
        "cmu_subject131/131_02",
        "bandai_namco/dataset-1-takes/dataset-1_walk-back_happy_001",
        "bandai_namco/dataset-1-takes/dataset-1_walk-left_not-confident_001",
        "ponton_xsens_vr/locomotion_squat_vr_mid/065.5-071.0s",
    )
    tail_fraction: float = 0.02

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise UnknownNameError(f"split must be one of {SPLITS}, got {self.split!r}")
        if self.residual not in RESIDUALS:
            raise UnknownNameError(f"residual must be one of {tuple(RESIDUALS)}, got {self.residual!r}")
        if not 0.0 <= self.type_balance <= 1.0:
            raise ConfigError(f"type_balance must be in [0, 1], got {self.type_balance}")
        if self.candidates < 1:
            raise ConfigError(f"candidates must be >= 1, got {self.candidates}")
        if self.experts < 1 or self.epochs < 1 or self.batch_size < 1 or not 0 <= self.dropout < 1:
            raise ConfigError(f"experts, epochs and batch_size must be >= 1 and dropout in [0, 1): {self}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, config: dict) -> MannConfig:
        """The config of a saved checkpoint (its config.json)."""
        return config_from_dict(cls, config, method="MANN")


PRESETS = {
    "paper": MannConfig(),
    "budget": MannConfig(epochs=10, dropout=0.0, input_dropout=0.3, candidates=3),
}


def preset(name: str, variant: str = "episodes", **overrides) -> MannConfig:
    if variant not in VARIANT_SETTINGS:
        raise UnknownNameError(f"unknown variant {variant!r}; available: {', '.join(VARIANTS)}")
    return from_preset(PRESETS, name, **{**VARIANT_SETTINGS[variant], **overrides})


def repo_id(variant: str) -> str:
    """``motionhub/mann-icub`` (episodes held out; the generator's), ``motionhub/mann-icub-tail`` (the paper's tail
    split), ``motionhub/mann-icub-residual`` (the residual network, episodes held out)."""
    return "motionhub/mann-icub" if variant == "episodes" else f"motionhub/mann-icub-{variant}"


def variant_of(config: MannConfig) -> str:
    """The variant a config trains: ``residual`` for a residual network, else its split."""
    return "residual" if config.residual != "none" else config.split
