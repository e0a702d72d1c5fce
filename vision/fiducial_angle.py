"""Cam angle of a fiducial (or a fused body of fiducials) against a datum direction.

Pure, streaming numerics. The in-plane angle of a tag is its x axis (corner 0 -> corner 1),
counter-clockwise as seen in the image (`vision.fiducials.fiducial_angle`); the cam angle is
that angle minus the datum direction (the line from the first datum tag's centre to the
second's, or the image x axis without datum tags), unwrapped.
"""

from __future__ import annotations

import numpy as np

from vision.cam_angle import PRIOR_SIGMA_PX, ScatterEstimator, Unwrapper, direction_angle, wrap


class FiducialAngleEstimator:
    """Cam angle of a fiducial's in-plane x axis against a datum direction.

    The datum is the line between two datum fiducials when given, else the image x axis.
    """

    def __init__(self, prior_sigma: float = PRIOR_SIGMA_PX) -> None:
        self.datum = ScatterEstimator(np.nan, circular=True)
        self.unwrapper = Unwrapper()
        self.prior_sigma = prior_sigma

    def update(
        self,
        time: float,
        tag_angle: float,
        tag_sigma: float,
        datum: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[float, float]:
        """Return (angle [rad], sigma [rad]); ``datum`` is (start, end) centres or None."""
        sigma_datum = 0.0
        datum_angle = 0.0
        if datum is not None:
            datum_angle = direction_angle(*datum)
            length = float(np.hypot(*(np.asarray(datum[1]) - datum[0])))
            self.datum.prior_sigma = self.prior_sigma * np.sqrt(2.0) / length
            sigma_datum = self.datum.update(datum_angle)
        raw = float(wrap(tag_angle - datum_angle))
        return self.unwrapper.update(time, raw), float(np.hypot(tag_sigma, sigma_datum))
