"""Dog Code configurations: the paper's (section 5) and a CPU budget one, for each Table 1 variant.

``variant``: ``ours`` (R + shared FSQ codebook), ``nocb`` (no FSQ: the encoders' outputs are used
as they are), ``nor`` (no R: the human's leg or arm rotations go into E^I directly), ``nornocb``.

Rates (choice, from section 5.0.1): windows of 60 frames at 20 fps (3 s) for the human side; the
dog mocap (60 fps) is "slowed down by a factor of three", i.e. its 60 fps frames are read as 20 fps
frames, so a dog window is 1 s of real dog motion (``dog_slowdown`` 3; 1 reads every third frame,
each of the three phases, so that a window is 3 s of dog motion). Mapped dog motion comes out at 20 fps.

The budget preset keeps the architecture's shape (kernel 11, strides, L = 3, n = 4, the losses) and
the optimiser with narrower layers, a smaller batch, fewer steps and twice the learning rate (chosen on a validation
split, ``PRESETS``); its figures are in ``model_zoo/dogcode/README.md``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from hub.errors import ConfigError, UnknownNameError
from model_zoo.configs import config_from_dict, from_preset

__all__ = ["DogCodeConfig", "PRESETS", "VARIANTS", "preset"]

VARIANTS = ("ours", "nocb", "nor", "nornocb")
DOG_BEHAVIOURS = (
    "standing",
    "walking",
    "trotting",
    "running",
    "sitting",
    "paw_raising",
)  # the paper's locomotion, idle, sitting and paw raising, as measured per frame (hub.datasets.dog_mocap.behaviours)


@dataclass(frozen=True)
class DogCodeConfig:
    variant: str = "ours"
    window: int = 60
    overlap: int = 10
    fps: int = 20
    dog_slowdown: int = 3
    kernel: int = 11
    encoder_hidden: int = 128
    decoder_hidden: int = 256
    levels: int = 3  # L
    latent: int = 4  # n, per chain
    discriminator_hidden: tuple[int, ...] = (128, 64, 32)
    chain_dim: int = 24  # 4 joints x 6D per front leg
    rear_dim: int = 69  # Hips, Spine, Spine1, rear legs, tail: 11 joints x 6D + hips position
    learning_rate: float = 1e-4
    batch_size: int = 64
    steps: int = 100_000  # generator + discriminator steps of the joint autoencoders (alternating)
    rear_steps: int = 40_000
    # The FK and end-effector MSEs are in m^2 (paw errors of centimetres: 1e-3), the rotations' normalised (about 0.3):
    # with equal weights the mapped paws did not follow R's at all (height correlation 0.03 on a walk); ee 100 ties
    # them to R's with the GMM scores of before, ee 200 broke D^Qrear (model_zoo/dogcode/README.md). ground (ours, not
    # the paper's: the front paws' heights above the lowest paw against R's, training.py) 1000 keeps the networks' own
    # step timing (validation synchrony 0.61 -> 0.93); 2000 and 3000 won over the discriminators (half-pose GMM 9.6 ->
    # 15.8, 39.3). Its price was D^Q's (the autoencoder steps): with standing and sitting clips in the validation
    # split, the term in D^Qrear's steps (rear_ground) is what keeps the timing, so ground 100, rear_ground 1000
    # (synchrony 0.92 / 0.92 | 0.82 / 0.94 -> 0.90 / 0.90 | 0.80 / 0.94, half-pose GMM 12.38 -> 10.24; seeds 1 and 2:
    # 14.16, 15.24; benchmarks/README.md).
    weights: dict = field(
        default_factory=lambda: {
            "rec": 1.0,
            "fk": 10.0,
            "ee": 100.0,
            "lc": 0.1,
            "adv": 0.1,
            "ground": 100.0,
            "rear_ground": 1000.0,
        }
    )
    seed: int = 0
    dog_behaviours: tuple[str, ...] = DOG_BEHAVIOURS  # D^Q: the dog windows all of whose frames do one of these
    test_clips: tuple[str, ...] = (
        "cmu_subject14/14_30",
        "bandai_namco/dataset-2/dataset-2_walk_normal_001",
        "bandai_namco/dataset-2/dataset-2_walk-turn-left_normal_001",
        "reactidle/003_genuine",
    )
    # Walking styles of human-vr-tracks (Bandai Namco's ``style``) held out of D^H with all their clips: a new user's
    # way of walking, reported beside the test clips (``eval run dogcode-table1``).
    test_styles: tuple[str, ...] = ("feminine",)

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise UnknownNameError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        if self.dog_slowdown not in (1, 3):
            raise ConfigError(f"dog_slowdown must be 1 or 3 (the dog mocap's 60 fps over 20), got {self.dog_slowdown}")

    @property
    def uses_codebook(self) -> bool:
        return self.variant in ("ours", "nor")

    @property
    def uses_retargeter(self) -> bool:
        return self.variant in ("ours", "nocb")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, config: dict) -> DogCodeConfig:
        """The config of a saved model (its config.json also holds the model's ``skeleton`` and ``input_dim``)."""
        return config_from_dict(cls, config, method="Dog Code", also=("skeleton", "input_dim"))


PRESETS = {
    "paper": DogCodeConfig(),
    # Minutes on 2 CPU cores: narrower convolutions (the paper's 128 / 256 units cost 0.6 s per step
    # here), a smaller batch, fewer steps; kernel, strides, FSQ, losses and optimiser as the paper.
    # Learning rate and D^Qrear's steps chosen along training on the validation split over seeds 0, 1, 2
    # (benchmarks/tune_dogcode.py --with-idle --every 100; half / full pose, mean and range): 1e-4 with 600 D^Qrear
    # steps 13.21 (10.24-15.24) / 28.92 (26.87-30.96); 2e-4 with 200 10.28 (8.22-12.42) / 25.82 (24.71-26.69). D^Qrear's
    # first 100-200 steps bring the timing (networks alone 0.88-0.97), its later ones make the full pose less dog-like.
    # The figures still move with the seed (model_zoo/dogcode/README.md, "Seeds"): seed 2 is, of 0, 1 and 2, the best
    # on the validation split by the full pose (24.71 / 26.06 / 26.69 for 2 / 0 / 1; the rule that chose 0 before).
    "budget": DogCodeConfig(
        encoder_hidden=64, decoder_hidden=96, batch_size=32, learning_rate=2e-4, steps=1_600, rear_steps=200, seed=2
    ),
}


def preset(name: str, variant: str = "ours", **overrides) -> DogCodeConfig:
    return from_preset(PRESETS, name, variant=variant, **overrides)
