"""Helpers shared by the tests: run ``calib`` in a subprocess, hash folders, find the real data.

The real third-party files live in ``../shared/data/external`` (SMACAL_SHARED overrides, e.g. in a
temp clone). Those whose licence allows it (MIT, BSD, Apache-2.0) are also copied, unmodified and
with their licence, into ``tests/data/external`` with the same layout: :func:`external` prefers the
copy, so the tests of those files run anywhere. The tests of the others (no licence stated, or a
copyleft one) carry :func:`requires_shared` and skip, saying which file, when ../shared is absent.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
# the read-only shared material beside the checkout (SMACAL_SHARED overrides, e.g. in a temp clone)
SHARED = Path(os.environ.get("SMACAL_SHARED", REPO.parent / "shared"))
SHARED_EXTERNAL = (SHARED / "data" / "external").resolve()
COPIED_EXTERNAL = REPO / "tests" / "data" / "external"

# folders of ../shared/data/external that stay out of the repository, and why (their SOURCES.md)
NOT_COPIED = {
    "spikelucky_master_thesis_matlab": "none stated",
    "shrouhu_Nitinol_Engine_Experiment_Data": "none stated",
    "maestrolab_calibrating": "none stated",
    "maestrolab_calibration_matlab": "none stated",
    "ge6rgii_acuro_marker_detector": "none stated",
    "matthewkuner_ASMADA": "GPL-3.0, copyleft",
    "npTDMS": "LGPL-3.0, copyleft",
}


def external(relative: str | Path) -> Path:
    """A file or folder of ../shared/data/external, read from its copy in tests/data when copied."""
    copy = COPIED_EXTERNAL / relative
    return copy if copy.exists() else SHARED_EXTERNAL / relative


def shared_reason(path: Path) -> str:
    """Why a test of PATH (a path below ../shared/data/external) cannot run without ../shared."""
    relative = Path(path).resolve().relative_to(SHARED_EXTERNAL)
    licence = NOT_COPIED.get(relative.parts[0])
    if licence is None:  # a permissive folder: the file should have been copied
        licence = "allows copying; copy it into tests/data/external with its licence"
    return f"needs ../shared/data/external/{relative.as_posix()} (licence: {licence}; not copied)"


def requires_shared(path: Path) -> pytest.MarkDecorator:
    """Skip the test, with the reason, when PATH (below ../shared/data/external) is absent."""
    return pytest.mark.skipif(not Path(path).exists(), reason=shared_reason(path))


def shared_or_skip(path: Path) -> Path:
    """PATH, or skip the calling test or fixture with the reason when it is absent."""
    if not Path(path).exists():
        pytest.skip(shared_reason(path))
    return Path(path)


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
