"""The calibration problem: a device, its experiments (sessions), targets, weights and nuisances.

A Problem only turns parameter values into weighted residuals; lmfit minimises them
(calib.fit). Residual of a target sample: (simulated + offset - measured) / sigma.

Material parameters are shared by every experiment. Nuisance parameters take one value per
experiment: a time offset, a measurement offset of a channel, the ambient temperature, or a
number of the manifest's geometry (e.g. the preload).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from calib.errors import CalibError
from ingest.channels import CHANNELS
from models.base import Device, Inputs, Simulation
from models.parameters import ParameterSet

NoValues: Mapping[str, float] = {}


@dataclass(frozen=True, kw_only=True)
class Target:
    """A measured channel to reproduce: samples, unit and per-sample 1-sigma noise."""

    channel: str
    unit: str
    time: np.ndarray
    values: np.ndarray
    sigma: np.ndarray
    sigma_method: str
    clean: np.ndarray | None = None  # the Kalman-smoothed values, for the report only


@dataclass(frozen=True, kw_only=True)
class ExperimentData:
    """One session as the fitter sees it: geometry, ambient, inputs and targets.

    ``setup`` is the device's validated setup of ``geometry`` and ``ambient_c``; it is rebuilt
    only when a nuisance parameter changes one of them.
    """

    session: str
    setup: Any
    inputs: Inputs
    targets: tuple[Target, ...]
    meta: Mapping[str, Any]
    geometry: Mapping[str, Any]
    ambient_c: float

    @property
    def times(self) -> np.ndarray:
        """Union of the targets' sample times [s] (where the device is simulated)."""
        return np.unique(np.concatenate([t.time for t in self.targets]))


OFFSET_BOUND = 1e6  # |offset| of a channel, in its unit: effectively unbounded


@dataclass(frozen=True)
class TimeOffset:
    """The session's clock offset: measured time = model time + offset [s]."""

    name: ClassVar[str] = "time_offset"
    unit: ClassVar[str] = "s"
    default_bounds: ClassVar[tuple[float, float]] = (-10.0, 10.0)


@dataclass(frozen=True)
class Ambient:
    """The session's ambient temperature [degC], starting at its manifest's ``ambient_c``."""

    name: ClassVar[str] = "ambient_c"
    unit: ClassVar[str] = "degC"
    default_bounds: ClassVar[tuple[float, float]] = (-30.0, 80.0)


@dataclass(frozen=True)
class ChannelOffset:
    """A measurement offset of a fitted channel: measured = simulated + offset [channel unit]."""

    channel: str
    default_bounds: ClassVar[tuple[float, float]] = (-OFFSET_BOUND, OFFSET_BOUND)

    def __post_init__(self) -> None:
        if self.channel not in CHANNELS:
            raise CalibError(f"offset.{self.channel}: '{self.channel}' is not a channel")

    @property
    def name(self) -> str:
        return f"offset.{self.channel}"

    @property
    def unit(self) -> str:
        return CHANNELS[self.channel].unit


@dataclass(frozen=True)
class GeometryValue:
    """A number of the manifest's geometry at ``path`` (e.g. ``("load", "preload_n")``), in the
    ``unit`` its device declares for that key (``Device.geometry_units``)."""

    path: tuple[str, ...]
    unit: str
    default_bounds: ClassVar[tuple[float, float]] = (0.0, OFFSET_BOUND)

    @property
    def name(self) -> str:
        return ".".join(("geometry", *self.path))


PerSessionQuantity = TimeOffset | Ambient | ChannelOffset | GeometryValue


@dataclass(frozen=True)
class Nuisance:
    """A quantity with one value per experiment, within ``[lower, upper]`` (in its unit).

    Results name it ``<name>[<session>]``: ``time_offset``, ``ambient_c``, ``offset.<channel>``
    or ``geometry.<key>.<key>``.
    """

    quantity: PerSessionQuantity
    lower: float
    upper: float

    def __post_init__(self) -> None:
        if not self.lower < self.upper:
            raise CalibError(
                f"per-session parameter '{self.name}': lower bound ({self.lower!r}) must be "
                f"less than upper bound ({self.upper!r})"
            )

    @property
    def name(self) -> str:
        return self.quantity.name

    @property
    def unit(self) -> str:
        return self.quantity.unit

    def applies_to(self, experiment: ExperimentData) -> bool:
        """Whether the session has what this nuisance moves (an offset needs its channel)."""
        if isinstance(self.quantity, ChannelOffset):
            return any(t.channel == self.quantity.channel for t in experiment.targets)
        return True

    def initial(self, experiment: ExperimentData) -> float:
        """The value the session's manifest implies (offsets start at zero)."""
        if isinstance(self.quantity, Ambient):
            return float(experiment.ambient_c)
        if isinstance(self.quantity, GeometryValue):
            return float(_lookup(experiment.geometry, self.quantity.path, self.name))
        return 0.0


