"""Every POST route's OpenAPI carries a request example for each media type it takes (binary ones aside), and each
example, sent as it is to a real ``motionhub serve``, is answered 200: ``/docs``' "Try it out" starts from a real
request. The examples are built from the shipped procedural demo motions, so they work with no data beside the
checkout."""

from __future__ import annotations

import json

import httpx

BINARY = ("application/vnd.apache.parquet",)


def _query(operation: dict, spec: dict) -> dict:
    """The required query parameters, each its first allowed value (as a "Try it out" user would pick one)."""
    params = {}
    for p in operation.get("parameters", []):
        if p["in"] == "query" and p.get("required"):
            schema = p["schema"]
            if "$ref" in schema:
                schema = spec["components"]["schemas"][schema["$ref"].rsplit("/", 1)[1]]
            params[p["name"]] = schema["enum"][0]
    return params


def test_every_post_route_has_an_example_that_works_as_it_is(server):
    spec = httpx.get(f"{server}/openapi.json", timeout=60).json()
    sent = []
    for path, operations in spec["paths"].items():
        if "post" not in operations:
            continue
        operation = operations["post"]
        content = operation["requestBody"]["content"]
        for media, doc in content.items():
            if media in BINARY:
                continue
            assert "example" in doc, f"POST {path} ({media}) has no request example"
            body = json.dumps(doc["example"]) if media == "application/json" else doc["example"]
            reply = httpx.post(
                f"{server}{path}",
                content=body,
                params=_query(operation, spec),
                headers={"content-type": media},
                timeout=300,
            )
            assert reply.status_code == 200, (path, media, reply.status_code, reply.text[:300])
            sent.append((path, media))
    assert len(sent) >= 9, sent  # score x2, quadruped-to-robot x2, human-to-humanoid, human-to-quadruped x2, lift, walk
