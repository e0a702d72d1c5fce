"""Fiducial detection on one image: ArUco/AprilTag markers via cv2.aruco, and a tag's in-plane angle.

Pure functions of an image array; nothing here opens a file. Coordinates are image pixels
(x right, y down) of the full frame, with ``offset`` added when a sub-image is given.

In-plane angle convention: a tag's x axis is the direction from its corner 0 to corner 1 (the
top edge of the upright bitmap, OpenCV's corner order), and its angle is measured
counter-clockwise as seen in the image from the image x axis (atan2(-dy, dx), y down).
"""

from __future__ import annotations

import cv2
import numpy as np

from vision.errors import TrackConfigError
from vision.markers import Detection


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The predefined dictionary ``name``, e.g. "DICT_4X4_50" or "DICT_APRILTAG_16h5"."""
    code = getattr(cv2.aruco, name, None) if name.startswith("DICT_") else None
    if not isinstance(code, int):
        known = sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
        raise TrackConfigError(f"unknown marker dictionary '{name}'; known: {', '.join(known)}")
    return cv2.aruco.getPredefinedDictionary(code)


def make_fiducial_detector(name: str) -> cv2.aruco.ArucoDetector:
    """An ArUco/AprilTag detector refining corners by fitting lines to the marker edges.

    Contour refinement reproduces the original ArUco library's corners (paroj_aruco test
    data: 0.12 px RMS, against 0.54 px for the corner-window method).
    """
    parameters = cv2.aruco.DetectorParameters()
    parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_CONTOUR
    return cv2.aruco.ArucoDetector(aruco_dictionary(name), parameters)


def detect_fiducials(
    gray: np.ndarray,
    detector: cv2.aruco.ArucoDetector,
    offset: tuple[float, float] = (0.0, 0.0),
) -> list[Detection]:
    """Find fiducials; each Detection carries its id and corners in frame coordinates.

    OpenCV 5.1's contour refinement asserts on some candidates cut by the image border (a
    search window through a marker): such an image gives no detection, and the tracker then
    searches the whole region of interest.
    """
    try:
        corners, ids, _ = detector.detectMarkers(gray)
    except cv2.error:
        return []
    found = []
    if ids is None:
        return found
    for quad, marker_id in zip(corners, ids.ravel(), strict=True):
        points = quad.reshape(4, 2).astype(np.float64) + np.asarray(offset)
        centre = points.mean(axis=0)
        area = float(cv2.contourArea(points.astype(np.float32)))
        side = float(np.sqrt(max(area, 0.0)))
        found.append(
            Detection(
                kind="fiducial",
                x=float(centre[0]),
                y=float(centre[1]),
                area=area,
                size=side,
                quality=1.0,
                marker_id=int(marker_id),
                corners=points,
            )
        )
    return found


def fiducial_angle(corners: np.ndarray) -> tuple[float, float]:
    """In-plane angle of a fiducial [rad], counter-clockwise as seen in the image, and its 1-sigma.

    The marker's x axis is estimated four times: from edges 0->1 and 3->2, and from edges
    3->0 and 2->1 turned by -90 degrees. The angle is their circular mean; sigma is their
    scatter divided by sqrt(4). The 3-D pose is not used, so a marker facing the camera
    squarely does not flip.
    """
    c = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    edges = np.array([c[1] - c[0], c[2] - c[3], c[0] - c[3], c[1] - c[2]])
    # image y points down: counter-clockwise as seen means atan2(-dy, dx)
    angles = np.arctan2(-edges[:, 1], edges[:, 0])
    angles[2:] -= np.pi / 2.0
    mean = float(np.angle(np.exp(1j * angles).mean()))
    spread = np.angle(np.exp(1j * (angles - mean)))
    side = float(np.mean(np.linalg.norm(edges, axis=1)))
    # floor: corner positions are no better than the 1/sqrt(12) px of pixel quantisation
    floor = np.sqrt(2.0 / 12.0) / side / 2.0
    return mean, float(max(np.std(spread, ddof=1) / 2.0, floor))
