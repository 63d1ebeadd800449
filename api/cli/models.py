"""``motionhub models``: train and list the models of the hub store; every method of ``model_zoo.registry``.

Examples:
    motionhub models train dogcode                       # the CPU budget preset, the default variant
    motionhub models train dogcode --variant all         # every variant (Dog Code: Ours and the Table 1 ablations)
    motionhub models train dogcode --preset paper        # the paper's hyperparameters (GPU hours)
    motionhub models train dogcode --steps 200 --set rear_steps=100
    motionhub models export mann --onnx --out mann.onnx  # checked against torch with ONNX Runtime
    motionhub models list
"""

from __future__ import annotations

import argparse
from pathlib import Path

from api.cli.progress import TrainingProgress
from hub.errors import MotionhubError, UnknownNameError
from hub.store import HubStore
from model_zoo.registry import (
    METHODS,
    load_checkpoint,
    method,
    method_of_repo,
    parse_overrides,
    train_into_store,
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    noun = sub.add_parser(
        "models",
        help="train and list models",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    verbs = noun.add_subparsers(dest="verb", metavar="VERB", required=True)
    train = verbs.add_parser("train", help="train a model into the hub store")
    train.add_argument("model", choices=list(METHODS), help="the method")
    train.add_argument("--preset", help="training preset (default: the method's CPU budget one; 'paper': the paper's)")
    train.add_argument("--variant", help="which variant, or 'all' (default: the method's main one)")
    train.add_argument("--steps", type=int, help="training steps (overrides the preset's 'steps')")
    train.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a config field")
    train.add_argument("--seed", type=int, help="random seed (overrides the preset's)")
    train.add_argument("--home", type=Path, help="hub store folder")
    train.add_argument(
        "--resume", action="store_true", help="continue the stopped run of the same settings (a resumable method)"
    )
    train.add_argument("--device", default="cpu", help="cpu (default), cuda or cuda:N (a resumable method)")
    train.set_defaults(handler=run_train)
    export = verbs.add_parser("export", help="export a checkpoint of the store (ONNX), checked against torch")
    export.add_argument("model", choices=list(METHODS), help="the method")
    export.add_argument("--variant", help="which variant (default: the method's main one)")
    export.add_argument("--onnx", action="store_true", required=True, help="write ONNX (opset 17)")
    export.add_argument("--out", type=Path, help="output file (default: the repo's name .onnx, here)")
    export.add_argument("--home", type=Path, help="hub store folder")
    export.set_defaults(handler=run_export)
    lst = verbs.add_parser("list", help="the models in the hub store, with the method of each")
    lst.add_argument("--home", type=Path, help="hub store folder")
    lst.set_defaults(handler=run_list)


def run_train(args: argparse.Namespace) -> int:
    m = method(args.model)
    preset = args.preset or m.presets[0]
    if preset not in m.presets:
        raise UnknownNameError(f"{m.name} has no preset {preset!r}; available: {', '.join(m.presets)}")
    variants = m.variants if args.variant == "all" else (args.variant or m.variants[0],)
    unknown = [v for v in variants if v not in m.variants]
    if unknown:
        raise UnknownNameError(f"{m.name} has no variant {unknown[0]!r}; available: {', '.join(m.variants)}, all")
    given = {"steps": args.steps, "seed": args.seed}
    overrides = parse_overrides(m.config_class, [*args.set, *(f"{k}={v}" for k, v in given.items() if v is not None)])
    store = HubStore(args.home)
    for variant in variants:
        cfg = m.config(preset, variant, overrides)
        with TrainingProgress(f"training {m.repo_id(variant)}") as progress:
            trained = train_into_store(m, store, variant, cfg, preset, progress, resume=args.resume, device=args.device)
        print(f"trained {trained.repo_id} ({preset}) in {trained.seconds:.0f} s -> {trained.path}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    m = method(args.model)
    if m.export_onnx is None:
        raise UnknownNameError(f"{m.name} has no ONNX export")
    repo = m.repo_id(args.variant or m.variants[0])
    model, revision = load_checkpoint(HubStore(args.home), repo)
    out, worst = m.export_onnx(model, args.out or Path(f"{repo.split('/')[-1]}.onnx"))
    print(
        f"exported {repo} ({revision[:12]}) to {out}; ONNX Runtime against torch on 16 inputs: max difference {worst:.2e}"
    )
    return 0 if worst < 1e-3 else 1


def run_list(args: argparse.Namespace) -> int:
    store = HubStore(args.home)
    repos = store.list_models()
    if not repos:
        raise MotionhubError(f"no models in {store.root}; train one with: motionhub models train {next(iter(METHODS))}")
    for repo in repos:
        try:
            owner = method_of_repo(repo).name
        except UnknownNameError:
            owner = "evaluation fit" if "gmm" in repo else "-"
        print(f"{repo:40s} {owner}")
    return 0
