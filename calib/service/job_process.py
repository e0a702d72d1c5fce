"""One job's process: ``python -m calib.service.job_process ROOT JOB_ID ATTEMPT SERVER_PID``.

The dispatcher starts one per running job, so a fit never holds the server's interpreter (its
GIL, its memory) and a cancelled job is stopped by ending its process. The job runs on the
batch engine (``run_batch`` on the job's input folder, the catalog being the service's), and its
end is recorded under its attempt: if the server was restarted meanwhile and queued the job
again, this attempt's result is not recorded (the new attempt's is). A watchdog ends the process
when the server that started it is gone, so a killed server leaves no fit running behind it.
"""

from __future__ import annotations

import os
import re
import sys
import threading
import time
import traceback
from pathlib import Path

from calib.errors import bad_input_errors
from calib.service.database import JobRecord, ServiceDB
from calib.service.layout import ServiceLayout

WATCHDOG_PERIOD_S = 0.5
PROGRESS_PERIOD_S = 0.5  # at most two progress writes a second
EXIT_LOST = 3  # the job is no longer this attempt's (cancelled, or queued again)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _watch(server_pid: int) -> None:
    while True:
        time.sleep(WATCHDOG_PERIOD_S)
        if not _alive(server_pid) or os.getppid() == 1:
            os._exit(EXIT_LOST)


class _Progress:
    """Writes the number of model evaluations, throttled; ends the process when the job is no
    longer this attempt's."""

    def __init__(self, db: ServiceDB, job: JobRecord) -> None:
        self.db, self.job, self.last = db, job, 0.0

    def __call__(self, _name: str, nfev: int) -> None:
        now = time.monotonic()
        if now - self.last < PROGRESS_PERIOD_S:
            return
        self.last = now
        held = self.db.report_progress(
            self.job.job_id,
            self.job.attempt,
            nfev=nfev,
            progress=f"fitting: {nfev} model evaluations",
        )
        if not held:
            os._exit(EXIT_LOST)


def _relative(message: object, layout: ServiceLayout) -> str:
    """A message with the service's folders taken out: ``wire-blocked/session.yaml: ...``."""
    text = str(message)
    for folder in (layout.jobs, layout.results):
        text = re.sub(rf"{re.escape(str(folder))}/job-\d+/", "", text)
    return text


def run_job(layout: ServiceLayout, db: ServiceDB, job: JobRecord, scheduler: str | None) -> bool:
    """Fit the job and record its end; False when its attempt no longer held it."""
    from calib.batch import run_batch
    from calib.service.jobs import job_input

    try:
        folder = job_input(layout, db, job.spec, job.name)
        db.report_progress(job.job_id, job.attempt, nfev=0, progress="reading the sessions")
        summary = run_batch(
            folder,
            layout.job_output(job.name),
            workers=1,
            scheduler=scheduler,
            catalog_path=layout.catalog,
            command=f"calib serve ({job.name})",
            on_evaluation=_Progress(db, job),
            only={job.name},
        )
    except bad_input_errors() as error:
        return db.finish(job.job_id, job.attempt, state="failed", message=_relative(error, layout))
    (row,) = (e.row for e in summary.entries if e.row.session == job.name)
    return db.finish(
        job.job_id,
        job.attempt,
        state="failed" if row.status == "error" else "done",
        message=_relative(row.message, layout),
        fit_id=db.latest_fit_id(row.key),
        fit_status=row.status,
        nfev=row.nfev,
    )


def main(argv: list[str]) -> int:
    root, job_id, attempt, server_pid = argv[0], int(argv[1]), int(argv[2]), int(argv[3])
    scheduler = argv[4] if len(argv) > 4 and argv[4] else None
    threading.Thread(target=_watch, args=(server_pid,), daemon=True).start()
    layout = ServiceLayout(Path(root))
    db = ServiceDB(layout.catalog)
    job = db.job(job_id)
    if job is None or job.attempt != attempt or job.state != "running":
        return EXIT_LOST
    try:
        return 0 if run_job(layout, db, job, scheduler) else EXIT_LOST
    except Exception:  # a bug: recorded as the job's error, the traceback in the job's log
        traceback.print_exc()
        last = traceback.format_exc().strip().splitlines()[-1]
        db.finish(job_id, attempt, state="failed", message=f"internal error: {last}")
        return 1


def exit_now(code: int) -> None:
    """End the process without the interpreter's teardown: once the job is recorded, the
    clean-up of the batch engine's modules takes ~1 s, during which the dispatcher still counts
    the job's slot as taken and the next job waits."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    exit_now(main(sys.argv[1:]))
