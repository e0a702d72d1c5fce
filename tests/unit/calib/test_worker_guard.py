"""calib.worker_guard: a process armed by either guard ends when the process it watches is
SIGKILLed; unarmed, the same process outlives it (so each check can fail)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

REPO = Path(__file__).resolve().parents[3]
ENDS_WITHIN_S = 10.0  # a pidfd wakes at once, the parent-death signal too; slack for a loaded CI
OUTLIVES_S = 2.0  # an unguarded sleeper must still be there this long after the kill

# a "coordinator" that starts a sleeping child (armed by GUARD), prints its pid, and sleeps
COORDINATOR = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", sys.argv[1]])
print(child.pid, flush=True)
time.sleep(600)
"""
SLEEPER = "import os, time\n{guard}\nprint('armed', flush=True)\ntime.sleep(600)\n"
GUARDS = {
    "parent-death signal": "from calib.worker_guard import die_with_parent\n"
    "assert die_with_parent()",
    "watch thread": "from calib.worker_guard import watch_coordinator\n"
    "watch_coordinator(os.getppid())",
    "none": "",
}


def start(guard: str) -> tuple[subprocess.Popen, psutil.Process]:
    """The coordinator and its child, once the child has armed its guard (it says so on the
    stdout it shares with the coordinator)."""
    coordinator = subprocess.Popen(
        [sys.executable, "-c", COORDINATOR, SLEEPER.format(guard=GUARDS[guard])],
        cwd=REPO,
        stdout=subprocess.PIPE,
        text=True,
    )
    child = psutil.Process(int(coordinator.stdout.readline()))
    assert coordinator.stdout.readline().strip() == "armed"
    return coordinator, child


def alive(process: psutil.Process) -> bool:
    return process.is_running() and process.status() != psutil.STATUS_ZOMBIE


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl and pidfd are Linux's")
@pytest.mark.parametrize("guard", ["parent-death signal", "watch thread"])
def test_an_armed_process_ends_when_its_coordinator_is_killed(guard):
    coordinator, child = start(guard)
    os.kill(coordinator.pid, signal.SIGKILL)
    coordinator.wait()
    try:
        child.wait(timeout=ENDS_WITHIN_S)
    except psutil.TimeoutExpired:
        child.kill()
        pytest.fail(f"{guard}: the child outlived its coordinator")


def test_without_a_guard_the_child_outlives_its_coordinator():
    coordinator, child = start("none")
    os.kill(coordinator.pid, signal.SIGKILL)
    coordinator.wait()
    time.sleep(OUTLIVES_S)
    still = alive(child)
    child.kill()
    assert still
