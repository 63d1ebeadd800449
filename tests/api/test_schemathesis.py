"""A bounded schemathesis run against the live service's OpenAPI schema: no 5xx, responses match the schema.

Driven through schemathesis's Python API (one Hypothesis run per operation, 15 examples each,
derandomised) rather than its pytest plugin, which does not support the pinned pytest 9.
"""

from __future__ import annotations

import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)

# What the issue asks: no 5xx, and responses that match the schema. (Not "every schema-valid body
# is accepted": a string is schema-valid text/plain but is rarely a valid BVH.)
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_headers_conformance,
    response_schema_conformance,
]


def test_openapi_no_server_errors_and_valid_responses(server):
    schema = schemathesis.openapi.from_url(f"{server}/openapi.json")
    operations = [result.ok() for result in schema.get_all_operations()]
    assert len(operations) >= 12
    checked = []
    for operation in operations:

        @given(case=operation.as_strategy())
        @settings(
            max_examples=15, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True, database=None
        )
        def check(case):
            case.call_and_validate(checks=CHECKS, timeout=30)

        check()
        checked.append(operation.label)
    assert "POST /v1/eval/score" in checked and "GET /datasets/{org}/{name}/resolve/{revision}/{path}" in checked
