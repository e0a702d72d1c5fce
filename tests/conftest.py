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


def pytest_sessionstart(session: pytest.Session) -> None:
    """Stop with one clear line when the shared real data are not where the tests look."""
    from smacal_testing import SHARED

    if not (SHARED / "data" / "external").is_dir():
        pytest.exit(
            f"shared test data not found at {SHARED} (expected ../shared beside the checkout); "
            "set SMACAL_SHARED to its folder",
            returncode=4,
        )


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        parts = Path(str(item.fspath)).parts
        if "unit" in parts:
            item.add_marker(pytest.mark.unit)
        elif "integration" in parts:
            item.add_marker(pytest.mark.integration)
