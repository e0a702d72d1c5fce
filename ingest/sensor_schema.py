"""The ``sensors:`` part of the manifest: one raw file, its format, reading options, time base
and channel map (unit, scale, known-weight calibration, bridge, tare).

Column locators by format: csv/tsv/mts/graphtec-gl/fluke/xlsx use the header text (xlsx also an
Excel letter such as ``I``), lvm the header name or, without header, the 1-based position
(``"2"``), tdms ``GROUP/CHANNEL`` or ``{group, channel}`` (for a group name holding ``/``), mcap
``TOPIC:FIELD`` (dotted, ``[i]`` for array elements). Instead of ``column``, a channel or time of
a csv/tsv/lvm/xlsx table may give ``position: N`` (1-based; xlsx also a letter); a csv/tsv/xlsx
sensor whose every column is given by position has no column-name row (`Sensor.headerless`).

Rows of a table (every format whose time is a column or a rate): ``rows: [first, last]`` keeps
data rows first..last (1-based, inclusive, counted after the header, units and skipped rows;
blank and comment lines are not rows); ``duplicates: drop`` drops a row equal to the row before
it in every column read, ``duplicates: first`` a row whose time stamp equals the one before it
whatever its other columns hold (a logger's second row for one sample).
A mat sensor names a series by ``variable:`` (with ``position: N`` for a matrix column;
`ingest.mat_schema`).

A ``video`` sensor (an overhead camera) has no ``time`` or ``channels``: the tracker
(`vision.pipeline.track_video`) gives the ``angle`` channel on the container's time stamps. It
takes ``markers`` (shapes, the default, or aruco) and, with aruco, ``dictionary`` and
``cam_id``; ``zero``, ``sign`` and ``offset`` set the angle's convention (`VideoZeroSpec`).
"""

from __future__ import annotations

import codecs
import difflib
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, field_validator, model_validator

from ingest.calibration_schema import CalibrationSpec, check_calibration, points_as_line
from ingest.channels import CHANNELS
from ingest.column_schema import (
    DATETIME,
    Position,
    TdmsColumn,
    TimeSpec,
    check_one_column,
    column_locator,
)
from ingest.mat_schema import MAT, check_variable_entry, check_variables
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
VIDEO_OPTIONS: tuple[str, ...] = (
    "markers", "dictionary", "cam_id", "trigger", "zero", "sign", "offset",
)  # fmt: skip
VIDEO_KEYS: tuple[str, ...] = ("file", "format", *VIDEO_OPTIONS)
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
    "xlsx": ("sheet", "header_rows", "units_row", "skip_rows"),
    "tdms": (),
    "mcap": (),
    "mat": (),
    VIDEO: VIDEO_OPTIONS,
}
TIME_FROM_FILE: tuple[str, ...] = ("tdms", "mcap", VIDEO)
"""Formats whose series carry their own time axis, so ``time:`` is not given."""
_ALL_OPTIONS = frozenset(key for keys in FORMAT_OPTIONS.values() for key in keys)
POSITION_FORMATS: tuple[str, ...] = ("csv", "tsv", "lvm", "xlsx")
"""Formats whose columns may be given by ``position: N`` (1-based) instead of ``column``."""
HEADERLESS_FORMATS: tuple[str, ...] = ("csv", "tsv", "xlsx")
"""Formats read without a column-name row when every column is given by position."""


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


class VideoZeroSpec(Schema):
    """Where a video's angle is zero: at ``time`` [s], or over ``window: [t0, t1]`` [s] (the
    median of its tracked frames, as a channel's ``tare:``); both on the video's own clock,
    before sync."""

    time: Number | None = None
    window: list[Number] | None = None

    @model_validator(mode="after")
    def _one_reference(self) -> VideoZeroSpec:
        if (self.time is None) == (self.window is None):
            raise invalid("expected either time: SECONDS or window: [t0, t1]")
        if self.window is not None and (len(self.window) != 2 or self.window[1] <= self.window[0]):
            raise invalid("expected [t0, t1] with t0 < t1 (seconds)", "window")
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

    column: Name | TdmsColumn | None = None
    variable: Name | None = None
    position: Position | None = None
    unit: Name
    scale: Number | None = None
    offset: Number | None = None
    calibration: Annotated[CalibrationSpec, BeforeValidator(points_as_line)] | None = None
    bridge: BridgeSpec | None = None
    tare: TareSpec | None = None
    sigma: Positive | None = None

    @model_validator(mode="before")
    @classmethod
    def _variable_path(cls, data: Any) -> Any:
        return check_variable_entry(data)

    @model_validator(mode="after")
    def _scale_offset(self) -> ChannelSpec:
        check_one_column(self.column, self.position, self.variable)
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
    def locator(self) -> str:
        """The reader's key of this column: its text, ``GROUP/CHANNEL``, ``position N`` or a
        MAT-file variable (`ingest.mat_schema.mat_locator`)."""
        return column_locator(self.column, self.position, self.variable)

    @property
    def direct_si(self) -> bool:
        """Whether the raw value goes to SI by the unit table alone (no sensor calibration)."""
        return self.scale is None and self.calibration is None and self.bridge is None


