"""The service's tables in the batch catalog (ROOT/catalog.sqlite): users, uploaded sessions and
the job queue.

The batch engine keeps writing its own tables (runs, fits, parameters, inputs, members) in the
same file, so a job's fit is one catalog row like any ``calib batch`` fit. The queue is durable:
a job is ``queued`` until a worker claims it (``running``, its ``attempt`` incremented), then
``done``, ``failed`` or ``cancelled``. A job still ``running`` when the server starts was in
flight at the last stop and is queued again; its old worker, if it still runs, holds an older
attempt and can no longer finish it (every update of a running job names its attempt).

Each call opens its own connection (SQLite in WAL mode, a busy timeout), so the HTTP threads,
the dispatcher and the job processes share the file safely.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from calib.catalog import Catalog
from calib.errors import CalibError

ROLES = ("read", "upload")
JOB_STATES = ("queued", "running", "done", "failed", "cancelled")
FINISHED_STATES = ("done", "failed", "cancelled")
BUSY_TIMEOUT_S = 30.0  # writers queue behind one another; a fit's catalog write takes < 1 s
ROW_ID_RANGE = range(-(2**63), 2**63)  # SQLite's INTEGER; an id outside it names no row

SCHEMA = """
CREATE TABLE IF NOT EXISTS users (
    name TEXT PRIMARY KEY,
    role TEXT NOT NULL CHECK (role IN ('read', 'upload')),
    token_sha256 TEXT NOT NULL UNIQUE,
    created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS uploads (
    session_id TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    device TEXT NOT NULL,
    specimen TEXT NOT NULL,
    description TEXT NOT NULL,
    files INTEGER NOT NULL,
    bytes INTEGER NOT NULL,
    listing TEXT NOT NULL,
    uploaded TEXT NOT NULL,
    uploader TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS jobs (
    job_id INTEGER PRIMARY KEY AUTOINCREMENT,
    spec TEXT NOT NULL,
    sessions TEXT NOT NULL,
    state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    attempt INTEGER NOT NULL DEFAULT 0,
    nfev INTEGER NOT NULL DEFAULT 0,
    progress TEXT NOT NULL DEFAULT '',
    message TEXT NOT NULL DEFAULT '',
    fit_id INTEGER,
    fit_status TEXT,
    completions INTEGER NOT NULL DEFAULT 0,
    submitter TEXT NOT NULL,
    submitted TEXT NOT NULL,
    started TEXT,
    finished TEXT
);
CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs (state, job_id);
"""


def now() -> str:
    """The time stamps of the service: UTC, ISO 8601, to the second."""
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclass(frozen=True, kw_only=True)
class User:
    name: str
    role: str

    @property
    def may_upload(self) -> bool:
        return self.role == "upload"


@dataclass(frozen=True, kw_only=True)
class UploadRecord:
    """A stored session: its id (sha256 of its file listing), what its manifest says, its files
    (name -> sha256 of the content) and who uploaded it when."""

    session_id: str
    name: str
    device: str
    specimen: str
    description: str
    files: int
    bytes: int
    listing: dict[str, str]
    uploaded: str
    uploader: str

    def public(self) -> dict[str, Any]:
        return {
            "session_id": self.session_id,
            "name": self.name,
            "device": self.device,
            "specimen": self.specimen,
            "description": self.description,
            "files": self.files,
            "bytes": self.bytes,
            "uploaded": self.uploaded,
            "uploader": self.uploader,
            "listing": self.listing,
        }


@dataclass(frozen=True, kw_only=True)
class JobRecord:
    job_id: int
    spec: dict[str, Any]
    sessions: tuple[str, ...]
    state: str
    attempt: int
    nfev: int
    progress: str
    message: str
    fit_id: int | None
    fit_status: str | None
    completions: int
    submitter: str
    submitted: str
    started: str | None
    finished: str | None

    @property
    def name(self) -> str:
        """The job's fit name (its campaign group and output folder)."""
        return f"job-{self.job_id}"

    def public(self) -> dict[str, Any]:
        return {
            "job_id": self.job_id,
            "name": self.name,
            "state": self.state,
            "sessions": list(self.sessions),
            "options": {k: v for k, v in self.spec.items() if k not in ("sessions", "validate")},
            "validate": self.spec.get("validate", []),
            "attempt": self.attempt,
            "nfev": self.nfev,
            "progress": self.progress,
            "message": self.message,
            "fit_id": self.fit_id,
            "fit_status": self.fit_status,
            "submitter": self.submitter,
            "submitted": self.submitted,
            "started": self.started,
            "finished": self.finished,
        }


_JOB_COLUMNS = (
    "job_id, spec, sessions, state, attempt, nfev, progress, message, fit_id, fit_status, "
    "completions, submitter, submitted, started, finished"
)
_UPLOAD_COLUMNS = (
    "session_id, name, device, specimen, description, files, bytes, listing, uploaded, uploader"
)


def _job(row: Sequence[Any]) -> JobRecord:
    (job_id, spec, sessions, state, attempt, nfev, progress, message, fit_id, fit_status,
     completions, submitter, submitted, started, finished) = row  # fmt: skip
    return JobRecord(
        job_id=job_id,
        spec=json.loads(spec),
        sessions=tuple(json.loads(sessions)),
        state=state,
        attempt=attempt,
        nfev=nfev,
        progress=progress,
        message=message,
        fit_id=fit_id,
        fit_status=fit_status,
        completions=completions,
        submitter=submitter,
        submitted=submitted,
        started=started,
        finished=finished,
    )


def _upload(row: Sequence[Any]) -> UploadRecord:
    (session_id, name, device, specimen, description, files, size, listing, uploaded,
     uploader) = row  # fmt: skip
    return UploadRecord(
        session_id=session_id,
        name=name,
        device=device,
        specimen=specimen,
        description=description,
        files=files,
        bytes=size,
        listing=json.loads(listing),
        uploaded=uploaded,
        uploader=uploader,
    )


def _where(*conditions: tuple[Any, ...]) -> tuple[str, list[Any]]:
    """A WHERE clause of the conditions whose values are given: each is (SQL with one ``?``
    per value, values...), dropped when its first value is None or empty; (SQL,) always kept."""
    kept, values = [], []
    for sql, *given in conditions:
        if given and not given[0]:
            continue
        kept.append(sql)
        values += given
    return (f"WHERE {' AND '.join(kept)}" if kept else ""), values


class ServiceDB:
    """The service's view of ROOT/catalog.sqlite; creates the tables (and the batch catalog's)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        with Catalog(self.path):  # the batch tables, migrated if need be
            pass
        with self.connect() as db:
            db.execute("PRAGMA journal_mode = WAL")
            db.executescript(SCHEMA)

    @contextmanager
    def connect(self) -> Iterator[sqlite3.Connection]:
        """A connection for one unit of work, committed on success, closed always."""
        try:
            db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S)
        except sqlite3.Error as error:
            raise CalibError(f"{self.path}: cannot open the catalog ({error})") from None
        try:
            with db:
                yield db
        finally:
            db.close()

    # users -----------------------------------------------------------------------------

    def add_user(self, name: str, role: str, token_sha256: str) -> None:
        if role not in ROLES:
            raise CalibError(f"--role {role}: expected one of {', '.join(ROLES)}")
        with self.connect() as db:
            if db.execute("SELECT 1 FROM users WHERE name = ?", (name,)).fetchone():
                raise CalibError(f"{self.path}: user '{name}' exists already")
            db.execute(
                "INSERT INTO users (name, role, token_sha256, created) VALUES (?, ?, ?, ?)",
                (name, role, token_sha256, now()),
            )

    def user_by_token_hash(self, token_sha256: str) -> User | None:
        with self.connect() as db:
            row = db.execute(
                "SELECT name, role FROM users WHERE token_sha256 = ?", (token_sha256,)
            ).fetchone()
        return None if row is None else User(name=row[0], role=row[1])

    def users(self) -> list[User]:
        with self.connect() as db:
            rows = db.execute("SELECT name, role FROM users ORDER BY name").fetchall()
        return [User(name=n, role=r) for n, r in rows]

    # uploads ---------------------------------------------------------------------------

    def add_upload(self, record: UploadRecord) -> tuple[UploadRecord, bool]:
        """Record a stored session; returns the record kept and whether it is new (the same
        files uploaded again are the same session, kept with their first upload)."""
        with self.connect() as db:
            cursor = db.execute(
                f"INSERT OR IGNORE INTO uploads ({_UPLOAD_COLUMNS}) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    record.session_id,
                    record.name,
                    record.device,
                    record.specimen,
                    record.description,
                    record.files,
                    record.bytes,
                    json.dumps(record.listing, sort_keys=True),
                    record.uploaded,
                    record.uploader,
                ),
            )
            created = cursor.rowcount == 1
        kept = self.upload(record.session_id)
        assert kept is not None
        return kept, created

    def upload(self, session_id: str) -> UploadRecord | None:
        with self.connect() as db:
            row = db.execute(
                f"SELECT {_UPLOAD_COLUMNS} FROM uploads WHERE session_id = ?", (session_id,)
            ).fetchone()
        return None if row is None else _upload(row)

    def uploads(
        self,
        *,
        device: str | None = None,
        specimen: str | None = None,
        text: str | None = None,
        since: str | None = None,
        until: str | None = None,
        limit: int = 200,
    ) -> list[UploadRecord]:
        """Sessions, newest first, filtered by device, specimen, a text in the name or
        description, and the upload date (ISO dates, inclusive)."""
        lowered = text.lower() if text else None
        clause, values = _where(
            ("device = ?", device),
            ("specimen = ?", specimen),
            ("(instr(lower(name), ?) > 0 OR instr(lower(description), ?) > 0)", lowered, lowered),
            ("substr(uploaded, 1, 10) >= ?", since),
            ("substr(uploaded, 1, 10) <= ?", until),
        )
        with self.connect() as db:
            rows = db.execute(
                f"SELECT {_UPLOAD_COLUMNS} FROM uploads {clause} "
                "ORDER BY uploaded DESC, rowid DESC LIMIT ?",
                (*values, limit),
            ).fetchall()
        return [_upload(row) for row in rows]

    # jobs ------------------------------------------------------------------------------

    def submit(self, spec: Mapping[str, Any], sessions: Sequence[str], submitter: str) -> JobRecord:
        with self.connect() as db:
            cursor = db.execute(
                "INSERT INTO jobs (spec, sessions, state, submitter, submitted) "
                "VALUES (?, ?, 'queued', ?, ?)",
                (json.dumps(dict(spec), sort_keys=True), json.dumps(list(sessions)), submitter,
                 now()),
            )  # fmt: skip
            job_id = int(cursor.lastrowid)
        job = self.job(job_id)
        assert job is not None
        return job

    def job(self, job_id: int) -> JobRecord | None:
        if job_id not in ROW_ID_RANGE:
            return None
        with self.connect() as db:
            row = db.execute(
                f"SELECT {_JOB_COLUMNS} FROM jobs WHERE job_id = ?", (job_id,)
            ).fetchone()
        return None if row is None else _job(row)

    def jobs(
        self, *, state: str | None = None, session_id: str | None = None, limit: int = 200
    ) -> list[JobRecord]:
        """Jobs, newest first; of one state, or naming one session."""
        clause, values = _where(
            ("state = ?", state),
            ("instr(sessions, ?) > 0", f'"{session_id}"' if session_id else None),
        )
        with self.connect() as db:
            rows = db.execute(
                f"SELECT {_JOB_COLUMNS} FROM jobs {clause} ORDER BY job_id DESC LIMIT ?",
                (*values, limit),
            ).fetchall()
        return [_job(row) for row in rows]

    def requeue_in_flight(self) -> list[int]:
        """Jobs left ``running`` by a server that stopped: queued again (at start-up)."""
        with self.connect() as db:
            ids = [r[0] for r in db.execute("SELECT job_id FROM jobs WHERE state = 'running'")]
            db.execute(
                "UPDATE jobs SET state = 'queued', progress = 'queued again after a restart' "
                "WHERE state = 'running'"
            )
        return ids

    def requeue(self, job_id: int, attempt: int) -> bool:
        """A running attempt given back (the server stops cleanly): the job is queued again."""
        with self.connect() as db:
            cursor = db.execute(
                "UPDATE jobs SET state = 'queued', progress = 'queued again: the server stopped' "
                "WHERE job_id = ? AND attempt = ? AND state = 'running'",
                (job_id, attempt),
            )
        return cursor.rowcount == 1

    def claim_next(self) -> JobRecord | None:
        """The oldest queued job, now running under a new attempt; None when none is queued."""
        with self.connect() as db:
            db.execute("BEGIN IMMEDIATE")
            row = db.execute(
                "SELECT job_id FROM jobs WHERE state = 'queued' ORDER BY job_id LIMIT 1"
            ).fetchone()
            if row is None:
                return None
            db.execute(
                "UPDATE jobs SET state = 'running', attempt = attempt + 1, started = ?, "
                "nfev = 0, progress = 'starting', message = '' WHERE job_id = ?",
                (now(), row[0]),
            )
        return self.job(row[0])

    def report_progress(self, job_id: int, attempt: int, *, nfev: int, progress: str) -> bool:
        """Progress of a running job; False when this attempt no longer holds it."""
        with self.connect() as db:
            cursor = db.execute(
                "UPDATE jobs SET nfev = ?, progress = ? "
                "WHERE job_id = ? AND attempt = ? AND state = 'running'",
                (nfev, progress, job_id, attempt),
            )
        return cursor.rowcount == 1

    def finish(
        self,
        job_id: int,
        attempt: int,
        *,
        state: str,
        message: str,
        fit_id: int | None = None,
        fit_status: str | None = None,
        nfev: int | None = None,
    ) -> bool:
        """Record the end of a running job's attempt; False (nothing written) when the attempt
        no longer holds the job (it was cancelled, or queued again after a restart)."""
        if state not in FINISHED_STATES:
            raise ValueError(f"not a finished state: {state}")
        with self.connect() as db:
            cursor = db.execute(
                "UPDATE jobs SET state = ?, message = ?, fit_id = ?, fit_status = ?, "
                "finished = ?, completions = completions + 1, progress = ?, "
                "nfev = coalesce(?, nfev) "
                "WHERE job_id = ? AND attempt = ? AND state = 'running'",
                (state, message, fit_id, fit_status, now(), state, nfev, job_id, attempt),
            )
        return cursor.rowcount == 1

    def cancel(self, job_id: int) -> str | None:
        """Cancel a queued or running job; returns the state it had (None: no such job). A
        running job's process is stopped by the dispatcher, which sees the new state."""
        if job_id not in ROW_ID_RANGE:
            return None
        with self.connect() as db:
            db.execute("BEGIN IMMEDIATE")
            row = db.execute("SELECT state FROM jobs WHERE job_id = ?", (job_id,)).fetchone()
            if row is None:
                return None
            if row[0] in ("queued", "running"):
                db.execute(
                    "UPDATE jobs SET state = 'cancelled', finished = ?, progress = 'cancelled', "
                    "message = 'cancelled' WHERE job_id = ?",
                    (now(), job_id),
                )
        return row[0]

    def count_jobs(self) -> dict[str, int]:
        with self.connect() as db:
            rows = db.execute("SELECT state, count(*) FROM jobs GROUP BY state").fetchall()
        return {state: 0 for state in JOB_STATES} | dict(rows)

    # fits (the batch engine's rows) -----------------------------------------------------

    def latest_fit_id(self, key: str) -> int | None:
        """The newest fit recorded under a batch key (computed now or by an earlier run)."""
        with self.connect() as db:
            row = db.execute(
                "SELECT fit_id FROM fits WHERE key = ? ORDER BY fit_id DESC LIMIT 1", (key,)
            ).fetchone()
        return None if row is None else int(row[0])

    def job_of_fit(self, fit_id: int) -> int | None:
        """The newest job whose result is this fit (None: a fit of no job)."""
        with self.connect() as db:
            row = db.execute("SELECT max(job_id) FROM jobs WHERE fit_id = ?", (fit_id,)).fetchone()
        return row[0]

    def fit(self, fit_id: int) -> dict[str, Any] | None:
        """A fit row with its parameters and members, as JSON-able values."""
        if fit_id not in ROW_ID_RANGE:
            return None
        with self.connect() as db:
            db.row_factory = sqlite3.Row
            row = db.execute(
                "SELECT fit_id, run_id, session, status, message, model, redchi, nfev, wall_s, "
                "fit_json, report, finished, label, kind FROM fits WHERE fit_id = ?",
                (fit_id,),
            ).fetchone()
            if row is None:
                return None
            parameters = db.execute(
                "SELECT name, unit, value, stderr, vary FROM parameters WHERE fit_id = ? "
                "ORDER BY rowid",
                (fit_id,),
            ).fetchall()
        fit = dict(row)
        fit["parameters"] = [dict(p) | {"vary": bool(p["vary"])} for p in parameters]
        return fit

    def job_fits(
        self,
        *,
        device: str | None = None,
        status: str | None = None,
        since: str | None = None,
        until: str | None = None,
        limit: int = 500,
    ) -> list[dict[str, Any]]:
        """The fits of finished jobs, newest first, with the job, its first session's upload
        and the fit's status; filtered by device (the fit's model), status and finish date."""
        clause, values = _where(
            ("j.fit_id IS NOT NULL",),
            ("f.model = ?", device),
            ("f.status = ?", status),
            ("substr(f.finished, 1, 10) >= ?", since),
            ("substr(f.finished, 1, 10) <= ?", until),
        )
        with self.connect() as db:
            db.row_factory = sqlite3.Row
            rows = db.execute(
                "SELECT j.job_id, j.sessions, f.fit_id, f.status, f.model, f.redchi, f.nfev, "
                "f.finished, f.message, f.report, u.name AS session_name, u.specimen "
                "FROM jobs j JOIN fits f ON f.fit_id = j.fit_id "
                "LEFT JOIN uploads u ON u.session_id = json_extract(j.sessions, '$[0]') "
                f"{clause} ORDER BY j.job_id DESC LIMIT ?",
                (*values, limit),
            ).fetchall()
        return [dict(r) | {"sessions": json.loads(r["sessions"])} for r in rows]

    def trend_rows(self, parameter: str, *, device: str | None = None) -> list[dict[str, Any]]:
        """One parameter's fitted value across the finished jobs, oldest first: with the
        sessions' specimen and name (the first session's) and the fit's status."""
        clause, values = _where(
            ("p.name = ?", parameter), ("j.state = 'done'",), ("f.model = ?", device)
        )
        with self.connect() as db:
            db.row_factory = sqlite3.Row
            rows = db.execute(
                "SELECT j.job_id, j.sessions, f.fit_id, f.status, f.model, f.finished, "
                "p.value, p.stderr, p.unit, p.vary, u.name AS session_name, u.specimen, "
                "u.uploaded FROM jobs j JOIN fits f ON f.fit_id = j.fit_id "
                "JOIN parameters p ON p.fit_id = f.fit_id "
                "LEFT JOIN uploads u ON u.session_id = json_extract(j.sessions, '$[0]') "
                f"{clause} ORDER BY j.job_id",
                values,
            ).fetchall()
        return [dict(r) | {"sessions": json.loads(r["sessions"])} for r in rows]

    def parameter_names(self) -> list[str]:
        """Names of the parameters fitted (varied) in some job, sorted."""
        with self.connect() as db:
            rows = db.execute(
                "SELECT DISTINCT p.name FROM parameters p JOIN jobs j ON j.fit_id = p.fit_id "
                "WHERE p.vary = 1 ORDER BY p.name"
            ).fetchall()
        return [r[0] for r in rows]
