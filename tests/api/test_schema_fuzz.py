"""schemathesis over /openapi.json of a real stack: no 5xx, every response fits the schema.

About 25 operations × 25 generated cases (≥ 500 requests), bounded to a few minutes;
the event stream (endless by design) is left out. Marked slow.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import content_type_conformance, response_schema_conformance

from tests.api.stack import Stack, running_stack

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    with running_stack(tmp_path_factory.mktemp("fuzz"), workers=0) as s:
        yield s


def test_no_server_error_and_schema_conformance(fuzzed: Stack) -> None:
    schema = schemathesis.openapi.from_url(f"{fuzzed.url}/openapi.json")
    operations = [r.ok() for r in schema.exclude(path="/api/events").get_all_operations()]
    assert len(operations) >= 20
    requests = 0

    for operation in operations:
        @given(case=operation.as_strategy())
        @settings(max_examples=25, deadline=None, database=None,
                  suppress_health_check=list(HealthCheck))
        def check(case: schemathesis.Case) -> None:
            nonlocal requests
            requests += 1
            case.call_and_validate(base_url=fuzzed.url, timeout=30, checks=[
                not_a_server_error, response_schema_conformance, content_type_conformance])

        check()
    assert requests >= 500
