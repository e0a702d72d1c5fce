"""Canonical channel names, their SI units and sign conventions (the project's glossary).

Every Trace names one of these channels, and its unit must be the one given here.
Temperatures stay in degrees Celsius, as in the SMA literature.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Channel:
    """One canonical channel: name, SI unit and what it means (with its sign convention)."""

    name: str
    unit: str
    description: str


_TABLE = [
    Channel("current", "A", "Electrical current through the SMA element"),
    Channel("voltage", "V", "Voltage across the SMA element"),
    Channel("duty", "1", "PWM duty ratio of the heating supply, 0..1"),
    Channel("command", "1", "On/off command of an actuator part (clutch, valve), 0 or 1"),
    Channel("temperature", "degC", "Temperature of the SMA element"),
    Channel("ambient_temperature", "degC", "Temperature of the surrounding air"),
    Channel("force", "N", "Axial force on the load cell, positive in tension"),
    Channel("torque", "N*m", "Torque about the output axis, positive counter-clockwise"),
    Channel("angle", "rad", "Output angle, positive counter-clockwise, unwrapped"),
    Channel("angular_velocity", "rad/s", "Time derivative of angle"),
    Channel("strain", "1", "Axial engineering strain, positive in extension"),
    Channel("stress", "Pa", "Axial stress in the SMA element, positive in tension"),
    Channel("curvature", "1/m", "Curvature of a bending element"),
    Channel("displacement", "m", "Contraction of the actuator, positive when it shortens"),
    Channel("martensite_fraction", "1", "Martensite volume fraction, 0 (austenite) .. 1"),
]

CHANNELS: dict[str, Channel] = {c.name: c for c in _TABLE}


def channel(name: str) -> Channel:
    """Return the canonical channel ``name``; KeyError lists the known channels."""
    try:
        return CHANNELS[name]
    except KeyError:
        raise KeyError(
            f"unknown channel '{name}'; known channels: {', '.join(sorted(CHANNELS))}"
        ) from None
