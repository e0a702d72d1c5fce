"""The batch catalog: runs, fits and fitted parameters in one SQLite file (DESIGN.md, batch).

Only the coordinating process writes it. A fit row is keyed by the hash of its inputs and
settings, so a later run can skip a session whose inputs and settings are unchanged.

Tables: ``runs`` (one per ``calib batch``), ``fits`` (one per session processed, with its
status: converged, failed, not_identified or error), ``parameters`` (value, standard error and unit of each
parameter of a fit), ``inputs`` (path and sha256 of each raw file a fit read) and ``members``
(the sessions of a fit, fitted or held out, each by its path below ROOT and its ``session:``).

A fit is named by its session's path below ROOT (``fits.session``), or by its campaign group's
name (``kind`` group); ``label`` holds the ``session:`` fields of its sessions.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from calib.errors import CalibError

SCHEMA_VERSION = 3  # 2: status not_identified; 3: label, kind, recording, members
STATUSES = ("converged", "failed", "not_identified", "error")
FITS_TABLE = """
CREATE TABLE IF NOT EXISTS {name} (
    fit_id INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    session TEXT NOT NULL,
    folder TEXT NOT NULL,
    key TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ({statuses})),
    message TEXT NOT NULL,
    model TEXT,
    redchi REAL,
    nfev INTEGER,
    wall_s REAL NOT NULL,
    fit_json TEXT,
    report TEXT,
    finished TEXT NOT NULL
);
"""


def _fits_table(name: str) -> str:
    return FITS_TABLE.format(name=name, statuses=", ".join(f"'{s}'" for s in STATUSES))


SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id INTEGER PRIMARY KEY AUTOINCREMENT,
    started TEXT NOT NULL,
    finished TEXT,
    root TEXT NOT NULL,
    command TEXT NOT NULL,
    smacal_version TEXT NOT NULL,
    executor TEXT NOT NULL,
    sessions INTEGER,
    skipped INTEGER,
    failed INTEGER
);
{fits}
CREATE INDEX IF NOT EXISTS fits_by_key ON fits (key);
CREATE TABLE IF NOT EXISTS parameters (
    fit_id INTEGER NOT NULL REFERENCES fits(fit_id),
    name TEXT NOT NULL,
    unit TEXT NOT NULL,
    value REAL NOT NULL,
    stderr REAL,
    vary INTEGER NOT NULL,
    PRIMARY KEY (fit_id, name)
);
CREATE TABLE IF NOT EXISTS inputs (
    fit_id INTEGER NOT NULL REFERENCES fits(fit_id),
    path TEXT NOT NULL,
    sha256 TEXT NOT NULL
);
""".replace("{fits}", _fits_table("fits"))
# version 3, on top of version 2's tables (so a version 1 file is migrated in two steps)
SCHEMA_3 = """
ALTER TABLE fits ADD COLUMN label TEXT NOT NULL DEFAULT '';
ALTER TABLE fits ADD COLUMN kind TEXT NOT NULL DEFAULT 'session';
ALTER TABLE fits ADD COLUMN recording TEXT;
CREATE TABLE IF NOT EXISTS members (
    fit_id INTEGER NOT NULL REFERENCES fits(fit_id),
    session TEXT NOT NULL,
    label TEXT NOT NULL,
    role TEXT NOT NULL CHECK (role IN ('fitted', 'held_out'))
);
"""
# deterministic outcomes: an unchanged session is skipped (an error is tried again)
FINAL_STATUSES = ("converged", "failed", "not_identified")


@dataclass(frozen=True, kw_only=True)
class ParameterRow:
    """One fitted (or fixed) parameter of a fit, in its unit."""

    name: str
    unit: str
    value: float
    stderr: float | None
    vary: bool


@dataclass(frozen=True, kw_only=True)
class MemberRow:
    """One session of a fit: its path below ROOT, its ``session:`` field, fitted or held out."""

    session: str
    label: str
    role: str = "fitted"


@dataclass(frozen=True, kw_only=True)
class FitRow:
    """What the catalog keeps of one fit: a session's, or a campaign group's (``kind``)."""

    session: str
    folder: str
    key: str
    status: str
    message: str
    model: str | None
    redchi: float | None
    nfev: int | None
    wall_s: float
    fit_json: str | None
    report: str | None
    parameters: tuple[ParameterRow, ...] = ()
    inputs: tuple[tuple[str, str], ...] = ()
    label: str = ""  # the session: field(s), comma-separated
    kind: str = "session"  # or group
    recording: str | None = None  # the session's processed recording (.mcap)
    members: tuple[MemberRow, ...] = ()


# the columns of the fits table that FitRow reads back, in FitRow's field names
_FIT_ROW_COLUMNS = (
    "session",
    "folder",
    "key",
    "status",
    "message",
    "model",
    "redchi",
    "nfev",
    "wall_s",
    "fit_json",
    "report",
    "label",
    "kind",
    "recording",
)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


