"""Test-video generator: a rotating elliptic cam with its markers, from a known angle history.

The cam carries a circle and a cross at the two ends of its major axis; two followers press on
the cam along the datum line, each with a square. Markers are drawn with exact area coverage
(polygons filled at 16x and averaged down), so the true centroids are known to ~0.02 px. Then,
as asked: perspective tilt, uneven and changing light, occlusions, blur, noise, JPEG and MPEG
compression. The truth (angle per frame, occluded and duplicated frames, reference points for
a plane homography) is returned with the file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from vision.fiducials import aruco_dictionary
from vision.video import VideoWriter

# Coverage resolution of markers: OpenCV's scan conversion biases a filled polygon by up to half a
# fine pixel, so marker centroids are exact to ~0.02 px at 16x (0.04 px at 8x, measured).
SUPERSAMPLE = 16
SUPERSAMPLE_BODY = 4  # cam and follower bodies: only their outline's look matters
INK, CAM, FOLLOWER, BACKGROUND, OCCLUDER = 30.0, 215.0, 195.0, 80.0, 50.0  # grey levels
NOISE_BANK = 16  # distinct noise images, cycled (generating 720p noise per frame is slow)


@dataclass(frozen=True)
class Degradations:
    """Image degradations; the defaults are a clean render."""

    blur_sigma: float = 0.0  # Gaussian blur [px]
    noise_sigma: float = 0.0  # additive Gaussian noise [grey levels]
    jpeg_quality: int | None = None  # JPEG-compress each frame before the video codec
    light_amplitude: float = 0.0  # relative gain swing, period LIGHT_PERIOD_S
    light_gradient: float = 0.0  # relative gain change across the frame width
    tilt_deg: float = 0.0  # perspective tilt of the cam plane about the image's x axis
    occlusions: tuple[tuple[int, int, str], ...] = ()  # (first frame, last frame, marker name)
    duplicate_after: tuple[int, ...] = ()  # frames written twice (a camera repeating a frame)


LIGHT_PERIOD_S = 3.0


@dataclass(frozen=True)
class Scene:
    """Geometry of the rendered rig, in pixels of the untilted image (y down)."""

    width: int = 320
    height: int = 240
    fps: float = 30.0
    marker_size: float = 14.0  # side of square and cross, diameter of circle [px]
    semi_major: float = 72.0  # [px]
    semi_minor: float = 50.0  # [px]
    datum_angle: float = 0.03  # direction square_0 -> square_1, counter-clockwise as seen [rad]
    outlined: bool = False  # outlined instead of filled markers
    codec: str = "mp4v"
    # a trigger light (x, y, side [px], in the image) that switches on at trigger_on_s; frame k
    # is exposed over [k, k + 1) / fps, so the frame it switches on in is partly lit
    trigger_light: tuple[int, int, int] | None = None
    trigger_on_s: float = 0.0


@dataclass(frozen=True)
class RenderedVideo:
    """A rendered file and its truth, one entry per written frame."""

    path: Path
    time: np.ndarray  # [s]
    angle: np.ndarray  # true cam angle of the image shown [rad]
    occluded: np.ndarray  # bool: a marker was (partly) hidden
    duplicate: np.ndarray  # bool: the image repeats the previous frame
    centres: dict[str, np.ndarray] = field(default_factory=dict)  # image positions [px]
    reference_image: np.ndarray | None = None  # (4, 2) image points [px]
    reference_plane: np.ndarray | None = None  # (4, 2) same points in the plane [px]


def tilt_homography(scene: Scene, tilt_deg: float) -> np.ndarray:
    """Plane -> image homography of the cam plane tilted about the image x axis (pinhole, f = width)."""
    f, c = float(scene.width), np.array([scene.width / 2.0, scene.height / 2.0])
    tilt = np.radians(tilt_deg)
    rot = cv2.Rodrigues(np.array([tilt, 0.5 * tilt, 0.0]))[0]
    plane = np.array(
        [[0, 0], [scene.width, 0], [scene.width, scene.height], [0, scene.height]], dtype=np.float64
    )
    pts3 = np.c_[plane - c, np.zeros(4)] @ rot.T + [0.0, 0.0, f]
    image = f * pts3[:, :2] / pts3[:, 2:] + c
    return cv2.getPerspectiveTransform(plane.astype(np.float32), image.astype(np.float32))


def _project(h: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return cv2.perspectiveTransform(np.asarray(pts, np.float64).reshape(-1, 1, 2), h).reshape(-1, 2)


def _unit(angle: float) -> np.ndarray:
    return np.array([np.cos(angle), -np.sin(angle)])  # counter-clockwise as seen, y down


def _rotated(poly: np.ndarray, angle: float, centre: np.ndarray) -> np.ndarray:
    u = _unit(angle)
    v = np.array([-u[1], u[0]])  # local y: (sin, cos), image-down when the angle is 0
    return centre + poly[:, :1] * u + poly[:, 1:] * v


def marker_polygons(kind: str, size: float, outlined: bool) -> list[tuple[np.ndarray, float]]:
    """Polygons (local coordinates, centred) with fill 1 (ink) or 0 (hole) for one marker."""
    s = size / 2.0
    if kind == "circle":
        t = np.linspace(0.0, 2.0 * np.pi, 129)[:-1]
        shape = lambda r: np.c_[r * np.cos(t), r * np.sin(t)]  # noqa: E731
    elif kind == "square":
        shape = lambda r: np.array([[-r, -r], [r, -r], [r, r], [-r, r]], float)  # noqa: E731
    else:  # cross, arms a third of the span

        def shape(r: float, w: float | None = None) -> np.ndarray:
            a = r / 3.0 if w is None else w
            return np.array(
                [
                    [-r, -a],
                    [-a, -a],
                    [-a, -r],
                    [a, -r],
                    [a, -a],
                    [r, -a],
                    [r, a],
                    [a, a],
                    [a, r],
                    [-a, r],
                    [-a, a],
                    [-r, a],
                ],
                float,
            )

    polys = [(shape(s), 1.0)]
    if outlined:
        t_line = max(size / 7.0, 2.0)
        inner = shape(s - t_line) if kind != "cross" else shape(s - t_line, s / 3.0 - t_line)
        polys.append((inner, 0.0))
    return polys


def _composite(
    image: np.ndarray, polys: list[tuple[np.ndarray, float]], level: float, ss: int = SUPERSAMPLE
) -> None:
    """Blend ``level`` into ``image`` with the exact area coverage of image-space polygons."""
    allpts = np.concatenate([p for p, _ in polys])
    x0, y0 = np.floor(allpts.min(axis=0)).astype(int) - 2
    x1, y1 = np.ceil(allpts.max(axis=0)).astype(int) + 3
    x0, y0 = max(x0, 0), max(y0, 0)
    x1, y1 = min(x1, image.shape[1]), min(y1, image.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    canvas = np.zeros(((y1 - y0) * ss, (x1 - x0) * ss), np.uint8)
    for poly, fill in polys:
        # pixel centres: low-res pixel i spans fine pixels i*ss..i*ss+ss-1 centred at i
        fine = ((poly - (x0, y0) + 0.5) * ss - 0.5) * 16.0
        cv2.fillPoly(canvas, [np.round(fine).astype(np.int32)], int(255 * fill), cv2.LINE_8, 4)
    cover = cv2.resize(canvas, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    cover = cover.astype(np.float32) / 255.0
    patch = image[y0:y1, x0:x1]
    patch[...] = patch * (1.0 - cover) + level * cover


def _layout(scene: Scene, angle: float) -> dict[str, tuple[np.ndarray, float]]:
    """Plane centre and orientation of each marker for a cam angle [rad]."""
    centre = np.array([scene.width / 2.0, scene.height / 2.0])
    major = scene.datum_angle + angle
    reach = scene.semi_major - 1.1 * scene.marker_size
    a, b, psi = scene.semi_major, scene.semi_minor, -angle
    radius = a * b / np.hypot(b * np.cos(psi), a * np.sin(psi))  # cam radius along the datum
    out = radius + 1.2 * scene.marker_size
    e = _unit(scene.datum_angle)
    return {
        "circle": (centre + reach * _unit(major), major),  # the nose: cross -> circle is the
        "cross": (centre - reach * _unit(major), major),  # cam line (DESIGN.md)
        "square_0": (centre - out * e, scene.datum_angle),
        "square_1": (centre + out * e, scene.datum_angle),
    }


def _draw_rig(image, scene: Scene, angle: float, h: np.ndarray) -> dict[str, np.ndarray]:
    layout = _layout(scene, angle)
    centre = np.array([scene.width / 2.0, scene.height / 2.0])
    t = np.linspace(0.0, 2.0 * np.pi, 361)[:-1]
    ellipse = np.c_[scene.semi_major * np.cos(t), scene.semi_minor * np.sin(t)]
    _composite(
        image,
        [(_project(h, _rotated(ellipse, scene.datum_angle + angle, centre)), 1.0)],
        CAM,
        SUPERSAMPLE_BODY,
    )
    s = scene.marker_size
    block = np.array([[-1.2, -1.0], [1.2, -1.0], [1.2, 1.0], [-1.2, 1.0]]) * s
    for name in ("square_0", "square_1"):
        pos, rot = layout[name]
        _composite(
            image, [(_project(h, _rotated(block, rot, pos)), 1.0)], FOLLOWER, SUPERSAMPLE_BODY
        )
    centres = {}
    for name, (pos, rot) in layout.items():
        kind = name.split("_")[0]
        polys = [
            (_project(h, _rotated(p, rot, pos)), f)
            for p, f in marker_polygons(kind, s, scene.outlined)
        ]
        _composite(image, polys, INK)
        centres[name] = _project(h, pos[None])[0]
    return centres


LIGHT_OFF, LIGHT_ON = 60.0, 250.0  # grey levels of the trigger light


def _light(image: np.ndarray, scene: Scene, k: int) -> None:
    """Draw the trigger light of frame k, lit for the part of its exposure after switch-on."""
    x, y, side = scene.trigger_light
    lit = float(np.clip(k + 1 - scene.trigger_on_s * scene.fps, 0.0, 1.0))
    image[y : y + side, x : x + side] = LIGHT_OFF + lit * (LIGHT_ON - LIGHT_OFF)


def _degrade(image, k: int, scene: Scene, deg: Degradations, gain_map, noise, rng) -> np.ndarray:
    if deg.light_amplitude or deg.light_gradient:
        gain = 1.0 + deg.light_amplitude * np.sin(2.0 * np.pi * k / (scene.fps * LIGHT_PERIOD_S))
        image = image * (gain_map * np.float32(gain))
    if deg.blur_sigma > 0:
        image = cv2.GaussianBlur(image, (0, 0), deg.blur_sigma)
    if noise is not None:
        image = image + noise[k % len(noise)]  # cycled: consecutive frames never share noise
    gray = np.clip(image + 0.5, 0, 255).astype(np.uint8)
    bgr = cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)
    if deg.jpeg_quality is not None:
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(deg.jpeg_quality)])
        bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return bgr


def _light_and_noise(
    scene: Scene, deg: Degradations, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray | None]:
    """The light-gradient gain map and the bank of noise images (None without noise)."""
    xs = np.linspace(-0.5, 0.5, scene.width, dtype=np.float32)
    shape = (scene.height, scene.width)
    gain_map = np.broadcast_to(1.0 + deg.light_gradient * xs, shape).astype(np.float32)
    noise = None
    if deg.noise_sigma > 0:
        noise = rng.normal(0.0, deg.noise_sigma, (NOISE_BANK, *shape)).astype(np.float32)
    return gain_map, noise


def _tag_bitmap(dictionary: str, marker_id: int, side: float, ss: int) -> np.ndarray:
    """A fiducial at ``ss`` times ``side`` [px] with a one-module white quiet zone, box-blurred
    over ``ss`` fine pixels so sampling it at 1x averages areas."""
    bitmap = cv2.aruco.generateImageMarker(aruco_dictionary(dictionary), marker_id, int(side * ss))
    border = int(side * ss / 6)
    tag = cv2.copyMakeBorder(bitmap, border, border, border, border, cv2.BORDER_CONSTANT, value=255)
    return cv2.blur(tag.astype(np.float32), (ss, ss))


def render_video(
    path: str | Path,
    angles: np.ndarray,
    scene: Scene,
    degradations: Degradations,
    rng: np.random.Generator,
) -> RenderedVideo:
    """Render one frame per entry of ``angles`` [rad] at ``scene.fps`` to ``path``.

    Occluded frames hide about half of the named marker under a dark disc; duplicated frames
    write the same image twice (the truth lists one entry per written frame).
    """
    deg = degradations
    h = tilt_homography(scene, deg.tilt_deg)
    base = np.full((scene.height, scene.width), BACKGROUND, np.float32)
    gain_map, noise = _light_and_noise(scene, deg, rng)
    occluded_frames = {}
    for first, last, name in deg.occlusions:
        for k in range(first, last + 1):
            occluded_frames.setdefault(k, []).append(name)
    rows, centres_all = [], {n: [] for n in ("circle", "cross", "square_0", "square_1")}
    with VideoWriter(path, scene.fps, (scene.width, scene.height), codec=scene.codec) as writer:
        for k, angle in enumerate(np.asarray(angles, dtype=np.float64)):
            image = base.copy()
            centres = _draw_rig(image, scene, float(angle), h)
            for name in occluded_frames.get(k, []):
                disc = marker_polygons("circle", 1.4 * scene.marker_size, False)[0][0]
                _composite(
                    image, [(disc + centres[name] + (0.7 * scene.marker_size, 0), 1.0)], OCCLUDER
                )
            if scene.trigger_light is not None:
                _light(image, scene, k)
            bgr = _degrade(image, k, scene, deg, gain_map, noise, rng)
            repeats = 2 if k in deg.duplicate_after else 1
            for r in range(repeats):
                writer.write(bgr)
                rows.append((float(angle), k in occluded_frames, r > 0))
                for name in centres_all:
                    centres_all[name].append(centres[name])
    truth = np.array(rows, dtype=np.float64).reshape(-1, 3)
    ref_plane = np.array([[0.1, 0.1], [0.9, 0.1], [0.9, 0.9], [0.1, 0.9]]) * (
        scene.width,
        scene.height,
    )
    return RenderedVideo(
        path=Path(path),
        time=np.arange(len(rows)) / scene.fps,
        angle=truth[:, 0],
        occluded=truth[:, 1].astype(bool),
        duplicate=truth[:, 2].astype(bool),
        centres={n: np.array(v) for n, v in centres_all.items()},
        reference_image=_project(h, ref_plane),
        reference_plane=ref_plane,
    )


def turned_bitmap(
    fine: np.ndarray, angle: float, centre: np.ndarray, scene: Scene, ss: int
) -> np.ndarray:
    """A frame of ``scene``'s size showing the ``ss``-times supersampled bitmap ``fine`` turned
    by ``angle`` [rad] (counter-clockwise as seen) about ``centre`` [px], on the background;
    the affine warp averages the fine pixels into each frame pixel."""
    half = fine.shape[0] / 2.0
    # image = centre + R(angle) (p - half) / ss, R counter-clockwise as seen (y down)
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, s], [-s, c]]) / ss
    shift = centre - rot @ np.array([half - 0.5, half - 0.5]) - 0.5 * (1 - 1 / ss)
    affine, size = np.c_[rot, shift], (scene.width, scene.height)
    white = cv2.warpAffine(np.ones_like(fine), affine, size, flags=cv2.INTER_LINEAR)
    drawn = cv2.warpAffine(fine, affine, size, flags=cv2.INTER_LINEAR)
    return BACKGROUND * (1.0 - white) + drawn


def render_fiducial_video(
    path: str | Path,
    angles: np.ndarray,
    scene: Scene,
    degradations: Degradations,
    rng: np.random.Generator,
    dictionary: str = "DICT_4X4_50",
    marker_id: int = 7,
) -> RenderedVideo:
    """Render a fiducial turning in place at the frame centre, at ``angles`` [rad] as seen.

    The tag (side 4 marker sizes) is drawn by an affine warp of its 16x bitmap with area
    averaging; light, blur, noise and compression are as in ``render_video`` (no tilt or
    occlusions).
    """
    ss = 16
    fine = _tag_bitmap(dictionary, marker_id, 4.0 * scene.marker_size, ss)
    centre = np.array([scene.width / 2.0, scene.height / 2.0])
    gain_map, noise = _light_and_noise(scene, degradations, rng)
    with VideoWriter(path, scene.fps, (scene.width, scene.height), codec=scene.codec) as writer:
        for k, angle in enumerate(np.asarray(angles, dtype=np.float64)):
            image = turned_bitmap(fine, angle, centre, scene, ss)
            writer.write(_degrade(image, k, scene, degradations, gain_map, noise, rng))
    n = len(angles)
    return RenderedVideo(
        path=Path(path),
        time=np.arange(n) / scene.fps,
        angle=np.asarray(angles, dtype=np.float64),
        occluded=np.zeros(n, bool),
        duplicate=np.zeros(n, bool),
    )


def smooth_angle_history(n_frames: int, fps: float, turns: float = 0.6) -> np.ndarray:
    """A test history [rad]: an SMA-like rise and return plus a slow drift over ``turns``."""
    t = np.arange(n_frames) / fps
    duration = max(n_frames / fps, 1e-9)
    return 2.0 * np.pi * turns * (0.5 - 0.5 * np.cos(2.0 * np.pi * t / duration)) + 0.4 * np.sin(
        2.0 * np.pi * t / 1.7
    )
