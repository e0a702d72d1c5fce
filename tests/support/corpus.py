"""Randomized overhead cam clips: the generalisation corpus of the tracker (issue 13, item 6).

Written independently of ``tests/support/render.py`` and of ``vision/``: nothing here is
imported from or tuned on either. Every clip's style is drawn at random from its seed
(``draw_style``), then the clip is drawn frame by frame (``draw_clip``) with OpenCV and numpy and
written with ``cv2.VideoWriter``.

The scene: a base plate (plain, fine texture, linear gradient or mottled low-frequency blobs),
two guide rails on one line through the cam's axis, an elliptic or round cam turning about its
centre with a circle and a cross on its major axis (on opposite sides of the centre, each at its
own distance), two knife-edge followers pushed out along the rails by the cam, a filled or
outlined square on each, an optional hub on the shaft, and now and then a hand (a blob and an
arm) over one marker for 2..8 frames. Light changes across the frame and in time (a gain within
+-15 %), then optical blur, motion blur over the exposure, sensor noise, an optional JPEG pass
and mp4v or MJPG compression. A perspective tilt of up to 15 deg is given by the four reference
points of the cam plane and their image positions (``ClipTruth.reference_plane`` and
``reference_image``), from which ``vision.geometry.homography_from_points`` builds the mapping.

Truth convention (DESIGN.md's, as ``vision/cam_angle.py`` ``ShapeAngleEstimator`` and
``vision/tracking.py`` ``ShapeTracker.initialise`` measure it): ``ClipTruth.angle`` is
the direction of the cross -> circle line minus the direction of the square_0 -> square_1 line,
both measured in the cam plane (plane coordinates in mm, x right, y down like the image, so a
direction (dx, dy) has angle atan2(-dy, dx): positive counter-clockwise as seen in the image),
unwrapped over the clip, starting in (-pi, pi]. ``square_0`` is the left follower (smaller image
x; the datum line is never steeper than RIG_ROTATION_MAX_DEG, so "left" is never ambiguous).

Marker coverage is exact area sampling: every pixel within EDGE_BAND_PX of a marker's edge is
sampled at SUPERSAMPLE x SUPERSAMPLE points mapped through the inverse homography into the cam
plane, where the shape test is exact (a true circle, square or cross, so perspective is exact
too); other pixels are wholly inside or outside. Measured over 180 random markers (all shapes
and styles, 12..40 px): without tilt the centroid of the drawn coverage is the true centre
(``centres``: the image of the marker's plane centre at mid-exposure) to 0.004 px RMS and
0.028 px at most (``test_vision_corpus.py`` ``test_drawn_centroids_match_the_truth`` holds it
to 0.05 px). Under a tilt the drawn shape is the exact projection, whose area centroid is not
the image of the plane centre: 0.08 px RMS, 0.26 px at most at 15 deg (perspective, not error;
``drawn_centres`` gives the centroid of the drawn ink, before blur, for comparison). The truth
angle is always computed from the plane centres.

Sizes: a tilted camera zooms out (by at most 7 %) to keep the whole rig in the frame, and each
marker's printed size varies by +-8 %, so image sizes (``sizes``) reach from about 10.5 to 43 px.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

NAMES = ("circle", "cross", "square_0", "square_1")
CAM_MARKERS = (0, 1)
# Samples per pixel side on the edges of markers: coverage steps of 1/64, centroids within
# 0.03 px (16 gives 0.008 px at five times the cost; 4 gives 0.12 px).
SUPERSAMPLE = 8
# A pixel whose centre is farther than its half-diagonal (0.71 px) from an edge is wholly in or
# out; sampled pixels reach a little beyond that for the scale change inside one marker.
EDGE_BAND_PX = 0.75
# The datum line is within this angle of the image x axis, so "the left follower" is defined.
RIG_ROTATION_MAX_DEG = 30.0
TILT_MAX_DEG = 15.0
MARKER_SIZE_PX = (12.0, 40.0)
# Standard frame sizes and rates of lab cameras; smaller frames weighted up to keep tests fast.
FRAME_RATES = (24.0, 25.0, 30.0, 30.0, 48.0, 50.0, 60.0)


@dataclass(frozen=True, kw_only=True)
class Profile:
    """Frame sizes [px] (with weights) and the duration range [s] clips are drawn from."""

    frame_sizes: tuple[tuple[int, int], ...]
    weights: tuple[float, ...]
    duration_s: tuple[float, float]


# Standard frame sizes of lab cameras; smaller frames weighted up to keep runs short.
FULL = Profile(
    frame_sizes=((480, 360), (640, 480), (800, 600), (960, 540), (1024, 576), (1280, 720)),
    weights=(3, 4, 2, 2, 1, 1),
    duration_s=(1.5, 4.0),
)
# The test's corpus: the same styles on frames up to 800x600 and 1.5..2.5 s, so 30 clips
# are drawn and tracked in about a minute on two cores.
QUICK = Profile(
    frame_sizes=((480, 360), (640, 480), (800, 600)),
    weights=(1, 2, 1),
    duration_s=(1.5, 2.5),
)
# Fastest cam turn drawn [rad per frame]: at 0.3 rad a marker 100 px from the axis moves 30 px.
MAX_TURN_PER_FRAME = 0.3
MAX_TURN_RATE = 4.0 * np.pi  # [rad/s] 2 turns per second, whatever the frame rate
LIGHT_MAX = 0.15  # largest change of the light's gain, across the frame plus in time
NOISE_SIGMA = (0.3, 6.0)  # [grey levels] a real sensor never repeats its noise exactly
BLUR_SIGMA = (0.0, 1.2)  # [px]
# A pixel covered by the hand beyond this fraction of the marker's area makes it occluded.
OCCLUDED_FRACTION = 0.005
MOTION_SUBSTEP_PX = 1.0  # motion blur: one drawing per this much travel during the exposure
BODY_SUBSTEPS = 4  # the cam's and followers' bodies are drawn at most this often per exposure


@dataclass(frozen=True, kw_only=True)
class ClipStyle:
    """Everything drawn at random for one clip (lengths in image px at the cam centre)."""

    width: int  # [px]
    height: int  # [px]
    fps: float  # [1/s]
    frames: int
    background: str  # plain | texture | gradient | mottled
    background_level: float  # [grey]
    background_amplitude: float  # [grey] texture std, gradient half-range or blob amplitude
    light_across: float  # [1] gain change across the frame (edge to centre)
    light_in_time: float  # [1] gain change in time
    noise_sigma: float  # [grey]
    blur_sigma: float  # [px]
    exposure: float  # [1] fraction of the frame period the shutter is open
    jpeg_quality: int | None
    codec: str  # mp4v | MJPG
    marker_size_px: float  # [px] circle diameter, square side, cross span
    circle_outlined: bool
    square_outlined: bool
    outline_fraction: float  # [1] ring / outline width over the marker size
    cross_arm_fraction: float  # [1] cross arm width over its span
    ink_level: float  # [grey]
    cam_level: float  # [grey]
    follower_level: float  # [grey]
    hub: bool
    follower_length: float  # [marker sizes] follower body from its tip
    semi_major_px: float  # [px]
    axis_ratio: float  # [1] minor / major semi-axis (1: round cam)
    offset_px: float  # [px] profile centre from the axis of rotation, towards the circle
    circle_radius_px: float  # [px] circle centre from the cam centre, along the major axis
    cross_radius_px: float  # [px] cross centre from the cam centre, on the other side
    rig_rotation_deg: float  # [deg] datum line against the image x axis
    tilt_deg: float  # [deg]
    tilt_axis_deg: float  # [deg]
    motion: tuple[str, ...]  # the angle history's segments, in order
    occlusions: tuple[tuple[int, int, str], ...]  # (first, last frame, marker)

    def describe(self) -> str:
        """One line for reports: what might limit a tracker on this clip."""
        shapes = (
            f"circle {'ring' if self.circle_outlined else 'disc'}, "
            f"square {'outline' if self.square_outlined else 'filled'}, "
            f"cross arm {self.cross_arm_fraction:.2f}"
        )
        return (
            f"{self.width}x{self.height}@{self.fps:g} {self.codec}"
            f"{'' if self.jpeg_quality is None else f'+jpeg{self.jpeg_quality}'}, "
            f"{self.background} bg {self.background_level:.0f}+-{self.background_amplitude:.0f}, "
            f"ink {self.ink_level:.0f} on cam {self.cam_level:.0f} / follower "
            f"{self.follower_level:.0f}, {self.marker_size_px:.1f} px ({shapes}), cam "
            f"{'round' if self.axis_ratio == 1 else f'b/a {self.axis_ratio:.2f}'}"
            f"{f' eccentric {self.offset_px:.0f} px' if self.offset_px else ''}, noise "
            f"{self.noise_sigma:.1f}, blur {self.blur_sigma:.2f} px, light "
            f"{self.light_across:+.2f}/{self.light_in_time:+.2f}, tilt {self.tilt_deg:.1f} deg, "
            f"motion {'+'.join(self.motion)}, occlusions {len(self.occlusions)}"
            f"{', hub' if self.hub else ''}"
        )


@dataclass(frozen=True, kw_only=True)
class ClipTruth:
    """What was drawn, per frame (frame i is exposed around time i / fps)."""

    path: Path
    seed: int
    style: ClipStyle
    time: np.ndarray  # (n,) [s]
    angle: np.ndarray  # (n,) [rad] circle -> cross against square_0 -> square_1, cam plane
    names: tuple[str, ...]  # marker order of the arrays below: NAMES
    centres: np.ndarray  # (n, 4, 2) [px] image of each marker's plane centre, mid-exposure
    # (n, 4, 2) [px] centroid of the drawn ink (before blur and hand): what an ideal centroid
    # measures; differs from ``centres`` by perspective (up to 0.26 px at 15 deg and 40 px)
    drawn_centres: np.ndarray
    plane_centres: np.ndarray  # (n, 4, 2) [mm] in the cam plane (x right, y down)
    sizes: np.ndarray  # (n, 4) [px] marker size in the image (perspective included)
    visible: np.ndarray  # (n, 4) bool: wholly inside the frame and not occluded
    occluded: np.ndarray  # (n, 4) bool: the hand covers part of the marker
    smear: np.ndarray  # (n, 4) [px] travel of the marker's centre during the exposure
    reference_plane: np.ndarray  # (4, 2) [mm] cam-plane points ...
    reference_image: np.ndarray  # (4, 2) [px] ... and where they are in the image
    plane_to_image: np.ndarray = field(repr=False)  # (3, 3) homography [mm -> px]

    @property
    def cam_visible(self) -> np.ndarray:
        """Frames in which both cam markers are visible (the angle is measurable)."""
        return self.visible[:, 0] & self.visible[:, 1]

    @property
    def effective_blur(self) -> np.ndarray:
        """(n,) [px] optical blur sigma combined with the cam markers' motion smear."""
        smear = np.max(self.smear[:, list(CAM_MARKERS)], axis=1)
        return np.hypot(self.style.blur_sigma, smear / np.sqrt(12.0))

    @property
    def clean(self) -> np.ndarray:
        """Frames with every marker visible, nothing occluded, and blur <= 0.6 px."""
        return self.visible.all(axis=1) & ~self.occluded.any(axis=1) & (self.effective_blur <= 0.6)

    @property
    def tilted(self) -> bool:
        return self.style.tilt_deg > 0.0


