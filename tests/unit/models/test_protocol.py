"""Protocol: validated on construction; steps hold their value (zero-order hold)."""

from __future__ import annotations

import numpy as np
import pytest

from models.errors import ProtocolError
from models.protocol import Protocol


def test_steps_hold_until_the_next_break_point() -> None:
    p = Protocol.steps("current", "A", [[0.0, 0.0], [1.0, 0.5], [3.0, 0.0]])
    values = p.value_at(np.array([-1.0, 0.5, 1.0, 2.999, 3.0, 10.0]))
    np.testing.assert_array_equal(values, [0.0, 0.0, 0.5, 0.5, 0.0, 0.0])


def test_non_increasing_times_name_the_step() -> None:
    with pytest.raises(ProtocolError, match=r"step 2 at 1.0 s follows 2.0 s"):
        Protocol.steps("current", "A", [[0.0, 0.0], [2.0, 0.5], [1.0, 0.0]])


def test_unit_mismatch_raises() -> None:
    with pytest.raises(ProtocolError, match="unit must be 'A', found 'mA'"):
        Protocol.steps("current", "mA", [[0.0, 400.0]])


def test_unknown_kind_raises() -> None:
    with pytest.raises(ProtocolError, match="kind 'power' is unknown"):
        Protocol.steps("power", "W", [[0.0, 1.0]])


def test_linear_trace_interpolates() -> None:
    p = Protocol("voltage", "V", np.array([0.0, 2.0]), np.array([0.0, 4.0]), "linear")
    assert p.value_at(0.5) == pytest.approx(1.0, rel=1e-15)
