"""SMA physics: parameters, protocols, constitutive laws, thermal models, elements and devices.

Pure functions of parameters and inputs; nothing here opens a file or imports ingest or calib.
The one exception runs on import: numba's on-disk cache is set up (``models.numba_cache``).
"""

from models import numba_cache

numba_cache.configure()  # before any kernel module imports numba
