"""The dependency rules of the design card, checked by importing each package alone."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from smacal_testing import REPO

FORBIDDEN = {
    "models": {"ingest", "vision", "calib", "reports"},
    "ingest": {"models", "calib", "reports"},
    "vision": {"models", "calib", "reports"},
}
MODULES = {
    "models": ["models.registry", "models.elements.wire_rate_form"],
    "ingest": ["ingest.session", "ingest.noise"],
    "vision": ["vision.pipeline", "vision.overlay_video"],
}


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_only_what_it_may(package: str) -> None:
    code = (
        "import importlib, json, sys\n"
        f"for m in {MODULES[package]!r}: importlib.import_module(m)\n"
        "print(json.dumps(sorted({n.split('.')[0] for n in sys.modules})))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True
    )
    loaded = set(json.loads(done.stdout))
    assert not (loaded & FORBIDDEN[package]), f"{package} pulls in {loaded & FORBIDDEN[package]}"


LIBRARY = ("calib", "ingest", "models", "reports", "vision")


def test_the_library_never_imports_the_test_support() -> None:
    # tests/support (synthetic sessions, the renderer, ...) is on the tests' path only
    pattern = re.compile(r"^\s*(from|import)\s+(support|smacal_testing)\b", re.MULTILINE)
    users = [
        str(path.relative_to(REPO))
        for package in LIBRARY
        for path in sorted((REPO / package).rglob("*.py"))
        if pattern.search(path.read_text(encoding="utf-8"))
    ]
    assert not users, f"library modules import the test support: {users}"
