"""The hub's web page: ``/`` (the catalogue), ``/datasets/{org}/{name}`` and ``/models/{org}/{name}`` (card, files,
the lines that download them, a dataset's episodes), ``/reports`` (the suites' and the scoring calls' reports), and
what opens a recording in Rerun's web viewer (``/viewer/``, ``api.pages.viewer``): ``/rrd/...`` serves an episode's
recording (``datasets view --save``'s, made once per dataset revision and kept in the store's cache) or a suite's
report; ``/try`` (a form per method route that says how its answer looks, ``HttpRoute.draw``: the page's script
calls the route, then ``POST /try/record/<route>`` draws the answer into a recording). Read-only like the rest of the
service (what it writes is cache: recordings); the recordings are made in its worker pool, under its limits.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from fastapi import APIRouter, HTTPException, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, HTMLResponse

from api.deps import IndexDep, ScorerDep
from api.pages.html import Html, card_html, code_block, escape, front_matter, link, page, size_text, table
from api.pages.viewer import VIEWER_FILES, viewer_dir, viewer_url
from api.repos import Repo
from api.routes.scoring import read_report
from hub.constants import MOTIONHUB_META_FILE

__all__ = ["router"]

router = APIRouter(include_in_schema=False)
RRD = "application/octet-stream"
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
STATIC = Path(__file__).parent / "static"


def _store_root(request: Request) -> Path:
    return Path(request.app.state.index.store.root)


def _meta(repo: Repo) -> dict:
    f = repo.files.get(MOTIONHUB_META_FILE)
    return json.loads(f.absolute.read_text()) if f else {}


def _licences(repo: Repo) -> str:
    if repo.kind == "datasets":
        return ", ".join(sorted({s["licence"] for s in _meta(repo).get("sources", {}).values()}))
    return front_matter(repo.card())[0].get("license", "")


def _find(request: Request, kind: str, org: str, name: str) -> Repo:
    repo = request.app.state.index.get(kind, f"{org}/{name}")
    if repo is None:
        raise HTTPException(404, detail=f"{kind[:-1]} {org}/{name} is not in this store")
    return repo


@router.get("/", response_class=HTMLResponse)
def catalogue(index: IndexDep) -> str:
    datasets = [
        (link(f"/datasets/{r.repo_id}", r.repo_id), _meta(r).get("kind", ""), len(_meta(r).get("episodes", [])),
         Html(f'<span class="licence">{escape(_licences(r))}</span>'))
        for r in index.of_kind("datasets")
    ]  # fmt: skip
    models = [
        (link(f"/models/{r.repo_id}", r.repo_id), len(r.files), Html(f'<span class="licence">{escape(_licences(r))}</span>'))
        for r in index.of_kind("models")
    ]  # fmt: skip
    return page(
        "The hub",
        Html("<h2>Datasets</h2>"),
        table(("dataset", "kind", "episodes", "licence"), datasets) if datasets else Html("<p>No dataset yet.</p>"),
        Html("<h2>Models</h2>"),
        table(("model", "files", "licence"), models) if models else Html("<p>No model yet.</p>"),
    )


def _files(repo: Repo) -> Html:
    rows = [(f.path, size_text(f.size)) for f in sorted(repo.files.values(), key=lambda f: f.path)]
    return table(("file", "size"), rows)


def _endpoint(request: Request) -> str:
    return str(request.base_url).rstrip("/")


@router.get("/datasets/{org}/{name}", response_class=HTMLResponse)
def dataset_page(org: str, name: str, request: Request) -> str:
    repo = _find(request, "datasets", org, name)
    base = _endpoint(request)
    episodes = [
        (e["episode_index"], e.get("task", ""), e.get("frames", ""), e.get("clip", ""),
         "yes" if e.get("mirrored") else "", e.get("source", ""), e.get("licence", ""),
         link(viewer_url(f"{base}/rrd/datasets/{repo.repo_id}/{e['episode_index']}.rrd"), "view"))
        for e in _meta(repo).get("episodes", [])
    ]  # fmt: skip
    lines = (
        f"# HF_ENDPOINT={base}\n"
        "from huggingface_hub import snapshot_download\n"
        f'snapshot_download("{repo.repo_id}", repo_type="dataset")\n\n'
        "from lerobot.datasets.lerobot_dataset import LeRobotDataset\n"
        f'dataset = LeRobotDataset("{repo.repo_id}")'
    )
    table_ = table(("episode", "task", "frames", "clip", "mirrored", "source", "licence", ""), episodes)
    return _repo_page(repo, lines, Html("<h2>Episodes</h2>"), table_)


def _repo_page(repo: Repo, lines: str, *middle: Html) -> str:
    """A repository's page: licence and revision, the lines to copy, ``middle``, the card, the files."""
    licence = Html(f'<p>Licence: <span class="licence">{escape(_licences(repo))}</span> &middot; revision '
                   f"{escape(repo.sha[:12])}</p>")  # fmt: skip
    files = (Html("<h2>Card</h2>"), card_html(repo.card()), Html("<h2>Files</h2>"), _files(repo))
    return page(repo.repo_id, licence, code_block(lines), *middle, *files, script=True)


