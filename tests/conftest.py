"""Shared fixtures: a seeded random generator, and markers set from the test's path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import calib  # noqa: F401  (sets up numba's cache, as every application path does, first)

SEED = 20261213
REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def rng() -> np.random.Generator:
    """The only source of randomness in the tests: a seeded generator per test."""
    return np.random.default_rng(SEED)


def pytest_report_header() -> str:
    """Say where the real data are read from: the copies in tests/data, and ../shared or not."""
    from smacal_testing import SHARED_EXTERNAL

    if SHARED_EXTERNAL.is_dir():
        return f"real data: tests/data/external and {SHARED_EXTERNAL}"
    return (
        f"real data: tests/data/external only; {SHARED_EXTERNAL} not found (set SMACAL_SHARED), "
        "so the tests of its unlicensed and copyleft files skip"
    )


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """A test that failed on a path in an absent ../shared says how to mark it (a hint only:
    the failure stays a failure)."""
    from smacal_testing import SHARED_EXTERNAL

    report = yield
    if (
        report.failed
        and not SHARED_EXTERNAL.is_dir()
        and str(SHARED_EXTERNAL) in str(report.longrepr)
    ):
        report.sections.append(
            (
                "real data",
                f"this test read {SHARED_EXTERNAL}, which is absent: read a copied file through "
                "smacal_testing.external(...), or mark the test requires_shared(PATH)",
            )
        )
    return report


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        parts = Path(str(item.fspath)).parts
        if "unit" in parts:
            item.add_marker(pytest.mark.unit)
        elif "integration" in parts:
            item.add_marker(pytest.mark.integration)
