"""Identity tracking: prediction and gating keep same-kind markers apart; misses stay gaps."""

from __future__ import annotations

import numpy as np
import pytest

from vision.markers import Detection
from vision.tracking import ShapeTracker, dedupe, identity_probability

AREA = 196.0


def _det(kind: str, x: float, y: float, area: float = AREA) -> Detection:
    return Detection(kind=kind, x=x, y=y, area=area, size=14.0, quality=1.0)


def _layout(sq0=(50.0, 100.0), sq1=(150.0, 100.0)) -> list[Detection]:
    return [
        _det("circle", 60, 100),
        _det("cross", 140, 100),
        _det("square", *sq1),
        _det("square", *sq0),
    ]


def test_initialise_names_the_left_square_first() -> None:
    tracker = ShapeTracker()
    assert tracker.initialise(_layout())
    assert (tracker.tracks["square_0"].x, tracker.tracks["square_1"].x) == (50.0, 150.0)


def test_initialise_needs_the_whole_layout() -> None:
    assert not ShapeTracker().initialise(_layout()[:3])
    # two squares side by side make no datum line
    assert not ShapeTracker().initialise(_layout((50.0, 100.0), (60.0, 100.0)))


def test_the_layout_posterior_says_how_sure_the_cam_pair_is() -> None:
    """Equal priors: one possible layout is sure (1); a second cross as likely and alike in
    size halves it (the two layouts score the same); a third square (a trigger light) makes
    three layouts, all with the same circle and cross: the cam pair stays sure."""
    tracker = ShapeTracker()
    assert tracker.initialise(_layout())
    assert tracker.layout_probability == pytest.approx(1.0)
    rival = ShapeTracker()
    assert rival.initialise(_layout() + [_det("cross", 140, 140)])
    assert rival.layout_probability == pytest.approx(0.5)
    light = ShapeTracker()
    assert light.initialise(_layout() + [_det("square", 100, 20)])
    assert light.layout_probability == pytest.approx(1.0)


def test_crossing_squares_keep_their_identity() -> None:
    # square_0 moves right and square_1 left at 6 px/frame; they pass each other at x = 100
    tracker = ShapeTracker(gate_px=10.0)
    tracker.initialise(_layout((40.0, 100.0), (160.0, 104.0)))
    for k in range(1, 21):
        a, b = 40.0 + 6 * k, 160.0 - 6 * k
        dets = [
            _det("circle", 60, 60),
            _det("cross", 140, 60),
            _det("square", b, 104.0),
            _det("square", a, 100.0),
        ]
        tracker.update(dets if k > 1 else dets)
        if k == 1:  # the first step has no speed yet: re-seed both tracks' motion from it
            continue
        assert tracker.tracks["square_0"].x == a
        assert tracker.tracks["square_1"].x == b
    assert tracker.tracks["square_0"].x > tracker.tracks["square_1"].x  # they did cross


def test_gate_and_kind_reject_impostors() -> None:
    tracker = ShapeTracker(gate_px=10.0)
    tracker.initialise(_layout())
    matched = tracker.update(
        [
            _det("square", 60, 100),
            _det("circle", 200, 100),
            _det("cross", 141, 101),
            _det("square", 51, 100),
            _det("square", 150, 100),
        ]
    )
    assert (
        matched["circle"] is None
    )  # the only circle is 140 px away; the square there is no circle
    assert matched["cross"].x == 141
    assert (matched["square_0"].x, matched["square_1"].x) == (51, 150)


def test_a_partly_hidden_marker_is_rejected_by_its_area() -> None:
    tracker = ShapeTracker()
    tracker.initialise(_layout())
    matched = tracker.update([*_layout()[1:], _det("circle", 60, 100, area=0.5 * AREA)])
    assert matched["circle"] is None


def test_misses_are_gaps_then_the_marker_is_reacquired() -> None:
    tracker = ShapeTracker(max_misses=2)
    tracker.initialise(_layout())
    for _ in range(3):
        assert tracker.update(_layout()[1:])["circle"] is None
    assert tracker.lost
    matched = tracker.update([_det("circle", 10, 10), *_layout()[1:]])  # jumped: found anywhere
    assert matched["circle"].x == 10 and not tracker.lost


def test_dedupe_drops_repeats_of_the_same_kind_only() -> None:
    kept = dedupe([_det("square", 10, 10), _det("square", 10.4, 10), _det("circle", 10, 10)])
    assert [(d.kind, d.x) for d in kept] == [("square", 10), ("circle", 10)]


def test_windows_follow_the_prediction() -> None:
    tracker = ShapeTracker(gate_px=10.0)
    tracker.initialise(_layout())
    tracker.update([_det("circle", 64, 100), *_layout()[1:]])
    x, y, half = tracker.windows()[0]
    assert x > 64 and y == 100 and half > 10.0
    np.testing.assert_allclose(len(tracker.windows()), 4)


