"""The session manifest (``session.yaml``) and the protocol YAML: schema, loading, errors.

The schema is a set of frozen pydantic models that forbid unknown keys. Loading turns every
problem (YAML syntax, unknown or missing key, wrong type, unit that cannot be converted,
missing file) into one `ManifestError` naming the file and the dotted key, e.g.
``sensors.logger.channels.displacement.unit``. Reading the raw files is left to
`ingest.session`.
"""

from __future__ import annotations

import difflib
import types
from pathlib import Path
from typing import Annotated, Any, Literal, TypeVar, Union, get_args, get_origin

import yaml
from pydantic import BaseModel, Field, ValidationError, field_validator, model_validator

from ingest.errors import ManifestError
from ingest.protocol_schema import (
    PROTOCOL_KINDS,
    ProtocolSpec,
    ProtocolTime,
    check_protocol_channels,
    protocol_forms,
    protocol_kinds,
)
from ingest.schema_base import Number, Schema, Text, invalid
from ingest.sensor_schema import (
    FORMAT_OPTIONS,
    SUPPORTED_FORMATS,
    TIME_FROM_FILE,
    VIDEO,
    BridgeSpec,
    ChannelSpec,
    Sensor,
    TareSpec,
    TimeSpec,
)
from ingest.yaml_loader import describe_yaml_error, load_yaml

__all__ = [
    "FORMAT_OPTIONS", "MANIFEST_NAME", "PROTOCOL_KINDS", "SUPPORTED_FORMATS", "SYNC_MODES", "TIME_FROM_FILE",
    "BridgeSpec", "ChannelSpec", "Manifest", "ProtocolSpec", "ProtocolTime", "Sensor", "TareSpec",
    "TimeSpec", "load_manifest", "load_protocol_spec", "protocol_forms",
]  # fmt: skip

MANIFEST_NAME = "session.yaml"
"""The file name of a session's manifest inside its folder."""
SYNC_MODES: tuple[str, ...] = ("auto", "start_time")

SchemaT = TypeVar("SchemaT", bound=Schema)


class Manifest(Schema):
    """A session: what was tested, the input applied, and how to read each raw file.

    ``window: [t_start, t_end]`` [s] keeps, of every channel, the samples with t_start <= t <=
    t_end on the session's time base (after sync); the protocol, and an input recorded by a
    channel, keep their whole time.
    """

    session: Text
    device: Text
    ambient_c: Number
    description: str = ""
    geometry: dict[str, Any] = {}
    protocol: ProtocolSpec
    sensors: Annotated[dict[str, Sensor], Field(min_length=1)]
    sync: dict[str, Number | Literal["auto", "start_time"]] = {}
    window: list[Number] | None = None

    @field_validator("window")
    @classmethod
    def _ordered_window(cls, window: list[float] | None) -> list[float] | None:
        if window is not None and (len(window) != 2 or window[1] <= window[0]):
            raise invalid(
                f"expected [t_start, t_end] in s (session time, after sync) with t_start < "
                f"t_end, found {window}"
            )
        return window

    @field_validator("sync", mode="before")
    @classmethod
    def _sync_values(cls, sync: Any) -> Any:
        if isinstance(sync, dict):
            for name, offset in sync.items():
                if isinstance(offset, str) and offset not in SYNC_MODES:
                    raise invalid(
                        f"expected an offset in s, or one of: {', '.join(SYNC_MODES)}; "
                        f"found '{offset}'",
                        name,
                    )
        return sync

    @model_validator(mode="after")
    def _cross_references(self) -> Manifest:
        for name in self.sync:
            if name not in self.sensors:
                raise invalid(
                    f"'{name}' is not a sensor; sensors: {', '.join(self.sensors)}", f"sync.{name}"
                )
        source: dict[str, str] = {}
        for sensor_name, sensor in self.sensors.items():
            for channel in sensor.channel_names:
                if channel in source:
                    where = "" if sensor.format == VIDEO else f".channels.{channel}"
                    raise invalid(
                        f"channel '{channel}' is given by sensors '{source[channel]}' and "
                        f"'{sensor_name}'; each channel must come from one sensor",
                        f"sensors.{sensor_name}{where}",
                    )
                source[channel] = sensor_name
        check_protocol_channels(self.protocol, source, "protocol")
        for name, mode in self.sync.items():
            if mode == "auto":
                kinds = protocol_kinds(self.protocol)
                sensor = self.sensors[name]
                if sensor.format == VIDEO and sensor.trigger is not None:
                    continue  # aligned by its trigger light
                if not any(k in sensor.channel_names for k in kinds):
                    video = (
                        " (a video records the angle only); give the offset in s, or a "
                        f"trigger light: sensors.{name}.trigger.roi"
                    )
                    raise invalid(
                        f"auto alignment cross-correlates a recorded protocol channel "
                        f"({', '.join(kinds) or 'none'}) with the protocol; sensor '{name}' "
                        f"records none{video if sensor.format == VIDEO else ''}",
                        f"sync.{name}",
                    )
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
    for key, spec in protocol_forms(manifest.protocol, "protocol"):
        if spec.file is not None:
            _check_file(path, spec.file, f"{key}.file")
    return manifest


def manifest_files(path: str | Path, manifest: Manifest) -> list[Path]:
    """The manifest itself, then every sensor and protocol file it names (resolved, each once)."""
    path = Path(path)
    named = [path.parent / s.file for s in manifest.sensors.values()]
    named += [
        path.parent / spec.file
        for _, spec in protocol_forms(manifest.protocol, "protocol")
        if spec.file is not None
    ]
    return list(dict.fromkeys(p.resolve() for p in [path, *named]))


def load_protocol_spec(path: str | Path) -> ProtocolSpec:
    """Load and check a standalone protocol YAML (the schema of the manifest's ``protocol``).

    Raises
    ------
    ManifestError
        Naming the YAML file and the dotted key, e.g. ``steps.2``.
    """
    path = Path(path)
    spec = _validate(ProtocolSpec, _load_yaml(path), path)
    for key, single in protocol_forms(spec):
        if single.channel is not None:
            raise ManifestError(
                path,
                f"{key + '.' if key else ''}channel",
                "a recorded channel needs a session; give steps or a file",
            )
        if single.file is not None:
            _check_file(path, single.file, f"{key + '.' if key else ''}file")
    return spec


def _check_file(yaml_path: Path, file: str, key: str) -> None:
    target = yaml_path.parent / file
    if not target.is_file():
        found = "not a regular file (a folder or device)" if target.exists() else "file not found"
        raise ManifestError(yaml_path, key, f"{found}: {target.resolve()}; expected a data file")


def _load_yaml(path: Path) -> dict:
    """Read a YAML mapping (`ingest.yaml_loader`: YAML 1.2 floats, no duplicate keys); syntax
    errors name the line."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ManifestError(path, None, "file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ManifestError(path, None, f"cannot read as UTF-8 text: {error}") from None
    try:
        data = load_yaml(text)  # libyaml; a refused file re-read in Python for its message
    except yaml.YAMLError as error:
        raise ManifestError(path, None, describe_yaml_error(error)) from None
    if not isinstance(data, dict):
        found = "an empty file" if data is None else _describe(data)
        raise ManifestError(path, None, f"expected a mapping of keys, found {found}")
    return data


def _validate(model: type[SchemaT], data: dict, path: Path) -> SchemaT:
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
