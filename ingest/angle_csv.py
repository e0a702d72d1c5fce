"""Write a TrackResult as the ``calib track`` CSV, atomically (temp file, then os.replace).

Columns (DESIGN.md): ``time [s], angle [rad], angle_sigma [rad], confidence [1]``. Gap frames
keep their row with ``nan`` angle and sigma and confidence 0, so gaps stay visible. A file
format, so it lives in ingest (vision only tracks, and writes no files but the overlay video).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ingest.atomic_file import atomic_output
from vision.config import TrackResult

HEADER = ("time [s]", "angle [rad]", "angle_sigma [rad]", "confidence [1]")


def write_angle_csv(result: TrackResult, path: str | Path) -> Path:
    """Write ``result`` to ``path``; an existing file is replaced only once writing succeeded."""
    table = np.column_stack([result.time, result.angle, result.sigma, result.confidence])
    with (
        atomic_output(path) as temporary,
        open(temporary, "w", encoding="utf-8", newline="") as handle,
    ):
        handle.write(",".join(HEADER) + "\n")
        # 17 significant digits: floats read back bit-identical
        np.savetxt(handle, table, fmt="%.17g", delimiter=",")
    return Path(path)


def read_angle_csv(path: str | Path) -> np.ndarray:
    """Read a file written by ``write_angle_csv`` back as an (n, 4) array (for checks)."""
    with open(path, encoding="utf-8") as handle:
        header = handle.readline().strip().split(",")
        if tuple(header) != HEADER:
            raise ValueError(
                f"{path}: expected header {','.join(HEADER)}, found {','.join(header)}"
            )
        return np.loadtxt(handle, delimiter=",", ndmin=2)
