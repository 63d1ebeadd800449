"""``POST /v1/eval/score`` and ``GET /v1/reports/{id}``."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, Response
from pydantic import ValidationError

from api.deps import ScorerDep
from api.schemas import ScoreRequest, ScoreResponse, errors

router = APIRouter(prefix="/v1", tags=["scoring"])
INLINE_POSES = 2000

BODY_DOC = {
    "requestBody": {
        "content": {
            "application/json": {"schema": ScoreRequest.model_json_schema(ref_template="#/components/schemas/{model}")},
            "text/plain": {"schema": {"type": "string"}, "description": "a BVH of the MANN dog skeleton"},
            "application/vnd.apache.parquet": {
                "schema": {"type": "string", "format": "binary"},
                "description": "a LeRobot-style parquet with observation.state",
            },
        },
        "required": True,
    }
}


@router.post("/eval/score", response_model=ScoreResponse, openapi_extra=BODY_DOC, responses=errors(409, 413, 415, 422))
async def create_score(
    request: Request,
    scorer: ScorerDep,
    metrics: Annotated[
        str | None, Query(description="comma-separated metrics (default gmm_half_pose,gmm_full_pose)")
    ] = None,
) -> Response:
    """Score a motion (JSON poses, a BVH upload or a parquet) with the evaluation module."""
    body = await request.body()
    kind = request.headers.get("content-type", "application/json").split(";")[0].strip().lower()
    wanted = [m.strip() for m in metrics.split(",") if m.strip()] if metrics else None
    if kind == "application/json":
        try:
            req = ScoreRequest.model_validate_json(body or b"null")  # parsed and validated in pydantic-core
        except ValidationError as exc:
            if any(e["type"] == "json_invalid" for e in exc.errors()):
                raise HTTPException(422, detail=f"body: not valid JSON ({exc.errors()[0]['msg']})") from None
            raise HTTPException(
                422, detail=[{"loc": ["body", *e["loc"]], "msg": e["msg"], "type": e["type"]} for e in exc.errors()]
            ) from None
        (morphology, poses), fps = scorer.poses_from_json(req.motion.poses, req.motion.names), req.motion.fps
        wanted = wanted or req.metrics
    elif kind in ("text/plain", "application/x-bvh", "text/x-bvh"):
        morphology, poses, fps = scorer.poses_from_bvh(body)
    elif kind in ("application/vnd.apache.parquet", "application/x-parquet", "application/octet-stream"):
        morphology, poses, fps = scorer.poses_from_parquet(body)
        fps = fps or 60.0
    else:
        raise HTTPException(
            415,
            detail=f"content-type {kind!r}: send application/json, text/plain (BVH) or application/vnd.apache.parquet",
        )
    if len(poses) <= INLINE_POSES:  # a few ms: cheaper than the hand-off to a thread
        report_id, scores = scorer.score(morphology, poses, fps, wanted)
    else:  # long motions in a thread (numpy releases the GIL), so that the event loop keeps serving
        report_id, scores = await run_in_threadpool(scorer.score, morphology, poses, fps, wanted)
    # Serialized by pydantic-core in one call: FastAPI's generic path (jsonable_encoder over every per-frame number) costs milliseconds.
    body = ScoreResponse(
        report_id=report_id, morphology=morphology, frames=len(poses), fps=fps, scores=scores
    ).model_dump_json()
    # The connection is closed after each score: a client's keep-alive connections stay with the worker process that
    # accepted them, and 8 of them split 5 / 3 or 6 / 2 between 2 workers doubled the p99; a new connection goes to
    # whichever worker is free to accept it (benchmarks/README.md).
    return Response(content=body, media_type="application/json", headers={"Connection": "close"})


@router.get(
    "/reports/{report_id}",
    response_class=FileResponse,
    responses={200: {"content": {"application/octet-stream": {}}, "description": "a Rerun .rrd"}, **errors(404)},
)
def read_report(report_id: str, scorer: ScorerDep) -> FileResponse:
    """The Rerun recording of a scoring call (dog skeleton and per-frame scores)."""
    if not (len(report_id) == 32 and all(c in "0123456789abcdef" for c in report_id)):
        raise HTTPException(404, detail=f"report {report_id!r} not found")
    path = scorer.report(report_id)
    if path is None:
        raise HTTPException(
            404, detail=f"report {report_id} not found (reports are kept for the last {scorer.max_reports} calls)"
        )
    return FileResponse(path, media_type="application/octet-stream", filename=f"{report_id}.rrd")
