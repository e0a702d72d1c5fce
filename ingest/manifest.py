"""The session manifest (``session.yaml``) and the protocol YAML: schema, loading, errors.

The schema is a set of frozen pydantic models that forbid unknown keys. Loading turns every
problem (YAML syntax, unknown or missing key, wrong type, unit that cannot be converted,
missing file) into one `ManifestError` naming the file and the dotted key, e.g.
``sensors.logger.channels.displacement.unit``. Reading the raw files is left to
`ingest.session`.
"""

from __future__ import annotations

import codecs
import difflib
import re
import types
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar, Union, get_args, get_origin

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ingest.channels import CHANNELS
from ingest.errors import ManifestError
from ingest.units import conversion_problem, to_si

PROTOCOL_KINDS: dict[str, str] = {
    kind: CHANNELS[kind].unit
    for kind in ("current", "voltage", "duty", "temperature", "stress", "angle", "command")
}
"""Protocol kind -> SI unit its values are converted to."""

SUPPORTED_FORMATS: tuple[str, ...] = ("csv", "tsv")


def _invalid(problem: str, key: str | int | None = None) -> PydanticCustomError:
    """A validation error with a one-line problem; ``key`` is appended to the error's location."""
    return PydanticCustomError("smacal", "{problem}", {"problem": problem, "key": key})


def _integer_as_text(value: object) -> object:
    # YAML reads `unit: 1` (dimensionless) or `column: 2` as integers; they are meant as text.
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return value


_EXPONENT = re.compile(r"[-+]?[0-9]+(\.[0-9]*)?[eE][-+]?[0-9]+")


def _exponent_as_number(value: object) -> object:
    # YAML 1.1 (PyYAML) reads `1e-3` without a dot as text; it is meant as a number.
    if isinstance(value, str) and _EXPONENT.fullmatch(value.strip()):
        return float(value)
    return value


Text = Annotated[str, Field(min_length=1)]
Name = Annotated[str, BeforeValidator(_integer_as_text), Field(min_length=1)]
Char = Annotated[str, Field(min_length=1, max_length=1)]
Number = Annotated[float, BeforeValidator(_exponent_as_number), Field(allow_inf_nan=False)]
Positive = Annotated[float, BeforeValidator(_exponent_as_number), Field(gt=0, allow_inf_nan=False)]


def _check_unit(unit: str, si_unit: str, key: str | None, hint: str = "") -> None:
    problem = conversion_problem(unit, si_unit)
    if problem is not None:
        raise _invalid(problem + hint, key)


