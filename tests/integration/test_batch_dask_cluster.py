"""``calib batch --scheduler`` on a real Dask cluster: ``dask scheduler`` and two ``dask worker``
processes on loopback. The catalog equals the local pool's, and a worker SIGKILLed mid-run
does not stop the campaign (the scheduler hands its tasks to the other worker)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import distributed  # a dev dependency: the tests run a real cluster
import pytest
from smacal_testing import EXAMPLES, REPO
from support.service import ServiceProcess, add_user, client, free_port, session_zip, wait_for_job

from calib.batch import BatchSettings, run_batch
from calib.cleaning_stage import CleaningChoice
from calib.pipeline import ParameterChoices

SESSIONS = 4
# quick fits: one parameter, no cleaning (the executor, not the fit, is under test)
SETTINGS = BatchSettings(
    choices=ParameterChoices(free=("h",)), cleaning=CleaningChoice(enabled=False)
)
START_TIMEOUT_S = 120  # the processes import dask and smacal on a loaded 2-core machine


@pytest.fixture()
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A scheduler and two single-threaded workers (no nanny: one process each) on loopback."""
    address = f"tcp://127.0.0.1:{free_port()}"
    env = dict(os.environ, PYTHONPATH=str(REPO))  # the workers import this checkout's calib
    common = dict(cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    dask = [sys.executable, "-m", "dask"]
    port = address.rsplit(":", 1)[1]
    processes = [
        subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"],
            **common,
        )
    ]
    try:
        for i in range(2):
            processes.append(
                subprocess.Popen(
                    [*dask, "worker", address, "--name", f"w{i}", "--nthreads", "1",
                     "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                     "--local-directory", str(tmp_path / f"w{i}")],
                    **common,
                )
            )  # fmt: skip
        with distributed.Client(address, timeout=f"{START_TIMEOUT_S}s") as client:
            client.wait_for_workers(2, timeout=START_TIMEOUT_S)
        yield address, processes[1:]
    finally:
        for process in processes:
            process.kill()
            process.wait()


@pytest.fixture()
def root(tmp_path: Path) -> Path:
    root = tmp_path / "campaign"
    for i in range(SESSIONS):
        example = ("wire-blocked", "wire-bias-spring")[i % 2]
        shutil.copytree(EXAMPLES / example, root / f"s{i}")
    return root


def catalog_view(summary) -> list[tuple]:
    return [
        (
            e.row.session,
            e.row.label,
            e.row.status,
            tuple((p.name, p.value) for p in e.row.parameters),
        )
        for e in summary.entries
    ]


def test_a_real_cluster_gives_the_pool_catalog_and_survives_a_killed_worker(
    root, tmp_path, cluster
):
    address, workers = cluster
    pooled = run_batch(root, tmp_path / "pool", settings=SETTINGS, workers=2)
    on_cluster = run_batch(root, tmp_path / "dask", settings=SETTINGS, scheduler=address)
    assert catalog_view(on_cluster) == catalog_view(pooled)
    assert {o.worker for o in on_cluster.outcomes} == {w.pid for w in workers}  # both worked

    killed = []

    def kill_a_worker(outcome) -> None:  # after the first outcome: the others are in flight
        if not killed:
            victim = next(w for w in workers if w.pid != outcome.worker)
            os.kill(victim.pid, signal.SIGKILL)
            killed.append(victim.pid)

    again = run_batch(
        root, tmp_path / "dask", settings=SETTINGS, scheduler=address, force=True,
        on_done=kill_a_worker,
    )  # fmt: skip
    assert killed
    assert catalog_view(again) == catalog_view(pooled)
    assert again.failed == 0 and again.skipped == 0


def test_calib_serve_sends_its_fits_to_the_cluster(cluster, tmp_path: Path):
    """``calib serve --scheduler``: a job's fit runs on the cluster (the catalog's run says
    which executor computed it) and the job ends done."""
    import sqlite3

    address, _ = cluster
    root = tmp_path / "service"
    token = add_user(root, "ann", "upload")
    service = ServiceProcess(root, extra=("--scheduler", address)).start()
    try:
        with client(service, token) as http:
            session = http.post("/api/v1/sessions", files={"archive": ("w.zip", session_zip())})
            job = http.post("/api/v1/jobs", json={"sessions": [session.json()["session_id"]]})
            final = wait_for_job(http, job.json()["job_id"])
    finally:
        service.stop()
    assert final["state"] == "done" and final["fit_status"] == "converged", final
    with sqlite3.connect(root / "catalog.sqlite") as db:
        executors = [r[0] for r in db.execute("SELECT executor FROM runs")]
    assert executors == [f"dask {address}"], executors
