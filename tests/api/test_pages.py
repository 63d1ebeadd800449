"""The hub's web page, over HTTP against a real ``motionhub serve``: the catalogue, the cards, the episodes and reports
that open in Rerun's web viewer (served by the service from the wheel), escaping, and no external link anywhere.
(In a real browser: tests/api/test_browser.py.)"""

from __future__ import annotations

import re
import time

import httpx


def _get(url: str) -> httpx.Response:
    reply = httpx.get(url, timeout=120)
    assert reply.status_code == 200, (url, reply.status_code, reply.text[:300])
    return reply


def _links(html: str) -> list[str]:
    return re.findall(r'(?:src|href)="([^"]*)"', html)


def _local(link: str, base: str) -> bool:
    """Relative (no scheme, not protocol-relative) or on this service."""
    return link.startswith(base) or not (re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", link) or link.startswith("//"))


def test_the_catalogue_lists_what_the_store_holds_with_licences(site, page_store):
    html = _get(f"{site}/").text
    for repo in page_store.list_datasets():
        assert f'href="/datasets/{repo}"' in html
    assert 'href="/models/motionhub/dogcode"' in html and 'href="/models/motionhub/lifting-stgnet"' in html
    assert "CC BY-NC 4.0" in html and "cc-by-nc-4.0" in html


def test_a_dataset_page_renders_its_card_files_download_lines_and_episodes(site):
    html = _get(f"{site}/datasets/motionhub/dog-mocap").text
    assert "<h1>motionhub/dog-mocap</h1>" in html and "<table>" in html
    assert "snapshot_download(&quot;motionhub/dog-mocap&quot;, repo_type=&quot;dataset&quot;)" in html
    assert "LeRobotDataset(&quot;motionhub/dog-mocap&quot;)" in html and f"HF_ENDPOINT={site}" in html
    assert "meta/info.json" in html and re.search(r"data/chunk-000/file-000\.parquet</td><td>[\d.]+ [kM]?B", html)
    views = re.findall(r'href="(/viewer/\?url=[^"]+)"', html)
    assert len(views) == 10  # the 5 clips of the served store and their mirrors
    assert "%2Frrd%2Fdatasets%2Fmotionhub%2Fdog-mocap%2F0.rrd" in views[0]


def test_what_a_card_holds_is_shown_as_text(site):
    html = _get(f"{site}/datasets/motionhub/dog-mocap").text
    assert "<script>document.title" not in html and "<img src=x" not in html
    assert "&lt;script&gt;document.title=&#x27;pwned&#x27;&lt;/script&gt;" in html or "&lt;script&gt;" in html
    assert "<th>a</th>" in html  # the card's own Markdown table is rendered


def test_no_page_links_outside_the_service(site):
    pages = ["/", "/datasets/motionhub/dog-mocap", "/datasets/motionhub/icub-retargets", "/reports"]
    pages += ["/models/motionhub/dogcode", "/models/motionhub/mann-icub", "/viewer/"]
    for path in pages:
        html = _get(f"{site}{path}").text
        outside = [
            link for link in _links(html) if not _local(link, site) and not link.startswith(("re_", "fav", "apple"))
        ]
        assert not outside, (path, outside)
        assert "fonts.googleapis" not in html


def test_an_episode_opens_as_its_recording_made_once_and_kept(site, page_store):
    from rerun.experimental import RrdReader

    url = f"{site}/rrd/datasets/motionhub/icub-retargets/1.rrd"
    first = _get(url)
    cached = list((page_store.root / "cache" / "views" / "motionhub" / "icub-retargets").rglob("episode-1.rrd"))
    assert len(cached) == 1 and cached[0].read_bytes() == first.content
    written = cached[0].stat().st_mtime_ns
    start = time.perf_counter()
    assert _get(url).content == first.content and cached[0].stat().st_mtime_ns == written
    assert time.perf_counter() - start < 10  # served from the cache (the figure: benchmarks/README.md)
    entities = RrdReader(str(cached[0])).store().schema().entity_paths()
    assert any(e.startswith("/world/icub") for e in entities)
    assert httpx.get(f"{site}/rrd/datasets/motionhub/icub-retargets/999.rrd").status_code == 404
    assert httpx.get(f"{site}/rrd/datasets/motionhub/nothing/0.rrd").status_code == 404


def test_reports_list_the_suites_and_the_scoring_calls(site, dog_poses):
    reply = httpx.post(f"{site}/v1/eval/score", json={"motion": {"fps": 60, "poses": dog_poses[:60].tolist()}})
    report_id = reply.json()["report_id"]
    html = _get(f"{site}/reports").text
    assert "datasets" in html and "%2Frrd%2Feval%2Fdatasets.rrd" in html
    assert report_id in html and f"%2Frrd%2Freports%2F{report_id}.rrd" in html
    assert _get(f"{site}/rrd/eval/datasets.rrd").content[:4] == b"RRF2"
    assert httpx.get(f"{site}/rrd/eval/nothing.rrd").status_code == 404


def test_the_web_viewer_is_served_from_the_wheel(site):
    index = _get(f"{site}/viewer/").text
    assert "re_viewer.js" in index
    wasm = _get(f"{site}/viewer/re_viewer_bg.wasm")
    assert wasm.headers["content-type"] == "application/wasm" and wasm.content[:4] == b"\0asm"
    assert httpx.get(f"{site}/viewer/../../etc/passwd").status_code == 404
    assert httpx.get(f"{site}/viewer/secret.txt").status_code == 404


def test_the_try_it_forms_start_from_the_routes_examples_and_their_answers_are_drawn(site):
    html = _get(f"{site}/try").text
    paths = re.findall(r'data-path="([^"]+)"', html)
    assert sorted(paths) == ["/v1/generate/humanoid-walk", "/v1/lift", "/v1/map/human-to-quadruped"]
    spec = _get(f"{site}/openapi.json").json()
    walk_example = spec["paths"]["/v1/generate/humanoid-walk"]["post"]["requestBody"]["content"]["application/json"]
    answer = httpx.post(f"{site}/v1/generate/humanoid-walk", json=walk_example["example"], timeout=120).json()
    made = httpx.post(f"{site}/try/record/v1/generate/humanoid-walk", json=answer, timeout=120)
    assert made.status_code == 200, made.text
    recording = _get(f"{site}{made.json()['recording']}").content
    assert recording[:4] == b"RRF2" and made.json()["viewer"].startswith("/viewer/?url=")
    assert httpx.post(f"{site}/try/record/v1/nothing", json={}).status_code == 404
    assert httpx.post(f"{site}/try/record/v1/generate/humanoid-walk", content=b"{not json").status_code == 422
    assert httpx.post(f"{site}/try/record/v1/generate/humanoid-walk", json={"joints": 3}).status_code == 422
    assert httpx.get(f"{site}/rrd/try/0123abc.rrd").status_code == 404
