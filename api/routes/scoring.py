"""``POST /v1/eval/score`` and ``GET /v1/reports/{id}``.

The body is read here and everything after (counting its numbers, decoding, validating, scoring, saving the report's
motion; rendering a report) runs in the service's worker pool (``api.work``), never on the event loop.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query, Request
from fastapi.responses import FileResponse, Response
from pydantic import ValidationError

from api.deps import ScorerDep
from api.errors import unprocessable
from api.schemas import ScoreRequest, ScoreResponse, errors
from eval.scoring import METRICS, Scorer
from hub.demo import demo_bvh
from hub.formats import BVH_MEDIA_TYPES
from hub.input_checks import Limits, count_numbers
from model_zoo.registry import json_body_schema

router = APIRouter(prefix="/v1", tags=["scoring"])
PARQUET_TYPES = ("application/vnd.apache.parquet", "application/x-parquet", "application/octet-stream")


def _dog_poses_example() -> dict:
    """Half a second of the procedural demo dog's walk as dog-mocap poses (works as it is, no data needed)."""
    from hub.datasets.dog_mocap import episode_frames
    from hub.demo import demo_dog

    walk = demo_dog("walk", seconds=0.5)
    poses = episode_frames(walk, False)["observation.state"]
    return {"motion": {"fps": walk.fps, "poses": poses.round(5).tolist()}}


BODY_DOC = {
    "requestBody": {
        "content": {
            "application/json": {"schema": json_body_schema(ScoreRequest), "example": _dog_poses_example()},
            "text/plain": {
                "schema": {"type": "string"},
                "description": "a BVH of the MANN dog skeleton",
                "example": demo_bvh("dog", "walk"),
            },
            "application/vnd.apache.parquet": {
                "schema": {"type": "string", "format": "binary"},
                "description": "a LeRobot-style parquet with observation.state",
            },
        },
        "required": True,
    }
}


def score_body(scorer: Scorer, limits: Limits, body: bytes, kind: str, wanted: list[str] | None) -> str:
    """The scores of a request body as the response's JSON (in a worker thread)."""
    if kind not in ("application/json", *BVH_MEDIA_TYPES, *PARQUET_TYPES):
        raise HTTPException(
            415,
            detail=f"content-type {kind!r}: send application/json, text/plain (BVH) or application/vnd.apache.parquet",
        )
    if kind in PARQUET_TYPES:
        morphology, poses, fps = scorer.poses_from_parquet(body)  # its size is checked from its metadata
        fps = fps or 60.0
    else:
        limits.check_values(count_numbers(body, kind))  # before anything is parsed
        if kind == "application/json":
            try:
                req = ScoreRequest.model_validate_json(body or b"null")  # parsed and validated in pydantic-core
            except ValidationError as exc:
                raise unprocessable(exc) from None
            (morphology, poses), fps = scorer.poses_from_json(req.motion.poses, req.motion.names), req.motion.fps
            wanted = wanted or req.metrics
        else:
            morphology, poses, fps = scorer.poses_from_bvh(body)
    report_id, scores = scorer.score(morphology, poses, fps, wanted)
    # Serialized by pydantic-core in one call: FastAPI's generic path (jsonable_encoder over every per-frame number) costs milliseconds.
    return ScoreResponse(
        report_id=report_id, morphology=morphology, frames=len(poses), fps=fps, scores=scores
    ).model_dump_json()


def _metrics(text: str | None) -> list[str] | None:
    """The ``metrics`` query: a comma-separated set of the known metrics (at most one of each kept)."""
    if not text:
        return None
    names = list(dict.fromkeys(m.strip() for m in text.split(",") if m.strip()))
    unknown = [m for m in names if m not in METRICS]
    if unknown:
        raise HTTPException(422, detail=f"metrics: unknown {unknown[:5]}; the metrics are {', '.join(METRICS)}")
    return names or None


@router.post(
    "/eval/score", response_model=ScoreResponse, openapi_extra=BODY_DOC, responses=errors(409, 413, 415, 422, 503)
)
async def create_score(
    request: Request,
    scorer: ScorerDep,
    metrics: Annotated[
        str | None,
        Query(
            max_length=256,
            description=f"comma-separated, of {', '.join(METRICS)} (default gmm_half_pose,gmm_full_pose)",
        ),
    ] = None,
) -> Response:
    """Score a motion (JSON poses, a BVH upload or a parquet) with the evaluation module."""
    wanted = _metrics(metrics)
    body = await request.body()
    kind = request.headers.get("content-type", "application/json").split(";")[0].strip().lower()
    settings = request.app.state.settings
    answer = await request.app.state.work.run(score_body, scorer, settings.limits, body, kind, wanted)
    # The connection is closed after each score: a client's keep-alive connections stay with the worker process that
    # accepted them, and 8 of them split 5 / 3 or 6 / 2 between 2 workers doubled the p99; a new connection goes to
    # whichever worker is free to accept it (benchmarks/README.md).
    return Response(content=answer, media_type="application/json", headers={"Connection": "close"})


@router.get(
    "/reports/{report_id}",
    response_class=FileResponse,
    responses={200: {"content": {"application/octet-stream": {}}, "description": "a Rerun .rrd"}, **errors(404, 503)},
)
async def read_report(report_id: str, scorer: ScorerDep, request: Request) -> FileResponse:
    """The Rerun recording of a scoring call (dog skeleton and per-frame scores)."""
    if not (len(report_id) == 32 and all(c in "0123456789abcdef" for c in report_id)):
        raise HTTPException(404, detail=f"report {report_id!r} not found")
    path = await request.app.state.work.run(scorer.report, report_id)  # the first request renders it
    if path is None:
        raise HTTPException(
            404, detail=f"report {report_id} not found (reports are kept for the last {scorer.max_reports} calls)"
        )
    return FileResponse(path, media_type="application/octet-stream", filename=f"{report_id}.rrd")
