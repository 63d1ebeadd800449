"""``motionhub datasets push|pull|view`` (kept apart from the local verbs in ``datasets``)."""

from __future__ import annotations

import argparse


def add_parsers(verbs: argparse._SubParsersAction) -> None:
    return None
