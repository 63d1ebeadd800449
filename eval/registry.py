"""The evaluation suites: ``motionhub eval run SUITE``. A suite is a function of the hub store that returns a
``SuiteResult`` (figures, a table, what to draw in the Rerun report); each lives in a module of ``eval/suites/``,
registered with ``@register_suite(name)``. ``suites()`` imports the modules of ``SUITE_MODULES`` (one line per module).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hub.errors import UnknownNameError
from hub.rerun_views import Plot

__all__ = ["SuiteResult", "register_suite", "suites", "suite", "SUITE_MODULES"]

SUITE_MODULES = (
    "eval.suites.datasets",
    "eval.suites.dogcode_table1",
    "eval.suites.mann_recorded",
    "eval.suites.mann_joypad",
    "eval.suites.lifting",
    "eval.suites.robot_retarget",
)


@dataclass
class SuiteResult:
    """What a suite hands to the report: figures, a table, and motions and series to draw.

    Attributes:
        name: the suite.
        results: nested figures (``results.json``).
        rows: (metric, value, unit) of the table (``results.md``).
        skeletons: what the report draws: ``{"path", "skeleton", "positions" (T, J, 3) m, "fps", "trackers"?}`` or a
            robot ``{"path", "urdf", "joints", "angles", "base_positions", "base_rotations", "fps"}``.
            Optional keys: ``label`` (what it is, short: shown in 3D and in the legend), ``about`` (a longer line for
            the legend), ``color`` (RGB; else the palette's).
            Robot paths have two parts (``world/aliengo``).
        overlays: lines and points drawn beside them (``hub.rerun_views.log_overlay``: footsteps, planned paths).
        series: plot path -> (T,) values at ``series_fps``; the last part of the path is the series' name (a drawn
            item's name gives it that item's colour).
        plots: the plot panels; every series lies under exactly one ``Plot.origin``.
        revisions: repo id -> content revision of what was evaluated.
        checks: what the suite expects, each True or False (``eval run`` exits 1 on a False).
        evaluations: repo id -> the evaluation its model card gets (``eval run --write-cards``).
    """

    name: str
    results: dict
    rows: list[tuple[str, float | str, str]]
    skeletons: list[dict] = field(default_factory=list)
    series: dict[str, np.ndarray] = field(default_factory=dict)
    series_fps: int = 60
    revisions: dict[str, str] = field(default_factory=dict)
    checks: dict[str, bool] = field(default_factory=dict)
    evaluations: dict[str, dict] = field(default_factory=dict)
    plots: list[Plot] = field(default_factory=list)
    overlays: list[dict] = field(default_factory=list)


_SUITES: dict[str, Callable[..., SuiteResult]] = {}


def register_suite(name: str):
    """Register the decorated function ``(store) -> SuiteResult`` as suite ``name``."""

    def wrap(fn):
        _SUITES[name] = fn
        return fn

    return wrap


def suites() -> dict[str, Callable[..., SuiteResult]]:
    """Every suite, by name, in the order of ``SUITE_MODULES`` (not of imports: a suite may use another's figures)."""
    for module in SUITE_MODULES:
        importlib.import_module(module)
    return dict(sorted(_SUITES.items(), key=lambda item: SUITE_MODULES.index(item[1].__module__)))


def suite(name: str) -> Callable[..., SuiteResult]:
    found = suites()
    if name not in found:
        raise UnknownNameError(f"unknown suite {name!r}; available: {', '.join(found)}")
    return found[name]
