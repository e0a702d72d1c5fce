"""What ``calib models`` prints: every registered device with its inputs, outputs, parameters."""

from __future__ import annotations

from typing import Any

from models.base import Device
from models.headlines import headline_outputs
from models.registry import DEVICES


def describe_device(device: Device) -> dict[str, Any]:
    """A JSON-ready description of one device."""
    return {
        "name": device.name,
        "description": device.description,
        "seed": device.seed,
        "version": device.version,
        "inputs": [
            {"name": i.name, "kinds": list(i.kinds), "description": i.description}
            for i in device.inputs
        ],
        "outputs": [
            {"name": o.name, "unit": o.unit, "description": o.description} for o in device.outputs
        ],
        "headline_outputs": [
            {"name": h.name, "unit": h.unit, "description": h.description}
            for h in headline_outputs(device.name, {o.name: o.unit for o in device.outputs})
        ],
        "default_free": list(device.default_free),
        "parameters": [
            {
                "name": p.name,
                "unit": p.unit,
                "default": p.default,
                "min": p.lower,
                "max": p.upper,
                "description": p.description,
                "source": p.source,
            }
            for p in device.parameters
        ],
    }


def describe_models() -> list[dict[str, Any]]:
    """Descriptions of all registered devices, sorted by name."""
    return [describe_device(DEVICES[name]) for name in sorted(DEVICES)]
