"""MANN's registration in the hub (``model_zoo.registry``): the episode split, the paper's tail split and the residual
network as variants, the presets, what training reads, where loading, the card, the ONNX export, the service and the
``motionhub generate`` command are (imported when used)."""

from __future__ import annotations

from pathlib import Path

from model_zoo.mann.configuration import VARIANTS, MannConfig, preset, repo_id
from model_zoo.registry import Method, lazy, lazy_value

__all__ = ["METHOD", "repo_id"]


def _config(preset_name: str, variant: str, overrides: dict) -> MannConfig:
    return preset(preset_name, variant=variant, **overrides)


def _train(cfg: MannConfig, roots: dict[str, Path], progress=None):
    from model_zoo.mann.training import train

    return train(cfg, roots["icub-retargets"], progress)


METHOD = Method(
    name="mann",
    config_class=MannConfig,
    variants=VARIANTS,
    presets=("budget", "paper"),
    demo_preset="budget",  # 10 epochs: about 2 minutes here
    repo_id=repo_id,
    config=_config,
    trains_on=("icub-retargets",),
    train=_train,
    load=lazy("model_zoo.mann.modeling:load_model"),
    card=lazy("model_zoo.mann.card:model_card"),
    export_onnx=lazy("model_zoo.mann.inference:export_onnx_checked"),
    service=lazy_value("model_zoo.mann.service:SERVICE"),
    commands=lazy_value("model_zoo.mann.cli:COMMANDS"),
)
