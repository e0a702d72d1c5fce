"""track_video on rendered clips: the generator's angle history is the independent truth."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from support.render import Degradations, Scene, render_video

from vision.config import TrackConfig
from vision.errors import MarkerKindError, NoMarkersError, TrackingWarning
from vision.geometry import PlaneMapping, homography_from_points
from vision.pipeline import track_video

# Angle error allowed on a 320x240 clip (cam line 114 px long): 0.1 deg is 0.2 px of centroid
# error across the cam line; the measured RMS is 0.02-0.03 deg for every degradation below.
RMS_TOLERANCE_DEG = 0.06
MAX_TOLERANCE_DEG = 0.20
# The 1-sigma must describe the error: error/sigma has an RMS near 1 (0.5..2 allows for the
# running estimate's few-frame memory and compression's correlated errors).
Z_RMS_RANGE = (0.5, 2.0)


def _errors(result, truth) -> np.ndarray:
    """Angle errors [rad] of tracked frames; the unwrapped start is defined modulo 2 pi."""
    err = result.angle - truth.angle
    ok = np.isfinite(err)
    turns = np.round(np.median(err[ok]) / (2 * np.pi))
    return err[ok] - 2 * np.pi * turns


def _track(path, config: TrackConfig | None = None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TrackingWarning)
        return track_video(path, config or TrackConfig())


# Each case keeps sensor noise that survives the codec: a noise-free still frame would be
# indistinguishable from a repeated one (see vision.video.DUPLICATE_MEAN_ABS).
DEGRADATIONS = {
    "clean": Degradations(noise_sigma=2.0),
    "blur": Degradations(blur_sigma=1.2, noise_sigma=3.0),
    "noise": Degradations(noise_sigma=6.0),
    "jpeg": Degradations(noise_sigma=2.0, jpeg_quality=60),
    "light": Degradations(noise_sigma=2.0, light_amplitude=0.3, light_gradient=0.4),
    "everything": Degradations(
        blur_sigma=0.8, noise_sigma=3.0, jpeg_quality=75, light_amplitude=0.25, light_gradient=0.3
    ),
}


@pytest.mark.parametrize("name", sorted(DEGRADATIONS))
def test_angle_matches_the_rendered_history(render_clip, name: str) -> None:
    truth = render_clip(DEGRADATIONS[name])
    result = _track(truth.path)
    assert result.fraction_tracked == 1.0
    err = np.degrees(_errors(result, truth))
    assert np.sqrt(np.mean(err**2)) < RMS_TOLERANCE_DEG
    assert np.max(np.abs(err)) < MAX_TOLERANCE_DEG
    z = _errors(result, truth) / result.sigma[result.tracked]
    assert Z_RMS_RANGE[0] < np.sqrt(np.mean(z**2)) < Z_RMS_RANGE[1]
    assert np.all(result.confidence[result.tracked] > 0)


def test_outlined_markers_are_tracked(render_clip) -> None:
    scene = Scene(outlined=True, marker_size=16.0)
    truth = render_clip(Degradations(noise_sigma=2.0), scene=scene)
    result = _track(truth.path)
    assert result.fraction_tracked == 1.0
    err = np.degrees(_errors(result, truth))
    assert np.sqrt(np.mean(err**2)) < RMS_TOLERANCE_DEG


def test_many_turns_unwrap(render_clip) -> None:
    truth = render_clip(Degradations(noise_sigma=2.0), n_frames=90, turns=2.5)
    result = _track(truth.path)
    assert np.ptp(truth.angle) > 4 * np.pi  # the history really turns more than twice
    assert result.fraction_tracked == 1.0  # up to 0.55 rad per frame, no gap to unwrap across
    err = np.degrees(_errors(result, truth))
    assert np.max(np.abs(err)) < MAX_TOLERANCE_DEG


def test_occlusions_are_gaps_never_filled(render_clip) -> None:
    # a hidden cam marker is a gap; a hidden follower is not: the datum is held meanwhile
    degradations = Degradations(
        noise_sigma=2.0, occlusions=((20, 24, "cross"), (40, 41, "square_1"))
    )
    truth = render_clip(degradations)
    with pytest.warns(TrackingWarning, match=r"tracked 55 of 60 frames \(91\.7 %\), 1 gaps"):
        result = track_video(truth.path, TrackConfig())
    cam_hidden = np.zeros(truth.time.size, bool)
    cam_hidden[20:25] = True
    np.testing.assert_array_equal(~result.tracked, cam_hidden)
    assert result.gaps == [(20, 24)]
    assert np.all(np.isnan(result.angle[cam_hidden]))
    assert np.all(result.confidence[cam_hidden] == 0.0)
    # the hidden follower has no position; the others are still reported
    square_1 = result.names.index("square_1")
    assert np.all(np.isnan(result.positions[40:42, square_1]))
    assert np.all(np.isfinite(result.positions[40:42, result.names.index("square_0")]))
    err = np.degrees(_errors(result, truth))
    assert np.max(np.abs(err)) < MAX_TOLERANCE_DEG  # the frames after a gap are right again


def test_tilted_camera_needs_the_plane_homography(render_clip) -> None:
    truth = render_clip(Degradations(noise_sigma=2.0, tilt_deg=12.0))
    mapping = PlaneMapping(
        homography=homography_from_points(truth.reference_image, truth.reference_plane)
    )
    corrected = _track(truth.path, TrackConfig(mapping=mapping))
    raw = _track(truth.path)
    err = np.degrees(_errors(corrected, truth))
    assert np.sqrt(np.mean(err**2)) < RMS_TOLERANCE_DEG
    # without the homography the tilt shows: the in-image angle is off by far more
    assert np.max(np.abs(np.degrees(_errors(raw, truth)))) > 5 * MAX_TOLERANCE_DEG


def test_duplicated_frames_are_flagged_as_gaps(render_clip) -> None:
    truth = render_clip(Degradations(noise_sigma=3.0, duplicate_after=(10, 30)))
    result = _track(truth.path)
    np.testing.assert_array_equal(result.duplicate, truth.duplicate)
    assert np.all(~result.tracked[truth.duplicate])
    assert result.tracked[~truth.duplicate].all()


def test_roi_limits_the_search(render_clip) -> None:
    truth = render_clip(Degradations(noise_sigma=2.0))
    full = _track(truth.path)
    inside = _track(truth.path, TrackConfig(roi=(20, 20, 280, 200)))
    np.testing.assert_allclose(inside.angle, full.angle, atol=1e-6)
    with pytest.raises(NoMarkersError):
        _track(truth.path, TrackConfig(roi=(0, 0, 40, 40)))  # a corner of bare table


def test_progress_reports_every_frame(render_clip) -> None:
    truth = render_clip(Degradations(noise_sigma=1.0), n_frames=12, turns=0.05)
    calls = []
    track_video(truth.path, TrackConfig(), progress=lambda done, total: calls.append((done, total)))
    assert calls == [(k, 12) for k in range(1, 13)]


def test_video_without_markers_is_an_error(tmp_path, rng) -> None:
    scene = Scene(marker_size=14.0)
    blank = Degradations(
        noise_sigma=2.0, occlusions=tuple((k, k, n) for k in range(8) for n in ("circle", "cross"))
    )
    truth = render_video(tmp_path / "hidden.mp4", np.zeros(8), scene, blank, rng)
    with pytest.raises(
        NoMarkersError, match=r"hidden\.mp4: expected drawn shapes, found none in any of 8 frames"
    ):
        track_video(truth.path, TrackConfig())


def test_fiducial_config_on_a_shapes_video_names_the_kind(render_clip) -> None:
    truth = render_clip(Degradations(noise_sigma=1.0), n_frames=5)
    with pytest.raises(MarkerKindError, match="found drawn shapes"):
        track_video(truth.path, TrackConfig(markers="aruco"))


def test_occluded_frames_are_gaps_and_tracked_ones_have_sigma(render_clip) -> None:
    # the Trace of the tracked frames is ingest.video_sensor.angle_trace (tests/unit/ingest)
    truth = render_clip(Degradations(noise_sigma=2.0, occlusions=((5, 6, "circle"),)))
    result = _track(truth.path)
    assert result.tracked.sum() == result.time.size - 2
    assert np.all(result.sigma[result.tracked] > 0)


# Identity check: each named track sits on its own marker (markers are >= 30 px apart here, so
# a swap would show as an error of tens of pixels; centroids are good to ~0.1 px).
IDENTITY_PX = 0.5


def test_each_identity_stays_on_its_marker(render_clip) -> None:
    truth = render_clip(DEGRADATIONS["everything"], n_frames=90, turns=1.5)
    result = _track(truth.path)
    for k, name in enumerate(result.names):
        miss = np.hypot(*(result.positions[:, k] - truth.centres[name]).T)
        assert np.nanmax(miss) < IDENTITY_PX, name


# A cam at rest near 180 deg: the raw angle sits by the +-180 deg cut, on either side of it as
# the rest position and each run's noise fall; the reading must not jump by a turn (the first
# angle is taken in [-90, 270) deg, vision.cam_angle). Rests 0.05 deg either side of 180, each
# with its own noise; 0.3 deg is ~10 sigma here, a wrong branch 360 deg.
REST_OFFSETS_DEG = (-0.05, 0.05, -0.05, 0.05)
REST_TOLERANCE_DEG = 0.3


def test_a_cam_at_rest_near_180_degrees_reads_the_same_in_every_run(render_clip) -> None:
    for run, offset in enumerate(REST_OFFSETS_DEG):
        rest = np.full(8, np.pi + np.radians(offset))
        truth = render_clip(
            Degradations(noise_sigma=3.0), n_frames=8, angles=rest, name=f"{run}.mp4"
        )
        result = _track(truth.path)
        assert result.fraction_tracked == 1.0
        np.testing.assert_allclose(
            np.degrees(result.angle), 180.0 + offset, atol=REST_TOLERANCE_DEG
        )
