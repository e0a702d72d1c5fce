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
    Channel("angle_1", "rad", "Rotation of joint 1 from its rest pose, positive as its wire pulls"),
    Channel("angle_2", "rad", "Rotation of joint 2 from its rest pose, positive as its wire pulls"),
    Channel("temperature_1", "degC", "Temperature of the SMA wire of joint 1"),
    Channel("temperature_2", "degC", "Temperature of the SMA wire of joint 2"),
    Channel("martensite_fraction_1", "1", "Martensite fraction of the wire of joint 1, 0 .. 1"),
    Channel("martensite_fraction_2", "1", "Martensite fraction of the wire of joint 2, 0 .. 1"),
    Channel("force_b", "N", "Tension of the second (B) spring of an antagonistic pair"),
    Channel("motor_current", "A", "Phase current of an electric motor"),
    Channel("temperature_a", "degC", "Temperature of the first (A) SMA element of a pair"),
    Channel("temperature_b", "degC", "Temperature of the second (B) SMA element of a pair"),
    Channel("martensite_fraction_a", "1", "Martensite fraction of the first (A) element, 0 .. 1"),
    Channel("martensite_fraction_b", "1", "Martensite fraction of the second (B) element, 0 .. 1"),
    Channel("cable_length_1", "m", "Length of cable 1 of a Stewart module (node at 90 deg)"),
    Channel("cable_length_2", "m", "Length of cable 2 of a Stewart module (node at -30 deg)"),
    Channel("cable_length_3", "m", "Length of cable 3 of a Stewart module (node at 210 deg)"),
    Channel("duty_1", "1", "PWM duty ratio applied to SMA wire 1, 0..1"),
    Channel("duty_2", "1", "PWM duty ratio applied to SMA wire 2, 0..1"),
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
