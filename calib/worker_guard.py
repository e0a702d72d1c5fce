"""Batch workers end with their coordinator, whatever ends it (SIGKILL included).

A local pool's processes are forked by multiprocessing's forkserver, itself started by the
coordinator. Nothing in multiprocessing ends them when the coordinator is killed: the forkserver
waits for all its clients (the workers too) to close its pipe, and the workers wait on a queue
whose write end they hold themselves; so they stay, each with a few hundred MB (issue 16).

Two guards, both armed in the child, so no signal handler of the coordinator is needed:
- on Linux the kernel's parent-death signal (``prctl(PR_SET_PDEATHSIG, SIGKILL)``): the
  forkserver dies with the coordinator (armed when this module is imported there, as the
  first of its preloaded modules) and each worker with the forkserver (armed by the pool's
  initializer), whatever the workers are doing;
- everywhere, a daemon thread in each worker that waits for the coordinator's exit (a pidfd
  where the system has one, else a poll of its pid) and then ends the worker.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import select
import signal
import sys
import threading

GUARD_ENV = "SMACAL_BATCH_COORDINATOR"  # the coordinator's pid, inherited by the forkserver
PR_SET_PDEATHSIG = 1  # linux/prctl.h
POLL_S = 0.5  # where there is no pidfd: how often a worker checks its coordinator


def die_with_parent() -> bool:
    """Have the kernel SIGKILL this process when its parent ends (Linux); whether it could.
    A parent that already ended (this process was re-parented) ends this one now."""
    if not sys.platform.startswith("linux"):
        return False
    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent or parent == 1:  # the parent ended before the signal was armed
        os._exit(1)
    return True


def watch_coordinator(pid: int) -> None:
    """End this process (exit code 1) when process ``pid`` ends, from a daemon thread."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        os._exit(1)
    except (AttributeError, OSError):
        fd = None

    def wait() -> None:
        if fd is not None:
            select.select([fd], [], [])
        else:
            while True:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    break
                except PermissionError:
                    pass
                threading.Event().wait(POLL_S)
        os._exit(1)

    threading.Thread(target=wait, name="smacal-coordinator-watch", daemon=True).start()


def guard_worker(coordinator: int) -> None:
    """The pool's initializer: die with the forkserver (Linux) and with the coordinator."""
    die_with_parent()
    watch_coordinator(coordinator)


def mark_coordinator() -> None:
    """Tell the forkserver (started after this) which process it belongs to."""
    os.environ[GUARD_ENV] = str(os.getpid())


# imported by the forkserver before it forks a worker: this guard first (it arms the
# forkserver's parent-death signal), then everything a task needs
FORKSERVER_PRELOAD = ["calib.worker_guard", "calib.batch_work"]


def start_forkserver() -> None:
    """Start the pool's forkserver now (it imports smacal while this process goes on: the
    ``calib batch`` command calls this before its own imports, so the two overlap).

    Light on purpose: this module imports nothing of the numerical stack.
    """
    import multiprocessing
    from multiprocessing import forkserver

    mark_coordinator()
    multiprocessing.get_context("forkserver").set_forkserver_preload(FORKSERVER_PRELOAD)
    forkserver.ensure_running()


def _arm_in_forkserver() -> None:
    """Imported by the forkserver (its parent is the coordinator named by GUARD_ENV)."""
    with contextlib.suppress(ValueError):
        if int(os.environ.get(GUARD_ENV, "0")) == os.getppid():
            die_with_parent()


_arm_in_forkserver()
