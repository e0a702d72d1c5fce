"""``calib serve`` on loopback, through its HTTP API: access, uploads, jobs, results.

One real server (uvicorn in a subprocess, started by the test module) with a read-only and an
upload user made by ``calib serve add-user``. The fit a job makes is compared with the same fit
made by ``calib fit`` on the example folder (the service is the batch engine, not a second
pipeline); the uploaded files are compared byte for byte with the originals.
"""

from __future__ import annotations

import hashlib
import io
import json
import sqlite3
import zipfile
from pathlib import Path

import httpx
import pytest
from support.service import (
    EXAMPLES,
    ServiceProcess,
    add_user,
    calib,
    client,
    session_zip,
    wait_for_job,
)

# the service's fit and calib fit's run the same code on the same bytes: equal to rounding
SAME_FIT_RTOL = 1e-9


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp("serve") / "root"
    tokens = {"ann": add_user(root, "ann", "upload"), "rob": add_user(root, "rob", "read")}
    running = ServiceProcess(root).start()
    running.tokens = tokens  # type: ignore[attr-defined]
    yield running
    running.stop()


@pytest.fixture(scope="module")
def ann(service):
    with client(service, service.tokens["ann"]) as http:
        yield http


@pytest.fixture(scope="module")
def rob(service):
    with client(service, service.tokens["rob"]) as http:
        yield http


@pytest.fixture(scope="module")
def fitted(ann):
    """The example session uploaded and fitted once: (upload body, finished job)."""
    upload = ann.post("/api/v1/sessions", files={"archive": ("w.zip", session_zip())},
                      data={"specimen": "wire-07"})  # fmt: skip
    assert upload.status_code == 201, upload.text
    job = ann.post("/api/v1/jobs", json={"sessions": [upload.json()["session_id"]]})
    assert job.status_code == 202, job.text
    return upload.json(), wait_for_job(ann, job.json()["job_id"])


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def _example_files(name: str = "wire-blocked") -> dict[str, bytes]:
    folder = EXAMPLES / name
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def test_health_and_openapi_need_no_token(service):
    health = httpx.get(f"{service.url}/healthz")
    assert health.status_code == 200 and health.json()["status"] == "ok"
    schema = httpx.get(f"{service.url}/openapi.json").json()
    assert "/api/v1/sessions" in schema["paths"] and "/api/v1/jobs/{job_id}" in schema["paths"]


@pytest.mark.parametrize("headers", [{}, {"Authorization": "Bearer wrong"},
                                     {"Authorization": "Basic YW5uOnB3"}])  # fmt: skip
def test_requests_without_a_valid_token_are_refused(service, headers):
    for path in ("/api/v1/sessions", "/api/v1/jobs", "/api/v1/me"):
        answer = httpx.get(f"{service.url}{path}", headers=headers)
        assert answer.status_code == 401, path
        assert answer.headers["www-authenticate"] == "Bearer"
    page = httpx.get(f"{service.url}/", headers=headers)
    assert page.status_code == 303 and page.headers["location"] == "/login"


def test_a_read_only_token_reads_but_cannot_upload_or_start_jobs(rob, fitted):
    upload, job = fitted
    assert rob.get("/api/v1/me").json() == {"name": "rob", "role": "read"}
    assert rob.get(f"/api/v1/jobs/{job['job_id']}").status_code == 200
    refused = rob.post("/api/v1/sessions", files={"archive": ("w.zip", session_zip())})
    assert refused.status_code == 403 and "may only read" in refused.json()["detail"]
    assert rob.post("/api/v1/jobs", json={"sessions": [upload["session_id"]]}).status_code == 403
    assert rob.post(f"/api/v1/jobs/{job['job_id']}/cancel").status_code == 403


def test_the_job_fit_is_calib_fits_fit(ann, fitted, tmp_path):
    upload, job = fitted
    assert job["state"] == "done" and job["fit_status"] == "converged", job
    fit = ann.get(f"/api/v1/fits/{job['fit_id']}").json()
    done = calib("fit", str(EXAMPLES / "wire-blocked"), "--out", str(tmp_path / "cli"))
    assert done.returncode == 0, done.stderr
    cli = json.loads((tmp_path / "cli" / "fit.json").read_text())
    cli_values = {name: p["value"] for name, p in cli["parameters"].items()}
    served = {p["name"]: p["value"] for p in fit["parameters"]}
    assert served.keys() == cli_values.keys()
    for name, value in served.items():
        assert value == pytest.approx(cli_values[name], rel=SAME_FIT_RTOL), name
    document = json.loads(ann.get(f"/api/v1/fits/{job['fit_id']}/fit.json").text)
    assert {name: p["value"] for name, p in document["parameters"].items()} == served
    report = ann.get(f"/api/v1/fits/{job['fit_id']}/report")
    assert report.status_code == 200 and "Verdict" in report.text and "<svg" in report.text


