"""``calib batch``: every session under a folder through ingest -> clean -> fit -> report.

The coordinating process finds the sessions, reads the campaign file (calib.campaign_file:
groups fitted jointly; every other session is its own fit), keys each fit by the sha256 of its
raw files and its settings, skips those the catalog already holds under that key (with their
fit.json still on disk), and hands the rest to workers (calib.executors: this process, a local
process pool, or an existing Dask cluster). Workers only compute (calib.batch_work); they
return the fit.json and report texts, and the coordinator writes them (atomically), the SQLite
catalog and the index. A failing fit is recorded with its error and the others go on.

A fit is named everywhere (output folder, catalog, terminal, index) by its session's path below
ROOT, or by its group's name; the sessions' ``session:`` fields are its ``label``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from calib import __version__
from calib.batch_work import (
    INDEX_HTML,
    BatchSettings,
    SessionOutcome,
    SessionTask,
    run_session,
)
from calib.campaign_file import Campaign, load_campaign
from calib.catalog import Catalog, FitRow, MemberRow
from calib.errors import CalibError, bad_input_errors
from calib.executors import connect_dask, dask, executor_name, in_process, process_pool
from calib.outputs import write_fit_outputs, write_index
from calib.report_document import agreement
from calib.result import FitResult
from ingest.atomic_file import atomic_write_bytes
from ingest.hashing import sha256_file
from ingest.manifest import MANIFEST_NAME, load_manifest, manifest_files
from reports.document import FittedValue, IndexChannel, IndexEntry
from reports.units import pretty_unit

__all__ = [
    "DEFAULT_CATALOG", "BatchEntry", "BatchSettings", "BatchSummary", "SessionOutcome",
    "SessionTask", "find_sessions", "index_entries", "run_batch", "run_session",
]  # fmt: skip

DEFAULT_CATALOG = "catalog.sqlite"
DEFAULT_SETTINGS = BatchSettings()


@dataclass(frozen=True)
class BatchEntry:
    """One fit of the batch as the index shows it: computed now or skipped."""

    row: FitRow
    skipped: bool


@dataclass(frozen=True, kw_only=True)
class BatchSummary:
    """The whole batch: every fit's entry, the run id, where the index went, and where the
    coordinator's time went (``timings``, s: plan, compute, write, index)."""

    run_id: int
    entries: tuple[BatchEntry, ...]
    index: Path
    catalog: Path
    timings: dict[str, float] = field(default_factory=dict)
    outcomes: tuple[SessionOutcome, ...] = ()  # the computed ones, without their texts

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


@dataclass(frozen=True)
class _SessionFiles:
    """A session's raw files (as its manifest names them) and its ``session:`` field."""

    files: tuple[Path, ...]
    label: str


def _session_files(folder: Path) -> _SessionFiles:
    """A manifest that does not load is keyed by its own bytes; its error is recorded by the fit."""
    manifest = folder / MANIFEST_NAME
    try:
        loaded = load_manifest(manifest)
        return _SessionFiles(tuple(manifest_files(manifest, loaded)), loaded.session)
    except bad_input_errors():
        return _SessionFiles((manifest,), "")


def task_key(
    name: str,
    fitted: Sequence[_SessionFiles],
    held_out: Sequence[_SessionFiles],
    settings: BatchSettings,
) -> str:
    """sha256 of the fit's name (its output folder: two copies of a session are two fits), its
    raw files, fitted then held out, and its settings."""
    digest = hashlib.sha256(f"{name}\0".encode())
    for role, sessions in (("fitted", fitted), ("held_out", held_out)):
        digest.update(f"{role}\0".encode())
        for session in sessions:
            for path in session.files:
                digest.update(f"{path.name}\0{sha256_file(path)}\0".encode())
            digest.update(b"\1")
    digest.update(json.dumps(settings.fingerprint(), sort_keys=True, default=str).encode())
    return digest.hexdigest()


@dataclass(frozen=True, kw_only=True)
class _Planned:
    """A fit to do or skip: its task and its members (for the catalog)."""

    task: SessionTask
    members: tuple[MemberRow, ...]


def plan_tasks(
    root: Path,
    folders: Sequence[Path],
    campaign: Campaign,
    settings: BatchSettings,
    command: str,
) -> list[_Planned]:
    """One task per campaign group (where its first session stands) and per other session."""
    relatives = [folder.relative_to(root).as_posix() for folder in folders]
    by_name = dict(zip(relatives, folders, strict=True))
    files = {name: _session_files(folder) for name, folder in by_name.items()}
    first = {g.sessions[0]: g for g in campaign.groups}
    grouped = campaign.grouped()
    planned = []
    for name in relatives:
        if name in first:
            g = first[name]
            group_settings = BatchSettings(
                model=g.model, choices=g.choices, options=g.options, cleaning=g.cleaning
            )
            fitted = [files[s] for s in g.sessions]
            held_out = [files[s] for s in g.held_out]
            task = SessionTask(
                name=g.name,
                folders=tuple(by_name[s] for s in g.sessions),
                held_out=tuple(by_name[s] for s in g.held_out),
                group=True,
                label=", ".join(f.label for f in fitted if f.label),
                key=task_key(g.name, fitted, held_out, group_settings),
                settings=group_settings,
                command=command,
                root=root,
            )
            members = tuple(
                MemberRow(session=s, label=files[s].label, role=role)
                for role, names in (("fitted", g.sessions), ("held_out", g.held_out))
                for s in names
            )
        elif name in grouped:
            continue
        else:
            task = SessionTask(
                name=name,
                folders=(by_name[name],),
                label=files[name].label,
                key=task_key(name, [files[name]], [], settings),
                settings=settings,
                command=command,
                root=root,
            )
            members = (MemberRow(session=name, label=files[name].label),)
        planned.append(_Planned(task=task, members=members))
    return planned


