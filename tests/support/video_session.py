"""A session with a rendered overhead clip beside a small logger, for the video report tests.

The logger is the bundled wire-blocked example's load cell (force, temperature; the sma_wire fit
uses those), the clip a 45-frame render of the cam markers (support.render) with the cross
hidden for a few frames, so the tracker leaves a gap. Returns the session folder and the clip's
truth.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import yaml

from support.render import Degradations, RenderedVideo, Scene, render_video, smooth_angle_history

N_FRAMES = 45  # 1.5 s at 30 fps: enough for the tracker's running noise estimate, fast
# sensor noise that survives the codec (a noise-free still frame would look like a repeat), and
# the cross half hidden over frames 20-22
DEGRADATIONS = Degradations(noise_sigma=2.0, occlusions=((20, 22, "cross"),))
SCENE = Scene()


def video_session(
    folder: Path, examples: Path, rng: np.random.Generator
) -> tuple[Path, RenderedVideo]:
    """FOLDER/session.yaml with the wire-blocked logger and FOLDER/overhead.mp4."""
    folder.mkdir(parents=True, exist_ok=True)
    clip = render_video(
        folder / "overhead.mp4",
        smooth_angle_history(N_FRAMES, SCENE.fps),
        SCENE,
        DEGRADATIONS,
        rng,
    )
    source = examples / "wire-blocked"
    shutil.copy(source / "loadcell.tsv", folder / "loadcell.tsv")
    manifest = yaml.safe_load((source / "session.yaml").read_text(encoding="utf-8"))
    manifest["session"] = "wire-cam"
    manifest["description"] = "the wire-blocked logger with an overhead camera on the cam"
    manifest["sensors"]["camera"] = {"file": "overhead.mp4", "format": "video", "markers": "shapes"}
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return folder, clip
