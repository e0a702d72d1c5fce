"""Provenance, Trace and Recording: the frozen data types every stage passes on.

Numpy only, no I/O. Each stage returns a new Recording instead of changing one.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ingest.channels import CHANNELS
from ingest.errors import TraceError


@dataclass(frozen=True)
class Provenance:
    """Where a Trace came from: the file, its sha256 and the column or topic inside it."""

    path: str
    sha256: str
    locator: str

    def to_dict(self) -> dict[str, str]:
        return {"path": self.path, "sha256": self.sha256, "locator": self.locator}


def _read_only_throughout(values: object) -> bool:
    """Whether ``values`` is a contiguous float64 array that no array under it can write to.

    Such an array is as frozen as a copy would be, so Traces may share it (e.g. one time base
    for every channel of a file); anything writeable, strided, or on memory not owned by a
    numpy array (a buffer, a memory map) is copied.
    """
    if not isinstance(values, np.ndarray) or values.dtype != np.float64:
        return False
    if not values.flags.c_contiguous:
        return False
    array = values
    while isinstance(array, np.ndarray):
        if array.flags.writeable:
            return False
        if array.base is None:
            return True
        array = array.base
    return False


def _frozen_array(values: object, what: str) -> np.ndarray:
    if _read_only_throughout(values):
        array = values
    else:
        array = np.array(values, dtype=np.float64, copy=True)
    if array.ndim != 1:
        raise TraceError(f"{what} must be one-dimensional, found shape {array.shape}")
    array.flags.writeable = False
    return array


def is_valid_time(time: np.ndarray) -> bool:
    """Whether ``time`` is non-empty, finite and strictly increasing, in one comparison pass.

    Strictly increasing between finite ends means all finite (NaN fails every comparison), so
    only a failing time base needs a second look, to say what is wrong.
    """
    return bool(
        time.size
        and np.isfinite(time[0])
        and np.isfinite(time[-1])
        and np.all(time[1:] > time[:-1])
    )


def _check_time(time: np.ndarray, channel: str) -> None:
    """Times must be finite and strictly increasing (the message says where not)."""
    if is_valid_time(time):
        return
    if not np.all(np.isfinite(time)):
        raise TraceError(f"trace '{channel}': time contains NaN or infinity")
    i = int(np.argmax(time[1:] <= time[:-1]))
    raise TraceError(
        f"trace '{channel}': time must be strictly increasing; "
        f"sample {i + 1} at {float(time[i + 1])!r} s follows {float(time[i])!r} s"
    )


@dataclass(frozen=True, kw_only=True)
class Trace:
    """One sampled signal of a canonical channel, in that channel's SI unit.

    Parameters
    ----------
    channel : name from ``ingest.channels.CHANNELS``, e.g. ``"force"``.
    unit : must equal the channel's unit (``"N"`` for force); checked.
    time : sample times [s] since the session start, finite and strictly increasing.
    values : samples, same length as ``time``; NaN marks a missing sample.
    provenance : file, sha256 and column of the raw data.
    sigma : optional 1-sigma measurement noise per sample, in ``unit``.

    The arrays are stored as read-only float64 copies; one that is read-only throughout
    already (a reader's frozen column, another Trace's time) is kept as it is, not copied.
    """

    channel: str
    unit: str
    time: np.ndarray
    values: np.ndarray
    provenance: Provenance
    sigma: np.ndarray | None = None

    def __post_init__(self) -> None:
        spec = CHANNELS.get(self.channel)
        if spec is None:
            raise TraceError(
                f"trace channel '{self.channel}' is not a canonical channel; "
                f"known: {', '.join(sorted(CHANNELS))}"
            )
        if self.unit != spec.unit:
            raise TraceError(
                f"trace '{self.channel}': unit must be '{spec.unit}', found '{self.unit}'"
            )
        time = _frozen_array(self.time, f"trace '{self.channel}' time")
        values = _frozen_array(self.values, f"trace '{self.channel}' values")
        if time.size != values.size:
            raise TraceError(f"trace '{self.channel}': {time.size} times but {values.size} values")
        if time.size < 2:
            raise TraceError(f"trace '{self.channel}': needs at least 2 samples, found {time.size}")
        _check_time(time, self.channel)
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "values", values)
        if self.sigma is not None:
            sigma = _frozen_array(self.sigma, f"trace '{self.channel}' sigma")
            if sigma.size != values.size:
                raise TraceError(
                    f"trace '{self.channel}': {sigma.size} sigmas but {values.size} values"
                )
            if np.any(~(sigma > 0)):
                raise TraceError(f"trace '{self.channel}': sigma must be positive and finite")
            object.__setattr__(self, "sigma", sigma)

    @property
    def duration(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.time[-1] - self.time[0])

    def with_sigma(self, sigma: np.ndarray | float) -> Trace:
        """Return a copy with per-sample noise ``sigma`` (a scalar is broadcast)."""
        sigma_array = np.broadcast_to(np.asarray(sigma, dtype=np.float64), self.values.shape)
        return Trace(
            channel=self.channel,
            unit=self.unit,
            time=self.time,
            values=self.values,
            provenance=self.provenance,
            sigma=sigma_array,
        )

    def shifted(self, offset_s: float) -> Trace:
        """Return a copy with ``offset_s`` [s] added to every time stamp."""
        time = self.time + offset_s
        time.flags.writeable = False  # a new array no one else holds: the Trace keeps it
        return Trace(
            channel=self.channel,
            unit=self.unit,
            time=time,
            values=self.values,
            provenance=self.provenance,
            sigma=self.sigma,
        )


@dataclass(frozen=True)
class Recording:
    """One session: its Traces keyed by channel, plus metadata (device, geometry, hashes).

    ``meta`` holds JSON-like values from the manifest (strings, numbers, nested mappings).
    """

    session: str
    traces: Mapping[str, Trace]
    meta: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.session:
            raise TraceError("recording: session id must not be empty")
        for key, trace in self.traces.items():
            if key != trace.channel:
                raise TraceError(
                    f"recording '{self.session}': key '{key}' holds a trace of channel "
                    f"'{trace.channel}'"
                )
        object.__setattr__(self, "traces", MappingProxyType(dict(self.traces)))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    def __getitem__(self, channel: str) -> Trace:
        try:
            return self.traces[channel]
        except KeyError:
            raise KeyError(
                f"recording '{self.session}' has no channel '{channel}'; "
                f"channels present: {', '.join(sorted(self.traces)) or 'none'}"
            ) from None

    def __contains__(self, channel: object) -> bool:
        return channel in self.traces

    def __iter__(self) -> Iterator[str]:
        return iter(self.traces)

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(self.traces)

    def with_trace(self, trace: Trace) -> Recording:
        """Return a new Recording with ``trace`` added or replaced."""
        traces = dict(self.traces)
        traces[trace.channel] = trace
        return Recording(self.session, traces, self.meta)
