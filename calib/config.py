"""Parameter files (``--params P.yaml``) and ``--set NAME=VALUE`` overrides.

P.yaml is ``{NAME: VALUE}`` or ``{NAME: {value, min, max, vary}}``; unknown names are errors
(raised by the ParameterSet, which names the parameter and lists the known ones).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from calib.errors import CalibError
from models.parameters import ParameterSet

FIELDS = ("value", "min", "max", "vary")


def read_params_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Overrides ``{NAME: {field: value}}`` from a parameter YAML; CalibError names file and key."""
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CalibError(f"{path}: parameter file not found") from None
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise CalibError(f"{path}: not a valid YAML file: {str(error).splitlines()[0]}") from None
    if not isinstance(document, Mapping):
        raise CalibError(
            f"{path}: expected a mapping NAME: VALUE or NAME: {{value, min, max, vary}}"
        )
    overrides: dict[str, dict[str, Any]] = {}
    for name, entry in document.items():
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


def apply_overrides(
    params: ParameterSet,
    params_file: str | Path | None,
    set_items: Sequence[str],
    free: tuple[str, ...] | None,
) -> ParameterSet:
    """Parameters after P.yaml, then ``--set``, then ``--free`` (which fixes all others)."""
    if params_file is not None:
        params = params.with_overrides(
            read_params_file(params_file), source=f"user ({Path(params_file).name})"
        )
    if set_items:
        params = params.with_overrides(parse_set_options(set_items), source="user (--set)")
    if free is not None:
        params = params.with_free(free)
    return params
