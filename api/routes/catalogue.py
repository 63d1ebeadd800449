"""``/v1/datasets`` and ``/v1/models``: what the store holds, with cards and licences."""

from __future__ import annotations

import json

from fastapi import APIRouter, HTTPException

from api.deps import IndexDep
from api.repos import Repo
from api.schemas import (
    DatasetDetail,
    DatasetPublic,
    DatasetsPublic,
    EpisodePublic,
    ModelDetail,
    ModelPublic,
    ModelsPublic,
    errors,
)
from hub.constants import MOTIONHUB_META_FILE

router = APIRouter(prefix="/v1", tags=["catalogue"])


def _json(repo: Repo, path: str) -> dict:
    f = repo.files.get(path)
    return json.loads(f.absolute.read_text()) if f else {}


def _dataset(repo: Repo) -> DatasetPublic:
    info, meta = _json(repo, "meta/info.json"), _json(repo, MOTIONHUB_META_FILE)
    return DatasetPublic(
        repo_id=repo.repo_id,
        sha=repo.sha,
        episodes=info.get("total_episodes", 0),
        frames=info.get("total_frames", 0),
        fps=info.get("fps", 0),
        tasks=info.get("total_tasks", 0),
        licence=sorted({s["licence"] for s in meta.get("sources", {}).values()}),
        publishable=meta.get("publishable", True),
    )


def _find(index, kind: str, org: str, name: str) -> Repo:
    repo = index.get(kind, f"{org}/{name}")
    if repo is None:
        raise HTTPException(404, detail=f"{kind[:-1]} {org}/{name} is not in this store; see GET /v1/{kind}")
    return repo


@router.get("/datasets", response_model=DatasetsPublic)
def read_datasets(index: IndexDep) -> DatasetsPublic:
    """The datasets of the store."""
    data = [_dataset(r) for r in index.of_kind("datasets")]
    return DatasetsPublic(data=data, count=len(data))


@router.get("/datasets/{org}/{name}", response_model=DatasetDetail, responses=errors(404))
def read_dataset(org: str, name: str, index: IndexDep) -> DatasetDetail:
    """One dataset: card, features, episodes and licences."""
    repo = _find(index, "datasets", org, name)
    meta = _json(repo, MOTIONHUB_META_FILE)
    episodes = [
        EpisodePublic(
            episode_index=e["episode_index"],
            task=e["task"],
            frames=e["frames"],
            source=e["source"],
            licence=e["licence"],
            clip=e.get("clip"),
        )
        for e in meta.get("episodes", [])
    ]
    return DatasetDetail(
        **_dataset(repo).model_dump(),
        card=repo.card(),
        features=_json(repo, "meta/info.json").get("features", {}),
        sources=meta.get("sources", {}),
        episode_list=episodes,
    )


@router.get("/models", response_model=ModelsPublic)
def read_models(index: IndexDep) -> ModelsPublic:
    """The model repositories of the store."""
    data = [ModelPublic(repo_id=r.repo_id, sha=r.sha, files=sorted(r.files)) for r in index.of_kind("models")]
    return ModelsPublic(data=data, count=len(data))


@router.get("/models/{org}/{name}", response_model=ModelDetail, responses=errors(404))
def read_model(org: str, name: str, index: IndexDep) -> ModelDetail:
    """One model: its config and card."""
    repo = _find(index, "models", org, name)
    return ModelDetail(
        repo_id=repo.repo_id,
        sha=repo.sha,
        files=sorted(repo.files),
        card=repo.card(),
        config=_json(repo, "config.json"),
    )
