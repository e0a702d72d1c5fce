"""The job dispatcher: a thread of the server that runs queued jobs, each in its own process.

At start it queues again the jobs a stopped server left running. Then, every ``POLL_S`` or when
woken by a new job, it: reaps finished processes (a process that ended without recording its
job, e.g. killed by the system, fails the job with its exit code and log), stops the processes
of cancelled jobs and of jobs running longer than ``timeout_s`` (failed with that message),
and claims queued jobs while fewer than ``slots`` run. On a clean stop the
running processes are ended and their jobs queued again, to be run at the next start.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

from calib.service.database import ServiceDB
from calib.service.layout import ServiceLayout

POLL_S = 0.5
STOP_GRACE_S = 5.0  # a stopped job process gets this long to exit before it is killed
log = logging.getLogger("smacal.serve")


@dataclass
class _Running:
    process: subprocess.Popen
    attempt: int
    name: str
    started: float = field(default_factory=time.monotonic)


class Dispatcher:
    """Runs the queue of ``db`` with at most ``slots`` job processes."""

    def __init__(
        self,
        layout: ServiceLayout,
        db: ServiceDB,
        *,
        slots: int,
        scheduler: str | None = None,
        timeout_s: float | None = None,
    ) -> None:
        self.layout, self.db, self.slots, self.scheduler = layout, db, slots, scheduler
        self.timeout_s = timeout_s
        self.running: dict[int, _Running] = {}
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="dispatcher", daemon=True)

    def start(self) -> None:
        removed = self.layout.remove_scratch()
        if removed:
            log.info("removed %d scratch file(s) left by the last stop", removed)
        requeued = self.db.requeue_in_flight()
        if requeued:
            log.info("queued again %d job(s) in flight at the last stop: %s", len(requeued),
                     ", ".join(f"job-{j}" for j in requeued))  # fmt: skip
        self._thread.start()

    def wake(self) -> None:
        self._wake.set()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        self._thread.join(timeout=STOP_GRACE_S + 5)
        for job_id, run in list(self.running.items()):
            _end(run.process)
            self.db.requeue(job_id, run.attempt)
        self.running.clear()

    def _loop(self) -> None:
        while not self._stop.is_set():
            try:
                self._step()
            except Exception:  # keep dispatching; the error is in the server's log
                log.exception("dispatcher step failed")
            self._wake.wait(POLL_S)
            self._wake.clear()

    def _step(self) -> None:
        for job_id, run in list(self.running.items()):
            code = run.process.poll()
            job = self.db.job(job_id)
            if code is None:
                if job is not None and job.state == "cancelled":
                    log.info("stopping %s (cancelled)", run.name)
                    _end(run.process)
                    del self.running[job_id]
                elif self.timeout_s and time.monotonic() - run.started > self.timeout_s:
                    log.info("stopping %s (over --job-timeout %g s)", run.name, self.timeout_s)
                    _end(run.process)
                    del self.running[job_id]
                    self.db.finish(job_id, run.attempt, state="failed",
                                   message=f"stopped after {self.timeout_s:g} s (calib serve "
                                   "--job-timeout)")  # fmt: skip
                continue
            del self.running[job_id]
            if job is not None and job.state == "running" and job.attempt == run.attempt:
                self.db.finish(
                    job_id,
                    run.attempt,
                    state="failed",
                    message=f"the job process ended with exit code {code} before recording a "
                    f"result (see logs/{run.name}.log)",
                )
            log.info("%s ended (exit code %s)", run.name, code)
        while len(self.running) < self.slots and not self._stop.is_set():
            job = self.db.claim_next()
            if job is None:
                break
            self.running[job.job_id] = _Running(self._spawn(job.job_id, job.attempt, job.name),
                                                job.attempt, job.name)  # fmt: skip
            log.info("started %s (attempt %d)", job.name, job.attempt)

    def _spawn(self, job_id: int, attempt: int, name: str) -> subprocess.Popen:
        command = [sys.executable, "-m", "calib.service.job_process", str(self.layout.root),
                   str(job_id), str(attempt), str(os.getpid()), self.scheduler or ""]  # fmt: skip
        with open(self.layout.job_log(name), "ab") as log_file:
            return subprocess.Popen(
                command, stdin=subprocess.DEVNULL, stdout=log_file, stderr=subprocess.STDOUT
            )


def _end(process: subprocess.Popen) -> None:
    process.terminate()
    try:
        process.wait(timeout=STOP_GRACE_S)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
