"""The ``sensors:`` part of the manifest: one raw file, its format, reading options, time base
and channel map (unit, scale, known-weight calibration, bridge, tare).

Column locators by format: csv/tsv/mts/graphtec-gl/fluke/xlsx use the header text (xlsx also an
Excel letter such as ``I``), lvm the header name or, without header, the 1-based position
(``"2"``), tdms ``GROUP/CHANNEL``, mcap ``TOPIC:FIELD`` (dotted, ``[i]`` for array elements),
mat ``variable:`` with ``position: N`` for a matrix column (`ingest.mat_schema`).

A ``video`` sensor (an overhead camera) has no ``time`` or ``channels``: the tracker
(`vision.pipeline.track_video`) gives the ``angle`` channel on the container's time stamps. It
takes ``markers`` (shapes, the default, or aruco) and, with aruco, ``dictionary``.
"""

from __future__ import annotations

import codecs
import difflib
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, field_validator, model_validator

from ingest.calibration_schema import CalibrationSpec, check_calibration, points_as_line
from ingest.channels import CHANNELS
from ingest.mat_schema import check_variables, variable_as_column
from ingest.schema_base import (
    Char,
    Name,
    Number,
    Positive,
    Schema,
    Text,
    check_unit,
    integer_as_text,
    invalid,
)

SUPPORTED_FORMATS: tuple[str, ...] = (
    "csv", "tsv", "graphtec-gl", "mts", "lvm", "fluke", "xlsx", "tdms", "mcap", "mat", "video",
)  # fmt: skip
"""Raw file formats: a reader in ``ingest.readers``, or the tracker of ``vision`` for video."""
VIDEO = "video"
VIDEO_KEYS: tuple[str, ...] = ("file", "format", "markers", "dictionary", "trigger")
"""Every key a video sensor takes."""
VIDEO_CHANNEL = "angle"
"""The channel a video sensor gives (the cam angle tracked from its markers)."""

# Reading options each format accepts, besides file, format, time and channels.
FORMAT_OPTIONS: dict[str, tuple[str, ...]] = {
    "csv": ("delimiter", "decimal", "header_rows", "units_row", "encoding", "na_values", "comment"),
    "tsv": ("delimiter", "decimal", "header_rows", "units_row", "encoding", "na_values", "comment"),
    "graphtec-gl": ("encoding",),
    "mts": ("encoding", "na_values"),
    "lvm": ("encoding", "delimiter", "decimal"),
    "fluke": ("encoding",),
    "xlsx": ("sheet", "header_rows"),
    "tdms": (),
    "mcap": (),
    "mat": (),
    VIDEO: ("markers", "dictionary", "trigger"),
}
TIME_FROM_FILE: tuple[str, ...] = ("tdms", "mcap", VIDEO)
DATETIME = "datetime"
"""Time unit of a clock-time column (csv/tsv), parsed with the time's ``format``."""
"""Formats whose series carry their own time axis, so ``time:`` is not given."""
_ALL_OPTIONS = frozenset(key for keys in FORMAT_OPTIONS.values() for key in keys)


class TriggerSpec(Schema):
    """A trigger light in a video's view, lit with the protocol's first step (``sync: auto``).

    ``roi`` is its image region [x, y, width, height] in pixels, inside the frame.
    """

    roi: list[Annotated[int, Field(ge=0)]]

    @field_validator("roi")
    @classmethod
    def _region(cls, roi: list[int]) -> list[int]:
        if len(roi) != 4 or roi[2] <= 0 or roi[3] <= 0:
            raise invalid(
                f"expected [x, y, width, height] in pixels with width, height > 0, found {roi}"
            )
        return roi


class TimeSpec(Schema):
    """Time of a sensor's rows: a column with its unit, or a constant sampling rate.

    ``unit: datetime`` marks a clock-time column (csv/tsv), parsed with ``format`` (strptime
    codes, e.g. ``"%Y-%m-%d %H:%M:%S.%f"``); its time is seconds since the first row.
    """

    column: Name | None = None
    variable: Name | None = None
    position: Annotated[int, Field(ge=1)] | None = None
    unit: Name | None = None
    rate_hz: Positive | None = None
    format: Text | None = None

    @model_validator(mode="before")
    @classmethod
    def _variable_as_column(cls, data: Any) -> Any:
        return variable_as_column(data)

    @model_validator(mode="after")
    def _one_source(self) -> TimeSpec:
        if (self.column is None) == (self.rate_hz is None):
            raise invalid("expected either {column, unit} or {rate_hz}, not both or neither")
        if self.column is not None:
            if self.unit is None:
                raise invalid("required key is missing (unit of the time column, e.g. s)", "unit")
            if self.unit == DATETIME:
                if self.format is None:
                    raise invalid(
                        "required key is missing (strptime format of the clock time)", "format"
                    )
                return self
            check_unit(self.unit, "s", "unit", hint=f"; or {DATETIME} with a format")
        elif self.unit is not None:
            raise invalid("a unit goes with a time column; rate_hz is always in Hz", "unit")
        if self.format is not None:
            raise invalid(f"only with unit: {DATETIME}", "format")
        return self