def test_uploaded_files_are_stored_byte_for_byte_and_once(service, ann, fitted):
    upload, _ = fitted
    originals = _example_files()
    assert upload["listing"] == {n: hashlib.sha256(d).hexdigest() for n, d in originals.items()}
    stored = service.root / "sessions" / upload["session_id"]
    for name, data in originals.items():
        assert (stored / name).read_bytes() == data
        assert not (stored / name).stat().st_mode & 0o222, "stored files are read-only"
    again = ann.post(
        "/api/v1/sessions", files={"archive": ("again.zip", session_zip(top_folder=False))}
    )
    assert again.status_code == 200 and again.json()["created"] is False
    assert again.json()["session_id"] == upload["session_id"]
    loose = ann.post("/api/v1/sessions",
                     files=[("files", (name, data)) for name, data in originals.items()])  # fmt: skip
    assert loose.status_code == 200 and loose.json()["session_id"] == upload["session_id"]


def test_the_recording_and_trend_of_a_job(ann, fitted):
    upload, job = fitted
    mcap = ann.get(f"/api/v1/jobs/{job['job_id']}/recordings/{upload['session_id']}.mcap")
    assert mcap.status_code == 200 and mcap.content[:8] == b"\x89MCAP0\r\n"
    fit = ann.get(f"/api/v1/fits/{job['fit_id']}").json()
    varied = next(p for p in fit["parameters"] if p["vary"])
    trend = ann.get("/api/v1/trends", params={"parameter": varied["name"]}).json()
    mine = [p for p in trend["points"] if p["job_id"] == job["job_id"]]
    assert mine[0]["value"] == varied["value"] and mine[0]["specimen"] == "wire-07"
    assert trend["unit"] == varied["unit"]
    figure = ann.get("/api/v1/trends.svg", params={"parameter": varied["name"]})
    assert figure.headers["content-type"].startswith("image/svg+xml")
    assert f"{varied['name']} [" in figure.text  # the axis names the unit
    listed = ann.get("/api/v1/fits", params={"device": "sma_wire", "status": "converged"}).json()
    assert job["job_id"] in [f["job_id"] for f in listed]
    assert ann.get("/api/v1/fits", params={"device": "no_such_device"}).json() == []


@pytest.mark.parametrize(
    ("member", "expected"),
    [("../evil.txt", ".."), ("/etc/evil.txt", "absolute"), ("a\\..\\evil.txt", "backslash")],
)
def test_traversal_names_in_a_zip_are_refused_and_nothing_is_stored(service, ann, member, expected):
    before = sorted(p.name for p in (service.root / "sessions").iterdir())
    members = {"session.yaml": _example_files()["session.yaml"], member: b"x"}
    answer = ann.post("/api/v1/sessions", files={"archive": ("bad.zip", _zip(members))})
    assert answer.status_code == 422
    body = answer.json()
    assert body["file"] == member and body["key"] == "archive", body
    assert expected in body["detail"].lower() and body["detail"].startswith("bad.zip: "), body
    assert sorted(p.name for p in (service.root / "sessions").iterdir()) == before
    assert not (service.root.parent / "evil.txt").exists()


def test_a_session_that_does_not_read_names_its_file_and_key(service, ann):
    files = _example_files()
    files["session.yaml"] = files["session.yaml"].replace(b"column: F_V", b"column: F_volts")
    before = len(list((service.root / "sessions").iterdir()))
    answer = ann.post("/api/v1/sessions", files={"archive": ("s.zip", _zip(files))})
    assert answer.status_code == 422, answer.text
    body = answer.json()
    assert "F_volts" in body["detail"] and "/tmp" not in body["detail"], body
    assert body["file"] in ("session.yaml", "loadcell.tsv"), body
    assert len(list((service.root / "sessions").iterdir())) == before
    missing = ann.post("/api/v1/sessions", files={"archive": ("s.zip", _zip({"a.txt": b"1"}))})
    assert missing.status_code == 422 and "session.yaml" in missing.json()["detail"]


