"""The service's queue and users in SQLite: claim order, the attempt as a lease, restart."""

from __future__ import annotations

import hashlib
import sqlite3
from pathlib import Path

import pytest

from calib.catalog import SCHEMA_VERSION
from calib.errors import CalibError
from calib.service.auth import authenticate, new_user, token_hash
from calib.service.database import ServiceDB, UploadRecord


@pytest.fixture
def db(tmp_path: Path) -> ServiceDB:
    return ServiceDB(tmp_path / "catalog.sqlite")


def _record(ident: str = "a" * 64, **fields) -> UploadRecord:
    values = dict(session_id=ident, name="s1", device="sma_wire", specimen="w1",
                  description="first wire", files=2, bytes=10,
                  listing={"session.yaml": "b" * 64}, uploaded="2026-12-17T10:00:00+00:00",
                  uploader="ann")  # fmt: skip
    return UploadRecord(**(values | fields))


def test_the_service_tables_live_in_a_batch_catalog(db: ServiceDB):
    with sqlite3.connect(db.path) as raw:
        tables = {r[0] for r in raw.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        version = raw.execute("PRAGMA user_version").fetchone()[0]
    assert {"runs", "fits", "parameters", "users", "uploads", "jobs"} <= tables
    assert version == SCHEMA_VERSION
    ServiceDB(db.path)  # opening again changes nothing


def test_jobs_are_claimed_oldest_first_each_once(db: ServiceDB):
    ids = [db.submit({"sessions": [str(i)]}, [str(i)], "ann").job_id for i in range(3)]
    claimed = [db.claim_next() for _ in range(3)]
    assert [j.job_id for j in claimed] == ids
    assert all(j.state == "running" and j.attempt == 1 for j in claimed)
    assert db.claim_next() is None


def test_only_the_current_attempt_records_the_end(db: ServiceDB):
    job = db.submit({"sessions": ["x"]}, ["x"], "ann")
    first = db.claim_next()
    assert db.requeue_in_flight() == [job.job_id]  # the server restarted
    second = db.claim_next()
    assert (first.attempt, second.attempt) == (1, 2)
    assert not db.report_progress(job.job_id, first.attempt, nfev=5, progress="old")
    assert not db.finish(job.job_id, first.attempt, state="done", message="old")
    assert db.finish(job.job_id, second.attempt, state="done", message="new", fit_id=7,
                     fit_status="converged")  # fmt: skip
    assert not db.finish(job.job_id, second.attempt, state="done", message="twice")
    final = db.job(job.job_id)
    assert (final.state, final.message, final.completions, final.fit_id) == ("done", "new", 1, 7)


def test_cancel_takes_a_job_from_the_queue_and_from_its_attempt(db: ServiceDB):
    queued = db.submit({"sessions": ["x"]}, ["x"], "ann")
    running = db.submit({"sessions": ["y"]}, ["y"], "ann")
    assert db.cancel(queued.job_id) == "queued"
    claimed = db.claim_next()
    assert claimed.job_id == running.job_id  # the cancelled one is not claimed
    assert db.cancel(running.job_id) == "running"
    assert not db.finish(running.job_id, claimed.attempt, state="done", message="late")
    assert db.job(running.job_id).state == "cancelled"
    assert db.cancel(999) is None
    assert db.count_jobs()["cancelled"] == 2


def test_a_clean_stop_gives_the_attempt_back(db: ServiceDB):
    job = db.submit({"sessions": ["x"]}, ["x"], "ann")
    claimed = db.claim_next()
    assert db.requeue(job.job_id, claimed.attempt)
    assert db.job(job.job_id).state == "queued"
    assert db.claim_next().attempt == 2


def test_the_same_session_twice_is_kept_with_its_first_upload(db: ServiceDB):
    kept, created = db.add_upload(_record())
    again, created_again = db.add_upload(_record(uploader="bob"))
    assert (created, created_again) == (True, False)
    assert again.uploader == "ann" and again.listing == kept.listing


def test_sessions_are_searched_by_device_specimen_text_and_date(db: ServiceDB):
    db.add_upload(_record())
    db.add_upload(_record("c" * 64, name="s2", device="snake_wire", specimen="rod",
                          description="Rod on the bench", uploaded="2026-12-18T09:00:00+00:00"))  # fmt: skip
    assert [u.name for u in db.uploads()] == ["s2", "s1"]  # newest first
    assert [u.name for u in db.uploads(device="sma_wire")] == ["s1"]
    assert [u.name for u in db.uploads(specimen="rod")] == ["s2"]
    assert [u.name for u in db.uploads(text="BENCH")] == ["s2"]
    assert [u.name for u in db.uploads(since="2026-12-18")] == ["s2"]
    assert [u.name for u in db.uploads(until="2026-12-17")] == ["s1"]
    assert db.jobs(session_id="c" * 64) == []


def test_a_token_finds_its_user_and_is_stored_only_hashed(db: ServiceDB):
    token = new_user(db, "ann", "upload")
    assert len(token) >= 40
    assert authenticate(db, f"Bearer {token}").name == "ann"
    assert authenticate(db, f"bearer {token}").may_upload
    assert authenticate(db, token).name == "ann"  # the cookie holds the bare token
    for header in (None, "", "Bearer", f"Basic {token}", f"Bearer {token}x", "Bearer " + "x" * 300):
        assert authenticate(db, header) is None, header
    assert token.encode() not in db.path.read_bytes()
    assert token_hash(token) == hashlib.sha256(token.encode()).hexdigest()
    with pytest.raises(CalibError, match="exists already"):
        new_user(db, "ann", "read")
    with pytest.raises(CalibError, match="user name"):
        new_user(db, "../ann", "read")
    with pytest.raises(CalibError, match="--role"):
        new_user(db, "zed", "admin")
