"""A bounded load on a real ``calib serve`` on 127.0.0.1: 50 concurrent uploads of distinct
sessions while 10 pollers send 200 status requests (a job's state, the session list, /healthz),
with one fit running meanwhile. Nothing may be lost: every request answered 2xx, the 50
sessions stored under 50 ids, each with the description it was sent with, all listed by
GET /api/v1/sessions. The status requests' p50/p95 latency is printed, not asserted (the
machine is shared). Every request has a timeout and the load a deadline
(support.service_load), so the test stops by itself.
"""

from __future__ import annotations

import hashlib
import zipfile
from collections.abc import Iterator
from io import BytesIO

import pytest
from support.service import ServiceProcess, add_user, client, session_zip, wait_for_job
from support.service_load import percentile, run_load, varied_session

UPLOADS = 50
STATUS_REQUESTS = 200
POLLERS = 10


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[ServiceProcess, str]]:
    root = tmp_path_factory.mktemp("load") / "service"
    root.mkdir()
    token = add_user(root, "rig", "upload")
    service = ServiceProcess(root, workers=1).start()
    try:
        yield service, token
    finally:
        service.stop()


def _manifest_sha256(archive: bytes) -> str:
    with zipfile.ZipFile(BytesIO(archive)) as opened:
        name = next(n for n in opened.namelist() if n.endswith("/session.yaml"))
        return hashlib.sha256(opened.read(name)).hexdigest()


def test_fifty_concurrent_uploads_and_200_status_requests_lose_nothing(
    server: tuple[ServiceProcess, str],
) -> None:
    service, token = server
    with client(service, token) as http:  # one fit runs during the load, as on a busy day
        first = http.post("/api/v1/sessions", files={"archive": ("s.zip", session_zip())})
        assert first.status_code == 201, first.text
        job = http.post("/api/v1/jobs", json={"sessions": [first.json()["session_id"]]})
        assert job.status_code == 202, job.text
    job_id = job.json()["job_id"]
    sent = dict(varied_session(i) for i in range(UPLOADS))  # description -> zip

    load = run_load(service.url, token, list(sent.values()), status_requests=STATUS_REQUESTS,
                    job_id=job_id, pollers=POLLERS)  # fmt: skip

    latencies = [1000 * t.seconds for t in load.status]
    print(
        f"\n{UPLOADS} uploads in {load.upload_wall_s:.1f} s ({UPLOADS / load.upload_wall_s:.1f}/s);"
        f" {len(load.status)} status requests: p50 {percentile(latencies, 50):.0f} ms, "
        f"p95 {percentile(latencies, 95):.0f} ms, max {max(latencies):.0f} ms; "
        f"load {load.wall_s:.1f} s"
    )
    refused = [t for t in load.uploads + load.status if not 200 <= t.status < 300]
    assert not refused, refused[:5]
    assert len(load.status) == STATUS_REQUESTS
    assert [t.status for t in load.uploads] == [201] * UPLOADS  # each a new session
    stored = {t.body["session_id"]: t.body for t in load.uploads}  # type: ignore[index]
    assert len(stored) == UPLOADS
    for body in stored.values():
        assert body["created"] is True
        archive = sent[body["description"]]  # the description it was sent with
        assert body["listing"]["session.yaml"] == _manifest_sha256(archive)

    with client(service, token) as http:
        listed = {s["session_id"]: s for s in http.get("/api/v1/sessions").json()}
        assert set(stored) <= set(listed)
        assert len(listed) == UPLOADS + 1  # and the first upload
        assert {listed[i]["description"] for i in stored} == set(sent)
        for session_id in list(stored)[:: UPLOADS // 5]:  # a few, one by one
            one = http.get(f"/api/v1/sessions/{session_id}")
            assert one.status_code == 200 and one.json() == listed[session_id]
        assert wait_for_job(http, job_id)["state"] == "done"
        assert http.get("/healthz").json()["jobs"]["done"] == 1
