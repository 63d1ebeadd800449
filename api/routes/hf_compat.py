"""The Hugging Face Hub read API over the hub store, as ``huggingface_hub`` and ``lerobot`` call it.

Errors use the Hub's own format so that ``huggingface_hub`` raises its typed errors with our
text: an ``X-Error-Code`` header (``RepoNotFound``, ``RevisionNotFound``, ``EntryNotFound``), a
body ``{"error": ...}`` and ``X-Request-Id``. Only indexed files are served (``api.repos``).
"""

from __future__ import annotations

import mimetypes
import os
from enum import StrEnum
from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.responses import FileResponse, JSONResponse
from starlette.datastructures import Headers
from starlette.responses import MalformedRangeHeader, RangeNotSatisfiable

from api.deps import IndexDep
from api.errors import hub_error
from api.repos import Repo
from api.schemas import errors
from hub.store import validate_repo_id

router = APIRouter(tags=["huggingface-hub compatible"])


class RepoKind(StrEnum):
    datasets = "datasets"
    models = "models"


def _split_ref(revision: str, path: str) -> tuple[str, str]:
    """(revision, path) of a route whose revision is a full ref: huggingface_hub sends ``refs/heads/main`` as
    ``refs%2Fheads%2Fmain``, which the router sees decoded, as the revision ``refs`` and a path ``heads/main/...``."""
    parts = path.split("/", 2)
    if revision == "refs" and len(parts) >= 2 and parts[0] in ("heads", "tags"):
        return f"refs/{parts[0]}/{parts[1]}", parts[2] if len(parts) > 2 else ""
    return revision, path


def _repo(index, kind: str, org: str, name: str, revision: str | None = None) -> Repo | JSONResponse:
    repo_id = f"{org}/{name}"
    try:
        validate_repo_id(repo_id)
    except ValueError:
        return hub_error(404, "RepoNotFound", f"Repository Not Found: {repo_id!r} is not a valid repo id")
    repo = index.get(kind, repo_id)
    if repo is None:
        return hub_error(
            404, "RepoNotFound", f"Repository Not Found: {kind[:-1]} {repo_id} is not in this motionhub store"
        )
    if revision is not None and not repo.resolves(revision):
        return hub_error(
            404,
            "RevisionNotFound",
            f"Revision Not Found: {repo_id} has revision 'main' ({repo.sha}) and tags {list(repo.tags)}, not {revision!r}",
        )
    return repo


def _info(repo: Repo, request: Request) -> dict:
    return {
        "id": repo.repo_id,
        "_id": repo.sha,
        "author": repo.repo_id.split("/")[0],
        "sha": repo.sha,
        "lastModified": repo.last_modified,
        "private": False,
        "gated": False,
        "disabled": False,
        "downloads": 0,
        "likes": 0,
        "tags": list(repo.tags) + (["LeRobot"] if repo.kind == "datasets" else ["motionhub"]),
        "siblings": [{"rfilename": f.path, "size": f.size, "blobId": f.sha256[:40]} for f in repo.files.values()],
        "usedStorage": sum(f.size for f in repo.files.values()),
    }


@router.get(
    "/api/{kind}/{org}/{name}", summary="Repository info at main", response_model=None, responses=errors(404, hub=True)
)
def read_repo_info(kind: RepoKind, org: str, name: str, index: IndexDep, request: Request) -> dict | JSONResponse:
    """Repository info (``sha``, ``siblings``) at its only revision."""
    repo = _repo(index, kind.value, org, name, "main")
    return repo if isinstance(repo, JSONResponse) else _info(repo, request)


@router.get(
    "/api/{kind}/{org}/{name}/revision/{revision:path}",
    summary="Repository info at a revision",
    response_model=None,
    responses=errors(404, hub=True),
)
def read_repo_revision(
    kind: RepoKind, org: str, name: str, revision: str, index: IndexDep, request: Request
) -> dict | JSONResponse:
    """Repository info at ``revision`` (main, the sha, or a tag such as v3.0)."""
    repo = _repo(index, kind.value, org, name, revision)
    return repo if isinstance(repo, JSONResponse) else _info(repo, request)


@router.get(
    "/api/{kind}/{org}/{name}/refs", summary="Branches and tags", response_model=None, responses=errors(404, hub=True)
)
def read_repo_refs(kind: RepoKind, org: str, name: str, index: IndexDep) -> dict | JSONResponse:
    """The ``main`` branch and the tags (LeRobot datasets carry their codebase version, ``v3.0``)."""
    repo = _repo(index, kind.value, org, name)
    if isinstance(repo, JSONResponse):
        return repo
    return {
        "branches": [{"name": "main", "ref": "refs/heads/main", "targetCommit": repo.sha}],
        "tags": [{"name": t, "ref": f"refs/tags/{t}", "targetCommit": repo.sha} for t in repo.tags],
        "converts": [],
        "pullRequests": [],
    }


