"""The methods of the hub, each registered once: the CLI, the service and the suites find them here, never by name.

A method is a folder of ``model_zoo/`` whose ``method.py`` defines ``METHOD``, a ``Method``: what it declares (its
name, variants and their repo ids, typed config and presets, the datasets it trains on, how to train, load and write
its card, and optionally what it serves: ``MethodService``, HTTP routes, live sessions and a demo call). What every
method needs done the same way is done here once: ``train_into_store`` (staging, ``training.json``, the card),
``refresh_card``, ``open_checkpoint`` / ``load_checkpoint``, ``parse_overrides``, ``dataset_kinds``. Heavy code is
named with ``lazy("module:function")`` and imported when used. Registering a method is one line of ``METHODS`` below;
its module is imported when first asked for.
"""

from __future__ import annotations

import importlib
import json
import os
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Protocol

from hub.constants import DATASET_REPO_IDS
from hub.errors import CheckpointError, ConfigError, RepoNotFoundError, UnknownNameError
from hub.input_checks import Limits
from hub.io import atomic_write_text
from hub.store import HubStore, content_revision

__all__ = [
    "METHODS",
    "Method",
    "MethodService",
    "Command",
    "DemoCall",
    "HttpRoute",
    "LiveRoute",
    "LiveSession",
    "Served",
    "Trained",
    "TrainingRun",
    "check_device",
    "training_state",
    "TrainingLog",
    "Progress",
    "Mapped",
    "method",
    "methods",
    "method_of_repo",
    "dataset_kinds",
    "lazy",
    "lazy_value",
    "load_checkpoint",
    "open_checkpoint",
    "parse_overrides",
    "refresh_card",
    "save_checkpoint",
    "train_into_store",
]

# name -> the module that defines its METHOD
METHODS: dict[str, str] = {
    "dogcode": "model_zoo.dogcode.method",
    "mann": "model_zoo.mann.method",
    "lifting": "model_zoo.lifting.method",
}


@dataclass(frozen=True)
class TrainingRun:
    """How a resumable method (``Method.resumable``) trains: on ``device``, its whole state (weights, optimiser,
    schedule, random generators, log) written to ``state`` every ``save_every_s`` and at its end, and with ``resume``
    continued from that state (the same steps as a run never stopped, and further where ``steps`` is larger)."""

    state: Path
    resume: bool = False
    device: str = "cpu"
    save_every_s: float = 180.0


def check_device(device: str) -> str:
    """``device`` if torch can train on it here: ``cpu``, or ``cuda`` / ``cuda:N`` with such a GPU.

    Raises:
        ConfigError: another name, or CUDA asked for where torch sees no GPU (the message says what to do).
    """
    import torch

    if device == "cpu":
        return device
    if not (device == "cuda" or (device.startswith("cuda:") and device[5:].isdigit())):
        raise ConfigError(f"--device {device!r}: use cpu, cuda or cuda:N")
    count = torch.cuda.device_count() if torch.cuda.is_available() else 0
    index = int(device[5:]) if ":" in device else 0
    if index >= count:
        raise ConfigError(
            f"--device {device}: torch sees {count} CUDA GPU{'s' if count != 1 else ''} here "
            "(torch.cuda.is_available() is False); train on the CPU: leave out --device"
            if count == 0
            else f"--device {device}: torch sees {count} CUDA GPUs here (cuda:0 to cuda:{count - 1})"
        )
    return device


@dataclass(frozen=True)
class Trained:
    """A checkpoint written into the store by ``Method.train``."""

    repo_id: str
    path: Path
    seconds: float


@dataclass(frozen=True)
class Mapped:
    """A motion file mapped offline by ``Method.map_file``: the motion (for BVH), its JSON document, one line."""

    motion: Any  # hub.motion.Motion
    document: dict
    summary: str


@dataclass(frozen=True)
class Served:
    """A checkpoint loaded for serving: what ``MethodService.load`` made of it, and which revision of which repo."""

    repo_id: str
    revision: str
    model: Any