def test_a_job_with_an_unknown_option_or_session_is_refused_before_it_is_queued(ann, fitted):
    upload, _ = fitted
    queued = ann.get("/api/v1/jobs").json()
    bad = ann.post("/api/v1/jobs", json={"sessions": [upload["session_id"]], "free": ["Zz"]})
    assert bad.status_code == 422 and bad.json()["key"] == "free" and "Zz" in bad.json()["detail"]
    unknown = ann.post("/api/v1/jobs", json={"sessions": ["0" * 64]})
    assert unknown.status_code == 422 and unknown.json()["key"] == "sessions[0]"
    extra = ann.post("/api/v1/jobs", json={"sessions": [upload["session_id"]], "colour": 1})
    assert extra.status_code == 422 and extra.json()["key"] == "colour"
    assert ann.get("/api/v1/jobs").json() == queued


def test_a_joint_job_fits_one_session_and_predicts_the_held_out_one(service, ann, fitted, tmp_path):
    """The campaign-group path, against ``calib fit S1 --validate S2`` on the example folders."""
    upload, _ = fitted
    other = ann.post(
        "/api/v1/sessions", files={"archive": ("b.zip", session_zip("wire-bias-spring"))}
    )
    held = other.json()["session_id"]
    body = {"sessions": [upload["session_id"]], "validate": [held], "free": ["As", "h"]}
    job = wait_for_job(ann, ann.post("/api/v1/jobs", json=body).json()["job_id"])
    assert job["state"] == "done" and job["validate"] == [held], job
    served = ann.get(f"/api/v1/fits/{job['fit_id']}/fit.json").json()
    done = calib("fit", str(EXAMPLES / "wire-blocked"), "--validate", str(EXAMPLES / "wire-bias-spring"),
                 "--free", "As,h", "--out", str(tmp_path / "cli"))  # fmt: skip
    assert done.returncode in (0, 1), done.stderr
    cli = json.loads((tmp_path / "cli" / "fit.json").read_text())
    for name in ("As", "h"):
        assert served["parameters"][name]["value"] == pytest.approx(
            cli["parameters"][name]["value"], rel=SAME_FIT_RTOL
        )
    assert served["validation"] and len(served["validation"]) == len(cli["validation"])
    recording = ann.get(f"/api/v1/jobs/{job['job_id']}/recordings/{held}.mcap")
    assert recording.status_code == 200  # the held-out session's recording too
    with sqlite3.connect(service.root / "catalog.sqlite") as db:
        runs = db.execute(
            "SELECT count(*) FROM fits WHERE run_id = (SELECT run_id FROM fits WHERE fit_id = ?)",
            (job["fit_id"],),
        ).fetchone()
    assert runs == (1,)  # the held-out session is predicted, not also fitted on its own


def test_a_job_that_fails_gives_its_one_line_error(ann, fitted):
    upload, _ = fitted
    job = ann.post("/api/v1/jobs", json={"sessions": [upload["session_id"]],
                                         "model": "bipennate_rotary"}).json()  # fmt: skip
    final = wait_for_job(ann, job["job_id"])
    assert final["state"] == "failed" and final["fit_status"] == "error", final
    assert final["message"].startswith("wire-blocked/session.yaml: device is 'sma_wire'"), final
    assert "\n" not in final["message"]


def test_cancel_stops_a_running_job(ann, fitted):
    upload, _ = fitted
    long = {"sessions": [upload["session_id"]], "method": "emcee", "emcee_steps": 100_000,
            "emcee_walkers": 32, "emcee_burn": 10}  # fmt: skip
    job = ann.post("/api/v1/jobs", json=long).json()
    cancelled = ann.post(f"/api/v1/jobs/{job['job_id']}/cancel").json()
    assert cancelled["state"] == "cancelled"
    final = wait_for_job(ann, job["job_id"])
    assert final["state"] == "cancelled" and final["fit_id"] is None
    assert ann.post("/api/v1/jobs/999999/cancel").status_code == 404


def test_security_headers_and_no_listing(service, ann, fitted):
    _, job = fitted
    for path in ("/healthz", "/api/v1/me", "/login"):
        headers = ann.get(path).headers
        assert headers["x-content-type-options"] == "nosniff"
        assert headers["x-frame-options"] == "DENY"
        assert "default-src 'none'" in headers["content-security-policy"]
        assert "access-control-allow-origin" not in headers  # CORS is off
    assert ann.get("/api/v1/me").headers["cache-control"] == "no-store"
    for path in ("/results/", f"/results/job-{job['job_id']}", "/results/../catalog.sqlite",
                 "/results/%2e%2e/catalog.sqlite", "/blobs/", "/sessions/"):  # fmt: skip
        answer = ann.get(path)
        assert answer.status_code == 404, path
    report = ann.get(f"/results/job-{job['job_id']}/job-{job['job_id']}/report.html")
    assert report.status_code == 200 and "Verdict" in report.text


