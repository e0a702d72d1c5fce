"""``calib batch``: every session of a folder, the catalog, skipping unchanged ones, the executors."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from smacal_testing import EXAMPLES, file_hashes, run_calib

import calib.catalog
import calib.executors
from calib.batch import BatchSettings, run_batch
from calib.catalog import Catalog
from calib.cleaning_stage import CleaningChoice
from calib.cli import main
from calib.pipeline import ParameterChoices, fit_sessions
from ingest.mcap_export import read_recording_mcap
from ingest.session import load_session

FAST = CleaningChoice(enabled=True, sensitivity=False)  # the refits add nothing to these checks
SETTINGS = BatchSettings(cleaning=FAST)
GOOD = ("wire-bias-spring", "wire-blocked")


@pytest.fixture()
def root(tmp_path: Path) -> Path:
    """The two examples (one nested a level down) and a session with a typo'd manifest key."""
    root = tmp_path / "campaign"
    shutil.copytree(EXAMPLES / GOOD[0], root / GOOD[0])
    shutil.copytree(EXAMPLES / GOOD[1], root / "day2" / GOOD[1])
    broken = root / "broken"
    shutil.copytree(EXAMPLES / GOOD[1], broken)
    text = (broken / "session.yaml").read_text()
    (broken / "session.yaml").write_text(text.replace("device:", "devise:"))
    return root


def fitted_values(fit_json: Path) -> dict[str, float]:
    import json

    document = json.loads(fit_json.read_text())
    return {n: p["value"] for n, p in document["parameters"].items() if p["vary"]}


def test_batch_fits_each_session_like_calib_fit_and_records_the_broken_one(root, tmp_path):
    out = tmp_path / "out"
    before = {p: file_hashes(p) for p in root.rglob("*") if p.is_dir()}
    summary = run_batch(root, out, settings=SETTINGS)
    by_folder = {Path(e.row.folder).name: e.row for e in summary.entries}
    assert [by_folder[n].status for n in (*GOOD, "broken")] == ["converged"] * 2 + ["error"]
    assert "devise: unknown key" in by_folder["broken"].message
    # second implementation: the single-session pipeline with the same settings
    direct = fit_sessions([root / GOOD[0]], cleaning=FAST)
    batch_values = fitted_values(out / GOOD[0] / "fit.json")
    assert batch_values == {n: p.value for n, p in direct.parameters.items() if p.vary}
    assert (out / "day2" / GOOD[1] / "report.html").is_file()
    # the aligned recording beside them, as `calib ingest` reads it (round trip)
    recording = read_recording_mcap(out / "day2" / GOOD[1] / "recording.mcap")
    loaded = load_session(root / "day2" / GOOD[1]).recording
    assert recording.traces.keys() == loaded.traces.keys()
    for channel, trace in loaded.traces.items():
        assert np.array_equal(recording.traces[channel].values, trace.values)
    # one name everywhere: the path below ROOT; the session: field beside it
    names = {e.row.session: (e.row.label, e.row.recording) for e in summary.entries}
    assert names == {
        GOOD[0]: (GOOD[0], str((out / GOOD[0] / "recording.mcap").resolve())),
        f"day2/{GOOD[1]}": (GOOD[1], str((out / "day2" / GOOD[1] / "recording.mcap").resolve())),
        "broken": ("", None),
    }
    index = (out / "index.html").read_text()
    assert "3 sessions" in index and "1 failed" in index and "devise: unknown key" in index
    assert 'href="day2/wire-blocked/report.html"' in index
    assert {p: file_hashes(p) for p in root.rglob("*") if p.is_dir()} == before  # raw untouched
    assert summary.failed == 1 and summary.skipped == 0