class BridgeSpec(Schema):
    """A Wheatstone bridge: volts -> strain, and -> curvature with ``distance_m``."""

    type: Literal["quarter", "half", "full"]
    gauge_factor: Positive
    excitation_v: Positive
    gain: Positive = 1.0
    distance_m: Positive | None = None


class TareSpec(Schema):
    """Zero the channel at a reference: a time ``window: [t0, t1]`` [s] or ``at: max|min`` of
    another channel ``of`` (both on the file's own time, before sync)."""

    window: list[Number] | None = None
    at: Literal["max", "min"] | None = None
    of: Name | None = None

    @model_validator(mode="after")
    def _one_reference(self) -> TareSpec:
        if (self.window is None) == (self.at is None):
            raise invalid("expected either window: [t0, t1] or at: max|min with of: CHANNEL")
        if self.window is not None and (len(self.window) != 2 or self.window[1] <= self.window[0]):
            raise invalid("expected [t0, t1] with t0 < t1 (seconds)", "window")
        if self.at is not None and self.of is None:
            raise invalid("required key is missing (the channel whose extreme is the zero)", "of")
        if self.window is not None and self.of is not None:
            raise invalid("only with at: max|min", "of")
        return self


class ChannelSpec(Schema):
    """One column mapped to a canonical channel: unit conversion, scale and offset, known-point
    calibration (`ingest.calibration_schema`), or a bridge; optionally tared.

    ``scale``, ``offset`` and ``calibration`` act in the declared ``unit`` when it measures the
    channel's quantity (then the unit table converts to SI), else they give the SI unit.
    """

    column: Name
    variable: Name | None = None
    position: Annotated[int, Field(ge=1)] | None = None
    unit: Name
    scale: Number | None = None
    offset: Number | None = None
    calibration: Annotated[CalibrationSpec, BeforeValidator(points_as_line)] | None = None
    bridge: BridgeSpec | None = None
    tare: TareSpec | None = None
    sigma: Positive | None = None

    @model_validator(mode="before")
    @classmethod
    def _variable_as_column(cls, data: Any) -> Any:
        return variable_as_column(data)

    @model_validator(mode="after")
    def _scale_offset(self) -> ChannelSpec:
        if self.scale == 0.0:
            raise invalid("scale must not be zero", "scale")
        if self.offset is not None and self.scale is None:
            raise invalid("offset needs a scale (value = scale * raw + offset)", "offset")
        given = [k for k in ("scale", "calibration", "bridge") if getattr(self, k) is not None]
        if len(given) > 1:
            raise invalid(
                f"give one of scale, calibration or bridge, not {' and '.join(given)}", given[1]
            )
        if self.calibration is not None:
            check_calibration(self.calibration)
        if self.bridge is not None:
            check_unit(self.unit, "V", "unit", hint=" (a bridge reads volts)")
        return self

    @property
    def direct_si(self) -> bool:
        """Whether the raw value goes to SI by the unit table alone (no sensor calibration)."""
        return self.scale is None and self.calibration is None and self.bridge is None


