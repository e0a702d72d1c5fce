"""Where ``calib batch`` runs its tasks: in this process, on a local process pool, or on an
existing Dask cluster. Each yields the tasks' outcomes as they finish; a worker that dies gives
its task an 'error' outcome (Dask first retries it on another worker).

The pool's workers fork from a forkserver that has imported smacal once (no threads or numba
state of this process are forked, and a worker does not re-import), and they end with this
process whatever ends it (calib.worker_guard).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from functools import partial
from multiprocessing import get_context

from calib.batch_work import SessionOutcome, SessionTask, run_session
from calib.errors import CalibError
from calib.worker_guard import guard_worker, start_forkserver

CONNECT_TIMEOUT = "10s"  # to reach an existing Dask scheduler


def in_process(
    tasks: Sequence[SessionTask], on_evaluation: Callable[[str, int], None] | None
) -> Iterator[SessionOutcome]:
    """One task after the other in this process; ``on_evaluation(name, nfev)`` as they go."""
    for task in tasks:
        progress = None if on_evaluation is None else partial(on_evaluation, task.name)
        yield run_session(task, progress)


AHEAD_PER_WORKER = 2  # tasks handed to the pool per worker before one finishes
DASK_AHEAD = 1000  # tasks on the Dask scheduler at once (it balances them across workers)


def process_pool(tasks: Sequence[SessionTask], workers: int) -> Iterator[SessionOutcome]:
    """The tasks on ``workers`` local processes, in the order given, outcomes as they finish.

    Only ``AHEAD_PER_WORKER`` tasks per worker are submitted ahead, so the coordinator's
    memory does not grow with the number of tasks.
    """
    start_forkserver()  # unless started already (calib batch starts it first thing)
    context = get_context("forkserver")
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=guard_worker, initargs=(os.getpid(),)
    ) as pool:
        yield from _windowed(tasks, pool.submit, workers * AHEAD_PER_WORKER)


def _windowed(
    tasks: Sequence[SessionTask], submit: Callable, window: int
) -> Iterator[SessionOutcome]:
    """Keep ``window`` tasks submitted; yield each outcome as its future finishes."""
    pending = iter(tasks)
    running = {}
    for task in itertools.islice(pending, window):
        running[submit(run_session, task)] = task
    while running:
        done, _ = wait(running, return_when=FIRST_COMPLETED)
        for future in done:
            task = running.pop(future)
            for queued in itertools.islice(pending, 1):
                running[submit(run_session, queued)] = queued
            yield _outcome(future, task)


def connect_dask(address: str):
    """A client of the existing Dask cluster at ``address``; CalibError when it is unreachable."""
    try:
        from distributed import Client
    except ImportError:
        raise CalibError("--scheduler needs dask.distributed: pip install 'smacal[dask]'") from None
    try:
        return Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as error:
        raise CalibError(f"cannot reach the Dask scheduler at {address}: {error}") from None


def dask(tasks: Sequence[SessionTask], client) -> Iterator[SessionOutcome]:
    """The tasks on the cluster of ``client``, ``DASK_AHEAD`` at a time (a task whose worker
    dies is retried)."""
    from distributed import as_completed as dask_completed

    pending, running, finished = iter(tasks), {}, dask_completed()

    def submit(task: SessionTask) -> None:
        future = client.submit(run_session, task, pure=False, retries=1)
        running[future.key] = task
        finished.add(future)

    for task in itertools.islice(pending, DASK_AHEAD):
        submit(task)
    for future in finished:
        task = running.pop(future.key)
        for queued in itertools.islice(pending, 1):
            submit(queued)
        yield _outcome(future, task)


def _outcome(future, task: SessionTask) -> SessionOutcome:
    """A future's outcome; a worker that died gives an error outcome for its task."""
    try:
        return future.result()
    except Exception as error:
        return SessionOutcome(
            task=task,
            status="error",
            message=f"worker failed ({type(error).__name__}): {error}",
        )


def executor_name(workers: int, scheduler: str | None) -> str:
    if scheduler:
        return f"dask {scheduler}"
    return "in-process" if workers == 1 else f"process pool ({workers} workers)"
