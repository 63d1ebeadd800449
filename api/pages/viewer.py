"""Rerun's web viewer, served by the service itself at ``/viewer/`` from the rerun-sdk wheel.

rerun-sdk 0.33 ships the web viewer (HTML, JS, Wasm) inside its native bindings and serves it with
``rerun.serve_web_viewer`` on a port of its own. The service copies those files once per rerun version into the
store (``<store>/cache/rerun-web-viewer/<version>/``): a short-lived child process serves them on a free loopback port,
they are fetched, and the child ends. From then on ``/viewer/`` serves them from disk, same origin as the pages and the
recordings (no CORS, no second port), and works offline: the copy of ``index.html`` has its Google Fonts links taken
out (the viewer's own font is in the Wasm) and a first script that answers any ``fetch`` to another host with an empty
204 itself (the viewer's anonymous usage analytics, sent to tel.rerun.io, would otherwise fail offline and log
errors), so the viewer talks to this service only. A recording opens at ``/viewer/?url=<absolute URL of the .rrd>``.
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from hub.errors import MotionhubError
from hub.io import atomic_path

__all__ = ["VIEWER_FILES", "viewer_dir", "viewer_url"]

VIEWER_FILES = ("index.html", "re_viewer.js", "re_viewer_bg.wasm", "favicon.ico", "apple-touch-icon.png")
EXTERNAL_LINK = re.compile(r'\s*<link[^>]*href="https?://[^"]*"[^>]*/?>', re.S)
_LOCK = threading.Lock()
SERVE = (
    "import sys, time, rerun; rerun.serve_web_viewer(web_port=int(sys.argv[1]), open_browser=False); time.sleep(600)"
)


def _version() -> str:
    from importlib.metadata import version

    return version("rerun-sdk")


def viewer_url(rrd_url: str) -> str:
    """The page that opens ``rrd_url`` (absolute) in the viewer."""
    from urllib.parse import quote

    return f"/viewer/?url={quote(rrd_url, safe='')}"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _fetch(port: int, name: str, deadline: float) -> bytes:
    import httpx

    while True:
        try:
            reply = httpx.get(f"http://127.0.0.1:{port}/{name}", timeout=30)
            if reply.status_code == 200:
                return reply.content
            raise MotionhubError(f"rerun's web viewer answered {reply.status_code} for {name}")
        except httpx.TransportError:
            if time.monotonic() > deadline:
                raise MotionhubError("rerun's web viewer did not start within 60 s") from None
            time.sleep(0.2)


SAME_ORIGIN_ONLY = """<script>
      // motionhub: the viewer talks to this service only (no usage analytics; it works offline)
      (() => {
        const fetchHere = window.fetch.bind(window);
        window.fetch = (input, init) => {
          const url = new URL(input instanceof Request ? input.url : input, location.href);
          return url.origin === location.origin ? fetchHere(input, init) : Promise.resolve(new Response(null, { status: 204 }));
        };
      })();
    </script>"""


def _offline(index: bytes) -> bytes:
    """``index.html`` without its links to external hosts (Google Fonts' preconnect and stylesheet), with ``fetch``
    kept to this origin before anything else runs, and with streaming Wasm compilation left on: the page deletes
    ``WebAssembly.instantiateStreaming`` for ``file://`` use; served over HTTP with ``application/wasm`` the browser
    compiles the 40 MB module while it downloads and keeps the compiled code for the next visit."""
    text = EXTERNAL_LINK.sub("", index.decode()).replace("delete WebAssembly.instantiateStreaming;", "")
    return text.replace("<head>", "<head>\n    " + SAME_ORIGIN_ONLY, 1).encode()


def _copy_viewer(folder: Path) -> None:
    port = _free_port()
    child = subprocess.Popen(
        [sys.executable, "-c", SERVE, str(port)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 60
        for name in VIEWER_FILES:
            raw = _fetch(port, name, deadline)
            with atomic_path(folder / name) as tmp:
                tmp.write_bytes(_offline(raw) if name == "index.html" else raw)
    finally:
        child.kill()
        child.wait(timeout=30)


def viewer_dir(store_root: Path) -> Path:
    """The folder holding the web viewer's files for this rerun version, copied out of the wheel the first time."""
    folder = Path(store_root) / "cache" / "rerun-web-viewer" / _version()
    if all((folder / name).is_file() for name in VIEWER_FILES):
        return folder
    with _LOCK:
        if not all((folder / name).is_file() for name in VIEWER_FILES):
            folder.mkdir(parents=True, exist_ok=True)
            _copy_viewer(folder)
    os.utime(folder)
    return folder
