"""Marker identity across frames: constant-velocity prediction, gating and assignment.

Pure numerics on Detections. A marker not matched inside its gate is missing in that frame
(a gap); nothing is interpolated. Identities of same-kind markers (the two follower squares)
are kept by the prediction, not by their order in the image.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from vision.cam_axis import CamAxis
from vision.markers import CIRCLE, CROSS, SQUARE, Detection

# Default layout of DESIGN.md: a circle and a cross on the cam, a square on each follower.
SHAPE_LAYOUT = (("circle", CIRCLE), ("cross", CROSS), ("square_0", SQUARE), ("square_1", SQUARE))
# The two ends of the cam line and of the datum line are further apart than this many marker
# sizes in any real layout (the angle error grows as 1 / separation).
LAYOUT_MIN_SEPARATION = 3.0
# Candidates of each kind tried when the layout is first looked for, and the spread of the
# markers' measured sizes in one layout (log scale: perspective of 15 deg and outlines against
# filled shapes make ~10 %).
INIT_CANDIDATES = 5
LAYOUT_SIZE_SPREAD = 0.15
# Default gate radius in marker sizes: the constant-velocity prediction misses a marker turning
# at radius r and rate w by about r w^2 dt^2 (one size at 14 px markers, r = 57 px and
# 0.5 rad per frame); a miss in the window is searched for again in the whole ROI.
GATE_SIZES = 1.0
# Search window beyond the gate, in marker sizes: the marker itself (0.71 sizes from its centre)
# plus room for the local-mean threshold.
WINDOW_MARGIN_SIZES = 1.2
# Half-width of the first-look window around each prediction, in marker sizes: a marker reaches
# 0.71 sizes from its centre, which leaves 0.29 sizes for the prediction's miss (at most 0.25
# on the benchmark clip: 9 px at 36 px markers). A marker not found there (cut by the window's
# edge) is looked for in its whole gate window: one window in six at 0.55 rad per frame.
NEAR_SIZES = 1.0
# Gain of the velocity update (alpha-beta filter, alpha = 1): 0.5 follows a change of speed in a
# couple of frames while halving the centroid noise passed on to the prediction.
VELOCITY_GAIN = 0.5
# A detection whose area differs from the track's by more than this fraction is another blob
# (or a partly occluded marker, whose centroid would be biased): rejected. A blurred 14 px
# cross's thresholded area swings by +-15 % with its orientation (99-129 px^2 measured).
AREA_TOLERANCE = 0.40
# Weight of a new area in the running area of a track.
AREA_GAIN = 0.1
# Spread of the prediction's miss, in marker sizes, for weighing rival candidates (the miss is
# at most 0.25 sizes on the benchmark clip, see NEAR_SIZES).
PREDICTION_SIGMA_SIZES = 0.25
# Cam markers missed by their gates are looked for on their circles about the cam's axis:
# within this fraction of the radius plus one marker size (perspective makes the circles
# ellipses: 1 - cos(15 deg) = 3.4 %), and, given the other marker, within this angle [rad] of
# the direction it keeps from it about the axis.
AXIS_RADIUS_TOLERANCE = 0.08
AXIS_OPPOSITE_TOLERANCE = np.radians(20.0)
# Re-acquisition after loss: squares are searched within this many marker sizes of their last
# position, since followers only slide along their guides.
REACQUIRE_SIZES = 4.0


@dataclass(kw_only=True)
class Track:
    """State of one marker identity."""

    name: str
    kind: str
    x: float
    y: float
    area: float
    size: float
    vx: float = 0.0
    vy: float = 0.0
    misses: int = 0

    def predicted(self) -> tuple[float, float]:
        steps = self.misses + 1
        return self.x + steps * self.vx, self.y + steps * self.vy


class ShapeTracker:
    """Keep the identities of the drawn markers of ``SHAPE_LAYOUT`` from frame to frame.

    Parameters
    ----------
    gate_px : gate radius [px] around the prediction; None sets it to GATE_SIZES marker sizes.
    max_misses : frames a marker may be missing before it is lost and re-acquired.
    """

    def __init__(self, gate_px: float | None = None, max_misses: int = 5) -> None:
        self.gate_px = gate_px
        self.max_misses = max_misses
        self.tracks: dict[str, Track] = {}
        # cam turn per frame [rad, image axes] and the frame count since circle and cross were
        # last both found: the cam markers are predicted by turning about the cam's axis (the
        # cam line's middle until the axis is known)
        self.cam_rate: float | None = None
        self._cam_phase: float | None = None
        self._frames_since_cam = 0
        self._cam_middle = (0.0, 0.0)
        self.axis = CamAxis()
        # posterior of the cam pair (circle, cross) the tracks started from, among the candidate
        # layouts of that frame (equal priors, `_layout_score` as log-likelihood; summed over
        # the layouts that differ in the squares only, which the cam angle does not rest on)
        self.layout_probability = 0.0

    @property
    def initialised(self) -> bool:
        return bool(self.tracks)

    @property
    def lost(self) -> bool:
        """True until initialised, and while a cam marker has been missing too long.

        A follower square missing for long is no reason to search the whole frame: it is
        looked for in its re-acquisition window (REACQUIRE_SIZES around where it was).
        """
        return not self.tracks or any(
            t.misses > self.max_misses for t in self.tracks.values() if t.kind != SQUARE
        )

    def gate(self, track: Track) -> float:
        """Gate radius [px]: wider with every frame missed, but not for a cam marker whose
        prediction the other one gives (`_from_partner`), which is as good as a fresh one."""
        base = self.gate_px if self.gate_px is not None else GATE_SIZES * track.size
        if track.misses and self._from_partner(track) is not None:
            return base
        return base * (1 + track.misses)

    def windows(self, near: bool = False, wide: bool = False) -> list[tuple[float, float, float]]:
        """(x, y, half-width) [px] of the image windows to search in the next frame.

        One window per track, in the order of ``tracks``: the whole gate, or with ``near``
        at most NEAR_SIZES around the prediction (the first look); ``wide`` gives the squares
        the gates of ``match(wide=True)``. A lost square's window is its re-acquisition gate.
        """
        out = []
        for track in self.tracks.values():
            px, py = self.predicted(track)
            gate = self.gate(track)
            if track.kind == SQUARE and track.misses > self.max_misses:
                px, py, gate = track.x, track.y, REACQUIRE_SIZES * track.size
            elif wide and track.kind == SQUARE:
                gate = max(gate, REACQUIRE_SIZES * track.size)
            # a marker reaches 0.71 sizes from its centre; the threshold needs a little margin
            half = gate + WINDOW_MARGIN_SIZES * track.size
            if near:
                half = min(half, NEAR_SIZES * track.size)
            out.append((px, py, half))
        return out

    def initialise(self, detections: Sequence[Detection]) -> bool:
        """Start tracks from one frame holding a circle, a cross and two squares.

        Of the candidates (the INIT_CANDIDATES likeliest of each kind), the set is taken whose
        markers are most alike in size (all are drawn the same size; a hub on the shaft or a
        chance blob is not) and likeliest by class, with both marker lines long enough;
        ``square_0`` is the left one (smaller x), so the datum line runs from the left
        follower to the right one. The posterior of its circle and cross among the sets is kept
        in ``layout_probability``.
        """
        by_kind = {
            kind: sorted((d for d in detections if d.kind == kind), key=lambda d: -d.quality)[
                :INIT_CANDIDATES
            ]
            for kind in (CIRCLE, CROSS, SQUARE)
        }
        if not by_kind[CIRCLE] or not by_kind[CROSS] or len(by_kind[SQUARE]) < 2:
            return False
        best, best_score, scores = None, -np.inf, []
        for circle, cross in itertools.product(by_kind[CIRCLE], by_kind[CROSS]):
            for a, b in itertools.combinations(by_kind[SQUARE], 2):
                score = _layout_score((circle, cross, a, b))
                scores.append((circle, cross, score))
                if score > best_score:
                    best, best_score = (circle, cross, a, b), score
        if best is None:
            return False
        circle, cross, a, b = best
        weights = [(c is circle and x is cross, math.exp(v - best_score)) for c, x, v in scores]
        self.layout_probability = sum(w for same, w in weights if same) / sum(w for _, w in weights)
        left, right = sorted((a, b), key=lambda d: d.x)
        chosen = {"circle": circle, "cross": cross, "square_0": left, "square_1": right}
        self.tracks = {
            name: Track(
                name=name,
                kind=kind,
                x=chosen[name].x,
                y=chosen[name].y,
                area=chosen[name].area,
                size=chosen[name].size,
            )
            for name, kind in SHAPE_LAYOUT
        }
        return True

    def _cost(self, tracks: list[Track], candidates: list[Detection], wide: bool) -> np.ndarray:
        """Distances to the predictions, inf outside the gate or for a foreign area."""
        cost = np.full((len(tracks), len(candidates)), np.inf)
        for i, track in enumerate(tracks):
            px, py = self.predicted(track)
            gate = self.gate(track)
            if track.misses > self.max_misses:  # lost: a square near where it was, a cam
                # marker anywhere, the nearest to where the other one places it (or was)
                if self._from_partner(track) is None:
                    px, py = track.x, track.y
                gate = REACQUIRE_SIZES * track.size if track.kind == SQUARE else np.inf
            elif wide and track.kind == SQUARE:
                gate = max(gate, REACQUIRE_SIZES * track.size)
            for j, det in enumerate(candidates):
                distance = math.hypot(det.x - px, det.y - py)
                area_ok = abs(det.area - track.area) <= AREA_TOLERANCE * track.area
                if distance <= gate and area_ok:
                    cost[i, j] = distance
        return cost

    def update(self, detections: Iterable[Detection]) -> dict[str, Detection | None]:
        """Assign this frame's detections to the tracks and advance them; None marks a miss."""
        matched = self.match(detections)
        self.commit(matched)
        return matched

    def predicted(self, track: Track) -> tuple[float, float]:
        """Position [px] expected in the next frame.

        Circle and cross turn with the cam: one missed while the other was seen is placed by
        it (`_from_partner`); else they are turned by the last turn rate about the cam's axis
        once it is confirmed (`CamAxis.confirmed`), about the middle of the cam line until
        then (a straight-line prediction would miss by r w^2 dt^2 per frame). The squares
        slide along their guides and get the constant-velocity prediction.
        """
        if track.kind not in (CIRCLE, CROSS):
            return track.predicted()
        rigid = self._from_partner(track)
        if rigid is not None:
            return rigid
        if self.cam_rate is None:
            return track.predicted()
        mx, my = self.axis.axis if self.axis.confirmed else self._cam_middle
        turn = self.cam_rate * (track.misses + 1)  # the track's position is misses frames old
        dx, dy = track.x - mx, track.y - my
        cos, sin = math.cos(turn), math.sin(turn)
        return mx + cos * dx - sin * dy, my + sin * dx + cos * dy

    def _from_partner(self, track: Track) -> tuple[float, float] | None:
        """Position [px] of a missing cam marker given by the other one, or None (also for a
        square, which no other marker places).

        The cam is rigid: once its axis is confirmed, a cam marker missed while the other one
        was seen in the last frame is where the cam's turn puts it (`_placed`). Its last
        position, some frames old, turned by the last rate would drift with every frame it
        stays hidden.
        """
        if track.kind not in (CIRCLE, CROSS) or not self.axis.confirmed or track.misses == 0:
            return None
        partner = self.tracks.get("cross" if track.kind == CIRCLE else "circle")
        if partner is None or partner.misses > 0:
            return None
        return self._placed(*self.predicted(partner), seen_is_circle=track.kind != CIRCLE)

    def _placed(self, x: float, y: float, seen_is_circle: bool) -> tuple[float, float]:
        """Where the cam's turn puts the other cam marker [px] given one at (x, y): at its own
        distance from the axis and its constant angle from the one seen."""
        axis = self.axis.axis
        turn = self.axis.separation if seen_is_circle else -self.axis.separation
        phase = math.atan2(y - axis[1], x - axis[0]) + turn
        radius = self.axis.radius(not seen_is_circle)
        return axis[0] + radius * math.cos(phase), axis[1] + radius * math.sin(phase)

    def _cam_line(self, matched: dict[str, Detection | None]) -> tuple[float, ...] | None:
        """(circle x, y, cross x, y) [px] of this frame, the missing end of the cam line put
        by the cam's turn (`_placed`) when one marker was seen and the axis is confirmed; or
        None."""
        circle, cross = matched.get("circle"), matched.get("cross")
        if circle is not None and cross is not None:
            return circle.x, circle.y, cross.x, cross.y
        seen = circle if circle is not None else cross
        if seen is None or not self.axis.confirmed:
            return None
        other = self._placed(seen.x, seen.y, seen_is_circle=seen is circle)
        if seen is circle:
            return seen.x, seen.y, other[0], other[1]
        return other[0], other[1], seen.x, seen.y

    def commit(self, matched: dict[str, Detection | None]) -> None:
        """Advance every track with its match of this frame (None: missing).

        The cam's turn rate follows the cam line, also while one of its markers is hidden
        (the other one and the axis give it); the axis is fitted on frames with both.
        """
        for name, det in matched.items():
            self._advance(self.tracks[name], det)
        line = self._cam_line(matched)
        if line is None:
            self._frames_since_cam += 1
            return
        cx, cy, xx, xy = line
        phase = math.atan2(xy - cy, xx - cx)
        if self._cam_phase is not None and self._frames_since_cam <= self.max_misses:
            step = (phase - self._cam_phase + np.pi) % (2.0 * np.pi) - np.pi
            self.cam_rate = step / (self._frames_since_cam + 1)
        self._cam_phase, self._frames_since_cam = phase, 0
        self._cam_middle = (0.5 * (cx + xx), 0.5 * (cy + xy))
        if matched.get("circle") is not None and matched.get("cross") is not None:
            self.axis.add((cx, cy), (xx, xy))

    def match(
        self, detections: Iterable[Detection], wide: bool = False
    ) -> dict[str, Detection | None]:
        """Assign detections to tracks without changing any state; None marks a miss.

        ``wide`` widens the squares' gates to REACQUIRE_SIZES (for a second look in the whole
        ROI): followers accelerate hard when the cam turns fast, and they are far apart.
        """
        detections = list(detections)
        matched: dict[str, Detection | None] = {name: None for name in self.tracks}
        for kind in (CIRCLE, CROSS, SQUARE):
            tracks = [t for t in self.tracks.values() if t.kind == kind]
            candidates = [d for d in detections if d.kind == kind]
            if not tracks or not candidates:
                continue
            cost = self._cost(tracks, candidates, wide)
            if len(tracks) == 1:  # the assignment of one track is its nearest candidate
                rows, cols = [0], [int(np.argmin(cost[0]))]
            else:
                rows, cols = linear_sum_assignment(np.where(np.isfinite(cost), cost, 1e12))
            for i, j in zip(rows, cols, strict=True):
                if np.isfinite(cost[i, j]):
                    matched[tracks[i].name] = candidates[j]
        if wide and self.axis.axis is not None:
            self._match_on_cam_circles(detections, matched)
        return matched

    def _match_on_cam_circles(
        self, detections: list[Detection], matched: dict[str, Detection | None]
    ) -> None:
        """Find cam markers missed by their gates on their own circles about the cam's axis.

        After a sudden step of the cam the prediction (at the old speed) misses; the marker is
        still at its distance from the axis. Of the candidates of its kind within
        AXIS_RADIUS_TOLERANCE of that distance, the one nearest the predicted phase is taken,
        or, when the other cam marker is known, the one at its usual angle from it.
        """
        axis = self.axis.axis
        for name, kind in (("circle", CIRCLE), ("cross", CROSS)):
            if matched.get(name) is not None or name not in self.tracks:
                continue
            track = self.tracks[name]
            radius = self.axis.radius(kind == CIRCLE)
            tolerance = AXIS_RADIUS_TOLERANCE * radius + track.size
            other = matched.get("cross" if kind == CIRCLE else "circle")
            if other is not None:  # at its constant angle from the other cam marker
                turn = self.axis.separation if kind == CROSS else -self.axis.separation
                want = np.arctan2(other.y - axis[1], other.x - axis[0]) + turn
            else:
                px, py = self.predicted(track)
                want = np.arctan2(py - axis[1], px - axis[0])
            best, best_turn = None, np.inf
            for det in detections:
                if det.kind != kind:
                    continue
                dx, dy = det.x - axis[0], det.y - axis[1]
                if abs(math.hypot(dx, dy) - radius) > tolerance:
                    continue
                if abs(det.area - track.area) > AREA_TOLERANCE * track.area:
                    continue
                turn = abs((np.arctan2(dy, dx) - want + np.pi) % (2.0 * np.pi) - np.pi)
                if turn < best_turn:
                    best, best_turn = det, turn
            if best is not None and (other is None or best_turn <= AXIS_OPPOSITE_TOLERANCE):
                matched[name] = best

    def _advance(self, track: Track, det: Detection | None) -> None:
        if det is None:
            track.misses += 1
            return
        if track.misses > self.max_misses:
            track.vx = track.vy = 0.0  # re-acquired: the old speed says nothing
        else:
            px, py = track.predicted()
            steps = track.misses + 1
            track.vx += VELOCITY_GAIN * (det.x - px) / steps
            track.vy += VELOCITY_GAIN * (det.y - py) / steps
        track.x, track.y, track.misses = det.x, det.y, 0
        track.area += AREA_GAIN * (det.area - track.area)
        track.size += AREA_GAIN * (det.size - track.size)


