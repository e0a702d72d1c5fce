"""``calib batch``: every session under a folder through ingest -> clean -> fit -> report.

The coordinating process finds the sessions, keys each by the sha256 of its raw files and the
fit settings, skips those the catalog already holds under that key (with their fit.json still
on disk), and hands the rest to workers: in this process (one worker), a local process pool, or
an existing Dask cluster (``scheduler``). Workers only compute; they return the fit.json and
report texts, and the coordinator writes them (atomically), the SQLite catalog and the index.
A failing session is recorded with its error and the others go on.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import posixpath
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from functools import partial
from multiprocessing import get_context
from pathlib import Path

from calib import __version__
from calib.catalog import Catalog, FitRow, ParameterRow
from calib.cleaning_stage import CleaningChoice
from calib.errors import CalibError, bad_input_errors
from calib.fit import FitOptions, Progress
from calib.outputs import FitOutputs, write_fit_outputs, write_index
from calib.pipeline import ParameterChoices, fit_sessions
from calib.report_document import agreement
from calib.result import FitResult
from ingest.hashing import sha256_file
from ingest.manifest import MANIFEST_NAME, load_manifest, manifest_files
from reports.document import FittedValue, IndexChannel, IndexEntry
from reports.units import pretty_unit

DEFAULT_CATALOG = "catalog.sqlite"
INDEX_HTML = "index.html"  # OUT/index.html, which every report links back to
CONNECT_TIMEOUT = "10s"  # to reach an existing Dask scheduler


@dataclass(frozen=True, kw_only=True)
class BatchSettings:
    """The fit settings every session of a batch gets (a session's device unless ``model``)."""

    model: str | None = None
    choices: ParameterChoices = ParameterChoices()
    options: FitOptions = FitOptions()
    cleaning: CleaningChoice = CleaningChoice()

    def fingerprint(self) -> dict[str, object]:
        """Everything that changes a fit, as JSON-able values (a P.yaml by its sha256)."""
        choices = dataclasses.asdict(self.choices)
        if self.choices.params_file is not None:
            choices["params_file"] = sha256_file(self.choices.params_file)
        return {
            "model": self.model,
            "choices": choices,
            "options": dataclasses.asdict(self.options),
            "cleaning": dataclasses.asdict(self.cleaning),
            "smacal": __version__,
        }


@dataclass(frozen=True, kw_only=True)
class SessionTask:
    """One session to fit: its folder, its output subfolder (relative), its key, the settings."""

    folder: Path
    relative: str
    key: str
    settings: BatchSettings
    command: str
    root: Path | None = None  # the batch's root: every file the session names must lie below it


@dataclass(frozen=True, kw_only=True)
class SessionOutcome:
    """What a worker returns for one session (texts, not files: the coordinator writes)."""

    task: SessionTask
    status: str  # converged, failed (the fit ran but did not converge) or error
    message: str
    session: str
    model: str | None = None
    redchi: float | None = None
    nfev: int | None = None
    wall_s: float = 0.0
    outputs: FitOutputs | None = None  # the texts of fit.json and report.html
    parameters: tuple[ParameterRow, ...] = ()
    inputs: tuple[tuple[str, str], ...] = ()
    detail: str = ""  # the traceback of an unexpected error, for the terminal


@dataclass(frozen=True)
class BatchEntry:
    """One session of the batch as the index shows it: computed now or skipped."""

    row: FitRow
    skipped: bool


@dataclass(frozen=True, kw_only=True)
class BatchSummary:
    """The whole batch: every session's entry, the run id and where the index went."""

    run_id: int
    entries: tuple[BatchEntry, ...]
    index: Path
    catalog: Path

    @property
    def failed(self) -> int:
        return sum(e.row.status != "converged" for e in self.entries)

    @property
    def skipped(self) -> int:
        return sum(e.skipped for e in self.entries)


def find_sessions(root: Path, exclude: Sequence[Path] = ()) -> list[Path]:
    """Folders under ``root`` holding a session.yaml, sorted; none inside ``exclude`` or hidden."""
    if not root.is_dir():
        raise CalibError(f"{root}: not a folder")
    excluded = [e.resolve() for e in exclude]
    found = []
    for manifest in sorted(root.rglob(MANIFEST_NAME)):
        folder = manifest.parent.resolve()
        relative = manifest.parent.relative_to(root)
        if any(part.startswith(".") for part in relative.parts):
            continue
        if any(folder == e or e in folder.parents for e in excluded):
            continue
        found.append(manifest.parent)
    if not found:
        raise CalibError(f"{root}: no sessions found (no */{MANIFEST_NAME} below it)")
    return found


def session_key(folder: Path, settings: BatchSettings) -> str:
    """sha256 of the session's raw files (as the manifest names them) and the settings.

    A manifest that does not load is keyed by its own bytes; its error is recorded by the fit.
    """
    manifest = folder / MANIFEST_NAME
    try:
        files = manifest_files(manifest, load_manifest(manifest))
    except bad_input_errors():
        files = [manifest]
    digest = hashlib.sha256()
    for path in files:
        digest.update(f"{path.name}\0{sha256_file(path)}\0".encode())
    digest.update(json.dumps(settings.fingerprint(), sort_keys=True, default=str).encode())
    return digest.hexdigest()


def check_files_below(folder: Path, root: Path) -> None:
    """Refuse a session that names a file outside the batch's root (``../../etc/passwd``, an
    absolute path, a symlink out): a batch reads only what lies below the folder it was given."""
    manifest = folder / MANIFEST_NAME
    top = root.resolve()
    for path in manifest_files(manifest, load_manifest(manifest)):
        if top != path and top not in path.parents:
            raise CalibError(
                f"{manifest}: a file it names lies outside the batch root {top}: {path}; "
                "expected every file below the root"
            )


def run_session(task: SessionTask, progress: Progress | None = None) -> SessionOutcome:
    """Ingest, clean, fit and render one session; every problem becomes an 'error' outcome.

    ``progress(nfev)`` is called after every model evaluation (in this process only).
    """
    start = time.perf_counter()
    s = task.settings
    try:
        if task.root is not None:
            check_files_below(task.folder, task.root)
        result = fit_sessions(
            [task.folder],
            model=s.model,
            choices=s.choices,
            options=s.options,
            progress=progress,
            command=task.command,
            validate_paths=(),
            cleaning=s.cleaning,
        )
        # the report links back to OUT/index.html from OUT/<relative>/report.html
        outputs = FitOutputs.of(result, index_href=posixpath.relpath(INDEX_HTML, task.relative))
    except bad_input_errors() as error:
        return SessionOutcome(
            task=task,
            status="error",
            message=str(error),
            session=task.relative,
            wall_s=time.perf_counter() - start,
        )
    except Exception as error:  # a bug must not stop the batch; its traceback is kept
        return SessionOutcome(
            task=task,
            status="error",
            message=f"internal error ({type(error).__name__}): {error}",
            session=task.relative,
            wall_s=time.perf_counter() - start,
            detail=traceback.format_exc(),
        )
    parameters = tuple(
        ParameterRow(name=n, unit=p.unit, value=p.value, stderr=p.stderr, vary=p.vary)
        for n, p in result.parameters.items()
    )
    return SessionOutcome(
        task=task,
        status=result.status,
        message=result.message,
        session=next(iter(result.sessions)),
        model=result.model,
        redchi=result.redchi,
        nfev=result.nfev,
        wall_s=time.perf_counter() - start,
        outputs=outputs,
        parameters=parameters,
        inputs=tuple((i.path, i.sha256) for i in result.inputs),
    )


def _in_process(
    tasks: Sequence[SessionTask], on_evaluation: Callable[[str, int], None] | None
) -> Iterator[SessionOutcome]:
    for task in tasks:
        progress = None if on_evaluation is None else partial(on_evaluation, task.relative)
        yield run_session(task, progress)


def _process_pool(tasks: Sequence[SessionTask], workers: int) -> Iterator[SessionOutcome]:
    # forkserver: workers fork from a clean server that has imported smacal once (no threads
    # or numba state of this process are forked, and each worker does not re-import)
    context = get_context("forkserver")
    context.set_forkserver_preload(["calib.batch"])
    with ProcessPoolExecutor(workers, mp_context=context) as pool:
        futures = {pool.submit(run_session, t): t for t in tasks}
        for future in as_completed(futures):
            yield _outcome(future, futures[future])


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


def _dask(tasks: Sequence[SessionTask], client) -> Iterator[SessionOutcome]:
    from distributed import as_completed as dask_completed

    futures = {client.submit(run_session, t, pure=False): t for t in tasks}
    for future in dask_completed(list(futures)):
        yield _outcome(future, futures[future])


def _outcome(future, task: SessionTask) -> SessionOutcome:
    """A future's outcome; a worker that died gives an error outcome for its session."""
    try:
        return future.result()
    except Exception as error:
        return SessionOutcome(
            task=task,
            status="error",
            message=f"worker failed ({type(error).__name__}): {error}",
            session=task.relative,
        )


def executor_name(workers: int, scheduler: str | None) -> str:
    if scheduler:
        return f"dask {scheduler}"
    return "in-process" if workers == 1 else f"process pool ({workers} workers)"


def _write_outputs(outcome: SessionOutcome, out: Path) -> tuple[str | None, str | None]:
    """Write fit.json and report.html of a computed session; returns their absolute paths."""
    if outcome.outputs is None:
        return None, None
    written = write_fit_outputs(outcome.outputs, out / outcome.task.relative)
    return str(written.fit_json.resolve()), str(written.report.resolve())


def _row(outcome: SessionOutcome, paths: tuple[str | None, str | None]) -> FitRow:
    task = outcome.task
    return FitRow(
        session=outcome.session,
        folder=str(task.folder.resolve()),
        key=task.key,
        status=outcome.status,
        message=outcome.message,
        model=outcome.model,
        redchi=outcome.redchi,
        nfev=outcome.nfev,
        wall_s=outcome.wall_s,
        fit_json=paths[0],
        report=paths[1],
        parameters=outcome.parameters,
        inputs=outcome.inputs,
    )


def _index_channels(fit_json: str | None) -> tuple[IndexChannel, ...]:
    """The verdict per fitted channel of a session, read from its fit.json (none when it is
    missing or unreadable: the index still lists the session)."""
    if fit_json is None:
        return ()
    try:
        result = FitResult.from_json(Path(fit_json).read_text(encoding="utf-8"))
    except (OSError, ValueError, KeyError):  # a damaged file (ResultError is a ValueError)
        return ()
    return tuple(
        IndexChannel(channel=c.channel, nrmse=c.nrmse, redchi=c.redchi, mark=c.mark)
        for c in agreement(result).checks
    )


def index_entries(entries: Iterable[BatchEntry], index: Path) -> list[IndexEntry]:
    """Index rows: link to each report relative to the index page, the verdict per channel
    from its fit.json; an error shows its message."""
    rows = []
    for entry in entries:
        row = entry.row
        href = "" if row.report is None else os.path.relpath(row.report, index.parent)
        summary = (
            ", ".join(
                f"{p.name} = {p.value:.4g} {pretty_unit(p.unit)}" for p in row.parameters if p.vary
            )
            or row.message
        )
        fitted = tuple(
            FittedValue(name=p.name, unit=p.unit, value=p.value, stderr=p.stderr)
            for p in row.parameters
            if p.vary
        )
        rows.append(
            IndexEntry(
                session=row.session,
                model=row.model or "—",
                status=row.status,
                report_href=href,
                redchi=row.redchi,
                summary=summary,
                skipped=entry.skipped,
                fitted=fitted,
                message=row.message,
                channels=_index_channels(row.fit_json),
            )
        )
    return rows


def run_batch(
    root: Path,
    out: Path,
    *,
    settings: BatchSettings = BatchSettings(),
    workers: int = 1,
    scheduler: str | None = None,
    catalog_path: Path | None = None,
    force: bool = False,
    command: str = "calib batch",
    on_planned: Callable[[int, int], None] | None = None,
    on_done: Callable[[SessionOutcome], None] | None = None,
    on_evaluation: Callable[[str, int], None] | None = None,
) -> BatchSummary:
    """Fit every session under ``root``; OUT/<relative folder>/{fit.json,report.html}, OUT/index.html.

    ``on_planned(to_run, skipped)`` is called once the unchanged sessions are known, and
    ``on_done(outcome)`` after each computed session. ``force`` recomputes unchanged ones.
    ``on_evaluation(relative folder, nfev)`` is called after every model evaluation of a
    session fitted in this process (one worker, no scheduler; workers elsewhere do not report).
    """
    if workers < 1:
        raise CalibError(f"--workers must be at least 1, found {workers}")
    folders = find_sessions(root, exclude=[out])
    catalog_path = catalog_path or out / DEFAULT_CATALOG
    client = connect_dask(scheduler) if scheduler else None  # before anything is written
    with Catalog(catalog_path) as catalog, client or contextlib.nullcontext():
        run_id = catalog.start_run(
            str(root.resolve()),
            command=command,
            version=__version__,
            executor=executor_name(workers, scheduler),
        )
        relatives = [folder.relative_to(root).as_posix() for folder in folders]
        entries: dict[str, BatchEntry] = {}
        tasks = []
        for folder, relative in zip(folders, relatives, strict=True):
            key = session_key(folder, settings)
            previous = None if force else catalog.finished_fit(key)
            if previous is not None and previous.fit_json and Path(previous.fit_json).is_file():
                entries[relative] = BatchEntry(previous, skipped=True)
            else:
                tasks.append(
                    SessionTask(
                        folder=folder,
                        relative=relative,
                        key=key,
                        settings=settings,
                        command=command,
                        root=root,
                    )
                )
        if on_planned is not None:
            on_planned(len(tasks), len(entries))
        if not tasks:
            outcomes: Iterable[SessionOutcome] = ()
        elif client is not None:
            outcomes = _dask(tasks, client)
        elif workers == 1 or len(tasks) == 1:
            outcomes = _in_process(tasks, on_evaluation)
        else:
            outcomes = _process_pool(tasks, min(workers, len(tasks)))
        for outcome in outcomes:
            row = _row(outcome, _write_outputs(outcome, out))
            catalog.add_fit(run_id, row)
            entries[outcome.task.relative] = BatchEntry(row, skipped=False)
            if on_done is not None:
                on_done(outcome)
        ordered = tuple(entries[relative] for relative in relatives)
        index = write_index(index_entries(ordered, out / INDEX_HTML), out / INDEX_HTML)
        summary = BatchSummary(run_id=run_id, entries=ordered, index=index, catalog=catalog_path)
        catalog.finish_run(
            run_id, sessions=len(ordered), skipped=summary.skipped, failed=summary.failed
        )
    return summary
