"""The tracker on a randomized corpus it was not written against (issue 13, item 6).

Clips come from ``support.corpus`` (an independent renderer: see its docstring): CLIPS seeds
drawn from the ``rng`` fixture, each clip's style drawn from its seed, on the QUICK profile
(frames up to 800x600, 1.5..2.5 s) to keep the file near a minute; the benchmark draws the
FULL profile (up to 1280x720, 1.5..4 s). The assertions are the issue's targets; each failure
message gives the corpus figures and the worst clips with what limits them.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from support.corpus import (
    FULL,
    GROSS_ERROR_DEG,
    NAMES,
    QUICK,
    ClipScore,
    ClipTruth,
    corpus_seeds,
    draw_and_score,
    draw_clip,
    draw_random_marker,
    draw_style,
    what_limits,
)

CLIPS = 30
# Issue 13 targets ("Targets", on the randomized corpus):
TRACKED_MIN = 0.97  # of the frames with both cam markers visible, tracked over the corpus
ANGLE_RMS_MAX_DEG = 0.1  # angle RMS for clips whose cam markers are >= LARGE_MARKER_PX
LARGE_MARKER_PX = 20.0
NORMALISED_RMS = (0.7, 1.5)  # RMS of error / sigma: sigma neither 30 % too big nor 50 % small
WITHIN_2_SIGMA_MIN = 0.90  # fraction of errors within 2 sigma
CLEAN_CONFIDENCE_MIN = 0.9  # confidence on clean frames (no occlusion, blur <= 0.6 px)
# ... on this share of them: an untracked clean frame has confidence 0, and the tracked target
# leaves 3 % of measurable frames untracked.
CLEAN_SHARE_MIN = TRACKED_MIN
# No clip below this fraction tracked: 97 % over the corpus would allow one clip at 10 %; a
# user's one clip should not lose more than one frame in ten.
TRACKED_FLOOR = 0.90
# The renderer's own accuracy: drawn-ink centroid against the true centre without tilt
# (measured 0.004 px RMS, 0.028 px max at SUPERSAMPLE 8); what the issue asks of the truth.
CENTROID_MAX_PX = 0.05
CENTROID_TRIALS = 40
# A FULL-profile clip whose first frame holds a decoy of the cross (see its test).
UNSURE_START_SEED = 218306493
# A FULL-profile clip whose circle is hidden for 6 frames in the middle of a step of the cam,
# drawn from seeds chosen afresh (corpus_seeds(default_rng(20261217), 5)), not tuned.
HIDDEN_IN_A_STEP_SEED = 1997546381
# A FULL-profile clip whose first tracked frames are smeared by fast motion (fresh seeds
# corpus_seeds(default_rng(20261218), 12), not tuned).
SMEARED_START_SEED = 1036949306

_CORPUS: dict[str, list[tuple[ClipTruth, ClipScore]]] = {}


def _run(rng: np.random.Generator, folder: Path) -> list[tuple[ClipTruth, ClipScore]]:
    """Draw, track and score the corpus once per session (every test's ``rng`` is the same
    seeded generator, so whichever test comes first draws the same seeds)."""
    if "clips" not in _CORPUS:
        seeds = corpus_seeds(rng, CLIPS)
        workers = min(2, os.cpu_count() or 1)
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            jobs = pool.map(draw_and_score, seeds, [folder] * CLIPS, [QUICK] * CLIPS)
            _CORPUS["clips"] = list(jobs)
    return _CORPUS["clips"]


@pytest.fixture
def corpus(rng: np.random.Generator, tmp_path_factory: pytest.TempPathFactory):
    return _run(rng, tmp_path_factory.mktemp("corpus"))


def _worst(clips, key, count: int = 3, *, largest: bool = False) -> str:
    """The ``count`` clips with the lowest (or largest) ``key(score)``, with their styles."""
    ranked = sorted(clips, key=lambda c: key(c[1]), reverse=largest)[:count]
    return " | ".join(
        f"seed {t.seed} ({key(s):.3f}: {what_limits(t, s)}): {t.style.describe()}"
        for t, s in ranked
    )


def _normalised_rms(score: ClipScore) -> float:
    z = score.normalised
    return float(np.sqrt(np.mean(z**2))) if z.size else 0.0


def test_drawn_centroids_match_the_truth(rng: np.random.Generator) -> None:
    """Without tilt, the ink's centroid is the true centre: the truth is exact."""
    errors = []
    for _ in range(CENTROID_TRIALS):
        coverage, (x0, y0, w, h), centre = draw_random_marker(rng, tilt_deg=0.0)
        ys, xs = np.mgrid[y0 : y0 + h, x0 : x0 + w]
        drawn = np.array([(coverage * xs).sum(), (coverage * ys).sum()]) / coverage.sum()
        errors.append(np.hypot(*(drawn - centre)))
    assert max(errors) <= CENTROID_MAX_PX, f"max {max(errors):.4f} px"


