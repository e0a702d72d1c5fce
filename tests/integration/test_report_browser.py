"""The demo's reports and index in headless Chromium, at 1280 and 400 px: no console error, every
image decoded, the verdict and parameter table present, nothing wider than the viewport, no
network request. Screenshots go to the pytest tmp folder (printed; run with -s to see them).
Besides the demo: the report of a session with a video (its overlay frames are images to decode)
and of a ``--profile-ci`` fit (its profile panels).

Chromium is Debian's ``chromium`` package, which ``.ci/run`` installs; the test installs nothing.
Without it the test fails and says how to install it; SMACAL_NO_BROWSER=1 skips it instead (for
a machine with no browser, knowingly).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from smacal_testing import EXAMPLES
from support.chromium_page import Chromium, PageReport, find_chromium
from support.synthetic import problem, session
from support.video_session import video_session

from calib.cli import main
from calib.demo import run_demo
from calib.fit import FitOptions, fit
from calib.report_document import report_document
from reports.html import render_report
from vision.errors import TrackingWarning

#: The viewport widths [CSS px] of the issue: a laptop, and a phone held upright.
WIDTHS = (1280, 400)

#: Viewport height [CSS px]; the screenshot covers the whole page whatever it is.
HEIGHT = 900


@pytest.fixture(scope="module")
def chromium() -> str:
    if os.environ.get("SMACAL_NO_BROWSER") == "1":
        pytest.skip("SMACAL_NO_BROWSER=1: the browser test is switched off")
    path = find_chromium()
    if path is None:
        pytest.fail(
            "Chromium not found on PATH: install Debian's package (apt-get install -y chromium; "
            ".ci/run does) or set SMACAL_NO_BROWSER=1 to skip the browser test"
        )
    return path


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The demo over the bundled examples (every report and the index)."""
    out = tmp_path_factory.mktemp("demo")
    run_demo(out, examples=EXAMPLES)
    return out


@pytest.fixture(scope="module")
def more_reports(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """The report of a fitted session with a video, and of a --profile-ci fit."""
    out = tmp_path_factory.mktemp("more")
    rng = np.random.default_rng(20261217)  # module-scoped: the rng fixture is per test
    folder, _ = video_session(out / "wire-cam", EXAMPLES, rng)
    with pytest.warns(TrackingWarning):  # the tracker's warning of the clip's (intended) gap
        assert main(["fit", str(folder), "--no-sensitivity", "--out", str(out / "video")]) == 0
    profiled = problem([session(rng, "b", {"kind": "blocked", "preload_n": 2.0},
                                ("force", "temperature"), duration=15.0)], ("CA", "h"))  # fmt: skip
    result = fit(profiled, options=FitOptions(profile_ci=True)).result
    (out / "profile").mkdir()
    (out / "profile" / "report.html").write_text(render_report(report_document(result)))
    return [out / "video" / "report.html", out / "profile" / "report.html"]


def _pages(demo: Path, more: list[Path]) -> list[Path]:
    return [demo / "index.html", *sorted(demo.glob("*/report.html")), *more]


def _problems(report: PageReport, *, is_index: bool) -> list[str]:
    check = report.check
    problems = [f"console: {e}" for e in report.errors]
    problems += [f"network request: {r}" for r in report.requests]
    problems += [f"image not decoded: {src}" for src in check["undecoded"]]
    problems += [f"wider than the {report.width} px viewport: {w}" for w in check["wide"]]
    if check["scrollWidth"] > check["viewport"]:
        problems.append(f"page scrolls sideways: {check['scrollWidth']} px > {check['viewport']}")
    tables = " ".join(check["classes"]).split()
    if "parameters" not in tables:
        problems.append("no parameter table")
    if not is_index and "verdict" not in check["ids"]:
        problems.append("no verdict block")
    if not is_index and check["images"] == 0:
        problems.append("no figure images (the measured points are raster images in the SVGs)")
    return problems


def test_demo_pages_render_cleanly_at_laptop_and_phone_width(
    chromium: str, demo: Path, more_reports: list[Path], tmp_path: Path
) -> None:
    shots = tmp_path / "screenshots"
    shots.mkdir()
    problems: dict[str, list[str]] = {}
    with Chromium(chromium) as browser:
        for page in _pages(demo, more_reports):
            name = page.parent.name if page.name == "report.html" else "index"
            for width in WIDTHS:
                shot = shots / f"{name}-{width}.png"
                report = browser.inspect(page.as_uri(), width=width, height=HEIGHT, screenshot=shot)
                print(f"screenshot: {shot}")
                found = _problems(report, is_index=page.name == "index.html")
                if found:
                    problems[f"{name} at {width} px"] = found
    assert len(list(shots.glob("*.png"))) == len(_pages(demo, more_reports)) * len(WIDTHS)
    assert not problems, problems


def test_the_check_sees_a_page_that_is_too_wide_and_a_network_request(
    chromium: str, tmp_path: Path
) -> None:
    # the check itself must be able to fail: a 900 px wide block and an external image
    page = tmp_path / "bad.html"
    page.write_text(
        '<!DOCTYPE html><html><head><meta name="viewport" content="width=device-width">'
        '</head><body><table class="parameters"><tr><td>x</td></tr></table>'
        '<div id="verdict" style="width:900px">wide</div>'
        '<img src="http://127.0.0.1:9/missing.png"><script>console.error("boom")</script>'
        "</body></html>",
        encoding="utf-8",
    )
    with Chromium(chromium) as browser:
        report = browser.inspect(
            page.as_uri(), width=400, height=600, screenshot=tmp_path / "b.png"
        )
    problems = _problems(report, is_index=False)
    assert any(p.startswith("wider than the 400 px viewport: div#verdict") for p in problems)
    assert "network request: http://127.0.0.1:9/missing.png" in problems
    assert "image not decoded: http://127.0.0.1:9/missing.png" in problems
    assert "console: console: boom" in problems
