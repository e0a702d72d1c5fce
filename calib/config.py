"""Parameter files (``--params P.yaml``), ``--set NAME=VALUE`` and per-session parameters.

P.yaml is ``{NAME: VALUE}`` or ``{NAME: {value, min, max, vary}}``; unknown names are errors
(raised by the ParameterSet, which names the parameter and lists the known ones). An optional
``per_session: {NUISANCE: {min, max}}`` section frees a parameter per session (calib.problem.Nuisance):
``time_offset``, ``ambient_c``, ``offset.<channel>`` or ``geometry.<key>.<key>``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from calib.errors import CalibError
from calib.problem import Nuisance
from ingest.channels import CHANNELS
from ingest.yaml_loader import describe_yaml_error, load_yaml
from models.parameters import ParameterSet

FIELDS = ("value", "min", "max", "vary")
PER_SESSION = "per_session"
# default bounds of per-session parameters (shared by all sessions; finite for global methods)
NUISANCE_BOUNDS = {"time_offset": (-10.0, 10.0), "ambient_c": (-30.0, 80.0)}
OFFSET_BOUND = 1e6  # |offset| of a channel, in its unit: effectively unbounded
GEOMETRY_UNITS = {"_n_per_m": "N/m", "_n": "N", "_kg": "kg", "_m": "m", "_s": "s", "_c": "degC"}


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


def nuisance_spec(name: str, fields: Mapping[str, Any], where: str) -> Nuisance:
    """A Nuisance from its name and optional ``{min, max}``, with the unit its name implies."""
    unknown = set(fields) - {"min", "max"}
    if unknown:
        raise CalibError(f"{where}: {name}.{sorted(unknown)[0]}: unknown field; expected min, max")
    if name in NUISANCE_BOUNDS:
        unit, (lower, upper) = ("s" if name == "time_offset" else "degC"), NUISANCE_BOUNDS[name]
    elif name.startswith("offset."):
        channel_name = name[len("offset.") :]
        if channel_name not in CHANNELS:
            raise CalibError(f"{where}: {name}: '{channel_name}' is not a channel")
        unit, lower, upper = CHANNELS[channel_name].unit, -OFFSET_BOUND, OFFSET_BOUND
    elif name.startswith("geometry."):
        suffix = next((s for s in GEOMETRY_UNITS if name.endswith(s)), None)
        if suffix is None:
            raise CalibError(
                f"{where}: {name}: cannot tell the unit from the key; expected it to end in "
                f"{', '.join(GEOMETRY_UNITS)}"
            )
        unit, lower, upper = GEOMETRY_UNITS[suffix], 0.0, OFFSET_BOUND
    else:
        raise CalibError(
            f"{where}: per-session parameter '{name}': expected time_offset, ambient_c, "
            "offset.<channel> or geometry.<key>"
        )
    for field in ("min", "max"):
        value = fields.get(field)
        if field in fields and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise CalibError(f"{where}: {name}.{field}: expected a number, found {value!r}")
    return Nuisance(name, unit, float(fields.get("min", lower)), float(fields.get("max", upper)))


def parse_per_session_option(text: str | None) -> tuple[Nuisance, ...]:
    """Nuisances from ``--per-session ambient_c,offset.force`` (default bounds)."""
    if text is None:
        return ()
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise CalibError("--per-session: expected a comma-separated list of names")
    return tuple(nuisance_spec(n, {}, "--per-session") for n in names)


def read_nuisances(params_file: str | Path | None) -> tuple[Nuisance, ...]:
    """The ``per_session`` section of a parameter file as Nuisances (empty without one)."""
    if params_file is None:
        return ()
    section = read_params_file(params_file).get(PER_SESSION, {})
    return tuple(nuisance_spec(str(n), f or {}, str(params_file)) for n, f in section.items())


def apply_overrides(
    params: ParameterSet,
    params_file: str | Path | None,
    set_items: Sequence[str],
    free: tuple[str, ...] | None,
) -> ParameterSet:
    """Parameters after P.yaml, then ``--set``, then ``--free`` (which fixes all others)."""
    if params_file is not None:
        overrides = read_params_file(params_file)
        overrides.pop(PER_SESSION, None)
        params = params.with_overrides(overrides, source=str(params_file), origin="file")
    if set_items:
        params = params.with_overrides(
            parse_set_options(set_items), source="--set", origin="command line"
        )
    if free is not None:
        params = params.with_free(free)
    return params
