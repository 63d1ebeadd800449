"""MANN configurations: the paper's (ADHERENT section III-C and its released code, notes section 6) and a CPU budget one.

``split``: ``episodes`` (whole episodes held out with their mirrors, ``test_clips``: a forward walk, a turn and a
start-stop) or ``tail`` (the paper's: the last ``tail_fraction`` of the concatenated samples, which leaks the
neighbouring frames of the same take into the test set; kept for comparison). The budget preset keeps the
architecture and the optimiser, trains 10 epochs (the first AdamWR period) instead of 150, and uses no dropout
instead of the paper's 0.3: chosen on a validation split of training clips (``benchmarks/tune_mann.py``; the test
clips touched neither training nor the choice), one-step joint RMSE 9.20 deg with dropout 0.3, 5.54 with 0.3 on the
hidden layers only, 3.29 with none. With our 62 k training samples (the paper had about 427 k) the input dropout
keeps the network from carrying the previous frame's joints through.

Variants: ``episodes`` (the default, the generator's checkpoint), ``tail`` (the paper's split) and ``residual``: the
joint positions predicted as a change from the previous frame's (``residual="positions"``, a departure from the
paper) with the paper's dropout 0.3, chosen on the same validation split (1.45 deg one-step against 1.60 without
dropout and 3.29 for the plain network) but a poor generator (model_zoo/mann/README.md), hence not the default.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

from hub.errors import ConfigError, UnknownNameError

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
    residual: blocks of y predicted as a change from x's previous frame (``modeling.RESIDUALS``): ``none`` (the
        paper), ``positions`` (joint positions), ``positions+velocities`` (and joint velocities).
    learning_rate: AdamW's initial rate, cosine-annealed with warm restarts.
    weight_decay: AdamWR's normalised weight decay (scaled by sqrt(1 / (batches per epoch x T_i))).
    restart_epochs: T_e, the first period (epochs); restart_mult: T_mult.
    batch_size, epochs, seed: the training run.
    test_clips: held-out clips (with their mirrors) for ``split="episodes"``.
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
    )
    tail_fraction: float = 0.02

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise UnknownNameError(f"split must be one of {SPLITS}, got {self.split!r}")
        if self.residual not in RESIDUALS:
            raise UnknownNameError(f"residual must be one of {tuple(RESIDUALS)}, got {self.residual!r}")
        if self.experts < 1 or self.epochs < 1 or self.batch_size < 1 or not 0 <= self.dropout < 1:
            raise ConfigError(f"experts, epochs and batch_size must be >= 1 and dropout in [0, 1): {self}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, config: dict) -> MannConfig:
        """The config of a saved checkpoint (its config.json)."""
        known = {f.name for f in fields(cls)}
        unknown = set(config) - known
        if unknown:
            raise ConfigError(f"unknown MANN config keys {sorted(unknown)} (config.json of a checkpoint)")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in config.items()})


PRESETS = {
    "paper": MannConfig(),
    "budget": MannConfig(epochs=10, dropout=0.0),
}


def preset(name: str, variant: str = "episodes", **overrides) -> MannConfig:
    if name not in PRESETS:
        raise UnknownNameError(f"unknown preset {name!r}; available: {', '.join(PRESETS)}")
    if variant not in VARIANT_SETTINGS:
        raise UnknownNameError(f"unknown variant {variant!r}; available: {', '.join(VARIANTS)}")
    return replace(PRESETS[name], **{**VARIANT_SETTINGS[variant], **overrides})


def repo_id(variant: str) -> str:
    """``motionhub/mann-icub`` (episodes held out; the generator's), ``motionhub/mann-icub-tail`` (the paper's tail
    split), ``motionhub/mann-icub-residual`` (the residual network, episodes held out)."""
    return "motionhub/mann-icub" if variant == "episodes" else f"motionhub/mann-icub-{variant}"


def variant_of(config: MannConfig) -> str:
    """The variant a config trains: ``residual`` for a residual network, else its split."""
    return "residual" if config.residual != "none" else config.split