# -- the angle history ------------------------------------------------------------------------


def _ease(u: np.ndarray) -> np.ndarray:
    """0 -> 1 with zero rate at both ends; peak rate 2 (per unit of u)."""
    u = np.clip(u, 0.0, 1.0)
    return u - np.sin(2.0 * np.pi * u) / (2.0 * np.pi)


@dataclass(frozen=True)
class _Segment:
    kind: str
    start: float  # [s]
    duration: float  # [s]
    begin: float  # [rad]
    change: float  # [rad] (amplitude for an oscillation)
    frequency: float = 0.0  # [Hz]

    def at(self, t: np.ndarray) -> np.ndarray:
        u = (t - self.start) / self.duration
        if self.kind == "rest":
            return np.full_like(t, self.begin)
        if self.kind == "oscillation":
            phase = 2.0 * np.pi * self.frequency * (t - self.start)
            return self.begin + self.change * np.sin(phase)
        return self.begin + self.change * _ease(u)

    @property
    def end(self) -> float:
        if self.kind == "rest":
            return self.begin
        if self.kind == "oscillation":
            return self.begin + self.change * np.sin(2 * np.pi * self.frequency * self.duration)
        return self.begin + self.change


def _draw_history(rng: np.random.Generator, total: float, fps: float) -> list[_Segment]:
    """Rests, ramps, steps, oscillations and (for some clips) whole turns, filling ``total``."""
    rate = min(MAX_TURN_PER_FRAME * fps, MAX_TURN_RATE)
    segments: list[_Segment] = []
    t, angle = 0.0, float(rng.uniform(-np.pi, np.pi))
    spins = rng.random() < 0.25
    while t < total:
        kinds = ["rest", "ramp", "step", "oscillation"] + (["turns"] * 2 if spins else [])
        kind = str(rng.choice(kinds))
        sign = float(rng.choice([-1.0, 1.0]))
        if kind == "rest":
            seg = _Segment(kind, t, float(rng.uniform(0.15, 0.8)), angle, 0.0)
        elif kind == "oscillation":
            amplitude = float(np.radians(rng.uniform(3.0, 40.0)))
            frequency = float(rng.uniform(0.5, 3.0))
            frequency = min(frequency, rate / (2 * np.pi * amplitude))
            half_periods = int(rng.integers(1, 5))
            duration = half_periods / (2 * frequency)  # back where it started
            seg = _Segment(kind, t, duration, angle, sign * amplitude, frequency)
        else:
            change = {
                "ramp": np.radians(rng.uniform(10.0, 120.0)),
                "step": np.radians(rng.uniform(5.0, 90.0)),
                "turns": 2 * np.pi * rng.integers(1, 4),
            }[kind]
            wanted = {
                "ramp": rng.uniform(0.3, 1.5),
                "step": rng.integers(2, 7) / fps,
                "turns": 0.0,
            }[kind]
            duration = max(float(wanted), 2.0 * change / rate)  # peak rate of _ease is 2
            seg = _Segment(kind, t, duration, angle, sign * float(change))
        segments.append(seg)
        t, angle = t + seg.duration, seg.end
    return segments


def _history_at(segments: list[_Segment], t: np.ndarray) -> np.ndarray:
    out = np.empty_like(t)
    starts = np.array([s.start for s in segments])
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)
    for i, seg in enumerate(segments):
        sel = index == i
        out[sel] = seg.at(t[sel])
    return out


