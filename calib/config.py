"""Parameter files (``--params P.yaml``), ``--set NAME=VALUE`` and per-session parameters.

P.yaml is ``{NAME: VALUE}`` or ``{NAME: {value, min, max, vary}}``; unknown names are errors
(raised by the ParameterSet, which names the parameter and lists the known ones). An optional
``per_session: {NAME: {min, max}}`` section frees a parameter per session, as does
``--per-session NAME,NAME``: ``time_offset``, ``ambient_c``, ``offset.<channel>`` or
``geometry.<key>.<key>``. Each name is parsed once, with the device, into its type
(calib.problem: TimeOffset, Ambient, ChannelOffset, GeometryValue); a geometry number takes the
unit its device declares for the key (``Device.geometry_units``).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from calib.errors import CalibError
from calib.problem import (
    Ambient,
    ChannelOffset,
    GeometryValue,
    Nuisance,
    PerSessionQuantity,
    TimeOffset,
)
from ingest.yaml_loader import describe_yaml_error, load_yaml
from models.base import Device
from models.errors import ParameterError
from models.parameters import ParameterSet

FIELDS = ("value", "min", "max", "vary")
PER_SESSION = "per_session"
PER_SESSION_KINDS = "expected time_offset, ambient_c, offset.<channel> or geometry.<key>"


def read_params_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Overrides ``{NAME: {field: value}}`` from a parameter YAML; CalibError names file and key.

    The ``per_session`` section, if any, is returned under that key unchanged.
    """
    path = Path(path)
    try:
        document = load_yaml(path.read_text(encoding="utf-8"))  # YAML 1.2 floats: 1e-6
    except FileNotFoundError:
        raise CalibError(f"{path}: parameter file not found") from None
    except UnicodeDecodeError as error:
        raise CalibError(f"{path}: cannot read as UTF-8 text: {error}") from None
    except yaml.YAMLError as error:
        raise CalibError(f"{path}: {describe_yaml_error(error, 'not a valid YAML file')}") from None
    if not isinstance(document, Mapping):
        raise CalibError(
            f"{path}: expected a mapping NAME: VALUE or NAME: {{value, min, max, vary}}"
        )
    overrides: dict[str, dict[str, Any]] = {}
    for name, entry in document.items():
        if name == PER_SESSION:
            if not isinstance(entry, Mapping):
                raise CalibError(f"{path}: {PER_SESSION}: expected a mapping NAME: {{min, max}}")
            overrides[PER_SESSION] = dict(entry)
            continue
        if isinstance(entry, Mapping):
            unknown = set(entry) - set(FIELDS)
            if unknown:
                raise CalibError(
                    f"{path}: {name}.{sorted(unknown)[0]}: unknown field; expected one of: {', '.join(FIELDS)}"
                )
            fields = dict(entry)
        else:
            fields = {"value": entry}
        for field in ("value", "min", "max"):
            if field in fields and (
                isinstance(fields[field], bool) or not isinstance(fields[field], int | float)
            ):
                raise CalibError(
                    f"{path}: {name}.{field}: expected a number, found {fields[field]!r}"
                )
        overrides[str(name)] = fields
    return overrides


def parse_set_options(items: Sequence[str]) -> dict[str, dict[str, float]]:
    """Overrides from ``--set NAME=VALUE`` options."""
    overrides = {}
    for item in items:
        name, sep, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = None
        if not sep or not name or value is None:
            raise CalibError(f"--set {item}: expected NAME=NUMBER, e.g. --set h=95.0")
        overrides[name.strip()] = {"value": value}
    return overrides


