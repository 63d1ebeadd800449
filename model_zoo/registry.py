"""The methods of the hub, each registered once: the CLI, the service and the suites find them here, never by name.

A method is a folder of ``model_zoo/`` whose ``method.py`` defines ``METHOD``, a ``Method``: its name, variants and
their repo ids, its typed config and presets, how to train a variant into the store, how to load a checkpoint, how
to rewrite its card with evaluation figures, and optionally what it serves (``MethodService``: HTTP routes and live
sessions). Registering a method is one line of ``METHODS`` below; its module is imported when first asked for.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Protocol

from hub.errors import CheckpointError, ConfigError, RepoNotFoundError, UnknownNameError
from hub.store import HubStore, content_revision
from hub.validation import Limits

__all__ = [
    "METHODS",
    "Method",
    "MethodService",
    "Command",
    "HttpRoute",
    "LiveRoute",
    "LiveSession",
    "Served",
    "Trained",
    "Mapped",
    "method",
    "methods",
    "method_of_repo",
    "load_checkpoint",
    "parse_overrides",
]

# name -> the module that defines its METHOD
METHODS: dict[str, str] = {
    "dogcode": "model_zoo.dogcode.method",
    "mann": "model_zoo.mann.method",
    "lifting": "model_zoo.lifting.method",
}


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
    and checks the ``hub.validation.Limits`` of what it answers (frames out) before building it. The service answers
    415 itself for a media type not in ``media_types``, and 413 for a body over the limits of size and numbers, so a
    handler sees only those."""

    path: str
    summary: str
    response_model: type
    handle: Callable[[Served, bytes, str, Limits], Any]
    request_body: dict  # the OpenAPI requestBody (media types and schemas)
    media_types: tuple[str, ...]  # accepted; others get 415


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
class MethodService:
    """What a method serves: the checkpoint (``repo_id``, made servable by ``load(path)``), routes and live sessions."""

    repo_id: str
    load: Callable[[Path], Any]
    http: tuple[HttpRoute, ...] = ()
    live: tuple[LiveRoute, ...] = ()


@dataclass(frozen=True)
class Method:
    """One method of the hub (module docstring).

    Attributes:
        name: ``motionhub models train NAME``.
        title: one line for listings.
        config_class: its typed configuration (a dataclass); ``config(preset, variant, overrides)`` makes one.
        variants: the checkpoints it trains (the first is the default); ``repo_id(variant)`` names each.
        presets: the training presets (the first is the default; "budget" is the CPU one, "paper" the paper's).
        config: ``(preset, variant, overrides) -> config``.
        train: ``(store, config, preset name, progress(step, total)) -> Trained``: trains and writes the checkpoint
            into the store atomically.
        load: ``(checkpoint folder) -> model``, strict.
        write_card: ``(checkpoint folder, evaluation dict) -> None``: the card and its ``model-index`` rewritten with
            evaluation figures (weights untouched), or None.
        map_file: ``(model, input file) -> Mapped`` for ``motionhub map FILE --model REPO``, or None.
        export_onnx: ``(model, out path) -> path`` for ``motionhub models export NAME --onnx``, or None.
        service: ``() -> MethodService`` (imported when the service starts), or None.
        commands: ``() -> tuple[Command, ...]``: the method's own command line verbs (``motionhub lift``), or None.
        demo: whether ``motionhub demo`` trains its main checkpoint when the store lacks it (the one its service
            calls use).
    """

    name: str
    title: str
    config_class: type
    variants: tuple[str, ...]
    presets: tuple[str, ...]
    repo_id: Callable[[str], str]
    config: Callable[[str, str, dict], Any]
    train: Callable[..., Trained]
    load: Callable[[Path], Any]
    write_card: Callable[[Path, dict], None] | None = None
    map_file: Callable[[Any, Path], Mapped] | None = None
    export_onnx: Callable[[Any, Path], Path] | None = None
    service: Callable[[], MethodService] | None = None
    commands: Callable[[], tuple[Command, ...]] | None = None
    datasets: tuple[str, ...] = field(default=())
    demo: bool = False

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
    try:
        return owner.load(path), content_revision(path)
    except (OSError, ValueError, RuntimeError, KeyError, TypeError) as exc:
        raise CheckpointError(
            f"{repo_id} in the store could not be loaded ({type(exc).__name__}: {exc}); retrain it with: {remedy}"
        ) from exc


def parse_overrides(config_class: type, pairs: Sequence[str]) -> dict:
    """``["steps=100", "batch_size=8"]`` -> typed overrides of ``config_class``'s fields (int, float, bool, str)."""
    types = {f.name: f.type for f in fields(config_class)}
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or key not in types:
            raise ConfigError(f"--set {pair!r}: expected FIELD=VALUE with FIELD one of {', '.join(sorted(types))}")
        kind = str(types[key])
        try:
            if kind in ("int", "<class 'int'>"):
                out[key] = int(value)
            elif kind in ("float", "<class 'float'>"):
                out[key] = float(value)
            elif kind in ("bool", "<class 'bool'>"):
                out[key] = {"true": True, "false": False}[value.lower()]
            elif kind in ("str", "<class 'str'>"):
                out[key] = value
            else:
                raise ConfigError(f"--set {key}: a {kind} field cannot be set from the command line")
        except (ValueError, KeyError):
            raise ConfigError(f"--set {pair!r}: {value!r} is not a {kind}") from None
    return out
