"""Dependencies of the routes, as named types."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from api.repos import RepoIndex
from api.settings import Settings
from eval.scoring import Scorer


def get_index(request: Request) -> RepoIndex:
    """The store's index, re-read if the store may have changed since (``RepoIndex.current``)."""
    return request.app.state.index.current()


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_scorer(request: Request) -> Scorer:
    return request.app.state.scorer


IndexDep = Annotated[RepoIndex, Depends(get_index)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
ScorerDep = Annotated[Scorer, Depends(get_scorer)]
