"""The service folder: its parts made at start, and the scratch a stopped server left removed."""

from __future__ import annotations

from pathlib import Path

import pytest

from calib.errors import CalibError
from calib.service.layout import ServiceLayout


def test_a_root_that_is_a_file_is_refused(tmp_path: Path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(CalibError, match="not a folder"):
        ServiceLayout.create(tmp_path / "f")


def test_scratch_is_removed_and_finished_things_are_kept(tmp_path: Path):
    layout = ServiceLayout.create(tmp_path / "root")
    kept = [layout.sessions / "abc" / "session.yaml", layout.jobs / "job-1" / "campaign.yaml",
            layout.blobs / "sha256" / "ab" / ("ab" + "0" * 62), layout.results / "job-1" / ".x"]  # fmt: skip
    left = [layout.scratch / "upload-1" / "session.yaml", layout.sessions / ".abc.x1.tmp" / "f",
            layout.jobs / ".job-2.x2" / "campaign.yaml", layout.blobs / "sha256" / "ab" / ".b.tmp"]  # fmt: skip
    for path in kept + left:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("x")
    assert layout.remove_scratch() == 4
    assert all(p.exists() for p in kept)
    assert not any(p.exists() for p in left)
    assert not (layout.sessions / ".abc.x1.tmp").exists()
    assert layout.remove_scratch() == 0


def test_only_files_below_the_results_are_served(tmp_path: Path):
    layout = ServiceLayout.create(tmp_path / "root")
    report = layout.results / "job-1" / "job-1" / "report.html"
    report.parent.mkdir(parents=True)
    report.write_text("x")
    (layout.root / "catalog.sqlite").write_text("secret")
    assert layout.result_file("job-1/job-1/report.html") == report.resolve()
    assert layout.result_file(str(report)) == report.resolve()  # the catalog's absolute path
    for outside in ("../catalog.sqlite", str(layout.root / "catalog.sqlite"), "job-1", "",
                    None, "job-1/missing.html", "/etc/passwd"):  # fmt: skip
        assert layout.result_file(outside) is None, outside
