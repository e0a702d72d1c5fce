"""Integration grids that contain the output times and the protocol's break points."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.errors import SimulationError

# 5e7 nodes: 400 MB per array of the grid, and the solver keeps several; a longer span is an
# error that says so (a time column in the wrong unit asks for 1e14 nodes: a MemoryError)
MAX_GRID_POINTS = 50_000_000


def integration_grid(
    output_times: np.ndarray, break_points: np.ndarray, max_step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Grid from min(0, t0) to the last output time, no step longer than ``max_step`` [s].

    Returns ``(grid, index)`` with ``grid[index] == output_times``. Break points of a
    piecewise-constant input are grid nodes, so a step never straddles a change of input.
    """
    if output_times.ndim != 1 or output_times.size == 0:
        raise SimulationError("output times must be a non-empty 1-D array")
    if not np.all(np.isfinite(output_times)) or np.any(np.diff(output_times) <= 0):
        raise SimulationError("output times must be finite and strictly increasing")
    if not max_step > 0:
        raise SimulationError(f"max_step must be > 0 s, found {max_step!r}")
    start, end = min(0.0, float(output_times[0])), float(output_times[-1])
    inner = break_points[(break_points > start) & (break_points < end)]
    nodes = np.unique(np.concatenate(([start], inner, output_times)))
    needed = float(np.sum(np.maximum(np.ceil(np.diff(nodes) / max_step - 1e-9), 1.0))) + 1.0
    if needed > MAX_GRID_POINTS:
        raise SimulationError(
            f"simulating {start:.6g} s to {end:.6g} s in steps of at most {max_step:g} s needs "
            f"{needed:.3g} grid points; expected at most {MAX_GRID_POINTS:.0e} (are the times "
            "in seconds?)"
        )
    return _subdivide(nodes, output_times, max_step)


@njit(cache=True)
def _subdivide(
    nodes: np.ndarray, output_times: np.ndarray, max_step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Cut each gap between nodes into equal steps no longer than max_step; the grid positions
    of the output times (every one is a node, both are sorted: one merge)."""
    n = nodes.size
    pieces = np.empty(n - 1, dtype=np.int64)
    for i in range(n - 1):
        pieces[i] = max(int(math.ceil((nodes[i + 1] - nodes[i]) / max_step - 1e-9)), 1)
    grid = np.empty(pieces.sum() + 1)
    node_index = np.empty(n, dtype=np.int64)
    k = 0
    for i in range(n - 1):
        node_index[i] = k
        step = (nodes[i + 1] - nodes[i]) / pieces[i]
        for j in range(pieces[i]):
            grid[k] = nodes[i] + j * step
            k += 1
    grid[k], node_index[n - 1] = nodes[n - 1], k
    index = np.empty(output_times.size, dtype=np.int64)
    j = 0
    for i in range(output_times.size):
        while nodes[j] != output_times[i]:
            j += 1
        index[i] = node_index[j]
    return grid, index
