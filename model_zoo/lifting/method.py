"""The lifting method's registration in the hub (``model_zoo.registry``): STGNet, its ablation and the VideoPose3D
baseline as variants, the presets, training into the store, loading, the card, ``motionhub lift`` and ``POST /v1/lift``."""

from __future__ import annotations

from pathlib import Path

from model_zoo.lifting.configuration import VARIANTS, LiftingConfig, preset
from model_zoo.registry import Method, lazy, lazy_value

__all__ = ["METHOD", "repo_id"]


def repo_id(variant: str) -> str:
    """``motionhub/lifting-stgnet``, ``motionhub/lifting-videopose3d``, ``motionhub/lifting-stgnet-n1`` ..."""
    return f"motionhub/lifting-{variant}"


def _config(preset_name: str, variant: str, overrides: dict) -> LiftingConfig:
    return preset(preset_name, variant=variant, **overrides)


def _train(cfg: LiftingConfig, roots: dict[str, Path], progress=None, run=None):
    from model_zoo.lifting.training import train

    return train(cfg, roots["dog-mocap"], progress, run)


METHOD = Method(
    name="lifting",
    config_class=LiftingConfig,
    variants=VARIANTS,
    presets=("budget", "paper", "demo", "cpu-long"),
    demo_preset="demo",
    resumable=True,  # --resume, --device cuda (model_zoo/lifting/training.py)  # the budget takes some 8 minutes here; the demo preset 1.5 (its card says what it costs)
    repo_id=repo_id,
    config=_config,
    trains_on=("dog-mocap",),
    train=_train,
    load=lazy("model_zoo.lifting.modeling:load_model"),
    card=lazy("model_zoo.lifting.card:model_card"),
    commands=lazy_value("model_zoo.lifting.cli:COMMANDS"),
    service=lazy_value("model_zoo.lifting.service:SERVICE"),
    dataset_kinds={"video-lifted-animal": "model_zoo.lifting.video_lifted"},  # it lifts with this method's checkpoint
)
