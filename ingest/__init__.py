"""Raw lab files -> Recording: readers, the session manifest, unit conversion.

Readers only read and rename to canonical channels; conversions are numerics on arrays.
Importing the package sets up numba's on-disk cache (``ingest.numba_cache``).
"""

from ingest import numba_cache

numba_cache.configure()  # before ingest.kalman_fast imports numba
