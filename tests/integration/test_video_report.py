"""A fitted session with a video sensor: its report shows the tracker's counts line and three
overlay frames, inline and small.

The session is a rendered clip beside the wire-blocked logger (support.video_session), fitted by
``calib fit`` in-process. Independent expectations: the counts line is the one ``load_session``
records in the session's quality (what ``calib inspect`` prints); the frames shown are the first,
middle and last of the tracked frames that session's angle channel holds; the overlay is drawn
where the render put the markers.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path

import cv2
import numpy as np
import pytest
from smacal_testing import EXAMPLES
from support.video_session import video_session

from calib.cli import main
from calib.report_video import OVERLAY_WIDTH_PX
from ingest.session import load_session

# the clip's gap is on purpose: the tracker's warning of it is expected
pytestmark = pytest.mark.filterwarnings("ignore::vision.errors.TrackingWarning")

IMAGE = re.compile(r'<img src="data:(image/(?:jpeg|png));base64,([A-Za-z0-9+/=]+)"')
CAPTION = re.compile(r"<span>frame (\d+) · t = ([0-9.e+-]+) s")
# Each overlay frame stays small enough to mail: a 320x240 JPEG at quality 80 is ~6 kB measured.
MAX_FRAME_BYTES = 60_000
# Frame times on the page carry 4 significant digits (reports.html.format_value).
TIME_ATOL_S = 1e-3
# The overlay's ring (radius 6 px at this frame size, vision.overlay_video) changes the frame by
# ~140 grey levels on average (measured; a ring 25 px off, across the datum line, ~25); the JPEG
# changes an empty corner by ~0.03.
RING_MIN_CHANGE, BACKGROUND_MAX_CHANGE = 80.0, 6.0


@pytest.fixture(scope="module")
def fitted(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("video")
    rng = np.random.default_rng(20261217)  # module-scoped: the rng fixture is per test
    folder, clip = video_session(root / "wire-cam", EXAMPLES, rng)
    out = root / "fit"
    assert main(["fit", str(folder), "--no-sensitivity", "--out", str(out)]) == 0
    return {"folder": folder, "clip": clip, "out": out, "page": (out / "report.html").read_text()}


def _frames(page: str) -> list[tuple[str, np.ndarray]]:
    return [
        (mime, cv2.imdecode(np.frombuffer(base64.b64decode(data), np.uint8), cv2.IMREAD_COLOR))
        for mime, data in IMAGE.findall(page)
    ]


def test_the_report_shows_the_trackers_counts_line(fitted) -> None:
    quality = load_session(fitted["folder"]).recording.meta["quality"]["angle"]
    page = fitted["page"]
    assert quality["summary"] in page
    assert f"{100 * quality['fraction_tracked']:.3g} % of the frames tracked" in page
    assert quality["missing"] > 0  # the occlusion left a gap, and the line says so


def test_three_overlay_frames_first_middle_last_tracked_decode_and_stay_small(fitted) -> None:
    page = fitted["page"]
    frames = _frames(page)
    assert len(frames) == 3
    for mime, image in frames:
        assert mime == "image/jpeg" and image is not None
        assert image.shape[1] <= OVERLAY_WIDTH_PX
    assert all(len(base64.b64decode(d)) <= MAX_FRAME_BYTES for _, d in IMAGE.findall(page))
    tracked = load_session(fitted["folder"]).recording["angle"].time  # tracked frames only
    expected = tracked[[0, (tracked.size - 1) // 2, tracked.size - 1]]
    shown = np.array([float(t) for _, t in CAPTION.findall(page)])
    np.testing.assert_allclose(shown, expected, atol=TIME_ATOL_S)


def test_the_overlay_is_drawn_where_the_markers_are(fitted) -> None:
    clip = fitted["clip"]
    page = fitted["page"]
    (_, first), *_ = _frames(page)
    index = int(CAPTION.findall(page)[0][0])
    capture = cv2.VideoCapture(str(clip.path))
    for _ in range(index + 1):
        ok, raw = capture.read()
        assert ok
    capture.release()
    assert first.shape == raw.shape  # 320 px wide: shown at its own size
    change = np.abs(first.astype(float) - raw.astype(float)).max(axis=2)
    yy, xx = np.mgrid[: raw.shape[0], : raw.shape[1]]
    x, y = clip.centres["circle"][index]
    ring = np.abs(np.hypot(xx - x, yy - y) - 6.0) <= 0.5
    assert change[ring].mean() > RING_MIN_CHANGE
    assert change[-30:, :30].mean() < BACKGROUND_MAX_CHANGE  # a corner with nothing drawn


def test_a_video_changed_since_the_fit_is_not_shown(fitted, tmp_path: Path) -> None:
    video = fitted["folder"] / "overhead.mp4"
    original = video.read_bytes()
    try:
        video.write_bytes(original + b"\0")  # the test's own copy of the clip
        report = tmp_path / "report.html"
        assert main(["report", str(fitted["out"] / "fit.json"), "--out", str(report)]) == 0
        page = report.read_text()
    finally:
        video.write_bytes(original)
    assert "Video not shown: changed since the fit." in page and not IMAGE.search(page)
