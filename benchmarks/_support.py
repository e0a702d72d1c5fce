"""The benchmarks' import path: this checkout's packages, and the tests' support code.

``python benchmarks/bench_<topic>.py`` puts benchmarks/ first on sys.path and nothing of the
checkout. Imported before anything of smacal, this module adds the checkout's root (so
``calib``, ``models``, ... are this tree's, as ``pythonpath = ["."]`` makes them for the tests,
even when the environment's editable install points at another checkout) and ``tests/``, for
``support`` (synthetic sessions, rendered clips, the timed bipennate run), which the tests use
too. Each folder is added once.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

for folder in (ROOT / "tests", ROOT):  # the root ends up first
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
