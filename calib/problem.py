"""The calibration problem: a device, its experiments (sessions), targets and weights.

A Problem only turns parameter values into weighted residuals; lmfit minimises them
(calib.fit). Residual of a target sample: (simulated - measured) / sigma.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.base import Device, Inputs, Simulation
from models.parameters import ParameterSet


@dataclass(frozen=True)
class Target:
    """A measured channel to reproduce: samples, unit and per-sample 1-sigma noise."""

    channel: str
    unit: str
    time: np.ndarray
    values: np.ndarray
    sigma: np.ndarray
    sigma_method: str


@dataclass(frozen=True)
class ExperimentData:
    """One session as the fitter sees it: setup, inputs (name -> Protocol) and targets."""

    session: str
    setup: Any
    inputs: Inputs
    targets: tuple[Target, ...]
    meta: Mapping[str, Any]

    @property
    def times(self) -> np.ndarray:
        """Union of the targets' sample times [s] (where the device is simulated)."""
        return np.unique(np.concatenate([t.time for t in self.targets]))


class Problem:
    """Device + experiments + parameters (the ``vary`` flags say which are free)."""

    def __init__(
        self, device: Device, experiments: tuple[ExperimentData, ...], params: ParameterSet
    ) -> None:
        self.device = device
        self.experiments = experiments
        self.params = params
        self._times = [e.times for e in experiments]
        self._index = [
            [np.searchsorted(times, t.time) for t in e.targets]
            for e, times in zip(experiments, self._times, strict=True)
        ]

    @property
    def ndata(self) -> int:
        return sum(t.values.size for e in self.experiments for t in e.targets)

    def simulate(self, params: ParameterSet) -> list[Simulation]:
        """One Simulation per experiment at the union of its target times."""
        return [
            self.device.simulate(params, e.inputs, times, e.setup)
            for e, times in zip(self.experiments, self._times, strict=True)
        ]

    def predictions(self, params: ParameterSet) -> list[list[np.ndarray]]:
        """Simulated values at each target's sample times, per experiment and target."""
        result = []
        for sim, e, index in zip(self.simulate(params), self.experiments, self._index, strict=True):
            result.append([sim[t.channel][i] for t, i in zip(e.targets, index, strict=True)])
        return result

    def residual(self, values: Mapping[str, float]) -> np.ndarray:
        """Weighted residuals (simulated - measured) / sigma of every target sample."""
        params = self.params.with_values(values)
        parts = [
            (p - t.values) / t.sigma
            for e, preds in zip(self.experiments, self.predictions(params), strict=True)
            for t, p in zip(e.targets, preds, strict=True)
        ]
        return np.concatenate(parts)
