"""Image-to-plane geometry: optional lens undistortion and a plane homography.

Applied to marker coordinates only (never to whole frames), so it costs nothing per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vision.errors import TrackConfigError


@dataclass(frozen=True)
class PlaneMapping:
    """Map image pixels to coordinates in the cam's plane.

    Parameters
    ----------
    camera_matrix : optional 3x3 intrinsic matrix [px]; with ``dist_coeffs`` undistorts points.
    dist_coeffs : optional OpenCV distortion coefficients (k1, k2, p1, p2[, k3...]).
    homography : optional 3x3 matrix from (undistorted) image pixels to plane coordinates.
    """

    camera_matrix: np.ndarray | None = None
    dist_coeffs: np.ndarray | None = None
    homography: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.camera_matrix is None) != (self.dist_coeffs is None):
            raise TrackConfigError("undistortion needs both camera_matrix and dist_coeffs")
        if self.camera_matrix is not None and np.shape(self.camera_matrix) != (3, 3):
            raise TrackConfigError(
                f"camera_matrix must be 3x3, found shape {np.shape(self.camera_matrix)}"
            )
        if self.homography is not None and np.shape(self.homography) != (3, 3):
            raise TrackConfigError(
                f"homography must be 3x3, found shape {np.shape(self.homography)}"
            )

    @property
    def identity(self) -> bool:
        return self.camera_matrix is None and self.homography is None

    def to_plane(self, points: np.ndarray) -> np.ndarray:
        """Map (n, 2) image points [px] to the plane; y is flipped back to image sense.

        The result keeps the image's handedness (x right, y down) so angle conventions do not
        change whether or not a mapping is used.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 1, 2)
        if self.camera_matrix is not None:
            k = np.asarray(self.camera_matrix, dtype=np.float64)
            pts = cv2.undistortPoints(pts, k, np.asarray(self.dist_coeffs, np.float64), P=k)
        if self.homography is not None:
            pts = cv2.perspectiveTransform(pts, np.asarray(self.homography, dtype=np.float64))
        return pts.reshape(-1, 2)


def homography_from_points(image_points: np.ndarray, plane_points: np.ndarray) -> np.ndarray:
    """Homography taking image points [px] to known plane points (any length unit, y down).

    Needs at least four points, no three collinear; fitted by least squares over all of them.
    """
    src = np.asarray(image_points, dtype=np.float64).reshape(-1, 2)
    dst = np.asarray(plane_points, dtype=np.float64).reshape(-1, 2)
    if src.shape != dst.shape or src.shape[0] < 4:
        raise TrackConfigError(
            f"a plane homography needs >= 4 matching point pairs, found {src.shape[0]} image and "
            f"{dst.shape[0]} plane points"
        )
    matrix, _ = cv2.findHomography(src, dst, 0)
    if matrix is None or not np.all(np.isfinite(matrix)):
        raise TrackConfigError("plane reference points are degenerate (collinear?)")
    return matrix
