"""Property-based tests of ``calib serve``'s HTTP API from its own OpenAPI document
(schemathesis), against a real server on loopback.

The server (one job slot) gets an upload token and one uploaded session whose fit has run, so
a job, a fit, a recording and fitted parameters exist. Every operation of /openapi.json is
tested: schemathesis's examples, coverage and fuzzing phases per operation, then stateful
sequences that follow the links it infers between responses and parameters (a session id from
GET /sessions into GET /sessions/{id}, ...). Fuzzed ids are mixed with the real ones (hooks
below), so the 200 bodies are checked too, not only the 404s. Every response must be no 5xx,
of a documented status code and content type, with a body and headers matching the document,
and schema-invalid requests must be refused.

POST /api/v1/jobs is not excluded: the jobs it queues for the real session are real fits on
the server's one slot, in the background (the example's fit takes ~7 s; a fuzzed option, e.g.
emcee with many steps, may make one long). They are not waited for: the server's stop at the
end of the module ends the one running and leaves the rest queued. What is checked of them is
that none failed with an internal error and that the dispatcher logged no failure.
"""

from __future__ import annotations

import copy
import re
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jsonschema_rs  # schemathesis's own JSON Schema validator (one of its dependencies)
import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from schemathesis.checks import (
    content_type_conformance,
    negative_data_rejection,
    not_a_server_error,
    response_headers_conformance,
    response_schema_conformance,
    status_code_conformance,
)
from support.service import ServiceProcess, add_user, client, session_zip, wait_for_job

CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
    response_headers_conformance,
    negative_data_rejection,
]
MAX_EXAMPLES = 10  # per operation and phase: ~800 requests in all, ~40 s on 2 loaded cores
STATEFUL_SCENARIOS = 20  # sequences of linked calls ...
STATEFUL_STEPS = 6  # ... of at most this many calls each
REQUEST_TIMEOUT_S = 60.0  # a request waits behind a fit's catalog write on a loaded machine
SERVER_ERRORS = re.compile(r"Traceback|Exception in ASGI application|dispatcher step failed")


@dataclass(frozen=True)
class Served:
    service: ServiceProcess
    auth: dict[str, str]
    path_ids: dict[str, Any]  # path parameter -> an id that exists
    query_values: dict[str, str]  # query parameter -> a value that finds something
    archive: bytes  # a valid session zip (its upload answers 200: uploaded before)


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    root = tmp_path_factory.mktemp("schema") / "service"
    root.mkdir()
    token = add_user(root, "rig", "upload")
    service = ServiceProcess(root, workers=1).start()
    try:
        archive = session_zip("wire-blocked")
        with client(service, token) as http:
            upload = http.post("/api/v1/sessions", files={"archive": ("s.zip", archive)})
            assert upload.status_code == 201, upload.text
            session_id = upload.json()["session_id"]
            submitted = http.post("/api/v1/jobs", json={"sessions": [session_id]})
            assert submitted.status_code == 202, submitted.text
            job = wait_for_job(http, submitted.json()["job_id"])
            assert job["state"] == "done", job
            fit = http.get(f"/api/v1/fits/{job['fit_id']}").json()
        fitted = next(p["name"] for p in fit["parameters"] if p["vary"])
        KNOWN["served"] = Served(
            service=service,
            auth={"Authorization": f"Bearer {token}"},
            path_ids={"session_id": session_id, "job_id": job["job_id"], "fit_id": job["fit_id"]},
            query_values={
                "session": session_id,
                "parameter": fitted,
                "device": "sma_wire",
                "status": "converged",
            },  # fmt: skip
            archive=archive,
        )
        yield KNOWN["served"]
    finally:
        KNOWN.clear()
        service.stop()


def _valid(value: Any, schema: dict[str, Any] | None) -> bool:
    """Whether ``value`` meets its schema in the document (its $refs resolved there)."""
    if schema is None:
        return False
    rooted = {**schema, "components": DOCUMENT.get("components", {})}
    try:
        return jsonschema_rs.is_valid(rooted, value)
    except ValueError:  # not a JSON value: a file part (format binary takes any bytes)
        return schema.get("format") == "binary"


def _schemas(context: Any, where: str) -> dict[str, dict[str, Any]]:
    """The schema of each path or query parameter, or each body property, of the operation."""
    operation = DOCUMENT["paths"][context.operation.path][context.operation.method.lower()]
    if where != "body":
        return {p["name"]: p.get("schema", {}) for p in operation.get("parameters", [])
                if p["in"] == where}  # fmt: skip
    for content in operation.get("requestBody", {}).get("content", {}).values():
        body = content.get("schema", {})
        if "$ref" in body:
            body = DOCUMENT["components"]["schemas"][body["$ref"].rsplit("/", 1)[1]]
        return body.get("properties", {})
    return {}