def _lookup(geometry: Mapping[str, Any], keys: Sequence[str], name: str) -> Any:
    node: Any = geometry
    for key in keys:
        if not isinstance(node, Mapping) or key not in node:
            raise CalibError(f"per-session parameter '{name}': the geometry has no '{key}'")
        node = node[key]
    if isinstance(node, bool) or not isinstance(node, int | float):
        raise CalibError(f"per-session parameter '{name}': expected a number in the geometry")
    return node


class Problem:
    """Device + experiments + shared parameters (``vary`` says which) + per-session nuisances."""

    def __init__(
        self,
        device: Device,
        *,
        experiments: tuple[ExperimentData, ...],
        params: ParameterSet,
        nuisances: tuple[Nuisance, ...] = (),
    ) -> None:
        self.device = device
        self.experiments = experiments
        self.params = params
        self.nuisances = nuisances
        self._times = [e.times for e in experiments]
        self._index = [
            [np.searchsorted(times, t.time) for t in e.targets]
            for e, times in zip(experiments, self._times, strict=True)
        ]
        # channel -> the name of its offset's per-session value
        self._offsets = {
            n.quantity.channel: n.name for n in nuisances if isinstance(n.quantity, ChannelOffset)
        }
        channels = {t.channel for e in experiments for t in e.targets}
        for n in nuisances:
            if isinstance(n.quantity, ChannelOffset) and n.quantity.channel not in channels:
                raise CalibError(
                    f"per-session parameter '{n.name}': no fitted channel "
                    f"'{n.quantity.channel}'; fitted channels: {', '.join(sorted(channels))}"
                )
            for e in experiments:
                if n.applies_to(e):
                    n.initial(e)  # checks geometry paths now, not in the middle of a fit

    @property
    def ndata(self) -> int:
        return sum(t.values.size for e in self.experiments for t in e.targets)

    def session_nuisances(self) -> list[tuple[Nuisance, ...]]:
        """Per experiment, the nuisances that apply to it (``offset.force`` only where force is)."""
        return [tuple(n for n in self.nuisances if n.applies_to(e)) for e in self.experiments]

    def initial_nuisances(self) -> list[dict[str, float]]:
        """Per experiment, the starting value of every nuisance that applies to it."""
        return [
            {n.name: n.initial(e) for n in applicable}
            for e, applicable in zip(self.experiments, self.session_nuisances(), strict=True)
        ]

    def _setup(self, experiment: ExperimentData, values: Mapping[str, float]) -> Any:
        """The experiment's setup, rebuilt where a nuisance moves its ambient or geometry."""
        moved = [
            (n.quantity, values[n.name])
            for n in self.nuisances
            if n.name in values and isinstance(n.quantity, Ambient | GeometryValue)
        ]
        if not moved:
            return experiment.setup
        geometry = copy.deepcopy(dict(experiment.geometry))
        ambient_c = experiment.ambient_c
        for quantity, value in moved:
            if isinstance(quantity, Ambient):
                ambient_c = value
                continue
            *path, last = quantity.path
            node = geometry
            for key in path:
                node = node[key]
            node[last] = value
        return self.device.setup(geometry, ambient_c)

    def simulate(
        self, params: ParameterSet, per_session: Sequence[Mapping[str, float]] | None = None
    ) -> list[Simulation]:
        """One Simulation per experiment at the union of its target times (minus time offset)."""
        per_session = per_session or [NoValues] * len(self.experiments)
        return [
            self.device.simulate(
                params,
                e.inputs,
                times - values.get("time_offset", 0.0),
                setup=self._setup(e, values),
            )
            for e, times, values in zip(self.experiments, self._times, per_session, strict=True)
        ]

    def predictions(
        self, params: ParameterSet, per_session: Sequence[Mapping[str, float]] | None = None
    ) -> list[list[np.ndarray]]:
        """Predicted measurements at each target's sample times, per experiment and target."""
        per_session = per_session or [NoValues] * len(self.experiments)
        result = []
        sims = self.simulate(params, per_session)
        for sim, e, index, values in zip(
            sims, self.experiments, self._index, per_session, strict=True
        ):
            result.append(
                [
                    sim[t.channel][i] + values.get(self._offsets.get(t.channel, ""), 0.0)
                    for t, i in zip(e.targets, index, strict=True)
                ]
            )
        return result

    def residual(
        self, values: Mapping[str, float], per_session: Sequence[Mapping[str, float]] | None = None
    ) -> np.ndarray:
        """Weighted residuals (predicted - measured) / sigma of every target sample."""
        params = self.params.with_values(values)
        parts = [
            (p - t.values) / t.sigma
            for e, preds in zip(
                self.experiments, self.predictions(params, per_session), strict=True
            )
            for t, p in zip(e.targets, preds, strict=True)
        ]
        return np.concatenate(parts)
