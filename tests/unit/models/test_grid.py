"""Integration grids: output times and break points are nodes, no step is longer than asked."""

from __future__ import annotations

import numpy as np
import pytest

from models.errors import SimulationError
from models.grid import integration_grid


def test_grid_holds_the_outputs_and_break_points(rng: np.random.Generator) -> None:
    outputs = np.sort(rng.uniform(0.5, 30.0, 400))
    breaks = np.array([-1.0, 1.0, 9.0, 17.25, 40.0])  # outside [0, 30] ones are ignored
    grid, index = integration_grid(outputs, breaks, max_step=0.02)
    assert np.array_equal(grid[index], outputs)  # exact: the outputs are nodes, not neighbours
    assert grid[0] == 0.0 and grid[-1] == outputs[-1]
    assert np.all(np.isin([1.0, 9.0, 17.25], grid))
    steps = np.diff(grid)
    assert np.all(steps > 0) and np.max(steps) <= 0.02 * (1 + 1e-9)


def test_regular_outputs_on_the_step_give_the_identity_index() -> None:
    outputs = np.arange(0.0, 30.0 + 0.005, 0.01)
    grid, index = integration_grid(outputs, np.array([1.0, 9.0]), max_step=0.01)
    assert grid.size == outputs.size
    assert np.array_equal(index, np.arange(outputs.size))


@pytest.mark.parametrize("outputs", [np.array([]), np.array([1.0, 1.0]), np.array([0.0, np.nan])])
def test_bad_output_times_raise(outputs: np.ndarray) -> None:
    with pytest.raises(SimulationError, match="output times"):
        integration_grid(outputs, np.array([]), 0.01)


def test_a_span_too_long_to_simulate_is_an_error_not_a_memory_error() -> None:
    # one corrupt time stamp 1e12 s after the start, at the 0.01 s step: 1e14 nodes (728 TiB)
    with pytest.raises(SimulationError, match=r"needs 1e\+14 grid points; expected at most 5e\+07"):
        integration_grid(np.array([0.0, 0.01, 1e12]), np.array([]), 0.01)
