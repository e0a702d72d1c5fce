"""``calib batch`` killed by SIGKILL (at the pool's start, mid-run, inside a catalog write)
leaves no process behind, and the rerun completes the rest with a consistent catalog."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from smacal_testing import EXAMPLES, REPO, run_calib

SESSIONS = 4
# quick fits: one parameter, no cleaning (the kill, not the fit, is under test)
FIT = ["--workers", "2", "--no-clean", "--free", "h"]
GONE_WITHIN_S = 10.0  # the kernel's parent-death signal is immediate; slack for a loaded CI

# `calib batch` that SIGKILLs itself at POINT (the test's only way to hit a point exactly)
KILLED_AT = """
import dataclasses, os, signal, sys
from concurrent.futures import ProcessPoolExecutor
import calib.batch
from calib.catalog import Catalog
from calib.cli import main

point, argv = sys.argv[1], sys.argv[2:]
calls = {"n": 0}

def die():
    os.kill(os.getpid(), signal.SIGKILL)

def at_second_call(function, *, before):
    def wrapped(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2 and before:
            die()
        result = function(*args, **kwargs)
        if calls["n"] == 2:
            die()
        return result
    return wrapped

class Dying(tuple):  # iterated inside add_fit's transaction, after the fits row's INSERT
    def __iter__(self):
        die()

if point == "start":  # the second submit forks the second worker
    ProcessPoolExecutor.submit = at_second_call(ProcessPoolExecutor.submit, before=False)
elif point == "mid-run":  # the first outcome is written; the second arrived
    calib.batch._write_outputs = at_second_call(calib.batch._write_outputs, before=True)
else:
    add_fit = Catalog.add_fit
    def dying_add_fit(self, run_id, row):
        calls["n"] += 1
        if calls["n"] == 2:
            row = dataclasses.replace(row, parameters=Dying(row.parameters))
        return add_fit(self, run_id, row)
    Catalog.add_fit = dying_add_fit
sys.exit(main(argv))
"""


@pytest.fixture()
def root(tmp_path: Path) -> Path:
    root = tmp_path / "campaign"
    for i in range(SESSIONS):
        shutil.copytree(EXAMPLES / "wire-blocked", root / f"s{i}")
    return root


def processes_of_group(pgid: int) -> list[psutil.Process]:
    found = []
    for process in psutil.process_iter():
        try:
            if os.getpgid(process.pid) == pgid and process.status() != psutil.STATUS_ZOMBIE:
                found.append(process)
        except (ProcessLookupError, psutil.NoSuchProcess):
            continue
    return found


@pytest.mark.parametrize("point", ["start", "mid-run", "catalog write"])
def test_a_killed_batch_leaves_no_process_and_the_rerun_completes(root, tmp_path, point):
    out = tmp_path / "out"
    argv = ["batch", str(root), "--out", str(out), *FIT]
    killed = subprocess.Popen(
        [sys.executable, "-c", KILLED_AT, point, *argv],
        cwd=REPO,
        stdout=subprocess.DEVNULL,
        stderr=(tmp_path / "stderr.txt").open("w"),  # not a pipe: an orphan would hold it
        start_new_session=True,  # its own process group: every process it starts is in it
    )
    killed.wait(timeout=300)
    assert killed.returncode == -signal.SIGKILL, (tmp_path / "stderr.txt").read_text()
    pgid = killed.pid  # the leader of its new session and process group
    deadline = time.monotonic() + GONE_WITHIN_S
    while (left := processes_of_group(pgid)) and time.monotonic() < deadline:
        time.sleep(0.2)
    for process in left:
        process.kill()
    assert not left, f"left after the kill at {point}: {[p.cmdline() for p in left]}"

    rerun = run_calib(*argv)
    assert rerun.returncode == 0, rerun.stderr
    db = sqlite3.connect(out / "catalog.sqlite")
    assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    runs = db.execute("SELECT run_id, finished, sessions FROM runs ORDER BY run_id").fetchall()
    assert [r[1] is None for r in runs] == [True, False]  # the killed run never finished
    assert runs[-1][2] == SESSIONS
    fits = db.execute("SELECT fit_id, session, run_id, fit_json FROM fits").fetchall()
    assert sorted(s for _, s, _, _ in fits) == [f"s{i}" for i in range(SESSIONS)]  # once each
    for fit_id, session, _, fit_json in fits:  # no half-written row, no missing file
        (n,) = db.execute("SELECT count(*) FROM parameters WHERE fit_id = ?", (fit_id,)).fetchone()
        assert n > 0, session
        assert Path(fit_json) == out / session / "fit.json"
        assert json.loads(Path(fit_json).read_text())["status"] == "converged"
    killed_fits = sum(r == runs[0][0] for _, _, r, _ in fits)
    assert killed_fits == {"start": 0, "mid-run": 1, "catalog write": 1}[point]