class LiveSession(Protocol):
    """One live connection's state. ``push`` takes a decoded client frame and says whether an update is due before
    the reply; the method's ``LiveRoute.update`` then updates all due sessions together; ``reply`` answers the frame."""

    batch_key: object  # sessions with the same key are updated in one batch (the model they run)

    def push(self, message: dict) -> bool: ...

    def reply(self, message: dict) -> dict: ...

    def close(self) -> None: ...


def json_body_schema(model: type) -> dict:
    """The JSON schema of a pydantic request model with its nested models written in place: an OpenAPI
    ``requestBody`` given by hand (``openapi_extra``) is not searched for component schemas, so a ``$ref`` to one
    would point at nothing."""
    schema = model.model_json_schema()
    defs = schema.pop("$defs", {})

    def inline(node):
        if isinstance(node, dict):
            if "$ref" in node:
                return inline(defs[node["$ref"].rpartition("/")[2]])
            return {k: inline(v) for k, v in node.items()}
        return [inline(v) for v in node] if isinstance(node, list) else node

    return inline(schema)


@dataclass(frozen=True)
class HttpRoute:
    """A POST route of a method. ``handle(served, body bytes, media type, limits)`` runs in the service's worker pool
    and returns the response (an instance of ``response_model``); it raises ``hub.errors`` for the client's mistakes,
    and checks the ``hub.input_checks.Limits`` of what it answers (frames out) before building it. The service answers
    415 itself for a media type not in ``media_types``, and 413 for a body over the limits of size and numbers, so a
    handler sees only those.

    For the web page's "try it" form (``api.pages``): ``draw(served, response JSON) -> [drawing]`` says what a
    response looks like, as the drawings of ``eval.registry.SuiteResult.skeletons`` (a skeleton's positions, a robot's
    URDF and angles); the form starts from the JSON example of ``request_body``; a file the user picks is sent as it is
    where the route takes ``text/plain``, else as ``file_name`` and ``file_text`` in that JSON, with the fields of
    ``upload_replaces`` left out."""

    path: str
    summary: str
    response_model: type
    handle: Callable[[Served, bytes, str, Limits], Any]
    request_body: dict  # the OpenAPI requestBody (media types and schemas)
    media_types: tuple[str, ...]  # accepted; others get 415
    draw: Callable[[Served, dict], list[dict]] | None = None
    upload_replaces: tuple[str, ...] = ()


@dataclass(frozen=True)
class LiveRoute:
    """A WebSocket route of a method: a session per connection (``open``), batched updates (``update``)."""

    path: str
    summary: str
    open: Callable[[Served], LiveSession]
    update: Callable[[list], None]


@dataclass(frozen=True)
class Command:
    """A command line verb of a method (``motionhub NAME ...``): ``add_arguments(parser)`` declares its options
    (argparse), ``run(args) -> exit code`` does the work; the CLI adds it beside its own nouns."""

    name: str
    help: str
    description: str
    add_arguments: Callable[[Any], None]
    run: Callable[[Any], int]


@dataclass(frozen=True)
class DemoCall:
    """A request that shows what a method serves (``motionhub demo`` sends it): ``POST path`` with the JSON ``body``
    (``about`` says what it is, in a few words); ``describe(status, response JSON)`` says in one line what came back;
    ``write(response JSON, folder) -> [paths]`` writes what a user would keep of it (an AMP file, a BVH), or None."""

    path: str
    body: dict
    about: str
    describe: Callable[[int, dict], str]
    write: Callable[[dict, Path], list[Path]] | None = None


@dataclass(frozen=True)
class MethodService:
    """What a method serves: the checkpoint (``repo_id``, made servable by ``load(path)``), routes and live sessions,
    and ``demo(store) -> DemoCall | None``: a request built from the store's data that ``motionhub demo`` sends."""

    repo_id: str
    load: Callable[[Path], Any]
    http: tuple[HttpRoute, ...] = ()
    live: tuple[LiveRoute, ...] = ()
    demo: Callable[[HubStore], DemoCall | None] | None = None


