"""The lifting method's registration in the hub (``model_zoo.registry``): STGNet, its ablation and the VideoPose3D
baseline as variants, the presets, training into the store, loading, the card, ``motionhub lift`` and ``POST /v1/lift``."""

from __future__ import annotations

from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.datasets import register_dataset_kind
from hub.store import HubStore, content_revision
from model_zoo.lifting.configuration import VARIANTS, LiftingConfig, preset
from model_zoo.registry import Method, Trained

__all__ = ["METHOD", "repo_id"]

DATASET = "dog-mocap"
register_dataset_kind("video-lifted-animal", "model_zoo.lifting.dataset")  # it lifts with this method's checkpoint


def repo_id(variant: str) -> str:
    """``motionhub/lifting-stgnet``, ``motionhub/lifting-videopose3d``, ``motionhub/lifting-stgnet-n1`` ..."""
    return f"motionhub/lifting-{variant}"


def _config(preset_name: str, variant: str, overrides: dict) -> LiftingConfig:
    return preset(preset_name, variant=variant, **overrides)


def _train(store: HubStore, cfg: LiftingConfig, preset_name: str, progress=None) -> Trained:
    from model_zoo.lifting.training import save_model, train

    root = store.existing_dataset_dir(DATASET_REPO_IDS[DATASET])
    model, log, info = train(cfg, root, progress)
    final = store.model_dir(repo_id(cfg.variant))
    with store.staging(final) as tmp:
        save_model(
            model,
            tmp,
            log,
            info,
            preset_name=preset_name,
            dataset_revisions={DATASET_REPO_IDS[DATASET]: content_revision(root)},
        )
    return Trained(repo_id(cfg.variant), final, log.seconds)


def _load(path: Path):
    from model_zoo.lifting.modeling import load_model

    return load_model(path)


def _write_card(path: Path, evaluation: dict) -> None:
    from model_zoo.lifting.card import refresh_card

    refresh_card(path, evaluation)


def _service():
    from model_zoo.lifting.service import SERVICE

    return SERVICE


def _commands():
    from model_zoo.lifting.cli import COMMANDS

    return COMMANDS


METHOD = Method(
    name="lifting",
    title="Imitation from Videos' tracking + STGNet lifting: 2D dog keypoints to 3D (with the VideoPose3D baseline)",
    config_class=LiftingConfig,
    variants=VARIANTS,
    presets=("budget", "paper"),
    repo_id=repo_id,
    config=_config,
    train=_train,
    load=_load,
    write_card=_write_card,
    commands=_commands,
    service=_service,
    datasets=(DATASET,),
)
