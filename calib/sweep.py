"""A parameter sweep: the device's headline outputs at every point of a grid (no I/O).

A StudyCase is one reference run (parameters, geometry, ambient, inputs, output times) and the
variables a point sets; ``evaluate`` simulates one point, ``run_points`` all of them, in chunks
on a local process pool. A point whose simulation fails (a singular parameter set, a setup the
device rejects) gets NaN outputs and its one-line error; the others are unaffected. With material
samples (calib.sweep_uncertainty) each point is simulated once per sample as well, and the 5th
and 95th percentiles of every output are kept.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from calib.sweep_spec import Variable
from models.base import Inputs
from models.errors import ModelError, ProtocolError, SetupError
from models.headlines import HeadlineOutput, headline_outputs, headline_values
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.registry import get_device

PERCENTILES = (5.0, 95.0)  # the spread columns of a sweep with material samples
POINTS_PER_TASK = 25  # points per pool task: amortises pickling the case (about 1 ms a point)


@dataclass(frozen=True, kw_only=True)
class StudyCase:
    """The reference run a sweep or design changes, and the variables a point sets."""

    model: str
    params: ParameterSet
    geometry: Mapping[str, Any]
    ambient_c: float
    inputs: Mapping[str, Protocol]
    time: np.ndarray
    variables: tuple[Variable, ...]

    @property
    def outputs(self) -> tuple[HeadlineOutput, ...]:
        device = get_device(self.model)
        return headline_outputs(self.model, {o.name: o.unit for o in device.outputs})


def _set_leaf(geometry: dict[str, Any], dotted: str, value: float) -> None:
    parts = dotted.split(".")
    node = geometry
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    old = node.get(parts[-1])
    if isinstance(old, int) and not isinstance(old, bool):  # a count: keep it a whole number
        if value != round(value):
            raise SetupError(f"geometry.{dotted}: expected a whole number, found {value!r}")
        node[parts[-1]] = int(round(value))
    else:
        node[parts[-1]] = value


def _scaled(protocol: Protocol, peak: float) -> Protocol:
    largest = float(np.max(np.abs(protocol.values)))
    if largest == 0.0:
        raise ProtocolError(f"input '{protocol.kind}': an all-zero protocol cannot be scaled")
    return Protocol(
        kind=protocol.kind,
        time=protocol.time,
        values=protocol.values * (peak / largest),
        interpolation=protocol.interpolation,
    )


def configure(
    case: StudyCase, point: Mapping[str, float], material: Mapping[str, float] | None = None
) -> tuple[ParameterSet, Any, Inputs]:
    """(parameters, validated setup, inputs) of ``case`` at ``point`` (material sample first)."""
    device = get_device(case.model)
    values = dict(material or {})
    geometry = copy.deepcopy(dict(case.geometry))
    ambient = case.ambient_c
    inputs = dict(case.inputs)
    for variable in case.variables:
        value = point[variable.name]
        if variable.kind == "parameter":
            values[variable.key] = value
        elif variable.kind == "geometry":
            _set_leaf(geometry, variable.key, value)
        elif variable.kind == "ambient":
            ambient = value
        else:
            inputs[variable.key] = _scaled(inputs[variable.key], value)
    params = case.params.with_values(values) if values else case.params
    return params, device.setup(geometry, ambient), inputs


def evaluate(
    case: StudyCase, point: Mapping[str, float], material: Mapping[str, float] | None = None
) -> dict[str, float]:
    """The headline outputs at ``point``; a failing run raises its ModelError."""
    device = get_device(case.model)
    params, setup, inputs = configure(case, point, material)
    simulation = device.simulate(params, inputs, case.time, setup=setup)
    return headline_values(case.model, {o.name: o.unit for o in device.outputs}, simulation, inputs)


@dataclass(frozen=True, kw_only=True)
class PointResult:
    """Outputs at one point, their spread over the material samples, or why the run failed."""

    values: np.ndarray  # one per headline output, NaN where undefined or failed
    low: np.ndarray | None = None  # 5th percentile over the samples
    high: np.ndarray | None = None  # 95th percentile
    error: str | None = None


def evaluate_point(
    case: StudyCase, point: Mapping[str, float], samples: Sequence[Mapping[str, float]] = ()
) -> PointResult:
    """``evaluate`` as a PointResult: NaN and the message instead of an exception."""
    names = [o.name for o in case.outputs]
    nan = np.full(len(names), math.nan)
    try:
        outputs = evaluate(case, point)
        values = np.array([outputs[n] for n in names])
    except ModelError as error:
        return PointResult(values=nan, error=str(error))
    if not samples:
        return PointResult(values=values)
    spread = np.full((len(samples), len(names)), math.nan)
    for i, sample in enumerate(samples):
        try:
            outputs = evaluate(case, point, sample)
        except ModelError:
            continue  # a failing sample counts as missing in the percentiles
        spread[i] = [outputs[n] for n in names]
    with np.errstate(all="ignore"):
        finite = np.isfinite(spread).any(axis=0)
        low, high = np.full(len(names), math.nan), np.full(len(names), math.nan)
        if finite.any():
            low[finite], high[finite] = np.nanpercentile(spread[:, finite], PERCENTILES, axis=0)
    return PointResult(values=values, low=low, high=high)


def _evaluate_chunk(
    case: StudyCase, points: Sequence[Mapping[str, float]], samples: Sequence[Mapping[str, float]]
) -> list[PointResult]:
    return [evaluate_point(case, point, samples) for point in points]


_WORKER: dict[str, Any] = {}  # a pool worker's case and samples, sent once (initializer)


def _start_worker(case: StudyCase, samples: Sequence[Mapping[str, float]]) -> None:
    _WORKER.update(case=case, samples=samples)


def _worker_chunk(points: Sequence[Mapping[str, float]]) -> list[PointResult]:
    return _evaluate_chunk(_WORKER["case"], points, _WORKER["samples"])


def run_points(
    case: StudyCase,
    points: Sequence[Mapping[str, float]],
    *,
    samples: Sequence[Mapping[str, float]] = (),
    workers: int = 1,
    points_per_task: int = POINTS_PER_TASK,
    on_done: Callable[[int], None] | None = None,
) -> list[PointResult]:
    """Evaluate every point, in order; ``workers`` > 1 runs chunks on a process pool.

    ``on_done`` is called with the number of points finished so far (for progress).
    """
    chunks = [points[i : i + points_per_task] for i in range(0, len(points), points_per_task)]
    results: list[list[PointResult] | None] = [None] * len(chunks)
    done = 0
    if workers <= 1 or len(chunks) == 1:
        for i, chunk in enumerate(chunks):
            results[i] = _evaluate_chunk(case, chunk, samples)
            done += len(chunk)
            if on_done:
                on_done(done)
    else:
        with ProcessPoolExecutor(
            max_workers=min(workers, len(chunks)),
            initializer=_start_worker,
            initargs=(case, list(samples)),
        ) as pool:
            futures = {pool.submit(_worker_chunk, chunk): i for i, chunk in enumerate(chunks)}
            for future in as_completed(futures):
                i = futures[future]
                results[i] = future.result()
                done += len(chunks[i])
                if on_done:
                    on_done(done)
    return [r for chunk in results for r in (chunk or [])]


def column(name: str, unit: str, stat: str = "") -> str:
    """``<name> [<unit>]`` or ``<name> <stat> [<unit>]`` (the simulation CSV convention)."""
    return f"{name} {stat} [{unit}]" if stat else f"{name} [{unit}]"


def sweep_table(
    case: StudyCase, points: Sequence[Mapping[str, float]], results: Sequence[PointResult]
) -> pd.DataFrame:
    """One row per point: the varied values, then each output (and its p5/p95 with samples)."""
    data: dict[str, Any] = {
        column(v.name, v.unit): [p[v.name] for p in points] for v in case.variables
    }
    spread = any(r.low is not None for r in results)
    for j, out in enumerate(case.outputs):
        data[column(out.name, out.unit)] = [r.values[j] for r in results]
        if spread:
            for stat, attr in (("p5", "low"), ("p95", "high")):
                data[column(out.name, out.unit, stat)] = [
                    math.nan if getattr(r, attr) is None else getattr(r, attr)[j] for r in results
                ]
    return pd.DataFrame(data)