class TrainingLog(Protocol):
    """What a method's ``train`` logs: its wall-clock time and the figures ``training.json`` keeps of the run."""

    seconds: float

    def summary(self) -> dict: ...


Progress = Callable[[int, int, "float | None"], None]  # (steps done, steps in all, the latest loss or None)


@dataclass(frozen=True)
class Method:
    """One method of the hub (module docstring): what it declares; ``train_into_store``, ``save_checkpoint``,
    ``refresh_card`` and ``open_checkpoint`` below do the rest once for every method.

    Attributes:
        name: ``motionhub models train NAME``.
        config_class: its typed configuration (a dataclass); ``config(preset, variant, overrides)`` makes one.
        variants: the checkpoints it trains (the first is the default); ``repo_id(variant)`` names each.
        presets: the training presets (the first is the default; "budget" is the CPU one, "paper" the paper's).
        config: ``(preset, variant, overrides) -> config``.
        trains_on: the datasets (names of ``hub.constants.DATASET_REPO_IDS``) its training reads from the store.
        train: ``(config, {dataset name: built folder}, progress | None) -> (model, log, info)``: the model (a
            ``save_pretrained`` module), its ``TrainingLog`` and what else ``training.json`` keeps; ``progress`` is
            called with the steps done of the total (``Progress``).
        load: ``(checkpoint folder) -> model``, strict.
        card: ``(config.json, training.json, evaluation.json or None) -> README text``: the model card.
        map_file: ``(model, input file) -> Mapped`` for ``motionhub map FILE --model REPO``, or None.
        export_onnx: ``(model, out path) -> (path, max difference from torch)`` for ``motionhub models export NAME
            --onnx``, or None.
        service: ``() -> MethodService`` (imported when the service starts), or None.
        commands: ``() -> tuple[Command, ...]``: the method's own command line verbs (``motionhub lift``), or None.
        dataset_kinds: the dataset kinds it builds (name -> the module whose ``KIND`` is its ``DatasetKind``), read
            by ``dataset_kinds()``: a kind that needs the method's checkpoint (``video-lifted-animal``).
        demo_preset: the preset ``motionhub demo`` trains its main checkpoint with when the store lacks it (the one its
            service calls use), or None where the demo trains none.
        resumable: whether ``train`` takes a fourth argument, a ``TrainingRun`` (a device, and a state to write and
            resume from: ``motionhub models train NAME --resume --device cuda``).
    """

    name: str
    config_class: type
    variants: tuple[str, ...]
    presets: tuple[str, ...]
    repo_id: Callable[[str], str]
    config: Callable[[str, str, dict], Any]
    trains_on: tuple[str, ...]
    train: Callable[[Any, dict, Progress | None], tuple[Any, TrainingLog, dict]]
    load: Callable[[Path], Any]
    card: Callable[[dict, dict, dict | None], str]
    map_file: Callable[[Any, Path], Mapped] | None = None
    export_onnx: Callable[[Any, Path], tuple[Path, float]] | None = None
    service: Callable[[], MethodService] | None = None
    commands: Callable[[], tuple[Command, ...]] | None = None
    dataset_kinds: dict[str, str] = field(default_factory=dict)
    demo_preset: str | None = None
    resumable: bool = False

    def repo_ids(self) -> list[str]:
        return [self.repo_id(v) for v in self.variants]

    def train_command(self, variant: str | None = None) -> str:
        """The command that makes ``variant``'s checkpoint (the remedy of a missing or broken one)."""
        variant = variant or self.variants[0]
        return f"motionhub models train {self.name}" + ("" if variant == self.variants[0] else f" --variant {variant}")

    def variant_of(self, repo_id: str) -> str:
        for v in self.variants:
            if self.repo_id(v) == repo_id:
                return v
        raise UnknownNameError(f"{repo_id} is not a checkpoint of {self.name}; its repos: {', '.join(self.repo_ids())}")


