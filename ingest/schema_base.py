"""Shared pieces of the manifest schema: strict frozen models, field types, one-line errors."""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field
from pydantic_core import PydanticCustomError

from ingest.units import conversion_problem


def invalid(problem: str, key: str | int | None = None) -> PydanticCustomError:
    """A validation error with a one-line problem; ``key`` is appended to the error's location."""
    return PydanticCustomError("smacal", "{problem}", {"problem": problem, "key": key})


def integer_as_text(value: object) -> object:
    # YAML reads `unit: 1` (dimensionless) or `column: 2` as integers; they are meant as text.
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return value


_EXPONENT = re.compile(r"[-+]?[0-9]+(\.[0-9]*)?[eE][-+]?[0-9]+")


def exponent_as_number(value: object) -> object:
    # The loader (ingest.yaml_loader) reads `1e-3` as a number; a number field also takes it
    # quoted, as manifests written for the YAML 1.1 loader did (text fields keep it as text).
    if isinstance(value, str) and _EXPONENT.fullmatch(value.strip()):
        return float(value)
    return value


Text = Annotated[str, Field(min_length=1)]
Name = Annotated[str, BeforeValidator(integer_as_text), Field(min_length=1)]
Char = Annotated[str, Field(min_length=1, max_length=1)]
Number = Annotated[float, BeforeValidator(exponent_as_number), Field(allow_inf_nan=False)]
Positive = Annotated[float, BeforeValidator(exponent_as_number), Field(gt=0, allow_inf_nan=False)]


def check_unit(unit: str, si_unit: str, key: str | None, *, hint: str = "") -> None:
    problem = conversion_problem(unit, si_unit)
    if problem is not None:
        raise invalid(problem + hint, key)


class Schema(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