class _Schema(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


_SchemaT = TypeVar("_SchemaT", bound=_Schema)


class TimeSpec(_Schema):
    """Time of a sensor's rows: a column with its unit, or a constant sampling rate."""

    column: Name | None = None
    unit: Name | None = None
    rate_hz: Positive | None = None

    @model_validator(mode="after")
    def _one_source(self) -> TimeSpec:
        if (self.column is None) == (self.rate_hz is None):
            raise _invalid("expected either {column, unit} or {rate_hz}, not both or neither")
        if self.column is not None:
            if self.unit is None:
                raise _invalid("required key is missing (unit of the time column, e.g. s)", "unit")
            _check_unit(self.unit, "s", "unit")
        elif self.unit is not None:
            raise _invalid("a unit goes with a time column; rate_hz is always in Hz", "unit")
        return self


class ChannelSpec(_Schema):
    """One column mapped to a canonical channel: unit conversion, or scale and offset to SI."""

    column: Name
    unit: Name
    scale: Number | None = None
    offset: Number | None = None
    sigma: Positive | None = None

    @model_validator(mode="before")
    @classmethod
    def _not_yet(cls, data: Any) -> Any:
        if isinstance(data, dict) and "bridge" in data:
            raise _invalid("bridge conversion is not supported yet; use scale and offset", "bridge")
        return data

    @model_validator(mode="after")
    def _scale_offset(self) -> ChannelSpec:
        if self.scale == 0.0:
            raise _invalid("scale must not be zero", "scale")
        if self.offset is not None and self.scale is None:
            raise _invalid("offset needs a scale (value = scale * raw + offset)", "offset")
        return self


class Sensor(_Schema):
    """One raw file: its format, reading options, time base and channel map."""

    file: Name
    format: Literal["csv", "tsv"]
    delimiter: Char
    decimal: Char = "."
    header_rows: Annotated[int, Field(ge=0)] = 0
    units_row: bool = False
    encoding: Text = "utf-8"
    na_values: list[Annotated[str, BeforeValidator(_integer_as_text)]] = []
    comment: Char | None = None
    time: TimeSpec
    channels: Annotated[dict[str, ChannelSpec], Field(min_length=1)]

    @model_validator(mode="before")
    @classmethod
    def _format_first(cls, data: Any) -> Any:
        # The format decides which keys make sense, so an unsupported one is reported first.
        if not isinstance(data, dict):
            return data
        fmt = data.get("format")
        if isinstance(fmt, str) and fmt not in SUPPORTED_FORMATS:
            raise _invalid(
                f"format '{fmt}' is not supported yet; supported: {', '.join(SUPPORTED_FORMATS)}",
                "format",
            )
        if "delimiter" not in data and fmt in SUPPORTED_FORMATS:
            data = {**data, "delimiter": "\t" if fmt == "tsv" else ","}
        return data

    @field_validator("encoding")
    @classmethod
    def _known_encoding(cls, encoding: str) -> str:
        try:
            codecs.lookup(encoding)
        except LookupError:
            raise _invalid(f"unknown text encoding '{encoding}'") from None
        return encoding

    @field_validator("channels")
    @classmethod
    def _canonical(cls, channels: dict[str, ChannelSpec]) -> dict[str, ChannelSpec]:
        for name, spec in channels.items():
            if name not in CHANNELS:
                raise _invalid(f"unknown channel; expected one of: {', '.join(CHANNELS)}", name)
            if spec.scale is None:
                hint = "; or give a scale (value = scale * raw + offset)"
                _check_unit(spec.unit, CHANNELS[name].unit, f"{name}.unit", hint)
        return channels

    @model_validator(mode="after")
    def _marks_differ(self) -> Sensor:
        if self.delimiter == self.decimal:
            raise _invalid(f"decimal mark and delimiter are both '{self.decimal}'", "decimal")
        return self


class ProtocolTime(_Schema):
    """The time column of a protocol file."""

    column: Name
    unit: Name

    @field_validator("unit")
    @classmethod
    def _seconds(cls, unit: str) -> str:
        _check_unit(unit, "s", None)
        return unit


class ProtocolSpec(_Schema):
    """The device input: break points ``steps: [[t, v], ...]`` or a column of a file."""

    kind: Literal["current", "voltage", "duty", "temperature", "stress", "angle", "command"]
    unit: Name
    steps: list[list[Number]] | None = None
    file: Name | None = None
    column: Name | None = None
    time: ProtocolTime | None = None
    delimiter: Char | None = None

    @model_validator(mode="before")
    @classmethod
    def _not_yet(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key, what in (("inputs", "several inputs"), ("channel", "a recorded channel")):
                if key in data:
                    raise _invalid(f"a protocol from {what} ({key}:) is not supported yet", key)
        return data

    @model_validator(mode="after")
    def _one_form(self) -> ProtocolSpec:
        _check_unit(self.unit, PROTOCOL_KINDS[self.kind], "unit")
        if (self.steps is None) == (self.file is None):
            raise _invalid("expected either steps or file (with column and time), not both")
        if self.file is not None:
            for key in ("column", "time"):
                if getattr(self, key) is None:
                    raise _invalid("required key is missing (protocol read from a file)", key)
            return self
        for key in ("column", "time", "delimiter"):
            if getattr(self, key) is not None:
                raise _invalid("only for a protocol read from a file, not with steps", key)
        _check_steps(self.steps, self.kind, self.unit)
        return self


def _check_steps(steps: list[list[float]], kind: str, unit: str) -> None:
    """Steps are [time_s, value] pairs with strictly increasing times; duty stays in 0..1."""
    if not steps:
        raise _invalid("expected at least one [time_s, value] step", "steps")
    for i, step in enumerate(steps):
        if len(step) != 2:
            raise _invalid(
                f"expected a pair [time_s, value], found {len(step)} numbers", f"steps.{i}"
            )
        if i > 0 and step[0] <= steps[i - 1][0]:
            raise _invalid(
                f"step {i} at {step[0]!r} s does not follow step {i - 1} at {steps[i - 1][0]!r} s;"
                " times must be strictly increasing",
                f"steps.{i}",
            )
        if kind == "duty":
            duty = float(to_si([step[1]], unit, "1", what="protocol")[0])
            if not 0.0 <= duty <= 1.0:
                raise _invalid(f"duty must be within 0..1, found {duty!r}", f"steps.{i}")


class Manifest(_Schema):
    """A session: what was tested, the input applied, and how to read each raw file."""

    session: Text
    device: Text
    ambient_c: Number
    description: str = ""
    geometry: dict[str, Any] = {}
    protocol: ProtocolSpec
    sensors: Annotated[dict[str, Sensor], Field(min_length=1)]
    sync: dict[str, Number] = {}

    @field_validator("sync", mode="before")
    @classmethod
    def _no_auto(cls, sync: Any) -> Any:
        if isinstance(sync, dict):
            for name, offset in sync.items():
                if offset == "auto":
                    raise _invalid(
                        "automatic alignment (auto) is not supported yet; give the offset in s",
                        name,
                    )
        return sync

    @model_validator(mode="after")
    def _cross_references(self) -> Manifest:
        for name in self.sync:
            if name not in self.sensors:
                raise _invalid(
                    f"'{name}' is not a sensor; sensors: {', '.join(self.sensors)}", f"sync.{name}"
                )
        source: dict[str, str] = {}
        for sensor_name, sensor in self.sensors.items():
            for channel in sensor.channels:
                if channel in source:
                    raise _invalid(
                        f"channel '{channel}' is given by sensors '{source[channel]}' and "
                        f"'{sensor_name}'; each channel must come from one sensor",
                        f"sensors.{sensor_name}.channels.{channel}",
                    )
                source[channel] = sensor_name
        return self


def load_manifest(path: str | Path) -> Manifest:
    """Load and check a ``session.yaml``; every sensor and protocol file must exist.

    Raises
    ------
    ManifestError
        Naming the file and the dotted key of the first problem found.
    """
    path = Path(path)
    manifest = _validate(Manifest, _load_yaml(path), path)
    for name, sensor in manifest.sensors.items():
        _check_file(path, sensor.file, f"sensors.{name}.file")
    if manifest.protocol.file is not None:
        _check_file(path, manifest.protocol.file, "protocol.file")
    return manifest


def load_protocol_spec(path: str | Path) -> ProtocolSpec:
    """Load and check a standalone protocol YAML (the schema of the manifest's ``protocol``).

    Raises
    ------
    ManifestError
        Naming the YAML file and the dotted key, e.g. ``steps.2``.
    """
    path = Path(path)
    spec = _validate(ProtocolSpec, _load_yaml(path), path)
    if spec.file is not None:
        _check_file(path, spec.file, "file")
    return spec


def _check_file(yaml_path: Path, file: str, key: str) -> None:
    target = yaml_path.parent / file
    if not target.is_file():
        raise ManifestError(yaml_path, key, f"file not found: {target.resolve()}")


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping (the last would win silently)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode) -> dict:
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        if not isinstance(key, str | int | float):
            continue  # unhashable keys are reported by construct_mapping itself
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key '{key}'", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _load_yaml(path: Path) -> dict:
    """Read a YAML mapping; syntax errors name the line."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ManifestError(path, None, "file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ManifestError(path, None, f"cannot read as UTF-8 text: {error}") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader: no arbitrary objects
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = " ".join((getattr(error, "problem", None) or str(error)).split())
        raise ManifestError(path, None, f"{where}invalid YAML: {problem}") from None
    if not isinstance(data, dict):
        found = "an empty file" if data is None else _describe(data)
        raise ManifestError(path, None, f"expected a mapping of keys, found {found}")
    return data


def _validate(model: type[_SchemaT], data: dict, path: Path) -> _SchemaT:
    try:
        return model.model_validate(data)
    except ValidationError as error:
        errors = error.errors(include_url=False)
        # a typo'd key is also a missing key: name the unknown key, it says more
        first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        loc = [str(part) for part in first["loc"]]
        ctx = first.get("ctx") or {}
        if first["type"] == "smacal" and ctx.get("key") is not None:
            loc.append(str(ctx["key"]))
        raise ManifestError(path, ".".join(loc) or None, _problem(first, model)) from None


# Pydantic error type -> what the manifest expected (e.g. "float_parsing" -> "a number").
_EXPECTED = {
    "string": "text", "float": "a number", "int": "a whole number", "bool": "true or false",
    "dict": "a mapping", "model": "a mapping", "list": "a list", "finite": "a finite number",
}  # fmt: skip


def _problem(error: Any, model: type[BaseModel]) -> str:
    """One line for one pydantic error, in the words of the manifest."""
    kind, ctx, found = error["type"], error.get("ctx") or {}, error.get("input")
    if kind == "smacal":
        return str(ctx["problem"])
    if kind == "extra_forbidden":
        allowed = _allowed_keys(model, list(error["loc"][:-1]))
        close = difflib.get_close_matches(str(error["loc"][-1]), allowed, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        return f"unknown key{hint}; expected one of: {', '.join(allowed)}"
    if kind == "missing":
        return "required key is missing"
    if kind == "literal_error":
        return f"expected one of {ctx['expected']}, found {_describe(found)}"
    if kind in ("string_too_short", "too_short"):
        return "must not be empty"
    if kind == "string_too_long":
        return f"expected one character, found {_describe(found)}"
    if kind in ("greater_than", "greater_than_equal"):
        bound = "> " + str(ctx.get("gt")) if kind == "greater_than" else ">= " + str(ctx.get("ge"))
        return f"expected a number {bound}, found {_describe(found)}"
    if kind.split("_")[0] in _EXPECTED:
        quote = "; quote it in YAML" if kind == "string_type" and found is not None else ""
        return f"expected {_EXPECTED[kind.split('_')[0]]}, found {_describe(found)}{quote}"
    return str(error["msg"])


def _describe(value: object) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"number {value!r}"
    if isinstance(value, str):
        return f"text '{value}'"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return f"{type(value).__name__} {value}"


def _allowed_keys(model: type[BaseModel], loc: list[Any]) -> list[str]:
    """The field names of the model found by following ``loc`` down from ``model``."""
    node: Any = model
    for part in [*loc, None]:
        while get_origin(node) in (Union, types.UnionType, Annotated):
            node = next(a for a in get_args(node) if a is not type(None))
        if part is None:
            break
        if isinstance(node, type) and issubclass(node, BaseModel):
            node = node.model_fields[str(part)].annotation
        elif get_origin(node) in (dict, list):
            node = get_args(node)[-1]
        else:
            return []
    if isinstance(node, type) and issubclass(node, BaseModel):
        return list(node.model_fields)
    return []
