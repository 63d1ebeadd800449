"""``motionhub models``: train and list the models of the hub store.

Examples:
    motionhub models train dogcode                       # the CPU budget preset, variant ours
    motionhub models train dogcode --variant all         # Ours and the three ablations of Table 1
    motionhub models train dogcode --preset paper        # the paper's hyperparameters (GPU hours)
    motionhub models list
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from hub.constants import DATASET_REPO_IDS
from hub.errors import MotionhubError
from hub.store import HubStore, content_revision

log = logging.getLogger("motionhub.models")


def add_parser(sub: argparse._SubParsersAction) -> None:
    noun = sub.add_parser(
        "models",
        help="train and list models",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verbs = noun.add_subparsers(dest="verb", metavar="VERB", required=True)
    train = verbs.add_parser("train", help="train a model into the hub store")
    train.add_argument("model", choices=["dogcode"], help="the method")
    train.add_argument(
        "--preset",
        default="budget",
        choices=["budget", "paper"],
        help="budget: minutes on a CPU (default); paper: section 5's settings",
    )
    train.add_argument(
        "--variant",
        default="ours",
        choices=["ours", "nocb", "nor", "nornocb", "all"],
        help="Dog Code or a Table 1 ablation (default ours)",
    )
    train.add_argument("--steps", type=int, help="autoencoder steps (override the preset)")
    train.add_argument("--rear-steps", type=int, help="D^Qrear steps (override the preset)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--home", type=Path, help="hub store folder")
    train.set_defaults(handler=run_train)
    lst = verbs.add_parser("list", help="the models in the hub store")
    lst.add_argument("--home", type=Path, help="hub store folder")
    lst.set_defaults(handler=run_list)


def run_train(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from model_zoo.dogcode.configuration import VARIANTS, preset
    from model_zoo.dogcode.training import repo_id, save_model, train

    store = HubStore(args.home)
    dog, human = (store.existing_dataset_dir(DATASET_REPO_IDS[n]) for n in ("dog-mocap", "human-vr-tracks"))
    overrides = {k: v for k, v in (("steps", args.steps), ("rear_steps", args.rear_steps)) if v is not None}
    for variant in VARIANTS if args.variant == "all" else (args.variant,):
        cfg = preset(args.preset, variant=variant, seed=args.seed, **overrides)
        with tqdm(
            total=cfg.steps + cfg.rear_steps, desc=f"training {repo_id(variant)}", unit="step", disable=None
        ) as bar:
            model, record, info = train(cfg, dog, human, progress=lambda step, total, losses: bar.update(1))
        final = store.model_dir(repo_id(variant))
        with store.staging(final) as tmp:
            save_model(
                model,
                tmp,
                record,
                info,
                preset_name=args.preset,
                dataset_revisions={
                    DATASET_REPO_IDS["dog-mocap"]: content_revision(dog),
                    DATASET_REPO_IDS["human-vr-tracks"]: content_revision(human),
                },
            )
        print(f"trained {repo_id(variant)} ({args.preset}) in {record.seconds:.0f} s -> {final}")
    return 0


def run_list(args: argparse.Namespace) -> int:
    store = HubStore(args.home)
    models = sorted(
        p.relative_to(store.root / "models").as_posix()
        for p in (store.root / "models").glob("*/*")
        if (p / "config.json").exists()
    )
    if not models:
        raise MotionhubError(f"no models in {store.root}; train one with: motionhub models train dogcode")
    for m in models:
        print(m)
    return 0
