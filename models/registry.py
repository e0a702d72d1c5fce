"""The explicit registry of devices: name -> device object (no inference, no elif chains)."""

from __future__ import annotations

from models.base import Device
from models.devices.bipennate.rotary import BipennateRotary
from models.devices.esmaa_bending import EsmaaBending, EsmaaBendingPPlus
from models.devices.isobaric import Isobaric
from models.devices.knee_orthosis import KneeOrthosis
from models.devices.origami_muscle import OrigamiMuscle
from models.devices.sma_wire import SmaWire
from models.devices.snake_wire import SnakeWire

DEVICES: dict[str, Device] = {
    device.name: device
    for device in (
        SmaWire(),
        SnakeWire(),
        BipennateRotary(),
        OrigamiMuscle(),
        EsmaaBending(),
        EsmaaBendingPPlus(),
        KneeOrthosis(),
        Isobaric(),
    )
}


def get_device(name: str) -> Device:
    """The device called ``name``; KeyError lists the registered names."""
    try:
        return DEVICES[name]
    except KeyError:
        raise KeyError(f"unknown model '{name}'; available: {', '.join(sorted(DEVICES))}") from None
