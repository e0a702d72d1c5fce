"""What every device model declares, and the Simulation it returns.

A device is an object with declared parameters, inputs and outputs and a
``simulate(params, inputs, time, setup=setup)`` method, where ``inputs`` maps each declared input name
to a Protocol; calib and the CLI rely on nothing else.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, TypeVar
from typing import Protocol as TypingProtocol

import numpy as np

from models.errors import ProtocolError, SimulationError
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol

Inputs = Mapping[str, Protocol]  # input name (InputSpec.name) -> its protocol


@dataclass(frozen=True)
class InputSpec:
    """An input a device accepts: its name and the protocol kinds it can be given as."""

    name: str
    kinds: tuple[str, ...]
    description: str


@dataclass(frozen=True)
class OutputSpec:
    """An output channel of a device, with its unit (the channel table's SI unit)."""

    name: str
    unit: str
    description: str


@dataclass(frozen=True, kw_only=True)
class Experiment:
    """A device's reference experiment: inputs, setup description and duration."""

    description: str
    inputs: Inputs
    geometry: Mapping[str, Any]
    ambient_c: float
    t_end: float


@dataclass(frozen=True, kw_only=True)
class Headline:
    """A number of a seed experiment, next to the paper's value where it has one."""

    name: str
    value: float
    unit: str
    paper: float | None
    source: str


@dataclass(frozen=True, kw_only=True)
class Simulation:
    """Simulated outputs of a device at the requested times.

    ``outputs`` maps channel -> values; ``units`` maps channel -> unit (``models.base.OutputSpec``).
    """

    device: str
    time: np.ndarray
    outputs: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=np.float64)
        for name, values in self.outputs.items():
            if np.shape(values) != time.shape:
                raise SimulationError(
                    f"{self.device}: output '{name}' has shape {np.shape(values)}, "
                    f"time has {time.shape}"
                )
            if name not in self.units:
                raise SimulationError(f"{self.device}: output '{name}' has no unit")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "outputs", MappingProxyType(dict(self.outputs)))
        object.__setattr__(self, "units", MappingProxyType(dict(self.units)))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))

    def __getitem__(self, channel: str) -> np.ndarray:
        try:
            return self.outputs[channel]
        except KeyError:
            raise KeyError(
                f"{self.device} simulation has no output '{channel}'; "
                f"outputs: {', '.join(self.outputs)}"
            ) from None


SetupT = TypeVar("SetupT")  # a device's validated setup (e.g. WireSetup), opaque to calib


class Device(TypingProtocol[SetupT]):
    """The interface of a device model (structural: any object with these members).

    ``Device[S]``: ``setup`` returns an ``S`` and ``simulate`` takes that ``S`` back; a bare
    ``Device`` is ``Device[Any]``.
    """

    name: str
    version: str
    seed: str
    description: str
    parameters: tuple[ParamSpec, ...]
    default_free: tuple[str, ...]
    inputs: tuple[InputSpec, ...]
    outputs: tuple[OutputSpec, ...]
    geometry_units: Mapping[str, str]  # numbers of the geometry -> unit (models.setup_keys)

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> SetupT:
        """Validate the manifest's geometry/load description; SetupError names the key."""
        ...

    def simulate(
        self, params: ParameterSet, inputs: Inputs, time: np.ndarray, *, setup: SetupT
    ) -> Simulation:
        """Outputs at ``time`` [s] for ``inputs``; raises SimulationError on failure."""
        ...

    def seed_experiment(self) -> Experiment:
        """The experiment ``calib simulate MODEL`` runs without a protocol file."""
        ...

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """The seed experiment's headline numbers (with the paper's values) from its simulation."""
        ...


def check_inputs(device: str, specs: tuple[InputSpec, ...], inputs: Inputs) -> None:
    """Raise ProtocolError unless ``inputs`` gives each declared input once, of an accepted kind."""
    names = [s.name for s in specs]
    unknown = sorted(set(inputs) - set(names))
    if unknown:
        raise ProtocolError(f"{device}: unknown input '{unknown[0]}'; inputs: {', '.join(names)}")
    for spec in specs:
        if spec.name not in inputs:
            raise ProtocolError(f"{device}: input '{spec.name}' is missing ({spec.description})")
        kind = inputs[spec.name].kind
        if kind not in spec.kinds:
            raise ProtocolError(
                f"{device}: input '{spec.name}' must be a {' or '.join(spec.kinds)} protocol, "
                f"found '{kind}'"
            )
