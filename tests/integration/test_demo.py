"""``calib demo`` is the batch over the examples plus the truth: its layout, progress, errors."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from smacal_testing import EXAMPLES

from calib.demo import read_truth, run_demo
from calib.errors import CalibError
from calib.result import FitResult

EXAMPLE = "wire-blocked"


def test_demo_writes_the_examples_reports_and_index_and_reads_their_truth(tmp_path: Path) -> None:
    examples, out = tmp_path / "examples", tmp_path / "out"
    shutil.copytree(EXAMPLES / EXAMPLE, examples / EXAMPLE)
    calls: list[tuple[str, int]] = []
    (fit,) = run_demo(
        out,
        examples=examples,
        progress=lambda name, nfev: calls.append((name, nfev)),
        command="calib demo",
    )
    assert sorted(os.listdir(out)) == ["index.html", EXAMPLE]  # no catalog left behind
    assert sorted(os.listdir(out / EXAMPLE)) == ["fit.json", "recording.mcap", "report.html"]
    assert fit.result.to_json() == (out / EXAMPLE / "fit.json").read_text(encoding="utf-8")
    assert FitResult.from_json(fit.result.to_json()).command == "calib demo"
    assert fit.report == (out / EXAMPLE / "report.html").resolve()
    assert fit.truth == read_truth(examples / EXAMPLE) and fit.truth
    assert f'href="{EXAMPLE}/report.html"' in (out / "index.html").read_text(encoding="utf-8")
    report = (out / EXAMPLE / "report.html").read_text(encoding="utf-8")
    assert '<a href="../index.html">' in report  # and back
    assert f"<h1>{EXAMPLE}</h1>" in report and 'id="verdict"' in report
    # progress after every model evaluation of the example's fit (the cleaning refits are quiet)
    assert calls == [(EXAMPLE, n) for n in range(1, fit.result.nfev + 1)]


def test_an_example_that_cannot_be_fitted_is_an_error_after_the_index(tmp_path: Path) -> None:
    examples, out = tmp_path / "examples", tmp_path / "out"
    shutil.copytree(EXAMPLES / EXAMPLE, examples / "broken")
    manifest = examples / "broken" / "session.yaml"
    manifest.write_text(manifest.read_text().replace("device:", "devise:"))
    with pytest.raises(CalibError, match="example broken: .*devise: unknown key"):
        run_demo(out, examples=examples)
    assert "devise: unknown key" in (out / "index.html").read_text(encoding="utf-8")


def test_no_examples_folder_or_no_examples_in_it(tmp_path: Path) -> None:
    with pytest.raises(CalibError, match="examples folder not found"):
        run_demo(tmp_path / "out", examples=tmp_path / "missing")
    with pytest.raises(CalibError, match=r"no example sessions \(\*/session.yaml\)"):
        run_demo(tmp_path / "out", examples=tmp_path)
    assert not (tmp_path / "out").exists()
