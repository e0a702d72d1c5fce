"""Integration grids that contain the output times and the protocol's break points."""

from __future__ import annotations

import numpy as np

from models.errors import SimulationError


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
    gaps = np.diff(nodes)
    pieces = np.maximum(np.ceil(gaps / max_step - 1e-9).astype(np.int64), 1)
    # each gap i is cut into pieces[i] equal steps
    starts = np.repeat(nodes[:-1], pieces)
    offsets = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    grid = np.append(starts + offsets * np.repeat(gaps / pieces, pieces), nodes[-1])
    node_index = np.append(np.cumsum(pieces) - pieces, pieces.sum())
    index = node_index[np.searchsorted(nodes, output_times)]
    return grid, index
