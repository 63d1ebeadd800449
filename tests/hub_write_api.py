"""A stand-in for the Hugging Face Hub's write API on a loopback port, for ``datasets push`` (the real Hub is out of
reach here). It answers what ``huggingface_hub``'s ``create_repo``, ``upload_folder`` and ``create_tag`` send: the
repository is created, every file is declared a regular (non-LFS) upload, the commit's NDJSON is unpacked into a
folder, the tag is recorded. The client under test is the unchanged ``huggingface_hub``."""

from __future__ import annotations

import base64
import hashlib
import json
import socket
import threading
import time
from pathlib import Path

import uvicorn
from fastapi import FastAPI, Request


def write_api(root: Path, base: str) -> tuple[FastAPI, dict]:
    """The app, and what it received: ``{"repos": {repo_id: {"files": {...}, "tags": [...]}}}``."""
    app, received = FastAPI(), {"repos": {}}

    @app.post("/api/repos/create")
    async def create(request: Request):
        body = await request.json()
        repo_id = f"{body.get('organization') or 'user'}/{body['name']}" if "/" not in body["name"] else body["name"]
        received["repos"].setdefault(repo_id, {"type": body.get("type"), "files": {}, "tags": []})
        return {"url": f"{base}/{body.get('type', 'model')}s/{repo_id}", "name": repo_id}

    @app.post("/api/validate-yaml")
    async def validate_yaml(request: Request):  # the card's front matter, checked before the commit
        return {"errors": [], "warnings": []}

    @app.post("/api/{kind}/{org}/{name}/preupload/{revision}")
    async def preupload(kind: str, org: str, name: str, revision: str, request: Request):
        files = (await request.json())["files"]
        return {
            "files": [{"path": f["path"], "uploadMode": "regular", "shouldIgnore": False, "oid": None} for f in files]
        }

    @app.post("/api/{kind}/{org}/{name}/commit/{revision}")
    async def commit(kind: str, org: str, name: str, revision: str, request: Request):
        repo = received["repos"][f"{org}/{name}"]
        for line in (await request.body()).decode().splitlines():
            item = json.loads(line)
            if item["key"] == "file":
                data = base64.b64decode(item["value"]["content"])
                target = root / org / name / item["value"]["path"]
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
                repo["files"][item["value"]["path"]] = hashlib.sha256(data).hexdigest()
        oid = hashlib.sha1(json.dumps(repo["files"], sort_keys=True).encode()).hexdigest()
        return {"commitUrl": f"{base}/{kind}/{org}/{name}/commit/{oid}", "commitOid": oid, "success": True}

    @app.post("/api/{kind}/{org}/{name}/tag/{revision}")
    async def tag(kind: str, org: str, name: str, revision: str, request: Request):
        received["repos"][f"{org}/{name}"]["tags"].append((await request.json())["tag"])
        return {}

    return app, received


def start(root: Path) -> tuple[str, dict, uvicorn.Server]:
    """Serve the write API on a free loopback port (a thread); returns its URL, what it received, and the server."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app, received = write_api(root, f"http://127.0.0.1:{port}")
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    threading.Thread(target=server.run, daemon=True).start()
    deadline = time.monotonic() + 10
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    return f"http://127.0.0.1:{port}", received, server
