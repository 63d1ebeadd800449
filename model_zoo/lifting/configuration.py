"""Lifting configurations: STGNet (Imitation from Videos, section II.B) and the VideoPose3D baseline, paper and budget.

Variants (one checkpoint each): ``stgnet`` (N = 4 STG modules, receptive field 243 frames), the
ablation ``stgnet-n1`` .. ``stgnet-n3`` (Table I: N modules, receptive field 3^(N+1)) and ``videopose3d`` (Pavllo et
al. 2019: 4 residual blocks of dilated temporal convolutions, the same receptive field, keypoints, data and budget).

Presets:
- ``paper``: STGNet with 71 features per joint (16 x 71 = 1,136 channels, 16.0 M parameters at N = 4 with
  the camera rays' 8 input features a joint, 15.8 M with the screen's 5; the paper's Table I gives 15.6 M, its exact
  widths are not stated) and VideoPose3D with 1,024 channels (17.2 M with rays, 17.1 M with screens; Table II's
  17.0 M); 60,000 steps of batch 1,024, Adam with VideoPose3D's exponential decay; the model at the mocap's 60 fps.
- ``budget``: the model at 30 fps (the rate of the real animal videos we have; the 243 frames cover 8 s), 16
  features per joint (256 channels; about 1 M parameters each), no dropout, and windows of
  ``receptive_field + outputs - 1`` frames of which the ``outputs`` = 128 middle ones are supervised in one dense
  pass, 16 windows a step, 3,000 steps, and lambda_t = 0.1 (eq. 23 leaves the weights open): a CPU run of under
  20 minutes on 2 cores. Each departure chosen on a validation split of training clips under training cameras
  (``benchmarks/tune_lifting.py``, 240 s runs, one thread; the test clips and camera sectors touched neither):
  MPJPE 174 mm for the previous budget (dropout 0.25, one strided output per window, 256 windows a step), 143 mm
  without dropout, 108 mm with the dense 128-frame targets (a dense pass computes about 12 frame positions per
  supervised frame against 121 for a strided one), 83 mm with lambda_t = 0.1 (the root trajectory on the shared
  trunk took capacity from the pose); then along 2,000 steps of one thread each (``--steps``), 63.1 mm at 30 fps
  against 73.7 at 60 fps (a step sees twice the motion at the same cost). STGNet's and VideoPose3D's seed chosen
  on the validation split under held-out-sector cameras (``BUDGET_SEEDS``).
- ``cpu-long``: the budget's network for 20,000 steps (about 80 minutes here), for a user without a GPU.
- ``demo``: the budget stopped at 600 steps, what ``motionhub demo`` trains.

Every preset reads camera rays (``camera_input``; the paper's network read screen coordinates) and trains with
points lost as video loses them; the README says what each cost and gained on the validation split.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from hub.errors import ConfigError, UnknownNameError
from model_zoo.configs import config_from_dict, from_preset

__all__ = ["LiftingConfig", "PRESETS", "VARIANTS", "preset"]

VARIANTS = ("stgnet", "videopose3d", "stgnet-n1", "stgnet-n2", "stgnet-n3")


@dataclass(frozen=True)
class LiftingConfig:
    """Attributes:
    model: ``stgnet`` or ``videopose3d``.
    modules: N, STG modules (STGNet) or residual blocks (VideoPose3D); receptive field 3^(N+1).
    joint_features: STGNet's features per joint (channels = 16 x joint_features).
    channels: VideoPose3D's channels.
    dropout: after each activation (VideoPose3D: 0.25).
    fps: the rate the model runs at (the dog mocap's 60 fps; other inputs are resampled to it).
    steps, batch_size (windows per step), learning_rate, lr_decay (per 1,000 steps), seed: the training run.
    outputs: supervised frames per window (1: the strided form; more: a dense pass over a longer window).
    weights: lambda_p, lambda_t, lambda_b of eq. 23 (pose, trajectory, bone); squared_loss: the printed squares.
    jitter: std of the 2D noise added to training inputs, body scales (the tracker's residual error).
    test_clips: dog-mocap clips held out with their mirrors (walk, trot / run, sit-stand, turn, step-up jump).
    test_cameras: virtual cameras per held-out clip (from the held-out azimuth sectors, ``cameras.py``).
    test_flip: inference averages the prediction with that of the mirrored input (VideoPose3D's test-time
        augmentation; ``inference.lift_pixels``).
    camera_input: ``rays`` (each point's camera ray K^-1 [u, v, 1] with the user's or the default intrinsics, and
        whether each point was seen; ``cameras.ray_inputs``) or ``screen`` (VideoPose3D's screen normalisation, the
        checkpoints before the camera-aware input: a config.json without this key).
    fov_range_deg: the horizontal fields of view the training cameras are drawn from.
    focal_unknown_rate: the share of training windows whose rays use the default focal length, flagged as a guess,
        so that one checkpoint serves known and unknown cameras.
    missing_rate: per window, the chance of each point being lost for a stretch (occluded, undetected), and a
        quarter of it per point and frame (a low likelihood); points out of the image are lost as well.
    aim_offset: training cameras are turned by up to this share of their half field of view (the dog seen off
        the image's centre and, near the edge, partly out of it).
    bf16: the training's forward pass and loss under bfloat16 autocast (the weights, Adam and inference stay
        float32): 17 % less time a budget step on this CPU and no loss of accuracy measured on the validation split
        (README, "bf16"); off in every preset, whose seeds were chosen for float32 training.
    """

    model: str = "stgnet"
    modules: int = 4
    joint_features: int = 71
    channels: int = 1024
    dropout: float = 0.25
    fps: int = 60
    steps: int = 60_000
    batch_size: int = 1024
    outputs: int = 1
    learning_rate: float = 1e-3
    lr_decay: float = 0.95
    seed: int = 0
    weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    squared_loss: bool = False  # eqs. 20-22 with the squared norm, as printed; the norm learns faster (training.py)
    jitter: float = 0.01
    test_clips: tuple[str, ...] = (
        "D1_008_KAN01_002",  # walk
        "D1_010_KAN01_003",  # run
        "D1_005_KAN01_001",  # sit-stand
        "D1_047_KAN01_001",  # turn
        "D1_ex04_KAN02_002",  # step-up jump
    )
    test_cameras: int = 4
    test_flip: bool = True
    camera_input: str = "rays"
    fov_range_deg: tuple[float, float] = (35.0, 100.0)
    focal_unknown_rate: float = 0.25
    missing_rate: float = 0.1
    aim_offset: float = 0.3
    bf16: bool = False

    def __post_init__(self) -> None:
        if self.model not in ("stgnet", "videopose3d"):
            raise UnknownNameError(f"model must be stgnet or videopose3d, got {self.model!r}")
        if min(self.modules, self.steps, self.batch_size, self.outputs) < 1 or not 0 <= self.dropout < 1:
            raise ConfigError(f"modules, steps, batch_size and outputs must be >= 1 and dropout in [0, 1): {self}")
        if self.camera_input not in ("rays", "screen"):
            raise ConfigError(f"camera_input must be rays or screen, got {self.camera_input!r}")
        if not 0 < self.fov_range_deg[0] <= self.fov_range_deg[1] < 180:
            raise ConfigError(f"fov_range_deg must be (low, high) degrees in (0, 180), got {self.fov_range_deg}")
        if not all(0 <= v <= 1 for v in (self.focal_unknown_rate, self.missing_rate, self.aim_offset)):
            raise ConfigError("focal_unknown_rate, missing_rate and aim_offset must be in [0, 1]")

    @property
    def receptive_field(self) -> int:
        return 3 ** (self.modules + 1)

    @property
    def variant(self) -> str:
        if self.model == "videopose3d":
            return "videopose3d"
        return "stgnet" if self.modules == 4 else f"stgnet-n{self.modules}"

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, config: dict) -> LiftingConfig:
        """A checkpoint's config; one written before the camera-aware input is what it was trained as (``LEGACY``)."""
        return config_from_dict(cls, {**LEGACY, **config}, method="lifting")


# what a config.json written before the camera-aware input leaves out: screen coordinates, the cameras of then
LEGACY = {
    "camera_input": "screen",
    "fov_range_deg": (40.0, 75.0),
    "focal_unknown_rate": 0.0,
    "missing_rate": 0.0,
    "aim_offset": 0.0,
}


BUDGET = LiftingConfig(
    joint_features=16,
    fps=30,
    channels=256,
    dropout=0.0,
    steps=3000,
    batch_size=16,
    outputs=128,
    lr_decay=0.77,
    weights=(1.0, 0.1, 1.0),
)
PRESETS = {
    "paper": LiftingConfig(),
    "budget": BUDGET,
    # what ``motionhub demo`` trains when the store has no STGNet: the budget's network and schedule for its first 600
    # of 3,000 steps (1.5 minutes here), so that the demo stays within minutes; its card gives its held-out MPJPE and
    # says how to train the budget (model_zoo/lifting/card.py)
    "demo": replace(BUDGET, steps=600),
    # what a user without a GPU trains in one sitting (<= 90 minutes on the 2-core machine: 20,000 steps at the 0.24 s
    # a step measured for the budget): the budget's network, the learning rate annealed to about 8 % by the end (the
    # budget's ends at 46 %); STGNet trained once, not tuned (model_zoo/lifting/README.md, "cpu-long")
    "cpu-long": replace(BUDGET, steps=20_000, lr_decay=0.88),
}


def _variant_fields(variant: str) -> dict:
    if variant not in VARIANTS:
        raise UnknownNameError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    if variant == "videopose3d":
        return {"model": "videopose3d", "modules": 4}
    return {"model": "stgnet", "modules": 4 if variant == "stgnet" else int(variant[-1])}


# the budget's seed of the two Table II lifters, chosen on the validation split (``benchmarks/tune_lifting.py --runs
# budget --steps 3000 --set seed=S``: its clips under held-out-sector cameras, the mirrored-input average; seeds 0 / 1
# / 2): STGNet 65.3 / 57.7 / 60.5 mm, VideoPose3D 50.2 / 43.5 / 59.7 (model_zoo/lifting/README.md, "The seed chosen on
# the validation split"); the ablations N = 1..3 keep 0, not chosen
BUDGET_SEEDS = {"stgnet": 1, "videopose3d": 1}


def preset(name: str, variant: str = "stgnet", **overrides) -> LiftingConfig:
    """The ``name`` preset for ``variant``, with ``overrides`` (``--set``) applied; the budget's seed is the variant's
    ``BUDGET_SEEDS`` one unless ``overrides`` give it."""
    cfg = from_preset(PRESETS, name, **{**_variant_fields(variant), **overrides})
    if name == "budget" and "seed" not in overrides:
        cfg = replace(cfg, seed=BUDGET_SEEDS.get(cfg.variant, cfg.seed))
    return cfg