def parse_free_option(text: str | None) -> tuple[str, ...] | None:
    """Names from ``--free As,Af,h`` (None when the option was not given)."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise CalibError("--free: expected a comma-separated list of parameter names")
    return names


@dataclass(frozen=True)
class ParameterFile:
    """A parameter file read once: its overrides ``{NAME: {field: value}}`` and its
    ``per_session`` section ``{NAME: {min, max} | None}``."""

    path: str | Path
    overrides: Mapping[str, Mapping[str, Any]]
    per_session: Mapping[str, Any]


def read_parameter_file(path: str | Path | None) -> ParameterFile | None:
    """The parameter file at ``path`` (None without one); CalibError names file and key."""
    if path is None:
        return None
    document = read_params_file(path)
    section = document.pop(PER_SESSION, {})
    return ParameterFile(path, document, section)


def per_session_quantity(name: str, device: Device, where: str) -> PerSessionQuantity:
    """What the per-session parameter ``name`` moves; geometry units from ``device``."""
    rest = name.partition(".")[2]
    if name == TimeOffset.name:
        return TimeOffset()
    if name == Ambient.name:
        return Ambient()
    if name.startswith("offset."):
        try:
            return ChannelOffset(rest)
        except CalibError as error:
            raise CalibError(f"{where}: {error}") from None
    if name.startswith("geometry."):
        unit = device.geometry_units.get(rest)
        if unit is None:
            declared = ", ".join(f"{k} [{u}]" for k, u in device.geometry_units.items())
            raise CalibError(
                f"{where}: {name}: model '{device.name}' declares no unit for the geometry key "
                f"'{rest}'; its geometry numbers: {declared or 'none'}"
            )
        return GeometryValue(tuple(rest.split(".")), unit)
    raise CalibError(f"{where}: per-session parameter '{name}': {PER_SESSION_KINDS}")


def nuisance_of(name: str, fields: Any, *, device: Device, where: str) -> Nuisance:
    """The Nuisance ``name`` with its optional ``{min, max}`` (else its kind's default bounds)."""
    fields = {} if fields is None else fields
    if not isinstance(fields, Mapping):
        raise CalibError(f"{where}: {name}: expected a mapping {{min, max}}, found {fields!r}")
    unknown = set(fields) - {"min", "max"}
    if unknown:
        raise CalibError(f"{where}: {name}.{sorted(unknown)[0]}: unknown field; expected min, max")
    quantity = per_session_quantity(name, device, where)
    for key in ("min", "max"):
        value = fields.get(key)
        if key in fields and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise CalibError(f"{where}: {name}.{key}: expected a number, found {value!r}")
    lower, upper = quantity.default_bounds
    return Nuisance(quantity, float(fields.get("min", lower)), float(fields.get("max", upper)))


def parse_per_session_option(text: str | None) -> tuple[str, ...]:
    """The names of ``--per-session ambient_c,offset.force`` (parsed with the device, by
    `per_session_nuisances`)."""
    if text is None:
        return ()
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise CalibError("--per-session: expected a comma-separated list of names")
    return names


def per_session_nuisances(
    device: Device, params_file: ParameterFile | None, option: Sequence[str]
) -> tuple[Nuisance, ...]:
    """The file's ``per_session`` section, then ``--per-session`` (default bounds; a name given
    in both keeps the file's place and takes the option's bounds)."""
    chosen: dict[str, Nuisance] = {}
    if params_file is not None:
        for name, fields in params_file.per_session.items():
            chosen[str(name)] = nuisance_of(
                str(name), fields, device=device, where=str(params_file.path)
            )
    for name in option:
        chosen[name] = nuisance_of(name, {}, device=device, where="--per-session")
    return tuple(chosen.values())


@contextmanager
def _named(where: str) -> Iterator[None]:
    """Prefix a ParameterError's message with WHERE (a file, or ``--set``), keeping its type."""
    try:
        yield
    except ParameterError as error:
        raise type(error)(f"{where}: {error}") from None


def apply_overrides(
    params: ParameterSet,
    *,
    params_file: ParameterFile | None,
    set_items: Sequence[str],
    free: tuple[str, ...] | None,
) -> ParameterSet:
    """Parameters after P.yaml (`read_parameter_file`), then ``--set``, then ``--free`` (which
    fixes all others)."""
    if params_file is not None:
        with _named(str(params_file.path)):  # the message names the file that gave the value
            params = params.with_overrides(
                params_file.overrides, source=str(params_file.path), origin="file"
            )
    if set_items:
        with _named("--set"):
            params = params.with_overrides(
                parse_set_options(set_items), source="--set", origin="command line"
            )
    if free is not None:
        params = params.with_free(free)
    return params
