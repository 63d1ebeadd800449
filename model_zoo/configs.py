"""What every method's typed config shares: a config from a checkpoint's ``config.json``, strictly, and a preset with
overrides."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import fields, replace
from typing import Any

from hub.errors import ConfigError, UnknownNameError

__all__ = ["config_from_dict", "from_preset"]


def config_from_dict(cls: type, config: dict, *, method: str, also: Iterable[str] = ()) -> Any:
    """``cls`` (a config dataclass) from ``config`` (a checkpoint's config.json: lists become tuples); the keys in
    ``also`` are the model's own (the skeleton), skipped.

    Raises:
        ConfigError: a key that is neither a field nor in ``also``, naming it and ``method``.
    """
    known = {f.name for f in fields(cls)}
    unknown = set(config) - known - set(also)
    if unknown:
        raise ConfigError(f"unknown {method} config keys {sorted(unknown)} (config.json of a checkpoint)")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in config.items() if k in known})


def from_preset(presets: dict[str, Any], name: str, **overrides) -> Any:
    """Preset ``name`` of ``presets`` with ``overrides`` applied (``dataclasses.replace``: each checked by the
    config's ``__post_init__``).

    Raises:
        UnknownNameError: no such preset (the message lists them).
    """
    if name not in presets:
        raise UnknownNameError(f"unknown preset {name!r}; available: {', '.join(presets)}")
    return replace(presets[name], **overrides)
