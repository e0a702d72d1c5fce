"""A drive that is neither a current nor a voltage is a ProtocolError (bad input, exit 2), not
a bare ValueError, in the Joule heating and in the wire stepper."""

from __future__ import annotations

import numpy as np
import pytest

from models.devices.sma_wire import PARAMETERS
from models.elements.wire import WireGeometry, WireLoad, WireMaterial, integrate_wire
from models.errors import ProtocolError
from models.thermal import current_power, joule_power_of, voltage_power


def test_joule_power_refuses_another_drive_kind() -> None:
    assert current_power(2.0, 3.0) == 12.0  # I^2 R
    assert voltage_power(6.0, 3.0) == 12.0  # V^2 / R
    assert joule_power_of("current") is current_power
    assert joule_power_of("voltage") is voltage_power
    with pytest.raises(
        ProtocolError, match="expected a drive kind 'current' or 'voltage', found 'duty'"
    ):
        joule_power_of("duty")


def test_the_wire_stepper_names_the_drive_kind_it_refuses() -> None:
    material = WireMaterial(**{p.name: p.default for p in PARAMETERS})
    time = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ProtocolError) as caught:
        integrate_wire(
            material,
            WireGeometry(2.54e-4, 0.1),
            WireLoad("dead_weight", 3.0),
            ambient_c=23.0,
            drive_kind="duty",
            time=time,
            drive=np.full(time.size, 0.5),
        )
    assert str(caught.value) == (
        "sma wire: expected a drive kind 'current' or 'voltage', found 'duty'"
    )