def test_unchanged_sessions_are_skipped_and_a_changed_one_is_refitted(root, tmp_path):
    out = tmp_path / "out"
    run_batch(root, out, settings=SETTINGS)
    second = run_batch(root, out, settings=SETTINGS)
    assert second.skipped == 2  # the broken session is tried again: an error is not final
    manifest = root / GOOD[0] / "session.yaml"
    manifest.write_text(manifest.read_text().replace("ambient_c: 23.0", "ambient_c: 24.0"))
    third = run_batch(root, out, settings=SETTINGS)
    assert third.skipped == 1
    with Catalog(out / "catalog.sqlite") as catalog:
        runs = catalog.runs()
        refitted = catalog.fits_of_run(third.run_id)
    assert [r[3:] for r in runs] == [(3, 0, 1), (3, 2, 1), (3, 1, 1)]  # sessions, skipped, failed
    assert sorted(s for s, _ in refitted) == ["broken", GOOD[0]]
    other_settings = BatchSettings(cleaning=CleaningChoice(enabled=False, sensitivity=False))
    assert (
        run_batch(root, out, settings=other_settings).skipped == 0
    )  # settings are part of the key


def test_catalog_holds_parameters_with_units_and_inputs(root, tmp_path):
    out = tmp_path / "out"
    summary = run_batch(root, out, settings=SETTINGS)
    db = sqlite3.connect(out / "catalog.sqlite")
    rows = db.execute(
        "SELECT p.name, p.unit, p.value FROM parameters p JOIN fits f USING (fit_id) "
        "WHERE f.session = ? AND p.vary = 1 ORDER BY p.name",
        (GOOD[0],),
    ).fetchall()
    expected = fitted_values(out / GOOD[0] / "fit.json")
    assert {n: v for n, _, v in rows} == expected
    assert dict((n, u) for n, u, _ in rows)["CA"] == "Pa/degC"
    (n_inputs,) = db.execute(
        "SELECT count(*) FROM inputs JOIN fits USING (fit_id) WHERE session = ?", (GOOD[0],)
    ).fetchone()
    assert n_inputs == 2  # session.yaml and logger.csv
    assert summary.run_id == 1


def test_process_pool_and_dask_give_the_in_process_numbers(root, tmp_path):
    from distributed import LocalCluster

    serial = run_batch(root, tmp_path / "serial", settings=SETTINGS)
    pooled = run_batch(root, tmp_path / "pool", settings=SETTINGS, workers=2)
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        dask = run_batch(
            root, tmp_path / "dask", settings=SETTINGS, scheduler=cluster.scheduler_address
        )
    for other in (pooled, dask):
        for a, b in zip(serial.entries, other.entries, strict=True):
            assert (a.row.session, a.row.status) == (b.row.session, b.row.status)
            assert [p.value for p in a.row.parameters] == [p.value for p in b.row.parameters]


def test_cli_end_to_end_exits_1_when_a_session_fails(root, tmp_path):
    out = tmp_path / "out"
    done = run_calib("batch", root, "--out", out, "--workers", "2", "--no-sensitivity")
    assert done.returncode == 1, done.stderr
    assert "3 session(s): 2 converged" in done.stdout
    assert "error broken" in done.stderr and "devise: unknown key" in done.stderr
    assert "day2/wire-blocked (session: wire-blocked)" in done.stderr
    shutil.rmtree(root / "broken")
    again = run_calib("batch", root, "--out", out, "--no-sensitivity")
    assert again.returncode == 0, again.stderr
    assert "2 unchanged, not rerun" in again.stdout


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda root, out: ["batch", str(root / "missing"), "--out", str(out)], "not a folder"),
        (lambda root, out: ["batch", str(out.parent / "empty"), "--out", str(out)],
         "no sessions found"),
        (lambda root, out: ["batch", str(root), "--out", str(out), "--workers", "0"],
         "--workers must be at least 1"),
    ],
)  # fmt: skip
def test_bad_batch_input_exits_2_and_writes_nothing(root, tmp_path, capsys, make, message):
    out = tmp_path / "out"
    (tmp_path / "empty").mkdir()
    assert main(make(root, out)) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_file_that_is_not_a_catalog_is_refused_and_left_alone(root, tmp_path, capsys):
    bogus = tmp_path / "notes.sqlite"
    bogus.write_text("these are my notes, not a database\n")
    assert main(["batch", str(root), "--out", str(tmp_path / "out"), "--catalog", str(bogus)]) == 2
    assert "notes.sqlite: not a usable SQLite catalog" in capsys.readouterr().err
    assert bogus.read_text() == "these are my notes, not a database\n"