class Sensor(Schema):
    """One raw file: its format, reading options, time base and channel map.

    ``channels`` is required for every format but video, which gives the ``angle`` channel
    from its markers (see `channel_names`); ``markers``, ``dictionary`` and ``trigger`` are
    video options.
    """

    file: Name
    format: Literal[
        "csv", "tsv", "graphtec-gl", "mts", "lvm", "fluke", "xlsx", "tdms", "mcap", "mat", "video"
    ]
    delimiter: Char | None = None
    decimal: Char = "."
    header_rows: Annotated[int, Field(ge=0)] = 0
    units_row: bool = False
    encoding: Text = "utf-8"
    na_values: list[Annotated[str, BeforeValidator(integer_as_text)]] = []
    comment: Char | None = None
    sheet: Annotated[str, BeforeValidator(integer_as_text)] | None = None
    markers: Literal["shapes", "aruco"] | None = None
    dictionary: Text | None = None
    trigger: TriggerSpec | None = None
    time: TimeSpec | None = None
    channels: Annotated[dict[str, ChannelSpec], Field(min_length=1)] = {}

    @model_validator(mode="before")
    @classmethod
    def _format_first(cls, data: Any) -> Any:
        # The format decides which keys make sense, so an unsupported one is reported first.
        if not isinstance(data, dict):
            return data
        fmt = data.get("format")
        if isinstance(fmt, str) and fmt not in SUPPORTED_FORMATS:
            raise invalid(
                f"format '{fmt}' is not supported yet; supported: {', '.join(SUPPORTED_FORMATS)}",
                "format",
            )
        if fmt == VIDEO:
            return _video_keys(data)
        if fmt in FORMAT_OPTIONS:
            allowed = FORMAT_OPTIONS[fmt]
            for key in data:
                if key in _ALL_OPTIONS and key not in allowed:
                    listed = ", ".join(allowed) or "none"
                    raise invalid(f"not an option of format '{fmt}'; its options: {listed}", key)
            if "time" in data and fmt in TIME_FROM_FILE:
                raise invalid(f"format '{fmt}' carries its own time axis; remove time", "time")
            if "time" not in data and fmt not in TIME_FROM_FILE:
                raise invalid("required key is missing ({column, unit} or {rate_hz})", "time")
        if "delimiter" not in data and fmt in ("csv", "tsv", "lvm"):
            data = {**data, "delimiter": "\t" if fmt in ("tsv", "lvm") else ","}
        return data

    @field_validator("encoding")
    @classmethod
    def _known_encoding(cls, encoding: str) -> str:
        try:
            codecs.lookup(encoding)
        except LookupError:
            raise invalid(f"unknown text encoding '{encoding}'") from None
        return encoding

    @field_validator("channels")
    @classmethod
    def _canonical(cls, channels: dict[str, ChannelSpec]) -> dict[str, ChannelSpec]:
        for name, spec in channels.items():
            if name not in CHANNELS:
                raise invalid(f"unknown channel; expected one of: {', '.join(CHANNELS)}", name)
            if spec.direct_si:
                hint = "; or give a scale (value = scale * raw + offset)"
                check_unit(spec.unit, CHANNELS[name].unit, f"{name}.unit", hint=hint)
            if spec.bridge is not None:
                if name not in ("strain", "curvature"):
                    raise invalid("a bridge gives strain or curvature", f"{name}.bridge")
                if name == "curvature" and spec.bridge.distance_m is None:
                    raise invalid(
                        "required key is missing (distance from the neutral axis)",
                        f"{name}.bridge.distance_m",
                    )
            if spec.tare is not None and spec.tare.of is not None and spec.tare.of not in channels:
                raise invalid(
                    f"'{spec.tare.of}' is not a channel of this sensor; channels: "
                    f"{', '.join(channels)}",
                    f"{name}.tare.of",
                )
        return channels

    @model_validator(mode="after")
    def _video_or_channels(self) -> Sensor:
        # channels has a default only so that a video sensor may leave it out
        if self.format != VIDEO and "channels" not in self.model_fields_set:
            raise invalid("required key is missing", "channels")
        if self.dictionary is not None and self.markers != "aruco":
            raise invalid("only with markers: aruco", "dictionary")
        if self.dictionary is not None:
            _check_dictionary(self.dictionary)
        return self

    @model_validator(mode="after")
    def _marks_differ(self) -> Sensor:
        if (
            self.time is not None
            and self.time.unit == DATETIME
            and self.format not in ("csv", "tsv")
        ):
            raise invalid(f"a {DATETIME} time column is read from csv or tsv only", "time.unit")
        if self.delimiter is not None and self.delimiter == self.decimal:
            raise invalid(f"decimal mark and delimiter are both '{self.decimal}'", "decimal")
        return self

    @model_validator(mode="after")
    def _mat_entries(self) -> Sensor:
        entries = {"time": self.time} if self.time is not None else {}
        check_variables(
            self.format, {**entries, **{f"channels.{n}": c for n, c in self.channels.items()}}
        )
        return self

    @property
    def channel_names(self) -> tuple[str, ...]:
        """The canonical channels this sensor gives: its channel map, or ``angle`` for video."""
        return (VIDEO_CHANNEL,) if self.format == VIDEO else tuple(self.channels)


def _video_keys(data: dict[str, Any]) -> dict[str, Any]:
    """Refuse every key a video sensor does not take, naming it; markers default to shapes."""
    for key in data:
        if key in VIDEO_KEYS:
            continue
        if key == "time":
            problem = "format 'video' carries its own time axis (frame time stamps); remove time"
        elif key == "channels":
            problem = f"format 'video' gives the {VIDEO_CHANNEL} channel; remove channels"
        else:
            close = difflib.get_close_matches(str(key), VIDEO_KEYS, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            problem = f"not a key of format 'video'{hint}; its keys: {', '.join(VIDEO_KEYS)}"
        raise invalid(problem, key)
    return {"markers": "shapes", **data}


def _check_dictionary(name: str) -> None:
    """The ArUco/AprilTag dictionary must be one OpenCV knows (cv2 is imported only here)."""
    import cv2

    if not (name.startswith("DICT_") and isinstance(getattr(cv2.aruco, name, None), int)):
        known = sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
        raise invalid(
            f"unknown marker dictionary '{name}'; known: {', '.join(known)}", "dictionary"
        )