class Sensor(Schema):
    """One raw file: its format, reading options, time base and channel map.

    ``channels`` is required for every format but video, which gives the ``angle`` channel
    from its markers (see `channel_names`); ``VIDEO_OPTIONS`` are video options.
    """

    file: Name
    format: Literal[
        "csv", "tsv", "graphtec-gl", "mts", "lvm", "fluke", "xlsx", "tdms", "mcap", "mat", "video"
    ]
    delimiter: Char | None = None
    decimal: Char = "."
    header_rows: Annotated[int, Field(ge=0)] = 0
    units_row: bool = False
    skip_rows: Annotated[int, Field(ge=0)] = 0
    encoding: Text = "utf-8"
    na_values: list[Annotated[str, BeforeValidator(integer_as_text)]] = []
    comment: Char | None = None
    sheet: Annotated[str, BeforeValidator(integer_as_text)] | None = None
    markers: Literal["shapes", "aruco"] | None = None
    dictionary: Text | None = None
    cam_id: Annotated[int, Field(ge=0)] | list[Annotated[int, Field(ge=0)]] | None = None
    trigger: TriggerSpec | None = None
    zero: VideoZeroSpec | None = None
    sign: Literal[1, -1] | None = None
    offset: Number | None = None  # [deg], a video's angle
    time: TimeSpec | None = None
    channels: Annotated[dict[str, ChannelSpec], Field(min_length=1)] = {}
    rows: list[Annotated[int, Field(ge=1)]] | None = None
    duplicates: Literal["drop", "first"] | None = None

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
        if self.cam_id is not None:
            if self.markers != "aruco":
                raise invalid("only with markers: aruco (fiducial ids)", "cam_id")
            ids = [self.cam_id] if isinstance(self.cam_id, int) else self.cam_id
            if not ids or len(set(ids)) != len(ids):
                raise invalid(f"expected distinct fiducial ids, found {self.cam_id}", "cam_id")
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
    def _locators_fit_the_format(self) -> Sensor:
        if self.format == MAT:  # variable: and its position: (`ingest.mat_schema`)
            return self
        entries = [(f"channels.{n}", c.column, c.position) for n, c in self.channels.items()]
        if self.time is not None and self.time.rate_hz is None:
            entries.insert(0, ("time", self.time.column, self.time.position))
        for key, column, position in entries:
            if position is not None and self.format not in POSITION_FORMATS:
                raise invalid(
                    f"format '{self.format}' names its columns; position is for "
                    f"{', '.join(POSITION_FORMATS)}",
                    f"{key}.position",
                )
            if isinstance(position, str) and self.format != "xlsx":
                raise invalid(
                    f"a column letter is for xlsx; expected a number >= 1, found '{position}'",
                    f"{key}.position",
                )
            if isinstance(column, TdmsColumn) and self.format != "tdms":
                raise invalid("{group, channel} names a TDMS channel; expected text", key)
        if self.headerless and self.units_row:
            raise invalid(
                "every column is given by position, so the file has no column-name row to put "
                "units under; remove units_row or name a column",
                "units_row",
            )
        return self

    @model_validator(mode="after")
    def _row_choice(self) -> Sensor:
        own_time = f"format '{self.format}' keeps each channel's own time axis"
        if self.rows is not None:
            if self.format in TIME_FROM_FILE:
                raise invalid(
                    f"{own_time}; crop it with the session's window: [t_start, t_end]", "rows"
                )
            if len(self.rows) != 2 or self.rows[0] > self.rows[1]:
                raise invalid(
                    f"expected [first, last] data rows (1-based) with first <= last, "
                    f"found {self.rows}",
                    "rows",
                )
        if self.duplicates is not None:
            if self.format in TIME_FROM_FILE:
                raise invalid(f"{own_time}; it has no repeated rows", "duplicates")
            if self.time is not None and self.time.rate_hz is not None:
                raise invalid(
                    "with rate_hz every row is one sample period; dropping rows would shift "
                    "the later ones (give the time column)",
                    "duplicates",
                )
        return self

    @property
    def headerless(self) -> bool:
        """Whether the file has no column-name row: a csv/tsv/xlsx table whose every column,
        time included, is given by position."""
        if self.format not in HEADERLESS_FORMATS:
            return False
        positions = [spec.position for spec in self.channels.values()]
        if self.time is not None and self.time.rate_hz is None:
            positions.append(self.time.position)
        return all(p is not None for p in positions)

    @property
    def locators(self) -> list[str]:
        """Every column this sensor reads, the time column first, each once."""
        columns = [spec.locator for spec in self.channels.values()]
        if self.time is not None and self.time.locator is not None:
            columns.insert(0, self.time.locator)
        return list(dict.fromkeys(columns))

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
