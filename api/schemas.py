"""Request and response models of motionhub's own routes (units in the field descriptions)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from eval.metrics import METRICS as REGISTRY
from eval.metrics import upload_metrics
from hub.input_checks import FPS_RANGE


class DatasetPublic(BaseModel):
    """A dataset in the catalogue."""

    repo_id: str
    sha: str = Field(description="content revision (40 hex digits)")
    episodes: int
    frames: int
    fps: int = Field(description="frames per second")
    tasks: int
    licence: list[str] = Field(description="licences of the sources, as they state them")
    publishable: bool = Field(description="false when the dataset holds data that must never be published (Human3.6M)")


class DatasetsPublic(BaseModel):
    data: list[DatasetPublic]
    count: int


class EpisodePublic(BaseModel):
    episode_index: int
    task: str
    frames: int
    source: str
    licence: str
    clip: str | None = None


class DatasetDetail(DatasetPublic):
    card: str = Field(description="the dataset card (README.md)")
    features: dict = Field(description="LeRobot features: dtype, shape, names")
    sources: dict
    episode_list: list[EpisodePublic]


class ModelPublic(BaseModel):
    repo_id: str
    sha: str
    files: list[str]


class ModelsPublic(BaseModel):
    data: list[ModelPublic]
    count: int


class ModelDetail(ModelPublic):
    card: str
    config: dict


METRICS = upload_metrics()
Metric = Literal[METRICS]
_METRIC_LIST = "; ".join(
    f"{m}: {REGISTRY[m].about} ({REGISTRY[m].unit}, {REGISTRY[m].better} is better)" for m in METRICS
)


class MotionIn(BaseModel):
    """A dog motion as Dog Code poses: dog-mocap's observation.state per frame."""

    fps: float = Field(60, ge=FPS_RANGE[0], le=FPS_RANGE[1], description="frames per second of the poses")
    poses: list[list[float]] = Field(
        min_length=1,
        description="(T, 129) per frame: 21 joints x 6D local rotation (Hips root-centric), then Hips position in m (root-centric)",
    )
    names: list[str] | None = Field(None, description="names of the 129 numbers, if not dog-mocap's order")


class ScoreRequest(BaseModel):
    motion: MotionIn
    metrics: list[Metric] | None = Field(
        None,
        max_length=2 * len(METRICS),
        description=f"metrics to compute, each once (default: gmm_half_pose and gmm_full_pose). {_METRIC_LIST}",
    )


class ScoreResponse(BaseModel):
    report_id: str = Field(description="GET /v1/reports/{report_id} returns the Rerun recording")
    morphology: str = Field(description="whose poses these are (dog), which decides the scores that apply")
    frames: int
    fps: float
    scores: dict = Field(
        description="per metric: mean and per-frame values (the GMM scores), or the value of the whole motion (jitter), "
        "each with its unit"
    )


class ErrorDetail(BaseModel):
    """motionhub's own error format: what is wrong, naming the field."""

    detail: str | list


class HubError(BaseModel):
    """The Hugging Face Hub's error format (with the X-Error-Code header)."""

    error: str


def errors(*codes: int, hub: bool = False) -> dict:
    """OpenAPI ``responses`` for the given error codes."""
    text = {
        400: "bad request",
        404: "not found",
        409: "the store lacks what this needs",
        413: "request body too large",
        415: "unsupported content type",
        416: "range not satisfiable",
        422: "malformed input: the field and the reason",
        503: "every worker is busy: retry after the Retry-After header's seconds",
    }
    return {c: {"description": text[c], "model": HubError if hub else ErrorDetail} for c in codes}


class Health(BaseModel):
    status: str


class Ready(BaseModel):
    ready: bool
    datasets: int
    models: int
    metrics: list[str]
