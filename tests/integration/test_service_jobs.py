"""A job's input folder and the checks of a request, on the example sessions."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from smacal_testing import EXAMPLES

from calib.campaign_file import CAMPAIGN_NAME
from calib.errors import UploadError
from calib.service.database import ServiceDB, UploadRecord
from calib.service.jobs import check_job, folder_names, job_input, job_sessions
from calib.service.layout import ServiceLayout
from calib.service.sessions import accept_session, rejection
from calib.service.uploads import UploadedFile


@pytest.fixture
def service(tmp_path: Path) -> tuple[ServiceLayout, ServiceDB]:
    layout = ServiceLayout.create(tmp_path / "root")
    return layout, ServiceDB(layout.catalog)


def _files(name: str) -> list[UploadedFile]:
    folder = EXAMPLES / name
    return [UploadedFile(p.relative_to(folder).as_posix(), p.read_bytes())
            for p in sorted(folder.rglob("*")) if p.is_file()]  # fmt: skip


def _record(name: str, ident: str) -> UploadRecord:
    return UploadRecord(session_id=ident, name=name, device="d", specimen="", description="",
                        files=1, bytes=1, listing={}, uploaded="", uploader="")  # fmt: skip


def test_folder_names_are_safe_and_unique_within_a_job():
    records = [_record("wire A/1", "1" * 64), _record("wire A/1", "2" * 64),
               _record("job-3", "3" * 64), _record("..", "4" * 64)]  # fmt: skip
    assert folder_names(records) == ["wire-A-1", "wire-A-1-22222222", "job-3-33333333", "session"]


def test_a_job_input_is_the_sessions_and_a_campaign_group(service):
    layout, db = service
    fitted = accept_session(layout, db, _files("wire-blocked"), uploader="ann").record
    held = accept_session(layout, db, _files("wire-bias-spring"), uploader="ann").record
    spec = {"sessions": [fitted.session_id], "validate": [held.session_id],
            "free": ["As", "Af"], "params": {"h": 90.0}}  # fmt: skip
    check_job(layout, db, spec)
    folder = job_input(layout, db, spec, "job-5")
    campaign = yaml.safe_load((folder / CAMPAIGN_NAME).read_text())
    assert campaign == {"groups": {"job-5": {"sessions": ["wire-blocked"],
                                             "validate": ["wire-bias-spring"],
                                             "free": ["As", "Af"], "params": "params.yaml"}}}  # fmt: skip
    assert yaml.safe_load((folder / "params.yaml").read_text()) == {"h": 90.0}
    for name in ("wire-blocked", "wire-bias-spring"):
        for path in (EXAMPLES / name).rglob("*"):
            if path.is_file():
                copy = folder / name / path.relative_to(EXAMPLES / name)
                assert copy.read_bytes() == path.read_bytes()
    assert job_sessions(db, spec) == {"wire-blocked": fitted.session_id,
                                      "wire-bias-spring": held.session_id}  # fmt: skip
    assert job_input(layout, db, spec, "job-5") == folder  # built once
    assert not [p for p in layout.jobs.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize(
    ("options", "key", "words"),
    [({"free": ["Zz"]}, "free", "Zz"), ({"model": "no_such"}, "model", "no_such"),
     ({"emcee_steps": 10}, "emcee_steps", "applies only to method emcee"),
     ({"set": {"As": "x"}}, "set.As", "")],
)  # fmt: skip
def test_a_request_is_checked_as_a_campaign_group_is(service, options, key, words):
    layout, db = service
    record = accept_session(layout, db, _files("wire-blocked"), uploader="ann").record
    with pytest.raises(UploadError) as caught:
        check_job(layout, db, {"sessions": [record.session_id], **options})
    assert caught.value.key == key and words in str(caught.value)
    assert "/tmp" not in str(caught.value) and "job-0" not in str(caught.value)
    assert not list((layout.root / "tmp").iterdir())


def test_a_loader_message_loses_the_scratch_folder_and_names_file_and_key(tmp_path: Path):
    error = ValueError(f"{tmp_path}/session.yaml: sensors.logger.file: file not found")
    found = rejection(error, tmp_path, ["session.yaml", "loadcell.tsv"])
    assert (str(found), found.file, found.key) == (
        "session.yaml: sensors.logger.file: file not found",
        "session.yaml",
        "sensors.logger.file",
    )
    line = rejection(ValueError(f"{tmp_path}/loadcell.tsv: line 12: expected a number"), tmp_path,
                     ["session.yaml", "loadcell.tsv"])  # fmt: skip
    assert (line.file, line.key) == ("loadcell.tsv", None)