def test_an_unreachable_scheduler_exits_2_before_writing(root, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(calib.executors, "CONNECT_TIMEOUT", "1s")
    out = tmp_path / "out"
    assert main(["batch", str(root), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err
    assert not out.exists()


def test_a_constant_recorded_channel_is_a_one_line_error_not_an_internal_one(tmp_path):
    # issue 11, item 5: a temperature column of exactly 23.0 degC, fitted, without a sigma:
    # recorded with the manifest error that says to give sigma, and the batch goes on
    root = tmp_path / "campaign"
    shutil.copytree(EXAMPLES / GOOD[1], root / "flat")
    data = root / "flat" / "loadcell.tsv"
    lines = data.read_text().splitlines()
    rows = [line.rsplit("\t", 1)[0] + "\t23.0" for line in lines[1:]]
    data.write_text("\n".join([lines[0], *rows]) + "\n")
    summary = run_batch(root, tmp_path / "out", settings=SETTINGS)
    (entry,) = summary.entries
    assert entry.row.status == "error" and "internal error" not in entry.row.message
    assert "sensors.logger.channels.temperature" in entry.row.message
    assert "sigma:" in entry.row.message and "\n" not in entry.row.message


def test_a_version_1_catalog_is_migrated_and_takes_not_identified(tmp_path):
    # version 1 refused the status not_identified (issue 11): its rows survive the migration
    path = tmp_path / "old.sqlite"
    v1 = calib.catalog.SCHEMA.replace("'not_identified', ", "")
    db = sqlite3.connect(path)
    db.executescript(v1 + "PRAGMA user_version = 1;")
    db.execute("INSERT INTO runs (started, root, command, smacal_version, executor) "
               "VALUES ('t', 'r', 'c', 'v', 'e')")  # fmt: skip
    db.execute("INSERT INTO fits (run_id, session, folder, key, status, message, wall_s, finished) "
               "VALUES (1, 's', 'f', 'k', 'converged', 'ok', 1.0, 't')")  # fmt: skip
    db.commit()
    with pytest.raises(sqlite3.IntegrityError):
        db.execute("INSERT INTO fits (run_id, session, folder, key, status, message, wall_s, "
                   "finished) VALUES (1, 's', 'f', 'k2', 'not_identified', 'x', 1.0, 't')")  # fmt: skip
    db.close()
    with Catalog(path) as catalog:
        assert catalog.finished_fit("k").status == "converged"
        run = catalog.start_run("r", command="c", version="v", executor="e")
        row = calib.catalog.FitRow(
            session="s2",
            folder="f2",
            key="k3",
            status="not_identified",
            message="Mf",
            model=None,
            redchi=None,
            nfev=None,
            wall_s=1.0,
            fit_json=None,
            report=None,
        )
        catalog.add_fit(run, row)
        assert catalog.finished_fit("k3").status == "not_identified"  # final: skipped next time
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == 3


def test_a_not_identified_session_is_recorded_and_skipped_when_unchanged(tmp_path):
    # the model is told the current never switches off: Mf cannot change the force
    root = tmp_path / "campaign"
    shutil.copytree(EXAMPLES / GOOD[1], root / "heating-only")
    manifest = root / "heating-only" / "session.yaml"
    text = manifest.read_text().replace("  - - 9.0\n    - 0.0\n", "")
    manifest.write_text(text)
    settings = BatchSettings(choices=ParameterChoices(free=("Mf",)), cleaning=FAST)
    first = run_batch(root, tmp_path / "out", settings=settings)
    (entry,) = first.entries
    assert entry.row.status == "not_identified" and "Mf" in entry.row.message
    assert first.failed == 1 and "not_identified" in (tmp_path / "out" / "index.html").read_text()
    again = run_batch(root, tmp_path / "out", settings=settings)
    assert again.skipped == 1
