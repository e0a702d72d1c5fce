"""A session's video block: the counts line, the overlay frames as data URIs, or the reason."""

from __future__ import annotations

import base64
import dataclasses
import math

import cv2
import numpy as np

from reports.document import VideoFrame, VideoView
from reports.html import render_report

PIXEL = cv2.imencode(".png", np.zeros((1, 1, 3), np.uint8))[1].tobytes()  # a 1x1 black PNG


def _with_video(make_document, view: VideoView):
    document = make_document()
    first = dataclasses.replace(document.sessions[0], videos=(view,))
    return render_report(dataclasses.replace(document, sessions=(first, *document.sessions[1:])))


def test_counts_line_and_each_frame_inline(make_document) -> None:
    frames = tuple(
        VideoFrame(
            index=k,
            time=k / 30,
            angle=math.radians(10.0 * k),
            image=PIXEL,
            mime="image/png",
            width=1,
            height=1,
        )  # fmt: skip
        for k in (0, 22, 44)
    )
    view = VideoView(sensor="camera", file="/lab/s1/overhead.mp4",
                     counts="tracked 42 of 45 frames (93.3 %), 1 gaps (3 frames untracked), "
                     "0 duplicated, 0 dropped", fraction_tracked=42 / 45, frames=frames)  # fmt: skip
    page = _with_video(make_document, view)
    assert "93.3 % of the frames tracked</strong>: tracked 42 of 45 frames" in page
    uri = "data:image/png;base64," + base64.b64encode(PIXEL).decode("ascii")
    assert page.count(f'<img src="{uri}"') == 3
    assert "<span>frame 22 · t = 0.7333 s · angle 220.00 deg</span>" in page
    assert "<code" in page and ">overhead.mp4</code>" in page  # the file name, its path in title


def test_a_video_that_is_not_shown_says_why(make_document) -> None:
    view = VideoView(sensor="cam <1>", file="s1/top.mp4", note="changed since the fit")
    page = _with_video(make_document, view)
    assert "Video not shown: changed since the fit." in page
    assert "cam &lt;1&gt;" in page and "<img" not in page  # escaped, no frames
    assert "of the frames tracked" not in page