def test_every_request_is_logged_with_its_user_and_outcome(service, ann, fitted):
    httpx.get(f"{service.url}/api/v1/me", headers={"Authorization": "Bearer wrong"})
    ann.get("/api/v1/me")
    lines = (service.root / "logs" / "serve.log").read_text().splitlines()
    assert any("GET /api/v1/me 401 user=-" in line for line in lines)
    assert any("GET /api/v1/me 200 user=ann" in line for line in lines)
    assert any("POST /api/v1/sessions 201 user=ann" in line for line in lines)


def test_tokens_are_stored_hashed(service):
    catalog = (service.root / "catalog.sqlite").read_bytes()
    for token in service.tokens.values():
        assert token.encode() not in catalog
    with sqlite3.connect(service.root / "catalog.sqlite") as db:
        hashes = {r[0] for r in db.execute("SELECT token_sha256 FROM users")}
    assert hashes == {hashlib.sha256(t.encode()).hexdigest() for t in service.tokens.values()}


def test_add_user_refuses_a_name_twice_and_a_bad_role(service, tmp_path):
    again = calib("serve", "add-user", "ann", "--role", "upload", "--root", str(service.root))
    assert again.returncode == 2 and "exists already" in again.stderr
    role = calib("serve", "add-user", "zed", "--role", "admin", "--root", str(tmp_path / "r"))
    assert role.returncode == 2 and "invalid choice" in role.stderr


def test_a_root_that_is_a_file_is_refused(tmp_path: Path):
    (tmp_path / "file").write_text("x")
    done = calib("serve", "--root", str(tmp_path / "file"), "--port", "1")
    assert done.returncode == 2 and "not a folder" in done.stderr


JOB_TIMEOUT_S = 4  # the small service's --job-timeout: far below the sampler job's length


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory):
    """A service with small limits: 50 kB and 3 files per upload, jobs stopped after 4 s."""
    root = tmp_path_factory.mktemp("small") / "root"
    token = add_user(root, "ann", "upload")
    options = ("--max-upload-mb", "0.05", "--max-files", "3", "--job-timeout", str(JOB_TIMEOUT_S))
    running = ServiceProcess(root, extra=options).start()
    with client(running, token) as http:
        yield running, http
    running.stop()


def test_uploads_beyond_the_limits_are_refused(small, rng):
    _, http = small
    too_big = http.post("/api/v1/sessions", files={"archive": ("b.zip", rng.bytes(2_000_000))})
    assert too_big.status_code == 413 and "limit" in too_big.json()["detail"]
    unpacked = _example_files() | {"padding.bin": rng.bytes(20_000)}  # 63 kB unpacked
    bulky = http.post("/api/v1/sessions", files={"archive": ("w.zip", _zip(unpacked))})
    assert bulky.status_code == 422, bulky.text
    many = _zip({"session.yaml": b"x", "a": b"1", "b": b"2", "c": b"3"})
    assert http.post("/api/v1/sessions", files={"archive": ("m.zip", many)}).status_code == 422
    assert http.get("/api/v1/sessions").json() == []


def test_a_job_over_the_time_limit_is_stopped_and_failed(small):
    service, http = small
    upload = http.post("/api/v1/sessions", files={"archive": ("w.zip", session_zip())})
    assert upload.status_code in (200, 201), upload.text
    long = {"sessions": [upload.json()["session_id"]], "method": "emcee",
            "emcee_steps": 100_000, "emcee_walkers": 32, "emcee_burn": 10}  # fmt: skip
    final = wait_for_job(http, http.post("/api/v1/jobs", json=long).json()["job_id"])
    assert final["state"] == "failed", final
    assert final["message"] == f"stopped after {JOB_TIMEOUT_S} s (calib serve --job-timeout)"


def test_a_second_server_on_the_same_folder_is_refused(small):
    service, _ = small
    done = calib("serve", "--root", str(service.root), "--port", str(service.port + 1))
    assert done.returncode == 2 and "another calib serve runs on this folder" in done.stderr