RECORDING_MCAP = "recording.mcap"


def _write_outputs(
    outcome: SessionOutcome, out: Path, root: Path
) -> tuple[str | None, str | None, str | None]:
    """Write fit.json and report.html of a computed fit in OUT/<name>/, and each session's
    recording as OUT/<its path below ROOT>/recording.mcap; returns the absolute paths of
    fit.json, report.html and (of a one-session fit) the recording."""
    if outcome.outputs is None:
        return None, None, None
    written = write_fit_outputs(outcome.outputs, out / outcome.task.name)
    recordings = [
        atomic_write_bytes(out / folder.relative_to(root) / RECORDING_MCAP, data)
        for folder, data in outcome.recordings
    ]
    own = str(recordings[0].resolve()) if recordings and not outcome.task.group else None
    return str(written.fit_json.resolve()), str(written.report.resolve()), own


def _row(
    outcome: SessionOutcome,
    paths: tuple[str | None, str | None, str | None],
    members: tuple[MemberRow, ...],
) -> FitRow:
    task = outcome.task
    return FitRow(
        session=task.name,
        folder=str(task.folders[0].resolve()),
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
        label=task.label,
        kind="group" if task.group else "session",
        recording=paths[2],
        members=members,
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
                label=row.label,
            )
        )
    return rows


def run_batch(
    root: Path,
    out: Path,
    *,
    settings: BatchSettings = DEFAULT_SETTINGS,
    workers: int = 1,
    scheduler: str | None = None,
    catalog_path: Path | None = None,
    force: bool = False,
    command: str = "calib batch",
    on_planned: Callable[[int, int], None] | None = None,
    on_done: Callable[[SessionOutcome], None] | None = None,
    on_evaluation: Callable[[str, int], None] | None = None,
    only: Collection[str] | None = None,
) -> BatchSummary:
    """Fit every session (or campaign group) under ``root``; OUT/<name>/{fit.json,report.html},
    OUT/index.html.

    ``on_planned(to_run, skipped)`` is called once the unchanged fits are known, and
    ``on_done(outcome)`` after each computed one. ``force`` recomputes unchanged ones.
    ``on_evaluation(name, nfev)`` is called after every model evaluation of a fit computed in
    this process (one worker, no scheduler; workers elsewhere do not report). ``only`` names
    the fits to run (a group's name, a session's path), leaving out the others (``calib
    serve``: a job's held-out sessions are not also fitted on their own).
    """
    if workers < 1:
        raise CalibError(f"--workers must be at least 1, found {workers}")
    started = time.perf_counter()
    folders = find_sessions(root, exclude=[out])
    campaign = load_campaign(
        root,
        [folder.relative_to(root).as_posix() for folder in folders],
        model=settings.model,
        choices=settings.choices,
        options=settings.options,
        cleaning=settings.cleaning,
    )
    catalog_path = catalog_path or out / DEFAULT_CATALOG
    client = connect_dask(scheduler) if scheduler else None  # before anything is written
    with Catalog(catalog_path) as catalog, client or contextlib.nullcontext():
        run_id = catalog.start_run(
            str(root.resolve()),
            command=command,
            version=__version__,
            executor=executor_name(workers, scheduler),
        )
        planned = plan_tasks(root, folders, campaign, settings, command)
        if only is not None:
            planned = [p for p in planned if p.task.name in only]
        members = {p.task.name: p.members for p in planned}
        entries: dict[str, BatchEntry] = {}
        tasks = []
        for p in planned:
            previous = None if force else catalog.finished_fit(p.task.key)
            if previous is not None and previous.fit_json and Path(previous.fit_json).is_file():
                entries[p.task.name] = BatchEntry(previous, skipped=True)
            else:
                tasks.append(p.task)
        if on_planned is not None:
            on_planned(len(tasks), len(entries))
        timings = {"plan_s": time.perf_counter() - started, "write_s": 0.0}
        if not tasks:
            outcomes: Iterable[SessionOutcome] = ()
        elif client is not None:
            outcomes = dask(tasks, client)
        elif workers == 1 or len(tasks) == 1:
            outcomes = in_process(tasks, on_evaluation)
        else:
            outcomes = process_pool(tasks, min(workers, len(tasks)))
        computing = time.perf_counter()
        timings["compute_started_at"] = time.time()
        done = []
        for outcome in outcomes:
            writing = time.perf_counter()
            name = outcome.task.name
            row = _row(outcome, _write_outputs(outcome, out, root), members[name])
            catalog.add_fit(run_id, row)
            entries[name] = BatchEntry(row, skipped=False)
            done.append(_without_texts(outcome))
            if on_done is not None:
                on_done(outcome)
            timings["write_s"] += time.perf_counter() - writing
        timings["compute_s"] = time.perf_counter() - computing
        indexing = time.perf_counter()
        ordered = tuple(entries[p.task.name] for p in planned)
        index = write_index(index_entries(ordered, out / INDEX_HTML), out / INDEX_HTML)
        timings["index_s"] = time.perf_counter() - indexing
        summary = BatchSummary(
            run_id=run_id,
            entries=ordered,
            index=index,
            catalog=catalog_path,
            timings=timings,
            outcomes=tuple(done),
        )
        catalog.finish_run(
            run_id, sessions=len(ordered), skipped=summary.skipped, failed=summary.failed
        )
    return summary


def _without_texts(outcome: SessionOutcome) -> SessionOutcome:
    """The outcome without its fit.json and report texts (written already; the summary keeps
    only numbers, so a long batch does not hold every report in memory)."""
    import dataclasses

    return dataclasses.replace(outcome, outputs=None, parameters=(), inputs=(), recordings=())
