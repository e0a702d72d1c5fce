"""A ``format: video`` sensor in session.yaml: the tracked cam angle as the ``angle`` channel.

Clips are rendered into tmp_path from a known angle history (support.render), the independent
truth; the tracker's own accuracy is tested in tests/unit/vision.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import yaml
from support.render import (
    Degradations,
    Scene,
    render_fiducial_video,
    render_video,
    smooth_angle_history,
)
from support.render_sheet import render_sheet_video

from ingest.errors import DataFormatError, ManifestError
from ingest.manifest import load_manifest
from ingest.recording import Provenance
from ingest.session import load_session
from ingest.video_sensor import angle_trace
from vision.config import TrackResult
from vision.errors import TrackingWarning

# Angle error allowed after removing the constant datum offset: the vision tests measure
# 0.02-0.03 deg RMS on such 320x240 clips; 0.1 deg leaves room for another noise draw.
RMS_TOLERANCE_DEG = 0.1
# A rendered fiducial's in-plane angle: ~0.1 deg RMS measured (tests/unit/vision), 2x margin.
FIDUCIAL_RMS_TOLERANCE_DEG = 0.2
# Frame times are the container's time stamps: exact here (2e-16 s measured); 1 ms allows for
# a coarser container time base.
TIME_ATOL_S = 1e-3
N_FRAMES = 45  # 1.5 s at 30 fps: enough for the tracker's running noise estimate, fast
# Sensor noise that survives the codec: a noise-free still frame would look like a repeat.
CLEAN = Degradations(noise_sigma=2.0)
STEPS = {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [0.5, 0.4], [1.0, 0.0]]}
CAMERA = {"file": "overhead.mp4", "format": "video", "markers": "shapes"}


def write(folder, sensors, sync=None, name="session.yaml"):
    manifest = {"session": "cam1", "device": "sma_wire", "ambient_c": 23.0,
                "protocol": STEPS, "sensors": sensors}  # fmt: skip
    if sync is not None:
        manifest["sync"] = sync
    path = folder / name
    path.write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return path


@pytest.fixture
def clip(tmp_path, rng):
    """A 45-frame overhead clip of the drawn cam markers, and its truth."""
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    return render_video(tmp_path / "overhead.mp4", history, Scene(), CLEAN, rng)


def _rms_deg_without_offset(values: np.ndarray, truth: np.ndarray) -> float:
    err = values - truth
    return float(np.degrees(np.sqrt(np.mean((err - err.mean()) ** 2))))


def test_video_sensor_gives_the_tracked_angle_with_sigma(tmp_path, clip):
    session = load_session(write(tmp_path, {"camera": CAMERA}))
    trace = session.recording["angle"]
    assert (trace.channel, trace.unit) == ("angle", "rad")
    assert trace.values.size == N_FRAMES
    np.testing.assert_allclose(trace.time, clip.time, rtol=0, atol=TIME_ATOL_S)
    assert _rms_deg_without_offset(trace.values, clip.angle) < RMS_TOLERANCE_DEG
    assert trace.sigma is not None and np.all(trace.sigma > 0)
    assert trace.provenance.locator == "cam angle (markers shapes)"
    sha = hashlib.sha256(clip.path.read_bytes()).hexdigest()
    assert trace.provenance.sha256 == sha
    assert (str(clip.path.resolve()), sha) in {(f.path, f.sha256) for f in session.inputs}
    quality = session.recording.meta["quality"]["angle"]
    assert quality["frames"] == N_FRAMES and quality["fraction_tracked"] == 1.0
    assert quality["gaps"] == 0 and quality["missing"] == 0 and "warning" not in quality


def test_angle_trace_has_the_tracked_frames_with_sigma():
    n = 5
    result = TrackResult(
        path="v.mp4",
        fps=30.0,
        time=np.arange(n) / 30.0,
        angle=np.array([0.1, np.nan, 0.3, np.nan, 0.5]),  # frames 1 and 3 are gaps
        sigma=np.array([1e-4, np.nan, 2e-4, np.nan, 3e-4]),
        confidence=np.array([0.9, 0.0, 1.0, 0.0, 0.8]),
        duplicate=np.zeros(n, bool),
        dropped_before=np.zeros(n, int),
        names=("circle",),
        positions=np.zeros((n, 1, 2)),
    )
    provenance = Provenance("v.mp4", "0" * 64, "markers shapes")
    trace = angle_trace(result, provenance)
    assert (trace.channel, trace.unit, trace.provenance) == ("angle", "rad", provenance)
    np.testing.assert_array_equal(trace.time, result.time[[0, 2, 4]])
    np.testing.assert_array_equal(trace.values, [0.1, 0.3, 0.5])
    np.testing.assert_array_equal(trace.sigma, [1e-4, 2e-4, 3e-4])


def test_sync_offset_shifts_the_video_time(tmp_path, clip):
    plain = load_session(write(tmp_path, {"camera": CAMERA})).recording["angle"]
    path = write(tmp_path, {"camera": CAMERA}, sync={"camera": 1.25}, name="shifted.yaml")
    shifted = load_session(path)
    assert shifted.recording.meta["sync_s"] == {"camera": 1.25}
    np.testing.assert_array_equal(shifted.recording["angle"].time, plain.time + 1.25)
    np.testing.assert_array_equal(shifted.recording["angle"].values, plain.values)


def test_partial_track_loads_without_the_gap_frames(tmp_path, rng):
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    occluded = Degradations(noise_sigma=2.0, occlusions=((20, 24, "cross"),))
    truth = render_video(tmp_path / "overhead.mp4", history, Scene(), occluded, rng)
    with pytest.warns(TrackingWarning, match=r"tracked 40 of 45 frames"):
        session = load_session(write(tmp_path, {"camera": CAMERA}))
    trace = session.recording["angle"]
    kept = ~truth.occluded
    assert trace.values.size == np.count_nonzero(kept)  # dropped, not filled
    np.testing.assert_allclose(trace.time, truth.time[kept], rtol=0, atol=TIME_ATOL_S)
    assert _rms_deg_without_offset(trace.values, truth.angle[kept]) < RMS_TOLERANCE_DEG
    quality = session.recording.meta["quality"]["angle"]
    assert (quality["frames"], quality["gaps"], quality["missing"]) == (45, 1, 5)
    assert quality["fraction_tracked"] == pytest.approx(40 / 45)
    assert "tracked 40 of 45 frames" in quality["warning"]


def test_aruco_markers_with_a_dictionary_reach_the_tracker(tmp_path, rng):
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    dictionary = "DICT_APRILTAG_16h5"
    truth = render_fiducial_video(tmp_path / "tag.mp4", history, Scene(), CLEAN, rng, dictionary)
    camera = {"file": "tag.mp4", "format": "video", "markers": "aruco", "dictionary": dictionary}
    trace = load_session(write(tmp_path, {"camera": camera})).recording["angle"]
    assert trace.provenance.locator == "cam angle (markers aruco)"
    assert _rms_deg_without_offset(trace.values, truth.angle) < FIDUCIAL_RMS_TOLERANCE_DEG


def test_markers_default_to_shapes(tmp_path):
    (tmp_path / "overhead.mp4").write_bytes(b"")
    camera = {"file": "overhead.mp4", "format": "video"}
    assert load_manifest(write(tmp_path, {"camera": camera})).sensors["camera"].markers == "shapes"


@pytest.mark.parametrize(
    ("extra", "key", "words"),
    [
        ({"fps": 30}, "fps", "not a key of format 'video'; its keys: file, format, markers"),
        ({"marker": "aruco"}, "marker", "did you mean 'markers'?"),
        ({"time": {"rate_hz": 30}}, "time", "carries its own time axis"),
        ({"channels": {"angle": {"column": "a", "unit": "rad"}}}, "channels", "remove channels"),
        ({"delimiter": ","}, "delimiter", "not a key of format 'video'"),
        ({"dictionary": "DICT_4X4_50"}, "dictionary", "only with markers: aruco"),
        ({"markers": "aruco", "dictionary": "DICT_9X9_1"}, "dictionary", "unknown marker dict"),
        ({"markers": "qr"}, "markers", "expected one of 'shapes' or 'aruco'"),
    ],
)
def test_wrong_key_of_a_video_sensor_is_named(tmp_path, extra, key, words):
    (tmp_path / "overhead.mp4").write_bytes(b"")
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"camera": {**CAMERA, **extra}}))
    assert caught.value.key == f"sensors.camera.{key}"
    assert words in caught.value.problem
    assert "\n" not in str(caught.value)


def test_video_options_are_refused_on_other_formats(tmp_path):
    (tmp_path / "log.csv").write_text("t,I\n0,0\n1,1\n", encoding="utf-8")
    logger = {"file": "log.csv", "format": "csv", "time": {"column": "t", "unit": "s"},
              "channels": {"current": {"column": "I", "unit": "A"}},
              "markers": "shapes"}  # fmt: skip
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"logger": logger}))
    assert caught.value.key == "sensors.logger.markers"
    assert "not an option of format 'csv'" in caught.value.problem
    logger.pop("markers")
    logger.pop("channels")
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"logger": logger}))
    assert (caught.value.key, caught.value.problem) == (
        "sensors.logger.channels", "required key is missing"
    )  # fmt: skip


# yaml.safe_dump sorts the sensors; the error names the second sensor giving the angle.
@pytest.mark.parametrize(
    ("encoder_name", "key"),
    [("encoder", "sensors.encoder.channels.angle"), ("a_encoder", "sensors.camera")],
)
def test_angle_from_the_camera_and_another_sensor_is_refused(tmp_path, encoder_name, key):
    (tmp_path / "overhead.mp4").write_bytes(b"")
    (tmp_path / "enc.csv").write_text("t,a\n0,0\n1,1\n", encoding="utf-8")
    encoder = {"file": "enc.csv", "format": "csv", "time": {"column": "t", "unit": "s"},
               "channels": {"angle": {"column": "a", "unit": "rad"}}}  # fmt: skip
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {encoder_name: encoder, "camera": CAMERA}))
    assert caught.value.key == key
    assert "channel 'angle' is given by sensors" in caught.value.problem


def test_auto_sync_of_a_video_asks_for_an_offset(tmp_path):
    (tmp_path / "overhead.mp4").write_bytes(b"")
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"camera": CAMERA}, sync={"camera": "auto"}))
    assert caught.value.key == "sync.camera"
    assert "a video records the angle only); give the offset in s" in caught.value.problem


# vision.trigger recovers a rendered light's switch-on within 0.01 frame (tests/unit/vision);
# a tenth of a frame at 30 fps leaves room for another noise draw and codec
TRIGGER_ATOL_S = 0.1 / 30.0
LIGHT = (8, 8, 12)  # x, y, side [px]: top-left corner, clear of the rig


def test_auto_sync_by_a_trigger_light_puts_its_switch_on_at_the_first_step(tmp_path, rng):
    t_on = 0.3217  # on the camera's clock; the protocol's first step is at 0.5 s
    scene = Scene(trigger_light=LIGHT, trigger_on_s=t_on)
    history = smooth_angle_history(N_FRAMES, scene.fps)
    clip = render_video(tmp_path / "overhead.mp4", history, scene, CLEAN, rng)
    camera = CAMERA | {"trigger": {"roi": [LIGHT[0], LIGHT[1], LIGHT[2], LIGHT[2]]}}
    session = load_session(write(tmp_path, {"camera": camera}, sync={"camera": "auto"}))
    offset = session.recording["angle"].time[0] - clip.time[0]
    assert offset == pytest.approx(0.5 - t_on, abs=TRIGGER_ATOL_S)


@pytest.mark.parametrize(
    ("trigger", "problem"),
    [({"roi": [1, 2, 3]}, "expected [x, y, width, height]"),
     ({"roi": [0, 0, 0, 5]}, "width, height > 0, found [0, 0, 0, 5]"),
     ({"roi": [0, 0, 4, 4], "level": 3}, "unknown key; expected one of: roi")],
)  # fmt: skip
def test_a_bad_trigger_region_names_its_key(tmp_path, trigger, problem):
    (tmp_path / "overhead.mp4").write_bytes(b"")
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"camera": CAMERA | {"trigger": trigger}}))
    assert caught.value.key.startswith("sensors.camera.trigger")
    assert problem in caught.value.problem


def test_a_trigger_region_outside_the_frame_names_the_video(tmp_path, clip):
    camera = CAMERA | {"trigger": {"roi": [310, 0, 40, 10]}}
    with pytest.raises(DataFormatError) as caught:
        load_session(write(tmp_path, {"camera": camera}, sync={"camera": "auto"}))
    assert "overhead.mp4" in str(caught.value) and "trigger region [310, 0, 40, 10]" in str(
        caught.value
    )


def test_garbage_video_is_a_data_format_error_naming_the_file(tmp_path):
    (tmp_path / "overhead.mp4").write_bytes(b"\x00not a video" * 100)
    with pytest.raises(DataFormatError) as caught:
        load_session(write(tmp_path, {"camera": CAMERA}))
    assert caught.value.path == str((tmp_path / "overhead.mp4").resolve())
    assert str(caught.value).startswith(f"{caught.value.path}: ")
    assert str(caught.value).count(caught.value.path) == 1 and "\n" not in str(caught.value)


def test_video_without_markers_is_a_data_format_error(tmp_path, rng):
    hidden = Degradations(
        noise_sigma=2.0, occlusions=tuple((k, k, n) for k in range(8) for n in ("circle", "cross"))
    )
    render_video(tmp_path / "overhead.mp4", np.zeros(8), Scene(), hidden, rng)
    with pytest.raises(DataFormatError, match=r"overhead\.mp4: expected drawn shapes, found none"):
        load_session(write(tmp_path, {"camera": CAMERA}))


# Convention keys: the converted angle against the tracker's own angle of the same clip is
# exact arithmetic (float rounding); against the rendered truth, the fiducial bound above.
CONVENTION_EXACT_RAD = 1e-12
TAG = {"file": "tag.mp4", "format": "video", "markers": "aruco"}


@pytest.fixture
def tag_clip(tmp_path, rng):
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    return render_fiducial_video(tmp_path / "tag.mp4", history, Scene(), CLEAN, rng)


@pytest.mark.parametrize(
    ("convention", "sign", "offset_deg"),
    [({"zero": {"time": 0.5}, "sign": -1, "offset": 90.0}, -1, 90.0),
     ({"zero": {"window": [0.0, 0.2]}}, 1, 0.0),
     ({"sign": -1}, -1, 0.0),
     ({"offset": -30.0}, 1, -30.0)],
)  # fmt: skip
def test_zero_sign_and_offset_set_the_angle_convention(
    tmp_path, tag_clip, convention, sign, offset_deg
):
    plain = load_session(write(tmp_path, {"camera": TAG})).recording["angle"]
    path = write(tmp_path, {"camera": TAG | convention}, name="convention.yaml")
    trace = load_session(path).recording["angle"]
    zero = convention.get("zero", {})
    if "time" in zero:  # 0.5 s is frame 15 exactly: the reference is that frame's angle
        reference = plain.values[np.argmin(np.abs(plain.time - zero["time"]))]
        truth_reference = tag_clip.angle[15]
    elif "window" in zero:
        inside = (plain.time >= zero["window"][0]) & (plain.time <= zero["window"][1])
        reference, truth_reference = np.median(plain.values[inside]), None
    else:
        reference, truth_reference = 0.0, None
    expected = sign * (plain.values - reference) + np.radians(offset_deg)
    np.testing.assert_allclose(trace.values, expected, rtol=0, atol=CONVENTION_EXACT_RAD)
    np.testing.assert_array_equal(trace.sigma, plain.sigma)  # a constant shift: same noise
    if truth_reference is not None:  # against the renderer's truth, with no offset removed
        truth = sign * (tag_clip.angle - truth_reference) + np.radians(offset_deg)
        rms = np.degrees(np.sqrt(np.mean((trace.values - truth) ** 2)))
        assert rms < FIDUCIAL_RMS_TOLERANCE_DEG
    assert trace.provenance.locator.startswith("cam angle (markers aruco; ")


@pytest.mark.parametrize(
    ("extra", "key", "words"),
    [({"zero": {}}, "zero", "expected either time: SECONDS or window: [t0, t1]"),
     ({"zero": {"time": 1.0, "window": [0, 1]}}, "zero", "expected either time"),
     ({"zero": {"window": [1.0, 0.5]}}, "zero.window", "t0 < t1"),
     ({"zero": {"at": "max"}}, "zero.at", "unknown key"),
     ({"sign": 2}, "sign", "-1"),
     ({"offset": "ninety"}, "offset", "number"),
     ({"cam_id": [3, 3]}, "cam_id", "expected distinct fiducial ids, found [3, 3]"),
     ({"cam_id": -1}, "cam_id", ""),
     ({"markers": "shapes", "cam_id": 3}, "cam_id", "only with markers: aruco")],
)  # fmt: skip
def test_a_bad_convention_key_is_named(tmp_path, extra, key, words):
    (tmp_path / "tag.mp4").write_bytes(b"")
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"camera": {**TAG, **extra}}))
    assert caught.value.key.startswith(f"sensors.camera.{key}")
    assert words in caught.value.problem
    assert "\n" not in str(caught.value)


def test_convention_keys_are_refused_on_other_formats(tmp_path):
    (tmp_path / "log.csv").write_text("t,I\n0,0\n1,1\n", encoding="utf-8")
    logger = {"file": "log.csv", "format": "csv", "time": {"column": "t", "unit": "s"},
              "channels": {"current": {"column": "I", "unit": "A"}}, "sign": -1}  # fmt: skip
    with pytest.raises(ManifestError) as caught:
        load_manifest(write(tmp_path, {"logger": logger}))
    assert caught.value.key == "sensors.logger.sign"
    assert "not an option of format 'csv'" in caught.value.problem


@pytest.mark.parametrize(
    ("zero", "words"),
    [({"time": 9.0}, "zero: time 9 s is outside the tracked frames ([0, 1.46667] s)"),
     ({"time": 0.75}, "zero: time 0.75 s falls in a tracking gap (0.6 to 0.833333 s)"),
     ({"window": [5.0, 6.0]}, "zero: window [5, 6] s holds no tracked frame")],
)  # fmt: skip
def test_a_zero_without_tracked_frames_names_the_video_and_the_key(tmp_path, rng, zero, words):
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    covered = [frozenset({1, 2, 3, 4} if 19 <= k <= 24 else ()) for k in range(N_FRAMES)]
    render_sheet_video(tmp_path / "tag.mp4", history, covered, Scene(), CLEAN, rng)
    camera = TAG | {"cam_id": [1, 2, 3, 4], "zero": zero}
    with (
        pytest.warns(TrackingWarning, match=r"tracked 39 of 45 frames"),
        pytest.raises(DataFormatError) as caught,
    ):
        load_session(write(tmp_path, {"camera": camera}))
    assert str(caught.value).startswith(str((tmp_path / "tag.mp4").resolve()) + ": ")
    assert words in str(caught.value)


def test_several_cam_ids_reach_the_tracker(tmp_path, rng):
    # tags 3, 4 alone, then all four (the layout is learned), then 1, 2 alone
    covered = [frozenset({1, 2} if k < 15 else {3, 4} if k >= 25 else ()) for k in range(N_FRAMES)]
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    truth = render_sheet_video(tmp_path / "tag.mp4", history, covered, Scene(), CLEAN, rng)
    camera = TAG | {"cam_id": [1, 2, 3, 4]}
    session = load_session(write(tmp_path, {"camera": camera}))
    trace = session.recording["angle"]
    assert trace.values.size == N_FRAMES
    assert _rms_deg_without_offset(trace.values, truth.angle) < FIDUCIAL_RMS_TOLERANCE_DEG
    assert session.recording.meta["quality"]["angle"]["summary"].startswith(
        "tracked 45 of 45 frames (100.0 %), 0 gaps (0 frames untracked)"
    )


def test_tags_never_seen_together_with_the_others_are_not_placed(tmp_path, rng):
    # 3, 4 then 1, 2: no frame shows how the pairs sit on the sheet, so 1, 2 give no pose
    covered = [frozenset({1, 2} if k < 20 else {3, 4}) for k in range(N_FRAMES)]
    history = smooth_angle_history(N_FRAMES, Scene().fps)
    render_sheet_video(tmp_path / "tag.mp4", history, covered, Scene(), CLEAN, rng)
    with pytest.warns(
        TrackingWarning,
        match=r"tracked 20 of 45 frames \(44\.4 %\), 1 gaps \(25 frames untracked\)",
    ):
        load_session(write(tmp_path, {"camera": TAG | {"cam_id": [1, 2, 3, 4]}}))