def lazy(target: str) -> Callable:
    """``"package.module:function"`` as a function that imports its module on the first call, so that a method's
    registration names its heavy code without importing it (torch, pinocchio) when the registry is read."""
    module, _, name = target.partition(":")

    def call(*args, **kwargs):
        return getattr(importlib.import_module(module), name)(*args, **kwargs)

    call.__name__, call.__qualname__ = name, target
    return call


def lazy_value(target: str) -> Callable[[], Any]:
    """``"package.module:NAME"`` as a function of no arguments that imports its module and returns ``NAME`` (a
    method's ``SERVICE`` or ``COMMANDS``)."""
    module, _, name = target.partition(":")
    return lambda: getattr(importlib.import_module(module), name)


def method(name: str) -> Method:
    """The registered method ``name``."""
    if name not in METHODS:
        raise UnknownNameError(f"unknown method {name!r}; available: {', '.join(METHODS)}")
    found = importlib.import_module(METHODS[name]).METHOD
    if found.name != name:
        raise UnknownNameError(f"{METHODS[name]} registers {found.name!r}, not {name!r}")
    return found


def methods() -> list[Method]:
    """Every registered method, in registration order."""
    return [method(name) for name in METHODS]


def method_of_repo(repo_id: str) -> Method:
    """The method whose checkpoint ``repo_id`` is."""
    for m in methods():
        if repo_id in m.repo_ids():
            return m
    raise UnknownNameError(
        f"{repo_id} is not a checkpoint of any method; known: {', '.join(r for m in methods() for r in m.repo_ids())}"
    )


def dataset_kinds() -> dict[str, str]:
    """Every dataset kind: the hub's own (``hub.datasets.DATASETS``), then those the methods declare
    (``Method.dataset_kinds``); name -> the module of its ``KIND``. Pass it as ``kinds`` to ``hub.datasets``."""
    from hub.datasets import DATASETS

    kinds = dict(DATASETS)
    for m in methods():
        kinds.update({k: v for k, v in m.dataset_kinds.items() if k not in kinds})
    return kinds


def training_state(store: HubStore, repo_id: str) -> Path:
    """Where a resumable method's last run of ``repo_id`` keeps its state (``TrainingRun.state``)."""
    return store.root / "training" / f"{repo_id}.state.pt"


def train_into_store(
    m: Method,
    store: HubStore,
    variant: str,
    cfg: Any,
    preset: str,
    progress: Progress | None = None,
    *,
    resume: bool = False,
    device: str = "cpu",
) -> Trained:
    """Train ``cfg`` on the store's datasets of ``m.trains_on`` and write the checkpoint of ``variant`` into the store
    in one rename (``HubStore.staging``): the weights, ``training.json`` (with the datasets' revisions) and the card.
    A resumable method trains on ``device`` and keeps its state under ``training_state``, also once done (``resume``
    continues it: a stopped run, or a finished one given more steps).

    Raises:
        ConfigError: ``resume`` or another device than the CPU for a method that is not resumable, or a bad device.
    """
    if not m.resumable and (resume or device != "cpu"):
        raise ConfigError(f"{m.name} trains on the CPU from the start only (no --resume, no --device)")
    roots = {name: store.existing_dataset_dir(DATASET_REPO_IDS[name]) for name in m.trains_on}
    if m.resumable:
        run = TrainingRun(training_state(store, m.repo_id(variant)), resume, check_device(device))
        model, log, info = m.train(cfg, roots, progress, run)
    else:
        model, log, info = m.train(cfg, roots, progress)
    final = store.model_dir(m.repo_id(variant))
    revisions = {DATASET_REPO_IDS[name]: content_revision(root) for name, root in roots.items()}
    with store.staging(final) as tmp:
        save_checkpoint(m, model, tmp, log, info, preset=preset, dataset_revisions=revisions)
    return Trained(m.repo_id(variant), final, log.seconds)


