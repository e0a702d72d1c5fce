"""Protocol: the input of a device over time (current, voltage, duty, temperature or stress).

Values are in the SI unit of their kind (temperature in degC): a protocol read from a file or
a manifest is converted where it is read (ingest, which declares the kinds and their units);
calib hands the SI arrays over. Which kinds a device takes is declared by its ``InputSpec``
and checked by ``models.base.check_inputs``. Steps hold their value until the next break
point (zero-order hold); a sampled trace is interpolated linearly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from models.errors import ProtocolError


@dataclass(frozen=True, kw_only=True)
class Protocol:
    """An input signal: its kind, break points and how values between them are read.

    Parameters
    ----------
    kind : what the values are (``current``, ``voltage``, ``duty``, ...); the device's
        ``InputSpec`` says which kinds it takes.
    time : break points [s], strictly increasing.
    values : value from each break point on, in the SI unit of ``kind`` (A, V, 1, degC, Pa, rad).
    interpolation : ``"hold"`` (steps) or ``"linear"`` (a sampled trace).
    """

    kind: str
    time: np.ndarray
    values: np.ndarray
    interpolation: Literal["hold", "linear"] = "hold"

    def __post_init__(self) -> None:
        if self.interpolation not in ("hold", "linear"):
            raise ProtocolError(
                f"protocol '{self.kind}': interpolation must be 'hold' or 'linear', "
                f"found '{self.interpolation}'"
            )
        time = np.array(self.time, dtype=np.float64)
        values = np.array(self.values, dtype=np.float64)
        if time.ndim != 1 or time.shape != values.shape or time.size == 0:
            raise ProtocolError(
                f"protocol '{self.kind}': time and values must be 1-D of equal, non-zero length"
            )
        if not (np.all(np.isfinite(time)) and np.all(np.isfinite(values))):
            raise ProtocolError(f"protocol '{self.kind}': times and values must be finite")
        if np.any(np.diff(time) <= 0):
            i = int(np.argmax(np.diff(time) <= 0))
            raise ProtocolError(
                f"protocol '{self.kind}': times must be strictly increasing; step {i + 1} at "
                f"{float(time[i + 1])!r} s follows {float(time[i])!r} s"
            )
        time.flags.writeable = False
        values.flags.writeable = False
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "values", values)

    @classmethod
    def steps(cls, kind: str, steps: list[list[float]] | np.ndarray) -> Protocol:
        """Piecewise-constant protocol from ``[[t0, v0], [t1, v1], ...]``."""
        array = np.asarray(steps, dtype=np.float64)
        if array.ndim != 2 or array.shape[1] != 2:
            raise ProtocolError(
                f"protocol '{kind}': steps must be a list of [time, value] pairs, "
                f"found shape {array.shape}"
            )
        return cls(kind=kind, time=array[:, 0], values=array[:, 1], interpolation="hold")

    def value_at(self, t: np.ndarray | float) -> np.ndarray:
        """Input at times ``t``; before the first break point the first value holds."""
        t = np.asarray(t, dtype=np.float64)
        if self.interpolation == "linear":
            return np.interp(t, self.time, self.values)
        index = np.searchsorted(self.time, t, side="right") - 1
        return self.values[np.clip(index, 0, self.values.size - 1)]

    @property
    def end_time(self) -> float:
        """The last break point [s]."""
        return float(self.time[-1])
