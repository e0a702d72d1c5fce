"""Raw lab files -> Recording: readers, the session manifest, unit conversion.

Readers only read and rename to canonical channels; conversions are numerics on arrays.
numba's on-disk cache is the application's to set up (``calib.numba_cache``).
"""
