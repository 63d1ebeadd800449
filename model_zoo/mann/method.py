"""MANN's registration in the hub (``model_zoo.registry``): the episode split, the paper's tail split and the residual
network as variants,
the presets, training into the store, loading and the card."""

from __future__ import annotations

from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.store import HubStore, content_revision
from model_zoo.mann.configuration import VARIANTS, MannConfig, preset, repo_id, variant_of
from model_zoo.registry import Method, Trained

__all__ = ["METHOD", "repo_id"]

DATASET = "icub-retargets"


def _config(preset_name: str, variant: str, overrides: dict) -> MannConfig:
    return preset(preset_name, variant=variant, **overrides)


def _train(store: HubStore, cfg: MannConfig, preset_name: str, progress=None) -> Trained:
    from model_zoo.mann.training import save_model, train

    root = store.existing_dataset_dir(DATASET_REPO_IDS[DATASET])
    model, log, info = train(cfg, root, progress)
    final = store.model_dir(repo_id(variant_of(cfg)))
    with store.staging(final) as tmp:
        save_model(
            model,
            tmp,
            log,
            info,
            preset_name=preset_name,
            dataset_revisions={DATASET_REPO_IDS[DATASET]: content_revision(root)},
        )
    return Trained(repo_id(variant_of(cfg)), final, log.seconds)


def _load(path: Path):
    from model_zoo.mann.modeling import load_model

    return load_model(path)


def _export_onnx(model, out: Path) -> Path:
    from model_zoo.mann.inference import export_onnx

    return export_onnx(model, out)


def _write_card(path: Path, evaluation: dict) -> None:
    from model_zoo.mann.card import refresh_card

    refresh_card(path, evaluation)


def _service():
    from model_zoo.mann.service import SERVICE

    return SERVICE


def _commands():
    from model_zoo.mann.cli import COMMANDS

    return COMMANDS


METHOD = Method(
    name="mann",
    title="ADHERENT's MANN: human-like iCub walking from a base trajectory (Viceconte et al.)",
    config_class=MannConfig,
    variants=VARIANTS,
    presets=("budget", "paper"),
    repo_id=repo_id,
    config=_config,
    train=_train,
    load=_load,
    write_card=_write_card,
    export_onnx=_export_onnx,
    service=_service,
    commands=_commands,
    datasets=(DATASET,),
)
