"""The work of ``calib batch`` that a worker does: one task (a session, or a campaign group) in,
its outcome (texts, bytes and numbers; no files) out. Only picklable values cross to the
coordinator, which writes the files: fit.json, report.html, and each session's aligned
recording as MCAP (what ``calib ingest`` writes).
"""

from __future__ import annotations

import dataclasses
import posixpath
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from calib import __version__
from calib.catalog import ParameterRow
from calib.cleaning_stage import CleaningChoice
from calib.errors import CalibError, bad_input_errors
from calib.fit import FitOptions, Progress
from calib.outputs import FitOutputs
from calib.pipeline import ParameterChoices, fit_sessions
from ingest.hashing import sha256_file
from ingest.manifest import MANIFEST_NAME, load_manifest, manifest_files
from ingest.mcap_export import ingest_to_mcap

INDEX_HTML = "index.html"  # OUT/index.html, which every report links back to


@dataclass(frozen=True, kw_only=True)
class BatchSettings:
    """The fit settings of a task (a session's device unless ``model``)."""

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
    """One fit: its name (a session's path below ROOT, or a group's name, also its output
    subfolder), the session folders fitted and held out, its key, the settings."""

    name: str
    folders: tuple[Path, ...]
    held_out: tuple[Path, ...] = ()
    group: bool = False
    label: str = ""  # the sessions' ``session:`` fields, comma-separated, for a person
    key: str
    settings: BatchSettings
    command: str
    root: Path | None = None  # the batch's root: every file a session names must lie below it

    @property
    def relative(self) -> str:
        """The output subfolder below OUT (the name)."""
        return self.name


@dataclass(frozen=True, kw_only=True)
class SessionOutcome:
    """What a worker returns for one task (texts, not files: the coordinator writes)."""

    task: SessionTask
    status: str  # converged, failed, not_identified or error
    message: str
    model: str | None = None
    redchi: float | None = None
    nfev: int | None = None
    wall_s: float = 0.0  # in the worker, from the task's start to its outcome
    cpu_s: float = 0.0  # the worker's CPU time for the task
    outputs: FitOutputs | None = None  # the texts of fit.json and report.html
    parameters: tuple[ParameterRow, ...] = ()
    inputs: tuple[tuple[str, str], ...] = ()
    detail: str = ""  # the traceback of an unexpected error, for the terminal
    recordings: tuple[tuple[Path, bytes], ...] = ()  # (session folder, its MCAP file's bytes)
    worker: int = 0  # the process id that computed it
    started_at: float = 0.0  # time.time() at the task's start in the worker (for the timings)


def run_session(task: SessionTask, progress: Progress | None = None) -> SessionOutcome:
    """Ingest, clean, fit and render one task; every problem becomes an 'error' outcome.

    The fit is `calib.pipeline.fit_sessions`, as ``calib fit`` calls it. ``progress(nfev)`` is
    called after every model evaluation (in this process only).
    """
    import os

    start, cpu, started_at = time.perf_counter(), time.process_time(), time.time()
    s = task.settings

    def failed(message: str, detail: str = "") -> SessionOutcome:
        return SessionOutcome(
            task=task,
            status="error",
            message=message,
            wall_s=time.perf_counter() - start,
            cpu_s=time.process_time() - cpu,
            detail=detail,
            worker=os.getpid(),
            started_at=started_at,
        )

    try:
        if task.root is not None:
            for folder in (*task.folders, *task.held_out):
                check_files_below(folder, task.root)
        result = fit_sessions(
            list(task.folders),
            model=s.model,
            choices=s.choices,
            options=s.options,
            progress=progress,
            command=task.command,
            validate_paths=list(task.held_out),
            cleaning=s.cleaning,
        )
        # the report links back to OUT/index.html from OUT/<name>/report.html
        outputs = FitOutputs.of(result, index_href=posixpath.relpath(INDEX_HTML, task.relative))
        recordings = tuple((f, recording_mcap(f)) for f in (*task.folders, *task.held_out))
    except bad_input_errors() as error:
        return failed(str(error))
    except Exception as error:  # a bug must not stop the batch; its traceback is kept
        return failed(
            f"internal error ({type(error).__name__}): {error}", detail=traceback.format_exc()
        )
    parameters = tuple(
        ParameterRow(name=n, unit=p.unit, value=p.value, stderr=p.stderr, vary=p.vary)
        for n, p in result.parameters.items()
    )
    return SessionOutcome(
        task=task,
        status=result.status,
        message=result.message,
        model=result.model,
        redchi=result.redchi,
        nfev=result.nfev,
        wall_s=time.perf_counter() - start,
        cpu_s=time.process_time() - cpu,
        outputs=outputs,
        parameters=parameters,
        inputs=tuple((i.path, i.sha256) for i in result.inputs),
        recordings=recordings,
        worker=os.getpid(),
        started_at=started_at,
    )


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


def recording_mcap(folder: Path) -> bytes:
    """The session's aligned recording and protocol inputs as MCAP bytes (`calib ingest`)."""
    with tempfile.TemporaryDirectory(prefix="smacal-batch-") as scratch:
        return ingest_to_mcap(folder, Path(scratch) / "recording.mcap").read_bytes()
