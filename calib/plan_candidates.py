"""CANDIDATES.yaml of ``calib plan``: experiments one could run next, each like a fitted session.

    candidates:
      - name: preload-4N             # unique
        like: wire-blocked           # a session of the fit: everything not overridden is its
        geometry: {load: {preload_n: 4.0}}   # merged into its geometry
        protocol: {kind: current, unit: A, steps: [[0, 0], [1, 0.65], [9, 0]]}  # session.yaml forms
        ambient_c: 23.0              # degC
        duration_s: 24               # s, from the session's first sample
        rate_hz: 100                 # Hz
        channels: {force: null, temperature: 0.3}  # recorded channels, 1-sigma in the channel's
                                                   # SI unit (null: the session's fitted noise)

Errors are one line naming the file and the dotted key (``candidates.1.rate_hz``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import Field, ValidationError

from calib.errors import CalibError
from ingest.errors import IngestError
from ingest.protocol_schema import ProtocolSpec, protocol_forms
from ingest.schema_base import Name, Number, Positive, Schema
from ingest.session import ProtocolData, protocol_inputs
from ingest.yaml_loader import describe_yaml_error, load_yaml


class CandidateSpec(Schema):
    """One candidate experiment: a fitted session (``like``) with overrides."""

    name: Name
    like: Name
    protocol: ProtocolSpec | None = None
    geometry: dict[str, Any] | None = None
    ambient_c: Number | None = None
    duration_s: Positive | None = None
    rate_hz: Positive | None = None
    channels: Annotated[dict[str, Positive | None], Field(min_length=1)] | None = None


class CandidatesFile(Schema):
    candidates: Annotated[list[CandidateSpec], Field(min_length=1)]


@dataclass(frozen=True, kw_only=True)
class Candidate:
    """A checked candidate: its spec, the protocol's inputs read (if overridden), where it is."""

    spec: CandidateSpec
    protocol: dict[str, ProtocolData] | None
    where: str  # "CANDIDATES.yaml: candidates.2"


def _problem(error: dict[str, Any]) -> tuple[str, str]:
    loc = [str(part) for part in error["loc"]]
    ctx = error.get("ctx") or {}
    if error["type"] == "smacal":
        if ctx.get("key") is not None:
            loc.append(str(ctx["key"]))
        return ".".join(loc), str(ctx["problem"])
    if error["type"] == "missing":
        return ".".join(loc), "required key is missing"
    if error["type"] == "extra_forbidden":
        known = (
            f"; expected one of: {', '.join(CandidateSpec.model_fields)}" if len(loc) == 3 else ""
        )
        return ".".join(loc), f"unknown key{known}"
    message = str(error["msg"])
    return ".".join(loc), f"{message[:1].lower()}{message[1:]}; found {error.get('input')!r}"


def read_candidates(path: str | Path) -> list[Candidate]:
    """The candidates of ``path``; CalibError names the file and the key of the first problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CalibError(f"{path}: file not found") from None
    try:
        document = load_yaml(text)
    except yaml.YAMLError as error:
        raise CalibError(f"{path}: {describe_yaml_error(error)}") from None
    if not isinstance(document, dict):
        raise CalibError(f"{path}: expected a mapping with a 'candidates:' list")
    try:
        checked = CandidatesFile.model_validate(document)
    except ValidationError as error:
        errors = error.errors(include_url=False)
        # a typo'd key is also a missing or wrong one: name the unknown key, it says more
        first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        key, problem = _problem(first)
        raise CalibError(f"{path}: {key}: {problem}") from None
    out, seen = [], set()
    for i, spec in enumerate(checked.candidates):
        where = f"{path}: candidates.{i}"
        if spec.name in seen:
            raise CalibError(f"{where}.name: '{spec.name}' is given more than once")
        seen.add(spec.name)
        out.append(Candidate(spec=spec, protocol=_protocol(spec, path, where), where=where))
    return out


def _protocol(spec: CandidateSpec, path: Path, where: str) -> dict[str, ProtocolData] | None:
    if spec.protocol is None:
        return None
    for key, single in protocol_forms(spec.protocol, "protocol"):
        if single.channel is not None:
            raise CalibError(
                f"{where}.{key}.channel: a planned experiment has no recording to take its "
                "input from; give steps or a file"
            )
        if single.file is not None and not (path.parent / single.file).is_file():
            found = (path.parent / single.file).resolve()
            raise CalibError(f"{where}.{key}.file: file not found: {found}")
    try:
        return protocol_inputs(spec.protocol, path)
    except IngestError as error:
        raise CalibError(f"{where}.protocol: {error}") from None