@router.get("/models/{org}/{name}", response_class=HTMLResponse)
def model_page(org: str, name: str, request: Request) -> str:
    repo = _find(request, "models", org, name)
    lines = (
        f"# HF_ENDPOINT={_endpoint(request)}\n"
        "from huggingface_hub import snapshot_download\n"
        f'path = snapshot_download("{repo.repo_id}")\n\n'
        "from model_zoo.registry import method_of_repo  # the method that reads it (from_pretrained, strict)\n"
        f'model = method_of_repo("{repo.repo_id}").load(path)'
    )
    return _repo_page(repo, lines)


def suite_reports(root: Path) -> list[Path]:
    """The suites' reports in the store (``motionhub eval run SUITE`` writes ``<store>/eval/SUITE/report.rrd``)."""
    return sorted(p for p in (root / "eval").glob("*/report.rrd") if NAME.match(p.parent.name))


def scoring_reports(root: Path) -> list[Path]:
    """The scoring calls' reports kept in the store (``<store>/reports/<id>/``), newest first."""
    folders = [p for p in (root / "reports").glob("*") if (p / "scores.json").is_file() and NAME.match(p.name)]
    return sorted(folders, key=lambda p: p.stat().st_mtime_ns, reverse=True)


@router.get("/reports", response_class=HTMLResponse)
def reports_page(request: Request) -> str:
    root, base = _store_root(request), _endpoint(request)
    suites = [
        (p.parent.name, size_text(p.stat().st_size), link(viewer_url(f"{base}/rrd/eval/{p.parent.name}.rrd"), "view"))
        for p in suite_reports(root)
    ]
    scored = [
        (p.name, json.loads((p / "scores.json").read_text()).get("morphology", ""),
         link(viewer_url(f"{base}/rrd/reports/{p.name}.rrd"), "view"))
        for p in scoring_reports(root)
    ]  # fmt: skip
    return page(
        "Reports",
        Html("<h2>Evaluation suites</h2><p>Written by <code>motionhub eval run SUITE</code>.</p>"),
        table(("suite", "size", ""), suites) if suites else Html("<p>No suite report in this store yet.</p>"),
        Html("<h2>Scoring calls</h2><p>Made by <code>POST /v1/eval/score</code>.</p>"),
        table(("report", "morphology", ""), scored) if scored else Html("<p>No scoring report yet.</p>"),
    )


def _episode_recording(root: Path, repo: Repo, episode: int) -> Path:
    """The episode's recording, made once per dataset revision into the store's cache (whole or not at all)."""
    from hub.datasets.view import record_episode
    from hub.io import atomic_path
    from model_zoo.registry import dataset_kinds

    out = root / "cache" / "views" / repo.repo_id / repo.sha / f"episode-{episode}.rrd"
    if not out.is_file():
        with atomic_path(out) as tmp:
            record_episode(repo.root, episode, tmp, dataset_kinds())
    return out


@router.get("/rrd/datasets/{org}/{name}/{episode}.rrd")
async def episode_recording(org: str, name: str, episode: int, request: Request) -> FileResponse:
    repo = _find(request, "datasets", org, name)
    count = len(_meta(repo).get("episodes", []))
    if not 0 <= episode < count:
        raise HTTPException(404, detail=f"{repo.repo_id} has episodes 0-{count - 1}, not {episode}")
    path = await request.app.state.work.run(_episode_recording, _store_root(request), repo, episode)
    return FileResponse(path, media_type=RRD)


@router.get("/rrd/eval/{suite}.rrd")
def suite_recording(suite: str, request: Request) -> FileResponse:
    found = {p.parent.name: p for p in suite_reports(_store_root(request))}
    if suite not in found:
        raise HTTPException(404, detail=f"no report of suite {suite!r} in this store; run: motionhub eval run {suite}")
    return FileResponse(found[suite], media_type=RRD)


@router.get("/rrd/reports/{report_id}.rrd")
async def scoring_recording(report_id: str, scorer: ScorerDep, request: Request) -> FileResponse:
    """``GET /v1/reports/{id}`` under a name ending in .rrd (how the web viewer knows a recording file)."""
    return await read_report(report_id, scorer, request)