def save_checkpoint(
    m: Method, model: Any, path: Path, log: TrainingLog, info: dict, *, preset: str, dataset_revisions: dict
) -> Path:
    """Write a trained ``model`` into ``path``: ``config.json`` + ``model.safetensors`` (``save_pretrained``),
    ``training.json`` (the preset, time, machine, datasets' revisions, ``log.summary()`` and ``info``) and the card."""
    import platform

    import torch

    path.mkdir(parents=True, exist_ok=True)
    model.save_pretrained(path)
    training = {
        "preset": preset,
        "seconds": round(log.seconds, 1),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, torch {torch.__version__}",
        **log.summary(),
        "dataset_revisions": dataset_revisions,
        **info,
    }
    atomic_write_text(path / "training.json", json.dumps(training, indent=1) + "\n")
    atomic_write_text(path / "README.md", m.card(_read_json(path / "config.json"), training, None))
    return path


def refresh_card(m: Method, path: Path, evaluation: dict) -> None:
    """Write ``evaluation.json`` into the saved checkpoint ``path`` and rebuild its card from it, ``config.json`` and
    ``training.json`` (the weights untouched), each file whole or not at all."""
    card = m.card(_read_json(path / "config.json"), _read_json(path / "training.json"), evaluation)
    atomic_write_text(path / "evaluation.json", json.dumps(evaluation, indent=1) + "\n")
    atomic_write_text(path / "README.md", card)


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def open_checkpoint(repo_id: str, path: Path, load: Callable[[Path], Any], remedy: str) -> Any:
    """``load(path)``, with a failure of a checkpoint that is there but broken raised as ``CheckpointError`` naming
    the repo, the cause and ``remedy`` (the one path by which the CLI, the suites and the service load)."""
    try:
        return load(path)
    except (OSError, ValueError, RuntimeError, KeyError, TypeError) as exc:
        raise CheckpointError(
            f"{repo_id} in the store could not be loaded ({type(exc).__name__}: {exc}); retrain it with: {remedy}"
        ) from exc


def load_checkpoint(store: HubStore, repo_id: str) -> tuple[Any, str]:
    """The model of checkpoint ``repo_id`` in ``store`` and its content revision.

    Raises:
        RepoNotFoundError: the store lacks it (the message says the command that trains it).
        CheckpointError: it is there but cannot be loaded (the same remedy).
    """
    owner = method_of_repo(repo_id)
    path = store.model_dir(repo_id)
    remedy = owner.train_command(owner.variant_of(repo_id))
    if not (path / "config.json").exists():
        raise RepoNotFoundError(repo_id, "model", store.root, remedy=remedy)
    return open_checkpoint(repo_id, path, owner.load, remedy), content_revision(path)


def parse_overrides(config_class: type, pairs: Sequence[str]) -> dict:
    """``["steps=100", "batch_size=8"]`` -> overrides of ``config_class``'s fields, typed from its annotations (int,
    float, bool, str, or one of them or None: ``none``).

    Raises:
        ConfigError: not FIELD=VALUE, an unknown field, a value not of the field's type, or a field of another type.
    """
    types = typing.get_type_hints(config_class)
    names = sorted(f.name for f in fields(config_class))
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or key not in names:
            raise ConfigError(f"--set {pair!r}: expected FIELD=VALUE with FIELD one of {', '.join(names)}")
        out[key] = _typed(key, value, types[key])
    return out


def _typed(key: str, value: str, kind: Any) -> Any:
    """``value`` as a ``kind`` (a scalar type, or ``T | None``)."""
    options = (
        typing.get_args(kind)
        if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union
        else (kind,)
    )
    scalars = [t for t in options if t is not type(None)]
    if type(None) in options and value.lower() == "none":
        return None
    if len(scalars) != 1 or scalars[0] not in _PARSERS:
        raise ConfigError(f"--set {key}: a {_name(kind)} field cannot be set from the command line")
    try:
        return _PARSERS[scalars[0]](value)
    except (ValueError, KeyError):
        raise ConfigError(f"--set {key}={value}: {value!r} is not a {_name(kind)}") from None


def _name(kind: Any) -> str:
    return getattr(kind, "__name__", None) or str(kind)


_PARSERS: dict[type, Callable[[str], Any]] = {
    int: int,
    float: float,
    bool: lambda v: {"true": True, "false": False}[v.lower()],
    str: str,
}
