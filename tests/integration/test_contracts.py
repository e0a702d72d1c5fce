"""Contracts between packages that no single package can check alone."""

from __future__ import annotations

from ingest.channels import CHANNELS
from ingest.manifest import PROTOCOL_KINDS
from models.protocol import PROTOCOL_UNITS
from models.registry import DEVICES


def test_protocol_kinds_agree_with_the_manifest_and_the_channel_units() -> None:
    assert PROTOCOL_KINDS == PROTOCOL_UNITS
    assert all(CHANNELS[kind].unit == unit for kind, unit in PROTOCOL_UNITS.items())


def test_every_device_output_is_a_channel_with_its_unit() -> None:
    for device in DEVICES.values():
        for output in device.outputs:
            assert output.name in CHANNELS, (
                f"{device.name}: output '{output.name}' is not a channel"
            )
            assert CHANNELS[output.name].unit == output.unit, f"{device.name}: '{output.name}'"


def test_every_device_input_kind_is_a_protocol_kind() -> None:
    for device in DEVICES.values():
        for spec in device.inputs:
            assert set(spec.kinds) <= set(PROTOCOL_UNITS), f"{device.name}: input '{spec.name}'"
