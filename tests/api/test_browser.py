"""The hub's web page in a real browser: headless Chromium from Debian's package, driven by Playwright (its Python
package, no browser download), against a real ``motionhub serve``. Skipped with the reason where either is absent
(``make test`` installs Chromium where it can)."""

from __future__ import annotations

import shutil
from urllib.parse import quote

import httpx
import pytest

from tests.api.conftest import HOSTILE

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH (apt-get install chromium): skipped")
sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (the test extra has it)")
# root needs --no-sandbox; WebGL through SwiftShader, as on a machine without a GPU
FLAGS = ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield chromium
        chromium.close()


@pytest.fixture
def tab(browser):
    """A page that records its console errors, failed requests and every URL it asked for."""
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.problems, page.requested = [], []
    page.on("console", lambda m: m.type == "error" and page.problems.append(f"console: {m.text}"))
    page.on("pageerror", lambda e: page.problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: page.problems.append(f"request failed: {r.url}"))
    page.on("request", lambda r: page.requested.append(r.url))
    yield page
    context.close()


def test_the_catalogue_lists_the_store_and_a_card_renders(tab, site, page_store):
    tab.goto(f"{site}/")
    listed = tab.locator("table a").all_inner_texts()
    assert set(page_store.list_datasets()) <= set(listed) and "motionhub/dogcode" in listed
    tab.click("text=motionhub/dog-mocap")
    assert tab.locator("main > h1").inner_text() == "motionhub/dog-mocap"
    assert tab.locator(".card h1, .card h2").count() >= 2 and tab.locator(".card table").count() >= 1
    assert tab.locator("pre.copy button").count() == 1  # the page's script ran
    assert not tab.problems, tab.problems


def test_a_card_holding_script_shows_it_as_text(tab, site):
    tab.goto(f"{site}/datasets/motionhub/dog-mocap")
    assert tab.title() == "motionhub/dog-mocap - motionhub"  # the card's script did not run
    assert HOSTILE.split(" ")[0] in tab.locator(".card").inner_text()
    assert tab.locator(".card script, .card img").count() == 0


def test_view_opens_the_episode_in_the_web_viewer(tab, site):
    tab.goto(f"{site}/datasets/motionhub/icub-retargets")
    with tab.expect_request(lambda r: "/rrd/datasets/motionhub/icub-retargets/0.rrd" in r.url, timeout=120_000):
        tab.click("text=view >> nth=0", timeout=120_000)  # the page renders slowly on a loaded 2-core machine
    tab.wait_for_selector("canvas", timeout=60_000)
    tab.wait_for_timeout(3000)  # the viewer decodes the recording and draws
    assert tab.url.startswith(f"{site}/viewer/?url=")
    assert all(u.startswith(site) for u in tab.requested), [u for u in tab.requested if not u.startswith(site)]
    assert not tab.problems, tab.problems


def test_a_scoring_report_opens_in_the_viewer_from_the_reports_page(tab, site, dog_poses):
    reply = httpx.post(f"{site}/v1/eval/score", json={"motion": {"fps": 60, "poses": dog_poses[:60].tolist()}})
    report_id = reply.json()["report_id"]
    tab.goto(f"{site}/reports")
    with tab.expect_request(lambda r: r.url.endswith(f"/rrd/reports/{report_id}.rrd"), timeout=120_000):
        tab.click(f"a[href*='{quote(report_id)}']")
    tab.wait_for_selector("canvas", timeout=60_000)
    assert not tab.problems, tab.problems


def test_a_try_it_form_round_trips_into_the_viewer(tab, site):
    """The walking form as it opens (the route's own example): POST to the method's route, the answer drawn, the
    viewer opened on the recording."""
    tab.goto(f"{site}/try")
    form = tab.locator("form.try[data-path='/v1/generate/humanoid-walk']")
    with tab.expect_request(lambda r: "/rrd/try/" in r.url, timeout=180_000):
        form.locator("button").click()
    tab.wait_for_selector("canvas", timeout=60_000)
    assert tab.url.startswith(f"{site}/viewer/?url=")
    assert not tab.problems, tab.problems