def _layout_score(markers: tuple[Detection, ...]) -> float:
    """Log-likelihood of (circle, cross, square, square) being the layout; -inf if it cannot be.

    Class posteriors, plus a Gaussian in log size about the set's median (LAYOUT_SIZE_SPREAD):
    the four markers are drawn the same size.
    """
    sizes = np.array([d.size for d in markers])
    size = float(np.median(sizes))
    circle, cross, a, b = markers
    for p, q in ((circle, cross), (a, b)):
        if np.hypot(p.x - q.x, p.y - q.y) < LAYOUT_MIN_SEPARATION * size:
            return -np.inf  # the marker lines need length to give an angle: not this layout
    quality = np.array([max(d.quality, 1e-12) for d in markers])
    spread = np.log(sizes / size) / LAYOUT_SIZE_SPREAD
    return float(np.sum(np.log(quality)) - 0.5 * np.sum(spread**2))


def identity_probability(
    tracker: ShapeTracker, name: str, chosen: Detection, candidates: Iterable[Detection]
) -> float:
    """Probability that ``chosen`` is the marker of track ``name`` and not another candidate.

    Each same-kind candidate inside the track's gate is weighed by a Gaussian likelihood of
    its distance to the prediction, of width PREDICTION_SIGMA_SIZES marker sizes: a lone
    candidate gives 1, two at the same distance 1/2.
    """
    track = tracker.tracks[name]
    px, py = tracker.predicted(track)
    scale = 2.0 * (PREDICTION_SIGMA_SIZES * track.size) ** 2
    gate = tracker.gate(track)
    d_chosen = (chosen.x - px) ** 2 + (chosen.y - py) ** 2
    total = 0.0
    for det in candidates:
        if det.kind != chosen.kind:
            continue
        d = (det.x - px) ** 2 + (det.y - py) ** 2
        if d <= gate * gate or det is chosen:
            total += math.exp(-(d - d_chosen) / scale)
    return float(1.0 / max(total, 1.0))


def dedupe(detections: Iterable[Detection], radius: float = 1.0) -> list[Detection]:
    """Drop detections of the same kind closer than ``radius`` [px] to one already kept."""
    kept: list[Detection] = []
    for det in detections:
        if all(k.kind != det.kind or math.hypot(k.x - det.x, k.y - det.y) >= radius for k in kept):
            kept.append(det)
    return kept
