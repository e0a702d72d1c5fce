"""Contracts between packages that no single package can check alone."""

from __future__ import annotations

from ingest.channels import CHANNELS
from ingest.protocol_schema import PROTOCOL_KINDS
from models.material import MATERIAL
from models.registry import DEVICES


def test_every_device_output_is_a_channel_with_its_unit() -> None:
    for device in DEVICES.values():
        for output in device.outputs:
            assert output.name in CHANNELS, (
                f"{device.name}: output '{output.name}' is not a channel"
            )
            assert CHANNELS[output.name].unit == output.unit, f"{device.name}: '{output.name}'"


def test_every_device_input_kind_is_a_protocol_kind() -> None:
    # ingest reads and converts exactly these kinds: a device taking another could never be driven
    for device in DEVICES.values():
        for spec in device.inputs:
            assert set(spec.kinds) <= set(PROTOCOL_KINDS), f"{device.name}: input '{spec.name}'"


def test_shared_parameter_names_have_the_shared_units() -> None:
    # a device may word a shared row its own way, or narrow its bounds, never change its unit
    for device in DEVICES.values():
        for p in device.parameters:
            if p.name in MATERIAL:
                assert p.unit == MATERIAL[p.name].unit, f"{device.name}: {p.name}"
            assert p.source, f"{device.name}: parameter '{p.name}' has no source"


def test_every_device_runs_its_seed_experiment() -> None:
    import numpy as np

    from models.parameters import ParameterSet

    for device in DEVICES.values():
        seed = device.seed_experiment()
        setup = device.setup(seed.geometry, seed.ambient_c)
        time = np.linspace(0.0, seed.t_end, 200)
        sim = device.simulate(
            ParameterSet.from_specs(device.parameters), seed.inputs, time, setup=setup
        )
        assert set(sim.outputs) == {o.name for o in device.outputs}, device.name
        assert all(np.all(np.isfinite(v)) for v in sim.outputs.values()), device.name
        assert device.headlines(sim), device.name


def _numbers(geometry: dict, prefix: str = "") -> dict[str, float]:
    """Dotted key -> value of every non-integer number of a geometry (counts are not moved)."""
    out: dict[str, float] = {}
    for key, value in geometry.items():
        if isinstance(value, dict):
            out |= _numbers(value, f"{prefix}{key}.")
        elif isinstance(value, float):
            out[f"{prefix}{key}"] = value
    return out


def test_every_number_of_a_seed_geometry_has_a_declared_unit_and_can_be_moved() -> None:
    import copy

    for device in DEVICES.values():
        seed = device.seed_experiment()
        numbers = _numbers(dict(seed.geometry))
        assert set(numbers) <= set(device.geometry_units), device.name
        for key, value in numbers.items():  # what a per-session geometry parameter does
            moved = copy.deepcopy(dict(seed.geometry))
            *path, last = key.split(".")
            node = moved
            for part in path:
                node = node[part]
            node[last] = value * 1.01
            device.setup(moved, seed.ambient_c)