def test_truth_follows_the_documented_convention(tmp_path: Path, rng: np.random.Generator):
    """The truth angle, recomputed by hand from the image centres of an untilted clip (image
    and plane then differ by a similarity, which keeps the angle between two lines)."""
    seeds = corpus_seeds(rng, 50)
    untilted = (s for s in seeds if draw_style(np.random.default_rng(s), QUICK).tilt_deg == 0)
    truth = draw_clip(tmp_path / "clip", next(untilted), QUICK)
    circle, cross, left, right = (truth.centres[:, i] for i in range(4))
    assert np.all(left[:, 0] < right[:, 0]), "square_0 is the left follower"
    cam = np.arctan2(-(circle - cross)[:, 1], (circle - cross)[:, 0])  # cross -> circle
    datum = np.arctan2(-(right - left)[:, 1], (right - left)[:, 0])
    by_hand = np.unwrap(cam - datum)
    by_hand += 2 * np.pi * np.round((truth.angle[0] - by_hand[0]) / (2 * np.pi))
    np.testing.assert_allclose(truth.angle, by_hand, atol=1e-9)
    assert -np.pi < truth.angle[0] <= np.pi
    assert truth.names == NAMES and truth.time.size == truth.style.frames


def test_occlusions_are_where_the_hand_is(tmp_path: Path, rng: np.random.Generator) -> None:
    """Hidden markers only in the drawn occlusion windows; each window hides its target."""
    seeds = corpus_seeds(rng, 50)
    occluded = (s for s in seeds if draw_style(np.random.default_rng(s), QUICK).occlusions)
    truth = draw_clip(tmp_path / "clip", next(occluded), QUICK)
    window = np.zeros(truth.time.size, bool)
    for first, last, name in truth.style.occlusions:
        window[first : last + 1] = True
        assert truth.occluded[first : last + 1, NAMES.index(name)].any(), (first, last, name)
    assert not truth.occluded[~window].any()
    assert not (truth.visible & truth.occluded).any()


def test_corpus_frames_with_both_cam_markers_are_tracked(corpus) -> None:
    measurable = sum(s.measurable for _, s in corpus)
    tracked = sum(s.tracked for _, s in corpus)
    fraction = tracked / measurable
    lowest = min(s.tracked_fraction for _, s in corpus)
    message = (
        f"tracked {fraction:.4f} of {measurable} frames, lowest clip {lowest:.3f}; worst: "
        + _worst(corpus, lambda s: s.tracked_fraction)
    )
    assert fraction >= TRACKED_MIN and lowest >= TRACKED_FLOOR, message


def test_corpus_angle_rms_for_large_markers(corpus) -> None:
    large = [(t, s) for t, s in corpus if s.marker_size_px >= LARGE_MARKER_PX and s.errors.size]
    assert large, "no clip with markers >= 20 px"
    errors = np.concatenate([s.errors for _, s in large])
    rms = float(np.degrees(np.sqrt(np.mean(errors**2))))
    gross = sum(s.gross for _, s in large)
    message = (
        f"angle RMS {rms:.4f} deg over {len(large)} clips ({gross} frames off by > "
        f"{GROSS_ERROR_DEG:g} deg); worst: " + _worst(large, lambda s: s.rms_deg, largest=True)
    )
    assert rms <= ANGLE_RMS_MAX_DEG, message


