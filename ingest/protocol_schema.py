"""The ``protocol:`` part of the manifest (and the standalone protocol YAML): steps, a file
column, a recorded channel, or several named inputs."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from ingest.channels import CHANNELS
from ingest.schema_base import Char, Name, Number, Schema, check_unit, invalid
from ingest.units import to_si

PROTOCOL_KINDS: dict[str, str] = {
    kind: CHANNELS[kind].unit
    for kind in ("current", "voltage", "duty", "temperature", "stress", "angle", "command")
}
"""Protocol kind -> SI unit its values are converted to (the channel's unit): the one table of
the kinds a device input can be (models take the converted values as they are)."""
ProtocolKind = Literal[tuple(PROTOCOL_KINDS)]  # type: ignore[valid-type]
PROTOCOL_DECIMAL = "."
"""The decimal mark of a protocol file (it takes a delimiter, not a decimal option)."""


class ProtocolTime(Schema):
    """The time column of a protocol file."""

    column: Name
    unit: Name

    @field_validator("unit")
    @classmethod
    def _seconds(cls, unit: str) -> str:
        check_unit(unit, "s", None)
        return unit


class ProtocolSpec(Schema):
    """The device input, in one of four forms: break points ``{kind, unit, steps}``, a column of
    a file ``{kind, unit, file, column, time}``, a recorded channel ``{channel: temperature}``,
    or several named inputs ``{inputs: {NAME: <protocol>, ...}}``."""

    kind: ProtocolKind | None = None
    unit: Name | None = None
    steps: list[list[Number]] | None = None
    file: Name | None = None
    column: Name | None = None
    time: ProtocolTime | None = None
    delimiter: Char | None = None
    channel: Name | None = None
    inputs: Annotated[dict[str, ProtocolSpec], Field(min_length=1)] | None = None

    @model_validator(mode="after")
    def _one_form(self) -> ProtocolSpec:
        others = [
            k
            for k in ("kind", "unit", "steps", "file", "column", "time", "delimiter", "channel")
            if getattr(self, k) is not None
        ]
        if self.inputs is not None:
            if others:
                raise invalid("only inputs: {NAME: <protocol>} with several inputs", others[0])
            return self
        if self.channel is not None:
            if self.channel not in CHANNELS:
                raise invalid(f"unknown channel; expected one of: {', '.join(CHANNELS)}", "channel")
            if others != ["channel"]:
                raise invalid("a recorded input takes only channel:", others[0])
            return self
        for key in ("kind", "unit"):
            if getattr(self, key) is None:
                raise invalid("required key is missing", key)
        check_unit(self.unit, PROTOCOL_KINDS[self.kind], "unit")
        if (self.steps is None) == (self.file is None):
            raise invalid("expected either steps or file (with column and time), not both")
        if self.file is not None:
            for key in ("column", "time"):
                if getattr(self, key) is None:
                    raise invalid("required key is missing (protocol read from a file)", key)
            if self.delimiter == PROTOCOL_DECIMAL:
                raise invalid(
                    f"'{PROTOCOL_DECIMAL}' is the decimal mark of a protocol file; "
                    "expected another delimiter, e.g. ',' or ';'",
                    "delimiter",
                )
            return self
        for key in ("column", "time", "delimiter"):
            if getattr(self, key) is not None:
                raise invalid("only for a protocol read from a file, not with steps", key)
        _check_steps(self.steps, self.kind, self.unit)
        return self


def _check_steps(steps: list[list[float]], kind: str, unit: str) -> None:
    """Steps are [time_s, value] pairs with strictly increasing times; duty stays in 0..1."""
    if not steps:
        raise invalid("expected at least one [time_s, value] step", "steps")
    for i, step in enumerate(steps):
        if len(step) != 2:
            raise invalid(
                f"expected a pair [time_s, value], found {len(step)} numbers", f"steps.{i}"
            )
        if i > 0 and step[0] <= steps[i - 1][0]:
            raise invalid(
                f"step {i} at {step[0]!r} s does not follow step {i - 1} at {steps[i - 1][0]!r} s;"
                " times must be strictly increasing",
                f"steps.{i}",
            )
        if kind == "duty":
            duty = float(to_si([step[1]], unit, "1", what="protocol")[0])
            if not 0.0 <= duty <= 1.0:
                raise invalid(f"duty must be within 0..1, found {duty!r}", f"steps.{i}")


def protocol_forms(spec: ProtocolSpec, key: str = "") -> list[tuple[str, ProtocolSpec]]:
    """``(dotted key, spec)`` of every single input: the spec itself, or each of its inputs."""
    if spec.inputs is None:
        return [(key, spec)]
    prefix = f"{key}." if key else ""
    return [(f"{prefix}inputs.{name}", sub) for name, sub in spec.inputs.items()]


def check_protocol_channels(spec: ProtocolSpec, source: dict[str, str], key: str) -> None:
    """A recorded input must name a channel that some sensor records."""
    if spec.inputs is not None:
        for name, sub in spec.inputs.items():
            check_protocol_channels(sub, source, f"{key}.inputs.{name}")
    elif spec.channel is not None and spec.channel not in source:
        raise invalid(
            f"no sensor records channel '{spec.channel}'; recorded: {', '.join(source) or 'none'}",
            f"{key}.channel",
        )


def protocol_kinds(spec: ProtocolSpec) -> list[str]:
    """The kinds of the step or file inputs (those that can be aligned against)."""
    if spec.inputs is not None:
        return [k for sub in spec.inputs.values() for k in protocol_kinds(sub)]
    return [spec.kind] if spec.kind is not None else []