def test_cam_markers_are_predicted_along_their_circle() -> None:
    # circle and cross at radius 60 px, speeding up by 0.1 rad/frame to 0.5 rad per frame: a
    # straight-line prediction would then miss by r w^2 = 15 px, beyond this 10 px gate; the
    # turning prediction misses only by the change of rate (6 px while speeding up)
    tracker = ShapeTracker(gate_px=10.0)
    centre = np.array([200.0, 200.0])
    phases = np.cumsum([min(0.1 * k, 0.5) for k in range(40)])

    def frame(k: int) -> list[Detection]:
        u = 60.0 * np.array([np.cos(phases[k]), np.sin(phases[k])])
        return [
            _det("circle", *(centre - u)),
            _det("cross", *(centre + u)),
            _det("square", 40.0, 200.0),
            _det("square", 360.0, 200.0),
        ]

    tracker.initialise(frame(0))
    for k in range(40):
        matched = tracker.update(frame(k))
        assert matched["circle"] is not None and matched["cross"] is not None, k
    assert tracker.cam_rate == pytest.approx(0.5)


def test_initialise_prefers_markers_of_one_size_to_a_hub() -> None:
    # a dark hub on the shaft is round too, but half the markers' size and closer to the cross
    hub = Detection(kind="circle", x=100, y=100, area=50.0, size=7.0, quality=1.0)
    tracker = ShapeTracker()
    assert tracker.initialise([hub, *_layout()])
    assert (tracker.tracks["circle"].x, tracker.tracks["circle"].y) == (60.0, 100.0)


def test_rival_candidates_share_the_identity_probability() -> None:
    tracker = ShapeTracker(gate_px=10.0)
    tracker.initialise(_layout())
    alone = _det("circle", 60.5, 100)
    assert identity_probability(tracker, "circle", alone, [alone]) == pytest.approx(1.0)
    twin = _det("circle", 59.5, 100)  # as near the prediction: a coin toss
    assert identity_probability(tracker, "circle", alone, [alone, twin]) == pytest.approx(0.5)


def test_cam_markers_missed_after_a_step_are_found_on_their_circles() -> None:
    # the cam turns slowly (0.05 rad per frame) long enough for its axis to be known, then
    # jumps by 1.2 rad in one frame: far outside the gate; the markers are on their circles
    tracker = ShapeTracker(gate_px=10.0)
    centre = np.array([200.0, 200.0])

    def frame(phase: float) -> list[Detection]:
        u = np.array([np.cos(phase), np.sin(phase)])
        return [
            _det("circle", *(centre - 50.0 * u)),
            _det("cross", *(centre + 70.0 * u)),
            _det("square", 40.0, 200.0),
            _det("square", 360.0, 200.0),
        ]

    tracker.initialise(frame(0.0))
    for k in range(12):
        tracker.update(frame(0.05 * k))
    np.testing.assert_allclose(tracker.axis.axis, centre, atol=1e-6)
    jumped = frame(0.55 + 1.2)
    assert tracker.match(jumped)["circle"] is None  # outside the gate
    matched = tracker.match(jumped, wide=True)
    assert matched["circle"] is jumped[0] and matched["cross"] is jumped[1]


# A cam marker predicted by the rigid turn from the other one is off by the change of rate
# within one frame only: here at most 0.04 rad at 50 px, i.e. 2 px.
RIGID_PREDICTION_PX = 2.5


def test_a_hidden_cam_marker_is_predicted_from_the_other_one() -> None:
    """The circle hidden for 14 frames while the cam speeds up, stops and swings back (as in
    corpus clip 1997546381): the cross and the axis say where it is. The old prediction
    turned its last position on at the rate of the frame it vanished in; a hub on the shaft,
    a circle too, then lay nearer to that prediction than the circle itself, and the circle's
    identity probability fell to 0. (``max_misses`` 20: not lost meanwhile; a lost cam marker
    is taken anywhere, the nearest to where the other one places it.)"""
    tracker = ShapeTracker(gate_px=10.0, max_misses=20)
    centre = np.array([200.0, 200.0])

    def frame(phase: float, circle: bool = True) -> list[Detection]:
        u = np.array([np.cos(phase), np.sin(phase)])
        dets = [
            _det("cross", *(centre + 50.0 * u)),
            _det("circle", *centre, area=AREA * 0.8),  # a hub on the axis, of about its size
            _det("square", 40.0, 200.0),
            _det("square", 360.0, 200.0),
        ]
        if circle:
            dets.insert(0, _det("circle", *(centre - 50.0 * u)))
        return dets

    start = frame(0.0)
    tracker.initialise([d for d in start if d.area == AREA])  # the layout, without the hub
    phase = 0.0
    for _ in range(12):  # a slow turn: the axis becomes known
        phase += 0.05
        tracker.update(frame(phase))
    assert tracker.axis.axis is not None
    rates = (0.09, 0.13, 0.17, 0.2, 0.16, 0.12, 0.08, 0.04, 0.0, -0.04, -0.08, -0.12, -0.16, -0.16)
    for rate in rates:
        phase += rate  # a step that stops, then a swing back, the circle hidden all along
        u = np.array([np.cos(phase), np.sin(phase)])
        px, py = tracker.predicted(tracker.tracks["circle"])
        assert np.hypot(*(np.array([px, py]) - (centre - 50.0 * u))) < RIGID_PREDICTION_PX
        matched = tracker.update(frame(phase, circle=False))
        assert matched["circle"] is None and matched["cross"] is not None
    assert tracker.cam_rate == pytest.approx(-0.16)  # followed with the cross alone
    back = frame(phase - 0.16)  # seen again, the cam still turning back
    matched = tracker.update(back)
    assert matched["circle"] is back[0]
    assert identity_probability(tracker, "circle", back[0], back) == pytest.approx(1.0)
