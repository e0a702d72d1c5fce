"""A job's input folder: its sessions and a campaign file of one group, for the batch engine.

Every job is one campaign group (``job-N``) of ``calib batch``: the sessions fitted jointly,
those held out, and the options of ``calib fit`` under the campaign file's keys. So a job is
fitted, keyed, recorded and reported by the batch engine itself, and its options are checked by
the campaign file's own checks; a request is checked that way before it is queued.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from calib.campaign_file import CAMPAIGN_NAME, load_campaign
from calib.cleaning_stage import CleaningChoice
from calib.errors import CalibError, UploadError
from calib.fit import FitOptions
from calib.pipeline import ParameterChoices
from calib.service.database import ServiceDB, UploadRecord
from calib.service.layout import ServiceLayout

PARAMS_NAME = "params.yaml"  # a job's inline parameter file, beside its campaign file
CHECK_NAME = "job-0"  # the group name a request is checked under, before it has an id
UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def folder_names(records: Sequence[UploadRecord]) -> list[str]:
    """A folder name per session, from its ``session:`` field, unique within the job."""
    names: list[str] = []
    for record in records:
        base = UNSAFE.sub("-", record.name).strip("-.") or "session"
        name = base
        if name in names or name.startswith("job-"):
            name = f"{base}-{record.session_id[:8]}"
        names.append(name)
    return names


def _records(db: ServiceDB, spec: Mapping[str, Any]) -> tuple[list[UploadRecord], int]:
    """The uploads the spec names, fitted then held out, and how many are fitted."""
    records = []
    for key in ("sessions", "validate"):
        for i, ident in enumerate(spec.get(key, [])):
            record = db.upload(ident)
            if record is None:
                raise UploadError(
                    f"{key}[{i}]: unknown session '{ident}'; expected the session_id of an "
                    "uploaded session (GET /api/v1/sessions)",
                    key=f"{key}[{i}]",
                )
            records.append(record)
    return records, len(spec.get("sessions", []))


def job_sessions(db: ServiceDB, spec: Mapping[str, Any]) -> dict[str, str]:
    """Folder name -> session id of a job's sessions (fitted, then held out)."""
    records, _ = _records(db, spec)
    return {name: r.session_id for name, r in zip(folder_names(records), records, strict=True)}


def _link_tree(source: Path, target: Path) -> None:
    """``target`` holding hard links to the files of ``source`` (copies across devices)."""
    for path in sorted(source.rglob("*")):
        destination = target / path.relative_to(source)
        if path.is_dir():
            destination.mkdir(parents=True, exist_ok=True)
            continue
        destination.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.link(path, destination)
        except OSError:
            shutil.copy2(path, destination)


def _write_input(
    layout: ServiceLayout, db: ServiceDB, spec: Mapping[str, Any], name: str, folder: Path
) -> list[str]:
    records, fitted = _records(db, spec)
    names = folder_names(records)
    for record, folder_name in zip(records, names, strict=True):
        _link_tree(layout.session_folder(record.session_id), folder / folder_name)
    group: dict[str, Any] = {"sessions": names[:fitted]}
    if names[fitted:]:
        group["validate"] = names[fitted:]
    for key, value in spec.items():
        if key in ("sessions", "validate") or value is None:
            continue
        if key == "params":
            (folder / PARAMS_NAME).write_text(yaml.safe_dump(dict(value)), encoding="utf-8")
            value = PARAMS_NAME
        group[key] = value
    (folder / CAMPAIGN_NAME).write_text(
        yaml.safe_dump({"groups": {name: group}}, sort_keys=False), encoding="utf-8"
    )
    return names


def _load(folder: Path, names: Sequence[str]) -> None:
    load_campaign(
        folder,
        list(names),
        model=None,
        choices=ParameterChoices(),
        options=FitOptions(),
        cleaning=CleaningChoice(),
    )


def check_job(layout: ServiceLayout, db: ServiceDB, spec: Mapping[str, Any]) -> None:
    """Build the job's input in a scratch folder and load its campaign file: the options
    checked as ``calib batch`` checks a group (an UploadError naming the option)."""
    scratch_parent = layout.scratch
    scratch_parent.mkdir(exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix="job-", dir=scratch_parent))
    try:
        names = _write_input(layout, db, spec, CHECK_NAME, scratch)
        try:
            _load(scratch, names)
        except CalibError as error:
            message = str(error).replace(f"{scratch / CAMPAIGN_NAME}: ", "")
            message = message.replace(f"groups.{CHECK_NAME}.", "").replace(f"{scratch}/", "")
            key, _, _ = message.partition(": ")
            raise UploadError(message, key=key if " " not in key else None) from None
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def job_input(layout: ServiceLayout, db: ServiceDB, spec: Mapping[str, Any], name: str) -> Path:
    """DIR/jobs/<name>: the sessions and campaign file of a job, built once (in a scratch
    folder renamed into place, so a job process killed half-way leaves no half-built input)."""
    folder = layout.job_input(name)
    if folder.is_dir():
        return folder
    scratch = Path(tempfile.mkdtemp(prefix=f".{name}.", dir=layout.jobs))
    try:
        _write_input(layout, db, spec, name, scratch)
        os.rename(scratch, folder)
    except OSError as error:
        if not folder.is_dir():  # else built meanwhile by an earlier attempt
            raise CalibError(f"{folder}: cannot build the job's input ({error})") from None
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return folder
