"""Calibration: the fit problem, lmfit bridge, results and the ``calib`` command line.

The only package that imports both ingest and models.
"""

from calib import numba_cache

__version__ = "0.1.0"

# before models or ingest import numba: one cache folder per environment, never a failed run
numba_cache.configure()
