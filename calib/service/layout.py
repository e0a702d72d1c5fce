"""Where the service keeps things below its root folder (``calib serve --root DIR``).

DIR/catalog.sqlite   the batch catalog plus the service's users, uploads and jobs
DIR/blobs/           uploaded files, content-addressed (sha256), never overwritten
DIR/sessions/ID/     an uploaded session materialised from its blobs (read-only files)
DIR/jobs/job-N/      a job's input folder: its sessions and its campaign.yaml
DIR/results/job-N/   what the batch engine wrote for the job: fit.json, report.html, MCAP
DIR/logs/            serve.log (one line per request) and job-N.log (a job process's output)
DIR/tmp/             scratch folders of uploads and job checks, removed when done (and at start)
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from calib.errors import CalibError


@dataclass(frozen=True)
class ServiceLayout:
    root: Path

    @classmethod
    def create(cls, root: Path) -> ServiceLayout:
        """The layout of ``root``, its folders made; a one-line error when it cannot be."""
        layout = cls(Path(root).resolve())
        if layout.root.exists() and not layout.root.is_dir():
            raise CalibError(f"--root {root}: not a folder")
        try:
            for folder in (layout.blobs, layout.sessions, layout.jobs, layout.results,
                           layout.logs):  # fmt: skip
                folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise CalibError(
                f"--root {root}: cannot create the service's folders ({error})"
            ) from None
        return layout

    @property
    def catalog(self) -> Path:
        return self.root / "catalog.sqlite"

    @property
    def blobs(self) -> Path:
        return self.root / "blobs"

    @property
    def sessions(self) -> Path:
        return self.root / "sessions"

    @property
    def jobs(self) -> Path:
        return self.root / "jobs"

    @property
    def results(self) -> Path:
        return self.root / "results"

    @property
    def logs(self) -> Path:
        return self.root / "logs"

    def remove_scratch(self) -> int:
        """Remove what a stopped server left half-made: DIR/tmp/*, and the hidden temporary
        files and folders that blobs, sessions and job inputs are built in before their rename
        (their names start with '.'). Returns how many were removed."""
        leftovers = [*self.scratch.glob("*")] if self.scratch.is_dir() else []
        leftovers += [p for p in self.sessions.glob(".*")] + [p for p in self.jobs.glob(".*")]
        leftovers += [p for p in self.blobs.rglob(".*") if p.is_file()]
        for path in leftovers:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        return len(leftovers)

    @property
    def scratch(self) -> Path:
        return self.root / "tmp"

    def result_file(self, path: str | Path | None) -> Path | None:
        """``path`` resolved, when it is a file below DIR/results (a fit's report or fit.json,
        a job's index); None otherwise (outside, a folder, missing): nothing else is served."""
        if not path:
            return None
        resolved = (self.results / path).resolve()  # an absolute path replaces results
        return resolved if resolved.is_relative_to(self.results) and resolved.is_file() else None

    def session_folder(self, session_id: str) -> Path:
        return self.sessions / session_id

    def job_input(self, name: str) -> Path:
        return self.jobs / name

    def job_output(self, name: str) -> Path:
        return self.results / name

    def job_log(self, name: str) -> Path:
        return self.logs / f"{name}.log"