def _mixed(
    generated: dict[str, Any], known: dict[str, Any], schemas: dict[str, dict[str, Any]]
) -> st.SearchStrategy:
    """Each generated value that has a known counterpart: either of the two. Only a value that
    meets its schema is swapped: a negative case (a value made to break the schema, which the
    server must refuse) stays as schemathesis made it."""
    present = {k: v for k, v in known.items()
               if k in generated and _valid(generated[k], schemas.get(k))}  # fmt: skip
    if not present:
        return st.just(generated)
    return st.fixed_dictionaries(
        {
            k: st.sampled_from([v, present[k]]) if k in present else st.just(v)
            for k, v in generated.items()
        }  # fmt: skip
    )


def _document() -> dict[str, Any]:
    """The API's OpenAPI document, from the app itself: the tests are built when the module is
    collected, before any server runs (schemathesis's fixture-loaded schema fails on pytest 9:
    'Function' object has no attribute '_nodeid'); test_the_server_serves_this_document
    checks that the live server's /openapi.json is the same."""
    from calib.service.app import create_app
    from calib.service.layout import ServiceLayout

    with tempfile.TemporaryDirectory() as folder:
        return create_app(ServiceLayout.create(Path(folder) / "service")).openapi()


DOCUMENT = _document()
schema = schemathesis.openapi.from_dict(copy.deepcopy(DOCUMENT))  # it edits the dict in place
KNOWN: dict[str, Served] = {}  # "served": the running server, set by the fixture


@schema.hook
def flatmap_path_parameters(context, path_parameters):  # type: ignore[no-untyped-def]
    if not isinstance(path_parameters, dict):
        return st.just(path_parameters)
    return _mixed(path_parameters, KNOWN["served"].path_ids, _schemas(context, "path"))


@schema.hook
def flatmap_query(context, query):  # type: ignore[no-untyped-def]
    if not isinstance(query, dict):
        return st.just(query)
    return _mixed(query, KNOWN["served"].query_values, _schemas(context, "query"))


@schema.hook
def flatmap_body(context, body):  # type: ignore[no-untyped-def]
    if not isinstance(body, dict):
        return st.just(body)
    served = KNOWN["served"]
    known: dict[str, Any] = {}
    if context.operation.path.endswith("/jobs") and "sessions" in body:
        known = {"sessions": [served.path_ids["session_id"]], "validate": []}
    elif context.operation.path.endswith("/sessions") and "archive" in body:
        known = {"archive": served.archive}
    return _mixed(body, known, _schemas(context, "body"))


def assert_server_sound(served: Served) -> None:
    """The server still answers, logged no error, and no job failed with an internal error."""
    with client(served.service, None) as http:
        assert http.get("/healthz").status_code == 200
    log = served.service.stderr_path.read_text(errors="replace")  # all of it (log() is a tail)
    found = SERVER_ERRORS.search(log)
    assert found is None, log[max(0, found.start() - 200) : found.start() + 3000]
    with client(served.service, served.auth["Authorization"].split()[1]) as http:
        failed = http.get("/api/v1/jobs", params={"status": "failed"}).json()
    internal = [j for j in failed if j["message"].startswith("internal error")]
    assert not internal, internal


@schema.parametrize()
@settings(
    max_examples=MAX_EXAMPLES,
    deadline=None,  # a real server on a shared machine: latency is not the property
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
def test_every_operation_conforms_to_its_document(case: schemathesis.Case, served: Served) -> None:
    case.call_and_validate(
        base_url=served.service.url, headers=served.auth, checks=CHECKS, timeout=REQUEST_TIMEOUT_S
    )


def test_linked_calls_conform_to_the_document(served: Served) -> None:
    class Machine(schema.as_state_machine()):  # type: ignore[misc]
        def get_call_kwargs(self, case: schemathesis.Case) -> dict[str, Any]:
            return {"base_url": served.service.url, "headers": served.auth,
                    "timeout": REQUEST_TIMEOUT_S}  # fmt: skip

        def validate_response(self, response, case, additional_checks=None, **kwargs):  # type: ignore[no-untyped-def]
            case.validate_response(response, checks=CHECKS, headers=served.auth)

    Machine.run(
        settings=settings(
            max_examples=STATEFUL_SCENARIOS,
            stateful_step_count=STATEFUL_STEPS,
            deadline=None,
            derandomize=True,
            database=None,
            suppress_health_check=list(HealthCheck),
        )
    )
    assert_server_sound(served)


def test_the_server_serves_this_document(served: Served) -> None:
    with client(served.service, None) as http:
        assert http.get("/openapi.json").json() == DOCUMENT


def test_the_server_survives_the_fuzzing(served: Served) -> None:
    """After the two tests above (run first, in file order): no hidden failure."""
    assert_server_sound(served)