# -- camera and rig geometry ------------------------------------------------------------------


def _direction(angle: np.ndarray) -> np.ndarray:
    """Unit vector (..., 2) of an angle counter-clockwise as seen, y down."""
    return np.stack([np.cos(angle), -np.sin(angle)], axis=-1)


@dataclass(frozen=True, kw_only=True)
class _Rig:
    """The rig in the cam plane [mm] and the camera's plane -> image homography."""

    scale: float  # [px/mm] at the cam centre without tilt
    homography: np.ndarray  # plane [mm] -> image [px]
    datum: float  # [rad] datum direction in the plane
    semi_major: float  # [mm]
    semi_minor: float  # [mm]
    offset: float  # [mm] profile centre from the axis of rotation along the major axis
    circle_radius: float  # [mm]
    cross_radius: float  # [mm]
    follower_length: float  # [mm]
    follower_width: float  # [mm]
    square_offset: float  # [mm] square centre beyond the follower's tip
    marker_sizes: np.ndarray  # (4,) [mm]
    segments: list[_Segment]

    def cam_angle(self, t: np.ndarray) -> np.ndarray:
        """Major axis (towards the circle) against the datum [rad]."""
        return _history_at(self.segments, t)

    def contact(self, alpha: np.ndarray, side: float) -> np.ndarray:
        """Distance [mm] from the axis of rotation to a knife-edge follower's tip on the datum
        line, on the ``side`` (+1: square_1's, -1: square_0's) of the axis.

        In the cam's frame (x along the major axis) the follower's ray has direction
        side * (cos alpha, -sin alpha); its exit from the offset ellipse solves a quadratic.
        """
        a, b, e = self.semi_major, self.semi_minor, self.offset
        wx, wy = side * np.cos(alpha), -side * np.sin(alpha)  # datum direction, cam frame
        qa = (wx / a) ** 2 + (wy / b) ** 2
        qb = -2.0 * wx * e / a**2
        qc = (e / a) ** 2 - 1.0  # < 0: the axis is inside the cam
        return (-qb + np.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)

    def poses(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Marker centres (len(t), 4, 2) [mm] and orientations (len(t), 4) [rad] at times t."""
        alpha = self.cam_angle(t)
        major = _direction(self.datum + alpha)
        datum = _direction(np.full_like(t, self.datum))
        left = (self.contact(alpha, -1.0) + self.square_offset)[:, None]
        right = (self.contact(alpha, 1.0) + self.square_offset)[:, None]
        centres = np.stack(
            [
                self.circle_radius * major,
                -self.cross_radius * major,
                -left * datum,
                right * datum,
            ],
            axis=1,
        )
        orient = np.stack([self.datum + alpha] * 2 + [np.full_like(t, self.datum)] * 2, axis=1)
        return centres, orient

    def to_image(self, points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, dtype=np.float64)
        h = self.homography
        w = pts[..., 0] * h[2, 0] + pts[..., 1] * h[2, 1] + h[2, 2]
        x = (pts[..., 0] * h[0, 0] + pts[..., 1] * h[0, 1] + h[0, 2]) / w
        y = (pts[..., 0] * h[1, 0] + pts[..., 1] * h[1, 1] + h[1, 2]) / w
        return np.stack([x, y], axis=-1)

    def local_scale(self, points: np.ndarray) -> np.ndarray:
        """Image px per plane mm at plane points (square root of the Jacobian determinant)."""
        h = self.homography
        pts = np.asarray(points, dtype=np.float64)
        w = pts[..., 0] * h[2, 0] + pts[..., 1] * h[2, 1] + h[2, 2]
        return np.sqrt(np.abs(np.linalg.det(h)) / np.abs(w) ** 3)


def _camera_homography(
    *, scale: float, focal: float, tilt: float, axis: float, principal: tuple[float, float]
) -> np.ndarray:
    """Plane [mm] -> image [px] for a camera that looks at the cam centre from ``tilt`` off
    the normal (about an in-plane ``axis``), ``focal`` px, ``scale`` px/mm at zero tilt."""
    distance = focal / scale  # [mm] camera to the cam centre
    rotation, _ = cv2.Rodrigues(np.array([np.cos(axis), np.sin(axis), 0.0]) * tilt)
    k = np.array([[focal, 0.0, principal[0]], [0.0, focal, principal[1]], [0.0, 0.0, 1.0]])
    # camera frame x right, y down (as the plane's axes), z towards the plane: no mirror
    extrinsic = np.column_stack([rotation[:, 0], rotation[:, 1], [0.0, 0.0, distance]])
    h = k @ extrinsic
    return h / h[2, 2]


# -- drawing ----------------------------------------------------------------------------------


def _shape_field(kind: str, u: np.ndarray, v: np.ndarray, half: float, style: ClipStyle):
    """A signed field (< 0 inside, |field| <= distance to the edge) [mm] of a marker shape."""
    if kind == "disc":
        return np.hypot(u, v) - half
    if kind == "circle":
        rho = np.hypot(u, v)
        if style.circle_outlined:
            return np.maximum(rho - half, half * (1 - 2 * style.outline_fraction) - rho)
        return rho - half
    if kind == "cross":
        arm = style.cross_arm_fraction * half  # half-width of an arm
        bar_u = np.maximum(np.abs(u) - half, np.abs(v) - arm)
        bar_v = np.maximum(np.abs(u) - arm, np.abs(v) - half)
        return np.minimum(bar_u, bar_v)
    outer = np.maximum(np.abs(u), np.abs(v)) - half
    if style.square_outlined:
        inner = half * (1 - 2 * style.outline_fraction)
        return np.maximum(outer, inner - np.maximum(np.abs(u), np.abs(v)))
    return outer


def _to_plane(inverse: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
    w = inverse[2, 0] * x + inverse[2, 1] * y + inverse[2, 2]
    return (
        (inverse[0, 0] * x + inverse[0, 1] * y + inverse[0, 2]) / w,
        (inverse[1, 0] * x + inverse[1, 1] * y + inverse[1, 2]) / w,
    )


def marker_coverage(
    *,
    kind: str,
    centre: np.ndarray,
    orientation: float | np.ndarray,
    size: float,
    style: ClipStyle,
    rig: _Rig,
    box: tuple[int, int, int, int],
    supersample: int = SUPERSAMPLE,
) -> np.ndarray:
    """Fraction of each pixel of ``box`` (x0, y0, w, h) covered by one marker [1].

    ``centre`` [mm] (2,) or (k, 2) with ``orientation`` [rad] () or (k,): the mean coverage
    over k poses (motion blur). Pixel (x, y) spans [x - 0.5, x + 0.5) (OpenCV's moments put
    its mass at x). Pixels near an edge are sampled supersample^2 times in the cam plane,
    where the shape test is exact.
    """
    x0, y0, w, h = box
    centres = np.asarray(centre, np.float64).reshape(-1, 2)
    d = _direction(np.asarray(orientation, np.float64).reshape(-1))  # (k, 2)
    inverse = np.linalg.inv(rig.homography)
    half = size / 2.0
    cx, cy = (centres[:, i].reshape(-1, 1, 1) for i in (0, 1))
    ux, uy = (d[:, i].reshape(-1, 1, 1) for i in (0, 1))

    def field(px: np.ndarray, py: np.ndarray, pose: slice | np.ndarray) -> np.ndarray:
        dx, dy = px - cx[pose], py - cy[pose]
        u, v = dx * ux[pose] + dy * uy[pose], dy * ux[pose] - dx * uy[pose]
        return _shape_field(kind, u, v, half, style)

    ys, xs = np.mgrid[y0 : y0 + h, x0 : x0 + w].astype(np.float64)
    px, py = _to_plane(inverse, xs, ys)
    values = field(px[None], py[None], slice(None))  # (k, h, w)
    coverage = (values < 0).astype(np.float64)
    band = EDGE_BAND_PX / (0.95 * float(rig.local_scale(centres.mean(axis=0))))
    edge = np.abs(values) < band
    if edge.any():
        pose, row, col = np.nonzero(edge)
        offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
        ox, oy = (o.ravel()[None, :] for o in np.meshgrid(offsets, offsets))
        sx, sy = _to_plane(inverse, xs[row, col][:, None] + ox, ys[row, col][:, None] + oy)
        inside = field(sx[:, None], sy[:, None], pose)[:, 0] < 0  # (edge pixels, samples)
        coverage[pose, row, col] = inside.mean(axis=1)
    return coverage.mean(axis=0)


def _polygon_coverage(points: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    """Anti-aliased coverage [1] of a filled polygon (image px) on the patch ``box``."""
    mask = np.zeros((box[3], box[2]), np.uint8)
    shift = 4
    points = np.asarray(points) - np.array(box[:2])
    pts = np.round(points * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(mask, [pts], 255, lineType=cv2.LINE_AA, shift=shift)
    return mask.astype(np.float32) / 255.0


def _over(canvas: np.ndarray, coverage: np.ndarray, level: float | np.ndarray) -> None:
    canvas *= 1.0 - coverage
    canvas += coverage * level


def _lowpass_noise(rng: np.random.Generator, shape: tuple[int, int], sigma: float) -> np.ndarray:
    noise = rng.standard_normal(shape).astype(np.float32)
    noise = cv2.GaussianBlur(noise, (0, 0), sigma)
    return noise / max(float(noise.std()), 1e-9)


def _background(rng: np.random.Generator, style: ClipStyle) -> np.ndarray:
    shape = (style.height, style.width)
    base = np.full(shape, style.background_level, np.float32)
    amp = style.background_amplitude
    if style.background == "texture":
        base += amp * _lowpass_noise(rng, shape, float(rng.uniform(0.6, 2.0)))
    elif style.background == "gradient":
        ys, xs = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float32)
        theta = rng.uniform(0, 2 * np.pi)
        ramp = np.cos(theta) * (xs - shape[1] / 2) + np.sin(theta) * (ys - shape[0] / 2)
        base += amp * ramp / np.abs(ramp).max()
    elif style.background == "mottled":
        blobs = _lowpass_noise(rng, shape, float(rng.uniform(15.0, 60.0)))
        base += amp * blobs / np.percentile(np.abs(blobs), 99)
    # every surface has some fine grain
    base += float(rng.uniform(0.0, 3.0)) * _lowpass_noise(rng, shape, 0.7)
    return base


def _rectangle(centre: np.ndarray, along: np.ndarray, length: float, width: float) -> np.ndarray:
    """Corners (4, 2) of a rectangle from ``centre`` reaching ``length`` along ``along``."""
    across = np.array([-along[1], along[0]])
    a, b = centre, centre + length * along
    return np.array(
        [
            a + width / 2 * across,
            b + width / 2 * across,
            b - width / 2 * across,
            a - width / 2 * across,
        ]
    )


def draw_style(rng: np.random.Generator, profile: Profile = FULL) -> ClipStyle:
    """Draw one clip's style at random (see the module docstring for the ranges)."""
    weights = np.array(profile.weights, float)
    width, height = profile.frame_sizes[rng.choice(len(weights), p=weights / weights.sum())]
    fps = float(rng.choice(FRAME_RATES))
    frames = int(round(rng.uniform(*profile.duration_s) * fps))
    background = str(rng.choice(["plain", "texture", "gradient", "mottled"]))
    amplitude = {
        "plain": 0.0,
        "texture": rng.uniform(4.0, 14.0),
        "gradient": rng.uniform(10.0, 30.0),
        "mottled": rng.uniform(10.0, 25.0),
    }[background]
    across = rng.uniform(0.0, LIGHT_MAX)
    in_time = rng.uniform(0.0, LIGHT_MAX - across) * rng.choice([-1.0, 1.0])
    # the layout must fit the frame: the cam's extent plus the followers along the datum
    follower_length = rng.uniform(2.2, 3.5)  # [marker sizes]
    rotation = rng.uniform(-RIG_ROTATION_MAX_DEG, RIG_ROTATION_MAX_DEG)
    beta = np.radians(rotation)
    # room along the datum for cam + follower, within the frame's half-width and half-height
    reach = min(0.42 * width / np.cos(beta), 0.42 * height / max(abs(np.sin(beta)), 1e-3))
    # cam markers: separation >= 3.5 sizes needs a >= 2.65 sizes; followers add 1 + length
    # round cams turn off their centre (eccentrics), elliptic ones mostly about it
    round_cam = rng.random() < 0.25
    eccentric = float(rng.uniform(0.1, 0.25)) if round_cam or rng.random() < 0.3 else 0.0
    spread = (1.0 + eccentric) / (1.0 - eccentric)  # the cam reaches a (1 + e) from the axis
    sizes_per_a = 2.65 / (1.0 - eccentric)
    largest = min(
        MARKER_SIZE_PX[1],
        reach / (sizes_per_a * spread + follower_length + 1.0),
        0.4 * height / (sizes_per_a * spread),
    )
    size = float(rng.uniform(MARKER_SIZE_PX[0], max(largest, MARKER_SIZE_PX[0])))
    a_min = sizes_per_a * size
    a_max = min(reach - (follower_length + 1.0) * size, 0.4 * height) / (1.0 + eccentric)
    semi_major = float(rng.uniform(a_min, max(a_min, a_max)))
    offset = eccentric * semi_major
    margin = 0.9 * size  # a marker's half-diagonal with room
    low = max(1.75 * size, 0.45 * semi_major)
    circle_radius = rng.uniform(low, semi_major + offset - margin)
    cross_radius = rng.uniform(low, max(low, semi_major - offset - margin))
    cam_level = rng.uniform(130.0, 215.0)
    contrast = rng.uniform(55.0, min(cam_level - 8.0, 170.0))
    ink = cam_level - contrast
    follower_level = rng.uniform(max(130.0, ink + 55.0), 215.0)
    occlusions = []
    for _ in range(int(rng.choice([0, 1, 2], p=[0.3, 0.5, 0.2]))):
        length = int(rng.integers(2, 9))
        first = int(rng.integers(3, max(frames - length - 3, 4)))
        occlusions.append((first, first + length - 1, str(rng.choice(NAMES))))
    tilted = rng.random() < 0.7
    return ClipStyle(
        width=int(width),
        height=int(height),
        fps=fps,
        frames=frames,
        background=background,
        background_level=float(rng.uniform(50.0, 190.0)),
        background_amplitude=float(amplitude),
        light_across=float(across),
        light_in_time=float(in_time),
        noise_sigma=float(rng.uniform(*NOISE_SIGMA)),
        blur_sigma=float(rng.uniform(*BLUR_SIGMA)),
        exposure=float(rng.uniform(0.05, 0.6)),
        jpeg_quality=int(rng.integers(60, 96)) if rng.random() < 0.5 else None,
        codec="mp4v" if rng.random() < 0.75 else "MJPG",
        marker_size_px=size,
        circle_outlined=bool(rng.random() < 0.3),
        square_outlined=bool(rng.random() < 0.3),
        outline_fraction=float(rng.uniform(0.15, 0.25)),
        cross_arm_fraction=float(rng.uniform(0.25, 1.0 / 3.0)),
        ink_level=float(ink),
        cam_level=float(cam_level),
        follower_level=float(follower_level),
        hub=bool(rng.random() < 0.5),
        follower_length=float(follower_length),
        semi_major_px=semi_major,
        axis_ratio=1.0 if round_cam else float(rng.uniform(0.6, 0.95)),
        offset_px=float(offset),
        circle_radius_px=float(circle_radius),
        cross_radius_px=float(cross_radius),
        rig_rotation_deg=float(rotation),
        tilt_deg=float(rng.uniform(2.0, TILT_MAX_DEG)) if tilted else 0.0,
        tilt_axis_deg=float(rng.uniform(0.0, 360.0)),
        motion=(),
        occlusions=tuple(occlusions),
    )


def _layout_extent(rig: _Rig) -> np.ndarray:
    """Plane points [mm] that bound everything the rig ever covers."""
    turn = np.linspace(0, 2 * np.pi, 73)
    cam = (rig.semi_major + rig.offset) * _direction(turn)
    datum = _direction(np.array(rig.datum))
    out = []
    for sign in (-1.0, 1.0):
        start = sign * datum * (rig.semi_major + rig.offset)
        out.append(_rectangle(start, sign * datum, rig.follower_length, rig.follower_width))
    return np.vstack([cam, *out])


def _build_rig(rng: np.random.Generator, style: ClipStyle) -> tuple[_Rig, list[_Segment]]:
    """The rig of ``style``; a tilted camera zooms out until the whole rig is in the frame."""
    scale = float(rng.uniform(2.0, 8.0))  # [px/mm]
    focal = float(style.width * rng.uniform(0.8, 2.0))
    principal = (
        style.width / 2 + rng.uniform(-0.03, 0.03) * style.width,
        style.height / 2 + rng.uniform(-0.03, 0.03) * style.height,
    )
    size_mm = style.marker_size_px / scale
    segments = _draw_history(rng, style.frames / style.fps + 1.0, style.fps)
    rig = _Rig(
        scale=scale,
        homography=np.eye(3),
        datum=float(np.radians(style.rig_rotation_deg)),
        semi_major=style.semi_major_px / scale,
        semi_minor=style.semi_major_px * style.axis_ratio / scale,
        offset=style.offset_px / scale,
        circle_radius=style.circle_radius_px / scale,
        cross_radius=style.cross_radius_px / scale,
        follower_length=size_mm * style.follower_length,
        follower_width=size_mm * float(rng.uniform(1.4, 2.0)),
        square_offset=size_mm * float(rng.uniform(0.95, 1.3)),
        marker_sizes=size_mm * rng.uniform(0.92, 1.08, size=4),
        segments=segments,
    )
    margin = 0.04 * min(style.width, style.height)
    zoom = 1.0
    for _ in range(40):
        homography = _camera_homography(
            scale=scale * zoom,
            focal=focal,
            tilt=np.radians(style.tilt_deg),
            axis=np.radians(style.tilt_axis_deg),
            principal=principal,
        )
        rig = replace(rig, homography=homography, scale=scale * zoom)
        corners = rig.to_image(_layout_extent(rig))
        if (
            corners.min() >= margin
            and corners[:, 0].max() <= style.width - margin
            and corners[:, 1].max() <= style.height - margin
        ):
            break
        zoom *= 0.97
    return rig, segments


def draw_random_marker(
    rng: np.random.Generator, *, tilt_deg: float | None = None
) -> tuple[np.ndarray, tuple[int, int, int, int], np.ndarray]:
    """One marker of a random clip style, kind and pose, alone: (coverage [1] on the patch
    ``box`` (x0, y0, w, h) [px], box, image of its plane centre [px]). ``tilt_deg`` overrides
    the style's tilt. For checking the drawing itself."""
    style = draw_style(rng)
    style = replace(
        style,
        tilt_deg=style.tilt_deg if tilt_deg is None else float(tilt_deg),
        circle_outlined=bool(rng.random() < 0.5),
        square_outlined=bool(rng.random() < 0.5),
    )
    rig, _ = _build_rig(rng, style)
    centre = rng.uniform(-0.3, 0.3, 2) * np.array([style.width, style.height]) / rig.scale
    image = rig.to_image(centre)
    size = style.marker_size_px / rig.scale
    box = _marker_box(image[None], 0.75 * size * float(rig.local_scale(centre)) + 2.0)
    coverage = marker_coverage(
        kind=str(rng.choice(["circle", "cross", "square"])),
        centre=centre,
        orientation=float(rng.uniform(-np.pi, np.pi)),
        size=size,
        style=style,
        rig=rig,
        box=box,
    )
    return coverage, box, image


def _hand(rng: np.random.Generator, target: np.ndarray, size: float, shape: tuple[int, int]):
    """A hand over ``target`` [px]: a palm, two finger blobs and an arm to the nearest edge."""
    height, width = shape
    palm = target + rng.uniform(-0.25, 0.25, 2) * size
    edges = np.array([palm[0], width - palm[0], palm[1], height - palm[1]])
    to_edge = [np.array([-1.0, 0]), np.array([1.0, 0]), np.array([0, -1.0]), np.array([0, 1.0])]
    arm_dir = to_edge[int(np.argmin(edges))]
    ellipses = [(palm, rng.uniform(1.3, 2.0, 2) * size, rng.uniform(0, 180))]
    for _ in range(2):
        finger = palm - arm_dir * size * rng.uniform(1.0, 1.8) + rng.normal(0, 0.5, 2) * size
        ellipses.append((finger, rng.uniform(0.35, 0.6, 2) * size, rng.uniform(0, 180)))
    arm_far = palm + arm_dir * max(width, height)
    return {
        "ellipses": ellipses,
        "arm": (palm, arm_far, float(rng.uniform(1.2, 2.0) * size)),
        "level": float(rng.uniform(120.0, 210.0)),
        "drift": rng.normal(0.0, 0.15, 2) * size,  # [px per frame]
    }


def _hand_coverage(hand: dict, step: int, shape: tuple[int, int]) -> np.ndarray:
    mask = np.zeros(shape, np.uint8)
    shift = 4
    move = hand["drift"] * step
    for centre, axes, tilt in hand["ellipses"]:
        c = tuple(int(round(v * 16)) for v in centre + move)
        a = tuple(int(round(v * 16)) for v in axes)
        cv2.ellipse(mask, c, a, tilt, 0, 360, 255, -1, cv2.LINE_AA, shift)
    start, end, width = hand["arm"]
    along = (end - start) / np.hypot(*(end - start))
    corners = _rectangle(start + move, along, float(np.hypot(*(end - start))), width)
    pts = np.round(corners * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(mask, [pts], 255, lineType=cv2.LINE_AA, shift=shift)
    return mask.astype(np.float32) / 255.0


def _marker_box(centres_px: np.ndarray, reach_px: float) -> tuple[int, int, int, int]:
    lo = np.floor(centres_px.min(axis=0) - reach_px).astype(int)
    hi = np.ceil(centres_px.max(axis=0) + reach_px).astype(int)
    return int(lo[0]), int(lo[1]), int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1)


def _write_frames(path: Path, style: ClipStyle):
    fourcc = cv2.VideoWriter_fourcc(*style.codec)
    # a grey camera: the codec stores the frame as luma (its chroma is flat)
    size = (style.width, style.height)
    writer = cv2.VideoWriter(str(path), fourcc, style.fps, size, isColor=False)
    if not writer.isOpened():
        raise RuntimeError(f"{path}: OpenCV cannot write {style.codec} video")
    return writer


def draw_clip(path: str | Path, seed: int, profile: Profile = FULL) -> ClipTruth:
    """Draw the clip of ``seed`` to ``path`` and return its truth.

    ``path``'s suffix is replaced by .mp4 (mp4v) or .avi (MJPG) as the drawn codec asks; the
    truth's ``path`` is the file written.
    """
    rng = np.random.default_rng(seed)
    style = draw_style(rng, profile)
    rig, segments = _build_rig(rng, style)
    style = ClipStyle(**{**style.__dict__, "motion": tuple(s.kind for s in segments)})
    path = Path(path).with_suffix(".mp4" if style.codec == "mp4v" else ".avi")
    shape = (style.height, style.width)
    n = style.frames
    times = np.arange(n) / style.fps
    exposure = style.exposure / style.fps

    plane, orient = rig.poses(times)
    centres = rig.to_image(plane)
    sizes = rig.marker_sizes[None, :] * rig.local_scale(plane)
    # travel during the exposure, from positions at its two ends
    before, _ = rig.poses(times - exposure / 2)
    after, _ = rig.poses(times + exposure / 2)
    smear = np.hypot(*np.moveaxis(rig.to_image(after) - rig.to_image(before), -1, 0))

    cam_outline = np.linspace(0, 2 * np.pi, 181)[:-1]
    base = _background(rng, style)
    datum = _direction(np.array(rig.datum))
    rail_level = float(np.clip(style.background_level + rng.uniform(-40.0, 40.0), 20.0, 230.0))
    for sign in (-1.0, 1.0):
        start = sign * datum * min(rig.semi_minor, rig.semi_major - rig.offset) * 0.9
        rail = _rectangle(start, sign * datum, 4.0 * rig.semi_major, rig.follower_width * 1.3)
        box = _marker_box(rig.to_image(rail), 2.0)
        _paste(base, _polygon_coverage(rig.to_image(rail), box), box, rail_level)
    hub_size = float(rig.marker_sizes.mean() * rng.uniform(0.3, 0.6))
    hub_level = float(rng.uniform(20.0, 90.0))
    hub_box = _marker_box(rig.to_image(np.zeros((1, 2))), hub_size * rig.scale)
    hub_cov = marker_coverage(
        kind="disc",
        centre=np.zeros(2),
        orientation=0.0,
        size=hub_size,
        style=style,
        rig=rig,
        box=hub_box,
    )

    # fixed patches holding each moving body over the whole clip
    outer = rig.semi_major + rig.offset  # farthest reach of the cam from its axis
    cam_box = _marker_box(rig.to_image(outer * _direction(cam_outline)), 2.0)
    follower_boxes = []
    for sign in (-1.0, 1.0):
        nearest = min(rig.semi_minor, rig.semi_major - rig.offset)
        sweep = _rectangle(
            sign * datum * nearest,
            sign * datum,
            outer - nearest + rig.follower_length,
            rig.follower_width,
        )
        follower_boxes.append(_marker_box(rig.to_image(sweep), 2.0))

    hands = {}
    for first, last, name in style.occlusions:
        target = centres[first, NAMES.index(name)]
        hands[(first, last)] = _hand(rng, target, float(sizes[first].mean()), shape)

    ys, xs = np.mgrid[0 : style.height, 0 : style.width].astype(np.float32)
    light_dir = rng.uniform(0, 2 * np.pi)
    ramp = np.cos(light_dir) * (xs - style.width / 2) + np.sin(light_dir) * (ys - style.height / 2)
    ramp /= np.abs(ramp).max()
    light_freq, light_phase = rng.uniform(0.2, 1.5), rng.uniform(0, 2 * np.pi)
    sway_freq = rng.uniform(0.1, 0.8)

    visible = np.zeros((n, 4), bool)
    occluded = np.zeros((n, 4), bool)
    drawn = np.zeros((n, 4, 2))
    noise = np.empty(shape, np.float32)
    cv2.setRNGSeed(int(rng.integers(0, 2**31 - 1)))
    writer = _write_frames(path, style)
    try:
        for i in range(n):
            steps = int(np.clip(np.ceil(smear[i].max() / MOTION_SUBSTEP_PX), 1, 24))
            sub_t = times[i] + exposure * ((np.arange(steps) + 0.5) / steps - 0.5)
            sub_plane, sub_orient = rig.poses(sub_t)
            canvas = base.copy()
            # followers, then the cam, then the hub, averaged over the exposure
            follower = [np.zeros((b[3], b[2]), np.float32) for b in follower_boxes]
            cam = np.zeros((cam_box[3], cam_box[2]), np.float32)
            body_t = sub_t[:: max(steps // BODY_SUBSTEPS, 1)]  # bodies need no fine smear
            for k in range(body_t.size):
                alpha = rig.cam_angle(body_t[k : k + 1])[0]
                for j, sign in enumerate((-1.0, 1.0)):
                    tip = float(rig.contact(np.array(alpha), sign))
                    body = _rectangle(
                        sign * datum * tip, sign * datum, rig.follower_length, rig.follower_width
                    )
                    follower[j] += _polygon_coverage(rig.to_image(body), follower_boxes[j])
                axis = _direction(np.array(rig.datum + alpha))
                minor = np.array([-axis[1], axis[0]])
                outline = (
                    rig.offset * axis
                    + rig.semi_major * np.cos(cam_outline)[:, None] * axis
                    + rig.semi_minor * np.sin(cam_outline)[:, None] * minor
                )
                cam += _polygon_coverage(rig.to_image(outline), cam_box)
            for j in range(2):
                _paste(canvas, follower[j] / body_t.size, follower_boxes[j], style.follower_level)
            _paste(canvas, cam / body_t.size, cam_box, style.cam_level)
            if style.hub:
                _paste(canvas, hub_cov, hub_box, hub_level)
            hand_cov = None
            for (first, last), hand in hands.items():
                if first <= i <= last:
                    cov = _hand_coverage(hand, i - first, shape)
                    hand_cov = cov if hand_cov is None else np.maximum(hand_cov, cov)
            for m, name in enumerate(NAMES):
                kind = name.split("_")[0]
                size = float(rig.marker_sizes[m])
                reach = 0.75 * size * rig.local_scale(plane[i, m]) + 2.0
                box = _marker_box(rig.to_image(sub_plane[:, m]), reach)
                # the average over many positions needs fewer samples of each
                cov = marker_coverage(
                    kind=kind,
                    centre=sub_plane[:, m],
                    orientation=sub_orient[:, m],
                    size=size,
                    style=style,
                    rig=rig,
                    box=box,
                    supersample=SUPERSAMPLE if steps <= 4 else SUPERSAMPLE // 2,
                )
                ys, xs = np.mgrid[box[1] : box[1] + box[3], box[0] : box[0] + box[2]]
                drawn[i, m] = (cov * xs).sum() / cov.sum(), (cov * ys).sum() / cov.sum()
                inside = _paste(canvas, cov, box, style.ink_level)
                covered = 0.0
                if hand_cov is not None:
                    covered = _overlap(hand_cov, cov, box) / max(cov.sum(), 1e-9)
                occluded[i, m] = covered > OCCLUDED_FRACTION
                visible[i, m] = inside and not occluded[i, m]
            if hand_cov is not None:
                level = next(h["level"] for (f, l_), h in hands.items() if f <= i <= l_)
                _over(canvas, hand_cov, level)
            if style.blur_sigma > 0.05:
                canvas = cv2.GaussianBlur(canvas, (0, 0), style.blur_sigma)
            t = times[i]
            gain = ramp * np.float32(style.light_across * np.cos(2 * np.pi * sway_freq * t))
            gain += np.float32(
                1.0 + style.light_in_time * np.sin(2 * np.pi * light_freq * t + light_phase)
            )
            canvas *= gain
            cv2.randn(noise, 0.0, style.noise_sigma)  # seeded above; twice numpy's speed
            canvas += noise
            frame = cv2.convertScaleAbs(canvas)  # rounds and saturates to 0..255
            if style.jpeg_quality is not None:
                ok, buf = cv2.imencode(
                    ".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, style.jpeg_quality]
                )
                frame = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
            writer.write(frame)
    finally:
        writer.release()

    reference_plane = _reference_points(rig, style)
    angle = _truth_angle(plane)
    return ClipTruth(
        path=path,
        seed=int(seed),
        style=style,
        time=times,
        angle=angle,
        names=NAMES,
        centres=centres,
        drawn_centres=drawn,
        plane_centres=plane,
        sizes=sizes,
        visible=visible,
        occluded=occluded,
        smear=smear,
        reference_plane=reference_plane,
        reference_image=rig.to_image(reference_plane),
        plane_to_image=rig.homography,
    )


def _paste(
    canvas: np.ndarray, cov: np.ndarray, box: tuple[int, int, int, int], level: float
) -> bool:
    """Composite ``cov`` at ``box``; True when the whole coverage lies inside the frame."""
    x0, y0, w, h = box
    height, width = canvas.shape
    cx0, cy0 = max(x0, 0), max(y0, 0)
    cx1, cy1 = min(x0 + w, width), min(y0 + h, height)
    if cx1 <= cx0 or cy1 <= cy0:
        return False
    part = cov[cy0 - y0 : cy1 - y0, cx0 - x0 : cx1 - x0].astype(np.float32)
    _over(canvas[cy0:cy1, cx0:cx1], part, level)
    return bool(part.sum() >= cov.sum() * (1.0 - 1e-6))


def _overlap(hand: np.ndarray, cov: np.ndarray, box: tuple[int, int, int, int]) -> float:
    x0, y0, w, h = box
    height, width = hand.shape
    cx0, cy0 = max(x0, 0), max(y0, 0)
    cx1, cy1 = min(x0 + w, width), min(y0 + h, height)
    if cx1 <= cx0 or cy1 <= cy0:
        return 0.0
    part = cov[cy0 - y0 : cy1 - y0, cx0 - x0 : cx1 - x0]
    return float((part * hand[cy0:cy1, cx0:cx1]).sum())


def _reference_points(rig: _Rig, style: ClipStyle) -> np.ndarray:
    """Four plane points [mm] seen near the frame's corners (say, marks on the base plate)."""
    w, h = style.width, style.height
    image = np.array(
        [[0.08 * w, 0.08 * h], [0.92 * w, 0.08 * h], [0.92 * w, 0.92 * h], [0.08 * w, 0.92 * h]]
    )
    inverse = np.linalg.inv(rig.homography)
    return np.stack(_to_plane(inverse, image[:, 0], image[:, 1]), axis=-1)


def _truth_angle(plane: np.ndarray) -> np.ndarray:
    """Cross -> circle against square_0 -> square_1 [rad] in the cam plane, unwrapped."""
    cam = plane[:, 0] - plane[:, 1]
    datum = plane[:, 3] - plane[:, 2]
    raw = np.arctan2(-cam[:, 1], cam[:, 0]) - np.arctan2(-datum[:, 1], datum[:, 0])
    raw = np.angle(np.exp(1j * raw))  # (-pi, pi]
    return np.unwrap(raw)


def corpus_seeds(rng: np.random.Generator, count: int) -> list[int]:
    """``count`` clip seeds drawn from ``rng`` (never hand-picked)."""
    return [int(s) for s in rng.integers(0, 2**31 - 1, size=count)]


# An error beyond this is no measurement noise but a wrong identity or a slipped turn [deg].
GROSS_ERROR_DEG = 2.0


@dataclass(frozen=True, kw_only=True)
class ClipScore:
    """A tracked clip against its truth (angles in the cam plane, see the module docstring)."""

    seed: int
    frame_tracked: np.ndarray  # (n,) bool: the tracker gave an angle
    frame_error: np.ndarray  # (n,) [rad] tracker - truth, NaN where untracked
    frame_sigma: np.ndarray  # (n,) [rad] the tracker's 1-sigma
    frame_confidence: np.ndarray  # (n,) [1]
    measurable_mask: np.ndarray  # (n,) bool: both cam markers visible
    clean_mask: np.ndarray  # (n,) bool: ClipTruth.clean
    marker_size_px: float  # [px] median size of the cam markers
    turn_offset: int  # whole turns between the tracker's zero and the truth's
    # frames per mistaken identity, e.g. {"circle at cam centre (hub)": 40}
    mistaken: dict[str, int] = field(default_factory=dict)
    decode_cpu_s: float = float("nan")  # [s] CPU time of a bare decode of the clip
    track_cpu_s: float = float("nan")  # [s] CPU time of track_video on it

    @property
    def measurable(self) -> int:
        return int(self.measurable_mask.sum())

    @property
    def used(self) -> np.ndarray:
        return self.frame_tracked & self.measurable_mask

    @property
    def tracked(self) -> int:
        return int(self.used.sum())

    @property
    def tracked_hidden(self) -> int:
        """Frames given an angle although a cam marker was hidden."""
        return int((self.frame_tracked & ~self.measurable_mask).sum())

    @property
    def tracked_fraction(self) -> float:
        return self.tracked / self.measurable if self.measurable else float("nan")

    @property
    def errors(self) -> np.ndarray:
        """[rad] on the tracked measurable frames."""
        return self.frame_error[self.used]

    @property
    def sigmas(self) -> np.ndarray:
        return self.frame_sigma[self.used]

    @property
    def clean_confidence(self) -> np.ndarray:
        return self.frame_confidence[self.clean_mask]

    @property
    def rms_deg(self) -> float:
        return float(np.degrees(np.sqrt(np.mean(self.errors**2)))) if self.errors.size else np.nan

    @property
    def gross(self) -> int:
        return int(np.sum(np.abs(np.degrees(self.errors)) > GROSS_ERROR_DEG))

    @property
    def normalised(self) -> np.ndarray:
        return self.errors / self.sigmas


def score_clip(
    angle: np.ndarray,
    sigma: np.ndarray,
    confidence: np.ndarray,
    positions: np.ndarray | None,
    truth: ClipTruth,
) -> ClipScore:
    """Compare a tracker's per-frame angle [rad], 1-sigma [rad] and confidence with the truth.

    ``positions`` (n, 4, 2) [px] in NAMES order (NaN where missing), when given, are checked
    for identity: a marker reported more than half a size from its true centre is a mistaken
    identity, named by what lies there (see ``ClipScore.mistaken``).

    Both angles are relative to the same datum line in the cam plane, so they are compared
    directly; the one free integer is the number of whole turns between the two unwrappings:
    the truth starts in (-pi, pi] at frame 0, a tracker in (-pi, pi] at its first tracked
    frame, so the turn count is fixed there (a later slip by a turn stays an error).
    """
    angle, sigma = np.asarray(angle, float), np.asarray(sigma, float)
    if angle.shape != truth.angle.shape:
        raise ValueError(f"{truth.path}: {angle.size} tracked frames, {truth.angle.size} drawn")
    tracked = np.isfinite(angle)
    error = angle - truth.angle
    first = np.flatnonzero(tracked)
    turns = int(np.round(error[first[0]] / (2 * np.pi))) if first.size else 0
    return ClipScore(
        seed=truth.seed,
        frame_tracked=tracked,
        frame_error=error - 2 * np.pi * turns,
        frame_sigma=sigma,
        frame_confidence=np.asarray(confidence, float),
        measurable_mask=truth.cam_visible,
        clean_mask=truth.clean,
        marker_size_px=float(np.median(truth.sizes[:, list(CAM_MARKERS)])),
        turn_offset=turns,
        mistaken=_mistaken(positions, truth) if positions is not None else {},
    )


def _mistaken(positions: np.ndarray, truth: ClipTruth) -> dict[str, int]:
    """Frames per 'marker -> what it was taken at' where the tracker put a marker wrong."""
    hub = truth.plane_to_image @ np.array([0.0, 0.0, 1.0])
    places = {**{n: truth.centres[:, i] for i, n in enumerate(NAMES)}}
    places["cam centre (hub)"] = np.broadcast_to(hub[:2] / hub[2], truth.centres[:, 0].shape)
    out: dict[str, int] = {}
    for i, name in enumerate(NAMES):
        found = np.isfinite(positions[:, i, 0])
        miss = np.hypot(*np.moveaxis(positions[:, i] - truth.centres[:, i], -1, 0))
        wrong = found & (miss > 0.5 * truth.sizes[:, i])
        for f in np.flatnonzero(wrong):
            near = min(places, key=lambda k: np.hypot(*(positions[f, i] - places[k][f])))
            gap = np.hypot(*(positions[f, i] - places[near][f]))
            where = near if gap <= 0.5 * truth.sizes[f, i] else "elsewhere"
            key = f"{name} at {where}"
            out[key] = out.get(key, 0) + 1
    return out


def what_limits(truth: ClipTruth, score: ClipScore) -> str:
    """A short diagnosis of a scored clip, from the truth of the frames it lost or got wrong."""
    notes = []
    lost = score.measurable_mask & ~score.frame_tracked
    if score.tracked == 0:
        notes.append("never tracked")
    elif lost.any():
        first = int(np.flatnonzero(score.frame_tracked)[0])
        follower_hidden = ~truth.visible[:, 2:].all(axis=1)
        fast = truth.effective_blur > 1.5
        after_occlusion = np.zeros_like(lost)
        for _, last_o, _ in truth.style.occlusions:
            after_occlusion[last_o + 1 : last_o + 1 + 10] = True
        parts = {
            "before the first lock": lost[:first].sum(),
            "a follower hidden": (lost & follower_hidden).sum(),
            "fast motion (blur > 1.5 px)": (lost & fast & ~follower_hidden).sum(),
            "after an occlusion": (lost & after_occlusion & ~follower_hidden & ~fast).sum(),
        }
        parts = {k: int(v) for k, v in parts.items() if v}
        named = ", ".join(f"{v} {k}" for k, v in parts.items())
        notes.append(f"lost {int(lost.sum())} frames" + (f" ({named})" if named else ""))
    if score.gross:
        notes.append(f"{score.gross} frames off by > {GROSS_ERROR_DEG:g} deg")
    if score.mistaken:
        ranked = sorted(score.mistaken.items(), key=lambda kv: -kv[1])[:3]
        notes.append("mistaken: " + ", ".join(f"{k} ({v})" for k, v in ranked))
    z = score.normalised
    z = z[np.isfinite(z)]
    if z.size and np.sqrt(np.mean(z**2)) > 1.5:
        notes.append(f"sigma {np.sqrt(np.mean(z**2)):.1f}x too small")
    if score.clean_mask.any() and np.median(score.clean_confidence) < 0.9:
        notes.append(f"clean confidence {np.median(score.clean_confidence):.2f}")
    if truth.style.marker_size_px < 16:
        notes.append(f"small markers ({truth.style.marker_size_px:.0f} px)")
    return "; ".join(notes) or "nothing"


def _decode_cpu(path: Path) -> float:
    start = time.process_time()
    capture = cv2.VideoCapture(str(path))
    while capture.grab():
        capture.retrieve()
    capture.release()
    return time.process_time() - start


def track_clip(truth: ClipTruth) -> tuple[np.ndarray, ...]:
    """Track a drawn clip with ``vision.pipeline.track_video`` (drawn shapes, the clip's
    plane mapping when tilted): (angle, sigma, confidence, positions in NAMES order) per
    frame; all gaps when the tracker finds no markers at all (or says they are of another
    kind)."""
    import warnings

    from vision.config import TrackConfig
    from vision.errors import MarkerKindError, NoMarkersError, TrackingWarning
    from vision.geometry import PlaneMapping, homography_from_points
    from vision.pipeline import track_video

    mapping = PlaneMapping()
    if truth.tilted:
        homography = homography_from_points(truth.reference_image, truth.reference_plane)
        mapping = PlaneMapping(homography=homography)
    n = truth.angle.size
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TrackingWarning)
            result = track_video(truth.path, TrackConfig(markers="shapes", mapping=mapping))
    except (NoMarkersError, MarkerKindError):  # the user gets no angle at all
        return np.full(n, np.nan), np.full(n, np.nan), np.zeros(n), np.full((n, 4, 2), np.nan)
    positions = np.full((n, 4, 2), np.nan)
    for i, name in enumerate(NAMES):
        if name in result.names:
            positions[:, i] = result.positions[:, result.names.index(name)]
    return result.angle, result.sigma, result.confidence, positions


def draw_and_score(
    seed: int, folder: str | Path, profile: Profile = FULL, timing: bool = False
) -> tuple[ClipTruth, ClipScore]:
    """Draw, track and score the clip of ``seed`` in ``folder``; the clip file is removed.

    With ``timing`` the clip is also decoded alone, and the CPU times of the bare decode and
    of the tracking (all threads of this process) are kept in the score.
    """
    truth = draw_clip(Path(folder) / f"clip_{seed}", seed, profile)
    try:
        decode = _decode_cpu(truth.path) if timing else float("nan")
        start = time.process_time()
        tracked = track_clip(truth)
        track = time.process_time() - start
        score = replace(score_clip(*tracked, truth), decode_cpu_s=decode, track_cpu_s=track)
    finally:
        truth.path.unlink(missing_ok=True)
    return truth, score
