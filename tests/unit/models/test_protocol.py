"""Protocol: validated on construction; steps hold their value (zero-order hold)."""

from __future__ import annotations

import numpy as np
import pytest

from models.errors import ProtocolError
from models.protocol import Protocol


def test_steps_hold_until_the_next_break_point() -> None:
    p = Protocol.steps("current", [[0.0, 0.0], [1.0, 0.5], [3.0, 0.0]])
    values = p.value_at(np.array([-1.0, 0.5, 1.0, 2.999, 3.0, 10.0]))
    np.testing.assert_array_equal(values, [0.0, 0.0, 0.5, 0.5, 0.0, 0.0])


def test_non_increasing_times_name_the_step() -> None:
    with pytest.raises(ProtocolError, match=r"step 2 at 1.0 s follows 2.0 s"):
        Protocol.steps("current", [[0.0, 0.0], [2.0, 0.5], [1.0, 0.0]])


def test_linear_trace_interpolates() -> None:
    p = Protocol(
        kind="voltage",
        time=np.array([0.0, 2.0]),
        values=np.array([0.0, 4.0]),
        interpolation="linear",
    )
    assert p.value_at(0.5) == pytest.approx(1.0, rel=1e-15)