@router.get(
    "/api/{kind}/{org}/{name}/tree/{revision}",
    summary="List the repository root",
    response_model=None,
    responses=errors(404, hub=True),
)
@router.get(
    "/api/{kind}/{org}/{name}/tree/{revision}/{path:path}",
    summary="List a folder",
    response_model=None,
    responses=errors(404, hub=True),
)
def read_repo_tree(
    kind: RepoKind, org: str, name: str, revision: str, index: IndexDep, path: str = "", recursive: bool = False
) -> list | JSONResponse:
    """Files and folders under ``path`` (all of them with ``recursive=true``)."""
    revision, path = _split_ref(revision, path)
    repo = _repo(index, kind.value, org, name, revision)
    if isinstance(repo, JSONResponse):
        return repo
    prefix = path.strip("/")
    if prefix and not any(p.startswith(prefix + "/") for p in repo.files):
        if prefix in repo.files:
            f = repo.files[prefix]
            return [{"type": "file", "oid": f.sha256[:40], "size": f.size, "path": f.path}]
        return hub_error(404, "EntryNotFound", f"Entry Not Found: {prefix!r} is not in {repo.repo_id}")
    entries, folders = [], set()
    for rel, f in repo.files.items():
        if prefix and not rel.startswith(prefix + "/"):
            continue
        rest = rel[len(prefix) + 1 :] if prefix else rel
        parts = rest.split("/")
        if len(parts) == 1 or recursive:
            entries.append({"type": "file", "oid": f.sha256[:40], "size": f.size, "path": rel})
        for depth in range(1, len(parts) if recursive else min(len(parts), 2)):
            folder = "/".join(([prefix] if prefix else []) + parts[:depth])
            if folder not in folders:
                folders.add(folder)
                entries.append({"type": "directory", "oid": repo.sha, "size": 0, "path": folder})
    return sorted(entries, key=lambda e: (e["type"] != "directory", e["path"]))


class HubFileResponse(FileResponse):
    """A FileResponse whose range errors (a malformed ``Range``: 400; a range beyond the file: 416 with
    ``Content-Range: bytes */size``) carry the Hub's error body rather than Starlette's plain text."""

    async def __call__(self, scope, receive, send) -> None:
        headers = Headers(scope=scope)
        http_range = headers.get("range")
        if http_range is not None and "if-range" not in headers and self.stat_result is not None:
            try:
                self._parse_range_header(http_range, self.stat_result.st_size)
            except MalformedRangeHeader as exc:
                return await hub_error(400, "BadRequest", f"Range {http_range!r}: {exc.content}")(scope, receive, send)
            except RangeNotSatisfiable as exc:
                size = exc.max_size
                response = hub_error(
                    416,
                    "RangeNotSatisfiable",
                    f"Range {http_range!r} is not within the file's {size} bytes",
                    headers={"Content-Range": f"bytes */{size}"},
                )
                return await response(scope, receive, send)
        await super().__call__(scope, receive, send)


class IndexedFileResponse(HubFileResponse):
    """A file served from a descriptor opened on exactly the indexed content (``RepoIndex.open_indexed``): the bytes
    match the ETag and Content-Length even if the store replaces the file meanwhile. Linux reopens the descriptor
    through ``/proc/self/fd`` for each read (ranges included); the descriptor is closed once the response is sent."""

    def __init__(self, fd: int, **kwargs) -> None:
        self._fd = fd
        super().__init__(f"/proc/self/fd/{fd}", stat_result=os.fstat(fd), **kwargs)

    async def __call__(self, scope, receive, send) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            os.close(self._fd)


def _resolve(index, kind: str, org: str, name: str, revision: str, path: str):
    revision, path = _split_ref(revision, path)
    repo = _repo(index, kind, org, name, revision)
    if isinstance(repo, JSONResponse):
        return repo
    opened = index.open_indexed(kind, repo.repo_id, path) if repo.files.get(path) is not None else None
    if opened is None:
        return hub_error(404, "EntryNotFound", f"Entry Not Found: {path!r} is not in {repo.repo_id} at {revision}")
    repo, f, fd = opened
    media = mimetypes.guess_type(f.path)[0] or "application/octet-stream"
    headers = {
        "ETag": f'"{f.sha256}"',
        "X-Repo-Commit": repo.sha,
        "Accept-Ranges": "bytes",
        "Cache-Control": "no-cache",
    }
    if not Path("/proc/self/fd").is_dir():  # no way to reopen a descriptor here: serve the path
        os.close(fd)
        return HubFileResponse(f.absolute, stat_result=os.stat(f.absolute), media_type=media, headers=headers)
    return IndexedFileResponse(fd, media_type=media, headers=headers)


FILE_RESPONSES = {
    200: {"content": {"application/octet-stream": {}}, "description": "The file; Range requests give 206"},
    206: {"description": "Partial content"},
    **errors(400, 404, 416, hub=True),
}


@router.api_route(
    "/datasets/{org}/{name}/resolve/{revision}/{path:path}",
    methods=["GET", "HEAD"],
    summary="Download a dataset file",
    response_model=None,
    responses=FILE_RESPONSES,
)
def resolve_dataset_file(org: str, name: str, revision: str, path: str, index: IndexDep):
    """A dataset file, with ``ETag``, ``X-Repo-Commit``, ``Content-Length`` and Range support."""
    return _resolve(index, "datasets", org, name, revision, path)


@router.api_route(
    "/{org}/{name}/resolve/{revision}/{path:path}",
    methods=["GET", "HEAD"],
    summary="Download a model file",
    response_model=None,
    responses=FILE_RESPONSES,
)
def resolve_model_file(org: str, name: str, revision: str, path: str, index: IndexDep):
    """A model file, with ``ETag``, ``X-Repo-Commit``, ``Content-Length`` and Range support."""
    return _resolve(index, "models", org, name, revision, path)
