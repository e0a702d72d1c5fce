"""Calibration: the fit problem, lmfit bridge, results and the ``calib`` command line.

The only package that imports both ingest and models.
"""

__version__ = "0.1.0"
