"""Benchmark: ``calib serve`` under load, and its overhead over ``calib fit``.

Scenario: a fresh ``calib serve`` (one job slot) on 127.0.0.1. First the load of the service's
load test (support.service_load): 50 distinct sessions uploaded at once while 10 pollers send
200 status requests (GET /api/v1/jobs/{id}, /api/v1/sessions, /healthz in turn), one fit
running meanwhile: uploads per second and the status requests' p50/p95 latency, against the
same status requests on the idle server (the baseline, first). Then, the
server idle, the time from upload to report of the example session (wire-blocked, its
description changed each time so every run is a new session and a new fit, never a catalog
hit): upload, submit the job, poll its state every POLL_S until done, GET its report; against
the same fit run by ``calib fit SESSION --out DIR`` in a fresh process (the baseline, in the
same run, alternating with the service's), median of 3 each (1 with --quick). The overhead
ratio is the service's median over the command's; the target is <= 1.2. The service's time is
split into upload, queue (submitted until seen running), run (until seen done) and report.
Without --quick, also two jobs queued at once: the slot's idle time between them (the first
seen done until the second seen running).

    python benchmarks/bench_serve.py [--quick] [--repeats N]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from io import BytesIO
from pathlib import Path

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import httpx
from support.service import REPO, ServiceProcess, add_user, client, session_zip, wait_for_job
from support.service_load import percentile, run_load, varied_session

UPLOADS = 50
STATUS_REQUESTS = 200
POLLERS = 10
POLL_S = 0.05  # the client's poll of the job's state: fine enough to time the service
TARGET_RATIO = 1.2
FIT_TIMEOUT_S = 600.0


def load_figures(service: ServiceProcess, token: str) -> dict[str, float]:
    """The load test's load; its figures (a running fit included), and the same status
    requests on the idle server first (their job: one cancelled at once, so nothing runs)."""
    with client(service, token) as http:
        first = http.post("/api/v1/sessions", files={"archive": ("s.zip", session_zip())})
        first.raise_for_status()
        spec = {"sessions": [first.json()["session_id"]]}
        idle_job = http.post("/api/v1/jobs", json=spec).json()["job_id"]
        http.post(f"/api/v1/jobs/{idle_job}/cancel").raise_for_status()
    idle = run_load(service.url, token, [], status_requests=STATUS_REQUESTS, job_id=idle_job,
                    pollers=POLLERS)  # fmt: skip
    with client(service, token) as http:  # the fit that runs during the load
        job = http.post("/api/v1/jobs", json=spec)
        job.raise_for_status()
    job_id = job.json()["job_id"]
    zips = [varied_session(i)[1] for i in range(UPLOADS)]
    load = run_load(service.url, token, zips, status_requests=STATUS_REQUESTS, job_id=job_id,
                    pollers=POLLERS)  # fmt: skip
    failed = [t for t in load.uploads + load.status + idle.status if not 200 <= t.status < 300]
    if failed:
        raise SystemExit(f"{len(failed)} requests failed under load, e.g. {failed[:3]}")
    with client(service, token) as http:
        wait_for_job(http, job_id, timeout=FIT_TIMEOUT_S)
    status_ms = [1000 * t.seconds for t in load.status]
    idle_ms = [1000 * t.seconds for t in idle.status]
    upload_ms = [1000 * t.seconds for t in load.uploads]
    figures = {
        "uploads_per_s": round(UPLOADS / load.upload_wall_s, 2),
        "status_p50_ms": round(percentile(status_ms, 50), 1),
        "status_p95_ms": round(percentile(status_ms, 95), 1),
        "status_idle_p50_ms": round(percentile(idle_ms, 50), 1),  # the baseline: no load
        "status_idle_p95_ms": round(percentile(idle_ms, 95), 1),
        "upload_p50_ms": round(percentile(upload_ms, 50), 1),
        "upload_p95_ms": round(percentile(upload_ms, 95), 1),
        "load_wall_s": round(load.wall_s, 2),
    }
    for kind in ("job", "sessions", "healthz"):
        ms = [1000 * t.seconds for t in load.status if t.kind == kind]
        figures[f"status_{kind}_p50_ms"] = round(percentile(ms, 50), 1)
        figures[f"status_{kind}_p95_ms"] = round(percentile(ms, 95), 1)
    return figures


def service_once(service: ServiceProcess, token: str, i: int) -> dict[str, float]:
    """Upload -> job -> poll -> report of a new variant of the example; its times."""
    _, archive = varied_session(i)
    with client(service, token) as http:
        start = time.perf_counter()
        upload = http.post("/api/v1/sessions", files={"archive": ("s.zip", archive)})
        upload.raise_for_status()
        uploaded = time.perf_counter()
        job = http.post("/api/v1/jobs", json={"sessions": [upload.json()["session_id"]]})
        job.raise_for_status()
        job_id = job.json()["job_id"]
        submitted = time.perf_counter()
        running_seen = None
        while time.perf_counter() - start < FIT_TIMEOUT_S:
            state = http.get(f"/api/v1/jobs/{job_id}").json()
            if state["state"] == "running" and running_seen is None:
                running_seen = time.perf_counter()
            if state["state"] in ("done", "failed", "cancelled"):
                break
            time.sleep(POLL_S)
        done = time.perf_counter()
        if state["state"] != "done":
            raise SystemExit(f"job {job_id} ended {state['state']}: {state['message']}")
        report = http.get(f"/api/v1/fits/{state['fit_id']}/report")
        report.raise_for_status()
        end = time.perf_counter()
    running_seen = running_seen or submitted  # claimed before the first poll
    return {
        "total_s": end - start,
        "upload_s": uploaded - start,
        "submit_s": submitted - uploaded,
        "queue_s": running_seen - submitted,
        "run_s": done - running_seen,
        "report_s": end - done,
        "report_bytes": len(report.content),
    }


def handoff_once(service: ServiceProcess, token: str, i: int) -> float:
    """Two jobs queued at once on the one slot: seconds from the first seen done to the second
    seen running (the slot's idle time between jobs)."""
    with client(service, token) as http:
        jobs = []
        for k in (i, i + 1):
            upload = http.post(
                "/api/v1/sessions", files={"archive": ("s.zip", varied_session(k)[1])}
            )
            upload.raise_for_status()
            job = http.post("/api/v1/jobs", json={"sessions": [upload.json()["session_id"]]})
            job.raise_for_status()
            jobs.append(job.json()["job_id"])
        first_done = second_running = None
        deadline = time.perf_counter() + 2 * FIT_TIMEOUT_S
        while second_running is None and time.perf_counter() < deadline:
            if first_done is None and http.get(f"/api/v1/jobs/{jobs[0]}").json()["state"] == "done":
                first_done = time.perf_counter()
            if first_done is not None:
                if http.get(f"/api/v1/jobs/{jobs[1]}").json()["state"] != "queued":
                    second_running = time.perf_counter()
            time.sleep(POLL_S / 2)
        if second_running is None:
            raise SystemExit(f"jobs {jobs} did not run one after the other in time")
        wait_for_job(http, jobs[1], timeout=FIT_TIMEOUT_S)
    return second_running - first_done


def cli_once(folder: Path, i: int) -> float:
    """``calib fit`` of the same variant in a fresh process; its wall time."""
    _, archive = varied_session(i)
    session = folder / f"variant-{i}"
    with zipfile.ZipFile(BytesIO(archive)) as opened:
        opened.extractall(session)
    session = session / "wire-blocked"
    command = [
        sys.executable,
        "-m",
        "calib",
        "fit",
        str(session),
        "--out",
        str(folder / f"out-{i}"),
    ]
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=FIT_TIMEOUT_S)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"calib fit failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one end-to-end run of each")
    parser.add_argument("--repeats", type=int, default=3, help="end-to-end runs of each")
    args = parser.parse_args()
    repeats = 1 if args.quick else args.repeats
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "service"
        root.mkdir()
        token = add_user(root, "bench", "upload")
        started = time.perf_counter()
        service = ServiceProcess(root, workers=1).start()
        start_s = time.perf_counter() - started
        try:
            figures = load_figures(service, token)
            served, commanded = [], []
            for r in range(repeats):  # alternating, so a change in the machine's load is shared
                if r % 2 == 0:
                    served.append(service_once(service, token, 1000 + r))
                    commanded.append(cli_once(Path(tmp), 2000 + r))
                else:
                    commanded.append(cli_once(Path(tmp), 2000 + r))
                    served.append(service_once(service, token, 1000 + r))
            handoff_s = None if args.quick else handoff_once(service, token, 3000)
        except httpx.HTTPError as error:
            raise SystemExit(f"the service failed: {error}\n{service.log()}") from None
        finally:
            service.stop()
    service_s = statistics.median(s["total_s"] for s in served)
    cli_s = statistics.median(commanded)
    ratio = service_s / cli_s
    middle = sorted(served, key=lambda s: s["total_s"])[len(served) // 2]
    figures |= {
        "serve_start_s": round(start_s, 2),
        "upload_to_report_s": round(service_s, 2),
        "calib_fit_s": round(cli_s, 2),
        "overhead_ratio": round(ratio, 3),
        "overhead_target_met": ratio <= TARGET_RATIO,
        # best of each: the runs least slowed by the rest of the machine (a shared one)
        "overhead_ratio_best": round(min(s["total_s"] for s in served) / min(commanded), 3),
        "e2e_upload_s": round(middle["upload_s"], 3),
        "e2e_submit_s": round(middle["submit_s"], 3),
        "e2e_queue_s": round(middle["queue_s"], 3),
        "e2e_run_s": round(middle["run_s"], 2),
        "e2e_report_s": round(middle["report_s"], 3),
        **({} if handoff_s is None else {"queue_handoff_s": round(handoff_s, 3)}),
        "repeats": repeats,
        "cores": os.cpu_count(),
        "load_average_1min": round(os.getloadavg()[0], 2),  # what else the machine ran
    }
    f = figures
    print(
        f"load: {UPLOADS} concurrent uploads at {f['uploads_per_s']:.1f}/s (each p50 "
        f"{f['upload_p50_ms']:.0f} ms, p95 {f['upload_p95_ms']:.0f} ms); {STATUS_REQUESTS} status "
        f"requests from {POLLERS} pollers: p50 {f['status_p50_ms']:.0f} ms, p95 "
        f"{f['status_p95_ms']:.0f} ms (job {f['status_job_p50_ms']:.0f}/{f['status_job_p95_ms']:.0f},"
        f" sessions {f['status_sessions_p50_ms']:.0f}/{f['status_sessions_p95_ms']:.0f}, healthz "
        f"{f['status_healthz_p50_ms']:.0f}/{f['status_healthz_p95_ms']:.0f} ms p50/p95); the same "
        f"requests on the idle server: p50 {f['status_idle_p50_ms']:.0f} ms, p95 "
        f"{f['status_idle_p95_ms']:.0f} ms"
    )
    print(
        f"upload to report {service_s:.2f} s (median of {repeats}: upload {f['e2e_upload_s']:.2f} s,"
        f" submit {f['e2e_submit_s']:.2f} s, queue {f['e2e_queue_s']:.2f} s, run "
        f"{f['e2e_run_s']:.2f} s, report {f['e2e_report_s']:.2f} s); calib fit {cli_s:.2f} s; "
        f"overhead x{ratio:.2f}: target <= {TARGET_RATIO} "
        f"{'met' if ratio <= TARGET_RATIO else 'NOT met'}"
    )
    if handoff_s is not None:
        print(f"two jobs queued on one slot: the second starts {handoff_s:.2f} s after the first "
              "is seen done")  # fmt: skip
    print(f"all runs: service {[round(s['total_s'], 2) for s in served]} s, calib fit "
          f"{[round(c, 2) for c in commanded]} s (best of each: x{f['overhead_ratio_best']:.2f}); "
          f"server start {start_s:.1f} s; load average {f['load_average_1min']}")  # fmt: skip
    units = {k: "ms" if k.endswith("_ms") else "s" if k.endswith("_s") else "1" for k in figures}
    units["uploads_per_s"] = "1/s"
    print(json.dumps({"benchmark": "serve", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