@router.get("/viewer/")
async def viewer_index(request: Request) -> FileResponse:
    folder = await request.app.state.work.run(viewer_dir, _store_root(request))
    return FileResponse(folder / "index.html", media_type="text/html")


@router.get("/viewer/{name}")
async def viewer_file(name: str, request: Request) -> FileResponse:
    if name not in VIEWER_FILES:
        raise HTTPException(404, detail=f"the viewer has no file {name!r}")
    folder = await request.app.state.work.run(viewer_dir, _store_root(request))
    media = {".wasm": "application/wasm", ".js": "text/javascript", ".html": "text/html"}.get(Path(name).suffix)
    return FileResponse(folder / name, media_type=media)


TRIED_KEPT = 32  # try-it recordings kept in the store's cache, the oldest dropped


def _drawable(request: Request) -> list[tuple[str, object]]:
    """(method name, HttpRoute) of every served route that says how its answer looks (``HttpRoute.draw``)."""
    found = []
    for name, (_, service) in request.app.state.models.methods.items():
        found += [(name, route) for route in service.http if route.draw is not None]
    return found


def _form(route) -> Html:
    content = route.request_body["content"]
    example = json.dumps(content.get("application/json", {}).get("example", {}), indent=1)
    takes_text = any(m.startswith("text/") for m in route.media_types)
    upload = "a BVH file, sent as it is" if takes_text else "a keypoint file (sent in the JSON as file_name, file_text)"
    return Html(
        f'<form class="try" data-path="{escape(route.path)}" data-text="{int(takes_text)}" '
        f'data-replaces="{escape(",".join(route.upload_replaces))}"><h2>POST {escape(route.path)}</h2>'
        f'<p>{escape(route.summary)}</p><p>Upload {escape(upload)}: <input type="file"></p>'
        f'<p>or send this request (edit it):</p><textarea rows="8">{escape(example)}</textarea>'
        '<p><button type="submit">send and view</button></p><div class="result"></div></form>'
    )


@router.get("/try", response_class=HTMLResponse)
def try_page(request: Request) -> str:
    forms = [_form(route) for _, route in _drawable(request)]
    intro = Html("<p>Each form calls the method's own route, then opens what it answered in Rerun's web viewer.</p>")
    return page("Try it", intro, *forms, script=True)


def _record(root: Path, route, served, answer: dict) -> str:
    """The drawing of ``answer`` as a recording in the store's cache; its id."""
    import uuid

    from eval.registry import SuiteResult
    from eval.reports import write_report

    folder = root / "cache" / "try"
    made = folder / uuid.uuid4().hex
    result = SuiteResult(f"try {route.path}", {}, [], skeletons=route.draw(served, answer))
    write_report(result, made, command=f"POST {route.path}")
    for old in sorted(folder.iterdir(), key=lambda p: p.stat().st_mtime_ns)[:-TRIED_KEPT]:
        shutil.rmtree(old, ignore_errors=True)
    return made.name


@router.post("/try/record/{path:path}")
async def record_answer(path: str, request: Request) -> dict:
    """A served route's answer (JSON) drawn into a recording; where the viewer opens it."""
    found = {route.path: (name, route) for name, route in _drawable(request)}
    if f"/{path}" not in found:
        raise HTTPException(404, detail=f"no route /{path} draws its answers; see /try")
    name, route = found[f"/{path}"]
    try:
        answer = json.loads(await request.body())
    except ValueError as exc:
        raise HTTPException(422, detail=f"the body is not the JSON the route answered ({exc})") from None
    served = await run_in_threadpool(request.app.state.models.require, name)
    try:
        made = await request.app.state.work.run(_record, _store_root(request), route, served, answer)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise HTTPException(422, detail=f"not an answer of /{path}: {type(exc).__name__}: {exc}") from None
    return {"viewer": viewer_url(f"{_endpoint(request)}/rrd/try/{made}.rrd"), "recording": f"/rrd/try/{made}.rrd"}


@router.get("/rrd/try/{made}.rrd")
def tried_recording(made: str, request: Request) -> FileResponse:
    path = _store_root(request) / "cache" / "try" / made / "report.rrd"
    if not (NAME.match(made) and path.is_file()):
        raise HTTPException(404, detail=f"no recording {made!r} (the last {TRIED_KEPT} are kept)")
    return FileResponse(path, media_type=RRD)


@router.get("/favicon.ico", status_code=204)
def favicon() -> None:
    """No icon (a browser asks for one with every page)."""


@router.get("/static/motionhub.js")
def page_script() -> FileResponse:
    return FileResponse(STATIC / "motionhub.js", media_type="text/javascript")
