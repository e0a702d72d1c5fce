"""A fit's files: rendered, then written atomically (the old file or the new one, never half)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pytest

from calib.outputs import (
    FitOutputs,
    render_fit_report,
    write_fit_outputs,
    write_index,
    write_report,
)
from calib.result import FitResult, InputFile, ParameterEstimate
from ingest import atomic_file
from reports.document import IndexEntry
from reports.html import render_index


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.fixture(scope="module")
def result() -> FitResult:
    """A failed one-parameter fit: no series, so it renders quickly."""
    h = ParameterEstimate(
        name="h",
        unit="W/(m^2*K)",
        value=96.0,
        stderr=None,
        ci95=None,
        min=1.0,
        max=np.inf,
        vary=True,
        initial=85.0,
        reference=85.0,
        source="seed 000",
        description="convection",
    )
    return FitResult(
        status="failed",
        message="did not converge",
        model="sma_wire",
        model_version="1",
        method="least_squares",
        parameters={"h": h},
        correlation={},
        metrics={},
        validation={},
        chisqr=np.nan,
        redchi=np.nan,
        aic=np.nan,
        bic=np.nan,
        ndata=10,
        nvarys=1,
        nfev=3,
        wall_s=0.1,
        warnings=(),
        inputs=(InputFile("s1/log.csv", "ab" * 32),),
        versions={"numpy": "2.1"},
        command="calib fit s1 --out o",
        method_info={"start": {"requested": "defaults", "method": "defaults"}},
    )


def test_fit_outputs_are_the_json_and_the_report(result: FitResult, tmp_path: Path) -> None:
    outputs = FitOutputs.of(result)
    assert outputs == FitOutputs(result.to_json(), render_fit_report(result))
    written = write_fit_outputs(outputs, tmp_path / "out" / "s1")
    assert written.fit_json == tmp_path / "out" / "s1" / "fit.json"
    assert written.report == tmp_path / "out" / "s1" / "report.html"
    assert written.fit_json.read_text(encoding="utf-8") == result.to_json()
    assert written.report.read_text(encoding="utf-8") == outputs.report_html
    assert "FIT FAILED" in outputs.report_html and "ab" * 32 in outputs.report_html
    assert _mode(written.report) == atomic_file.NEW_FILE_MODE
    again = write_fit_outputs(result, tmp_path / "again")  # a result is rendered first
    assert again.report.read_bytes() == written.report.read_bytes()


def test_report_and_index(result: FitResult, tmp_path: Path) -> None:
    target = write_report(result, tmp_path / "wire" / "report.html")
    assert target.read_text(encoding="utf-8") == render_fit_report(result)
    entries = [
        IndexEntry(
            session="run01",
            model="sma_wire",
            status="converged",
            report_href="run01/report.html",
            redchi=1.0,
            summary="ok",
        )
    ]
    target = write_index(entries, tmp_path / "index.html")
    assert target.read_text(encoding="utf-8") == render_index(entries)


def test_a_file_that_exists_is_replaced_and_keeps_its_mode(
    result: FitResult, tmp_path: Path
) -> None:
    target = tmp_path / "report.html"
    target.write_text("old content that is longer than the new one")
    target.chmod(0o600)
    write_report(result, target)
    assert target.read_text(encoding="utf-8") == render_fit_report(result)
    assert _mode(target) == 0o600
    assert os.listdir(tmp_path) == ["report.html"]


def test_failed_rename_keeps_the_old_files_and_no_temporary(
    result: FitResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "fit.json").write_text("old")

    def refuse(src: str, dst: object) -> None:
        assert Path(src).exists(), "the temporary file is complete before the rename"
        raise OSError("disk went away")

    monkeypatch.setattr(atomic_file.os, "replace", refuse)
    with pytest.raises(OSError, match="disk went away"):
        write_fit_outputs(FitOutputs("{}", "<p>new</p>"), tmp_path)
    monkeypatch.undo()
    assert (tmp_path / "fit.json").read_text() == "old"
    assert os.listdir(tmp_path) == ["fit.json"]


def test_failure_while_writing_removes_the_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "index.html"
    target.write_text("old")

    def broken_fsync(fd: int) -> None:
        raise OSError("I/O error")

    monkeypatch.setattr(atomic_file.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="I/O error"):
        write_index([], target)
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["index.html"]


def test_text_that_cannot_be_encoded_leaves_the_old_file(tmp_path: Path) -> None:
    (tmp_path / "fit.json").write_text("old")
    with pytest.raises(UnicodeEncodeError):
        write_fit_outputs(FitOutputs("lone surrogate \ud800", ""), tmp_path)
    assert (tmp_path / "fit.json").read_text() == "old"
    assert os.listdir(tmp_path) == ["fit.json"]
