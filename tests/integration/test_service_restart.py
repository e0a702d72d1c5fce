"""kill -9 of ``calib serve`` with one job in flight and two queued, then a restart: every
job completes, exactly once, and the killed server leaves no fit running behind it."""

from __future__ import annotations

import sqlite3
import time
from pathlib import Path

from support.service import ServiceProcess, add_user, client, session_zip, wait_for_job

ORPHAN_EXIT_S = 10.0  # the job process's watchdog looks for its server every 0.5 s


def _job_processes(root: Path) -> list[int]:
    """PIDs of job processes of this service root (their command line names the root)."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            command = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"calib.service.job_process" in command and str(root).encode() in command:
            found.append(int(proc.name))
    return found


def _wait_running(http, job_id: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = http.get(f"/api/v1/jobs/{job_id}").json()
        if job["state"] == "running" and job["progress"] != "starting":
            return
        assert job["state"] in ("queued", "running"), job
        time.sleep(0.1)
    raise AssertionError(f"job {job_id} did not start within {timeout} s")


def test_jobs_in_flight_and_queued_complete_exactly_once_after_kill_9(tmp_path: Path):
    root = tmp_path / "root"
    token = add_user(root, "ann", "upload")
    first = ServiceProcess(root, workers=1).start()
    try:
        with client(first, token) as http:
            ids = [
                http.post(
                    "/api/v1/sessions", files={"archive": (f"{n}.zip", session_zip(n))}
                ).json()["session_id"]
                for n in ("wire-blocked", "wire-bias-spring")
            ]
            jobs = [
                http.post("/api/v1/jobs", json={"sessions": [ids[i % 2]], "seed": i}).json()[
                    "job_id"
                ]
                for i in range(3)
            ]
            _wait_running(http, jobs[0])
            assert _job_processes(root), "the first job runs in its own process"
    finally:
        first.kill()
    deadline = time.monotonic() + ORPHAN_EXIT_S
    while _job_processes(root) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _job_processes(root), "the killed server's job process kept running"

    second = ServiceProcess(root, workers=1).start()
    try:
        with client(second, token) as http:
            finished = [wait_for_job(http, job_id) for job_id in jobs]
    finally:
        second.stop()
    assert [j["state"] for j in finished] == ["done"] * 3, finished
    assert finished[0]["attempt"] == 2  # in flight at the kill: run again
    assert [j["attempt"] for j in finished[1:]] == [1, 1]  # queued: run once
    with sqlite3.connect(root / "catalog.sqlite") as db:
        completions = dict(db.execute("SELECT job_id, completions FROM jobs"))
        fits = dict(db.execute("SELECT session, count(*) FROM fits GROUP BY session"))
    assert completions == dict.fromkeys(jobs, 1)
    assert fits == {f"job-{j}": 1 for j in jobs}  # one catalog fit per job, none twice
    for job in finished:
        assert (root / "results" / job["name"] / job["name"] / "report.html").is_file()
    log = (root / "logs" / "serve.log").read_text()
    assert f"queued again 1 job(s) in flight at the last stop: job-{jobs[0]}" in log


def test_a_clean_stop_gives_running_jobs_back_to_the_queue(tmp_path: Path):
    """SIGTERM: the server ends its job processes and queues their jobs for the next start."""
    root = tmp_path / "root"
    token = add_user(root, "ann", "upload")
    first = ServiceProcess(root, workers=1).start()
    with client(first, token) as http:
        session = http.post("/api/v1/sessions", files={"archive": ("w.zip", session_zip())}).json()
        job = http.post("/api/v1/jobs", json={"sessions": [session["session_id"]]}).json()
        _wait_running(http, job["job_id"])
    first.stop()
    assert not _job_processes(root)
    with sqlite3.connect(root / "catalog.sqlite") as db:
        state = db.execute("SELECT state FROM jobs WHERE job_id = ?", (job["job_id"],)).fetchone()
    assert state == ("queued",)
    second = ServiceProcess(root, workers=1).start()
    try:
        with client(second, token) as http:
            assert wait_for_job(http, job["job_id"])["state"] == "done"
    finally:
        second.stop()
