"""Atomic writes: replace as a whole, or leave the old file and no temporary file behind."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from calib.result import FitResult
from ingest import atomic_file
from reports import write
from reports.html import IndexEntry, render_index
from reports.write import (
    atomic_write_bytes,
    atomic_write_text,
    write_index,
    write_report,
)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_write_creates_parent_and_file(tmp_path: Path) -> None:
    target = tmp_path / "out" / "deep" / "report.html"
    assert atomic_write_text(target, "<p>é</p>") == target
    assert target.read_bytes() == "<p>é</p>".encode()
    assert os.listdir(target.parent) == ["report.html"]
    assert _mode(target) == atomic_file.NEW_FILE_MODE


def test_write_replaces_an_existing_file(tmp_path: Path) -> None:
    target = tmp_path / "fit.bin"
    target.write_bytes(b"old content that is longer than the new one")
    target.chmod(0o600)
    atomic_write_bytes(str(target), b"new")
    assert target.read_bytes() == b"new"
    assert _mode(target) == 0o600  # an existing file keeps its mode
    assert os.listdir(tmp_path) == ["fit.bin"]


def test_failed_rename_keeps_old_file_and_removes_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "report.html"
    target.write_text("old")

    def refuse(src: str, dst: object) -> None:
        assert Path(src).exists(), "the temporary file is complete before the rename"
        raise OSError("disk went away")

    monkeypatch.setattr(write.os, "replace", refuse)
    with pytest.raises(OSError, match="disk went away"):
        atomic_write_text(target, "new")
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["report.html"]


def test_failure_while_writing_removes_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "report.html"
    target.write_text("old")

    def broken_fsync(fd: int) -> None:
        raise OSError("I/O error")

    monkeypatch.setattr(write.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="I/O error"):
        atomic_write_bytes(target, b"new")
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["report.html"]


def test_text_that_cannot_be_encoded_leaves_old_file(tmp_path: Path) -> None:
    target = tmp_path / "report.html"
    target.write_text("old")
    with pytest.raises(UnicodeEncodeError):
        atomic_write_text(target, "lone surrogate \ud800")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["report.html"]


def test_write_report_writes_the_rendered_page(
    tmp_path: Path, result: FitResult, report_html: str
) -> None:
    target = write_report(result, tmp_path / "wire" / "report.html")
    assert target.read_text(encoding="utf-8") == report_html


def test_write_index(tmp_path: Path) -> None:
    entries = [IndexEntry("run01", "sma_wire", "converged", "run01/report.html", 1.0, "ok")]
    target = write_index(entries, tmp_path / "index.html")
    assert target.read_text(encoding="utf-8") == render_index(entries)