class Catalog:
    """An open catalog file; use as a context manager (commits per call, closes on exit)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path)
            version = self.db.execute("PRAGMA user_version").fetchone()[0]
            tables = self.db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
        except (sqlite3.DatabaseError, OSError) as error:
            raise CalibError(f"{self.path}: not a usable SQLite catalog ({error})") from None
        if tables and version == 1:
            self._migrate_from_1()
            version = 2
        if tables and version not in (2, SCHEMA_VERSION):
            self.db.close()
            raise CalibError(
                f"{self.path}: catalog schema version {version}, expected {SCHEMA_VERSION} "
                "(give another --catalog file)"
            )
        with self.db:
            self.db.executescript(SCHEMA)
        if not tables or version == 2:
            self.db.executescript(
                f"BEGIN;{SCHEMA_3}PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;"
            )

    def _migrate_from_1(self) -> None:
        """Version 1 refused the status not_identified: rebuild ``fits`` with the new check
        (SQLite cannot alter a CHECK), rows and ids kept, in one transaction."""
        with self.db:
            self.db.executescript(
                "BEGIN;"
                + _fits_table("fits_v2")
                + "INSERT INTO fits_v2 SELECT * FROM fits; DROP TABLE fits;"
                "ALTER TABLE fits_v2 RENAME TO fits;"
                "CREATE INDEX IF NOT EXISTS fits_by_key ON fits (key);"
                "PRAGMA user_version = 2; COMMIT;"
            )

    def __enter__(self) -> Catalog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.db.close()

    def start_run(self, root: str, *, command: str, version: str, executor: str) -> int:
        """A new run row; returns its id."""
        with self.db:
            cursor = self.db.execute(
                "INSERT INTO runs (started, root, command, smacal_version, executor) "
                "VALUES (?, ?, ?, ?, ?)",
                (_now(), root, command, version, executor),
            )
        return int(cursor.lastrowid)

    def finish_run(self, run_id: int, *, sessions: int, skipped: int, failed: int) -> None:
        with self.db:
            self.db.execute(
                "UPDATE runs SET finished = ?, sessions = ?, skipped = ?, failed = ? "
                "WHERE run_id = ?",
                (_now(), sessions, skipped, failed, run_id),
            )

    def add_fit(self, run_id: int, row: FitRow) -> int:
        """Record one session's outcome with its parameters and inputs; returns the fit id."""
        with self.db:
            cursor = self.db.execute(
                "INSERT INTO fits (run_id, session, folder, key, status, message, model, redchi, "
                "nfev, wall_s, fit_json, report, finished, label, kind, recording) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    run_id,
                    row.session,
                    row.folder,
                    row.key,
                    row.status,
                    row.message,
                    row.model,
                    row.redchi,
                    row.nfev,
                    row.wall_s,
                    row.fit_json,
                    row.report,
                    _now(),
                    row.label,
                    row.kind,
                    row.recording,
                ),
            )
            fit_id = int(cursor.lastrowid)
            self.db.executemany(
                "INSERT INTO parameters (fit_id, name, unit, value, stderr, vary) "
                "VALUES (?, ?, ?, ?, ?, ?)",
                [(fit_id, p.name, p.unit, p.value, p.stderr, int(p.vary)) for p in row.parameters],
            )
            self.db.executemany(
                "INSERT INTO inputs (fit_id, path, sha256) VALUES (?, ?, ?)",
                [(fit_id, path, sha) for path, sha in row.inputs],
            )
            self.db.executemany(
                "INSERT INTO members (fit_id, session, label, role) VALUES (?, ?, ?, ?)",
                [(fit_id, m.session, m.label, m.role) for m in row.members],
            )
        return fit_id

    def finished_fit(self, key: str) -> FitRow | None:
        """The latest converged, failed or not-identified fit recorded under ``key``, or None."""
        found = self.db.execute(
            f"SELECT fit_id, {', '.join(_FIT_ROW_COLUMNS)} FROM fits "
            "WHERE key = ? AND status IN (?, ?, ?) ORDER BY fit_id DESC LIMIT 1",
            (key, *FINAL_STATUSES),
        ).fetchone()
        if found is None:
            return None
        fit_id, *fields = found
        return FitRow(
            **dict(zip(_FIT_ROW_COLUMNS, fields, strict=True)),
            parameters=self._parameters(fit_id),
            members=self._members(fit_id),
        )

    def _members(self, fit_id: int) -> tuple[MemberRow, ...]:
        rows = self.db.execute(
            "SELECT session, label, role FROM members WHERE fit_id = ? ORDER BY rowid", (fit_id,)
        ).fetchall()
        return tuple(MemberRow(session=s, label=lb, role=r) for s, lb, r in rows)

    def _parameters(self, fit_id: int) -> tuple[ParameterRow, ...]:
        rows = self.db.execute(
            "SELECT name, unit, value, stderr, vary FROM parameters WHERE fit_id = ? "
            "ORDER BY rowid",
            (fit_id,),
        ).fetchall()
        return tuple(
            ParameterRow(name=n, unit=u, value=v, stderr=s, vary=bool(vary))
            for n, u, v, s, vary in rows
        )

    def runs(self) -> list[tuple]:
        """All runs: (run_id, started, finished, sessions, skipped, failed), oldest first."""
        return self.db.execute(
            "SELECT run_id, started, finished, sessions, skipped, failed FROM runs ORDER BY run_id"
        ).fetchall()

    def fits_of_run(self, run_id: int) -> list[tuple[str, str]]:
        """(session, status) of the fits a run computed."""
        return self.db.execute(
            "SELECT session, status FROM fits WHERE run_id = ? ORDER BY fit_id", (run_id,)
        ).fetchall()
