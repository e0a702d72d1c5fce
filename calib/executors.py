"""Where ``calib batch`` runs its tasks: in this process, on a local process pool, or on an
existing Dask cluster. Each yields the tasks' outcomes as they finish; a worker that dies gives
its task an 'error' outcome (Dask first retries it on another worker).

The pool's workers fork from a forkserver that has imported smacal once (no threads or numba
state of this process are forked, and a worker does not re-import), and they end with this
process whatever ends it (calib.worker_guard).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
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


def process_pool(tasks: Sequence[SessionTask], workers: int) -> Iterator[SessionOutcome]:
    """The tasks on ``workers`` local processes, in the order given, outcomes as they finish."""
    start_forkserver()  # unless started already (calib batch starts it first thing)
    context = get_context("forkserver")
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=guard_worker, initargs=(os.getpid(),)
    ) as pool:
        futures = {pool.submit(run_session, t): t for t in tasks}
        for future in as_completed(futures):
            yield _outcome(future, futures.pop(future))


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
    """The tasks on the cluster of ``client`` (a task whose worker dies is retried)."""
    from distributed import as_completed as dask_completed

    futures = {client.submit(run_session, t, pure=False, retries=1): t for t in tasks}
    for future in dask_completed(list(futures)):
        yield _outcome(future, futures.pop(future))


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
