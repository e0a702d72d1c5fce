"""Shared fixtures: a seeded random generator, and markers set from the test's path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

SEED = 20261213
REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def rng() -> np.random.Generator:
    """The only source of randomness in the tests: a seeded generator per test."""
    return np.random.default_rng(SEED)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        parts = Path(str(item.fspath)).parts
        if "unit" in parts:
            item.add_marker(pytest.mark.unit)
        elif "integration" in parts:
            item.add_marker(pytest.mark.integration)
