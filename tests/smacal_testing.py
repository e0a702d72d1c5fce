"""Helpers shared by the integration tests: run ``calib`` in a subprocess, hash folders."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
# the read-only shared material beside the checkout (SMACAL_SHARED overrides, e.g. in a temp clone)
SHARED = Path(os.environ.get("SMACAL_SHARED", REPO.parent / "shared"))


def run_calib(*args: str | Path, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    """Run ``python -m calib ARGS`` and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "calib", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


def file_hashes(folder: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.is_file()
    }