def test_corpus_sigma_is_true(corpus) -> None:
    z = np.concatenate([s.normalised for _, s in corpus])
    z = z[np.isfinite(z)]
    rms = float(np.sqrt(np.mean(z**2)))
    within = float(np.mean(np.abs(z) <= 2.0))
    message = f"RMS(error/sigma) {rms:.3f}, within 2 sigma {within:.3f} of {z.size}; worst: " + (
        _worst(corpus, _normalised_rms, largest=True)
    )
    assert NORMALISED_RMS[0] <= rms <= NORMALISED_RMS[1] and within >= WITHIN_2_SIGMA_MIN, message


def test_corpus_confidence_on_clean_frames(corpus) -> None:
    confidence = np.concatenate([s.clean_confidence for _, s in corpus])
    assert confidence.size, "no clean frame in the corpus"
    share = float(np.mean(confidence >= CLEAN_CONFIDENCE_MIN))
    message = (
        f"confidence >= {CLEAN_CONFIDENCE_MIN} on {share:.3f} of {confidence.size} clean frames "
        f"(median {np.median(confidence):.3f}); worst: "
        + _worst(corpus, lambda s: np.median(s.clean_confidence) if s.clean_confidence.size else 1)
    )
    assert share >= CLEAN_SHARE_MIN, message


def test_an_unsure_first_layout_gives_no_angle(tmp_path: Path) -> None:
    """Clip 218306493 of the FULL profile (the benchmark's corpus): on its first frame a
    textured blob scores as the cross at a layout posterior of 0.79, and was reported 107 deg
    off with confidence 1. The frame the tracks start from gives an angle only when the layout
    is sure (vision.shape_step.LAYOUT_SURE), so no tracked frame is off by GROSS_ERROR_DEG."""
    truth, score = draw_and_score(UNSURE_START_SEED, tmp_path, FULL)
    assert score.gross == 0, what_limits(truth, score)
    assert score.tracked_fraction >= TRACKED_FLOOR


def test_a_cam_marker_hidden_in_a_step_keeps_the_turn_count(tmp_path: Path) -> None:
    """Clip 1997546381 of the FULL profile: the circle is hidden in frames 41-46 while the cam
    steps and swings back. The hidden circle was predicted by turning its last position on at
    the step's rate, a hub on the shaft lay nearer that prediction, and the circle, seen again
    from frame 44, was refused up to frame 57; the unwrapper then carried the step's rate over
    the 17 frames and put frames 58-65 a whole turn (360 deg) off, with confidence 0.95-1.
    Now the cross and the cam's axis place the hidden circle, and the unwrapper extrapolates
    a rate only as long as the acceleration seen allows (vision.cam_angle.Unwrapper)."""
    truth, score = draw_and_score(HIDDEN_IN_A_STEP_SEED, tmp_path, FULL)
    assert score.gross == 0, what_limits(truth, score)
    assert score.tracked_fraction >= TRACKED_MIN, what_limits(truth, score)


def test_an_axis_from_smeared_first_frames_does_not_steer_the_tracks(tmp_path: Path) -> None:
    """Clip 1036949306 of the FULL profile: its first two tracked frames, smeared by 10-13 px
    of motion, fit a cam axis 100 px off the shaft exactly (two frames always fit). The cam
    markers predicted about it were lost in frames 3-29 (0.69 of the frames tracked); placed
    by it (the rigid prediction) in all but 2 frames. Predictions now use an axis only once
    AXIS_MIN_FRAMES frames have confirmed it (vision.cam_axis.CamAxis.confirmed)."""
    truth, score = draw_and_score(SMEARED_START_SEED, tmp_path, FULL)
    assert score.tracked_fraction >= TRACKED_MIN, what_limits(truth, score)
    assert score.gross == 0, what_limits(truth, score)
