"""The campaign file (``ROOT/campaign.yaml``, optional): which sessions ``calib batch`` fits jointly.

Each entry of ``groups`` is one joint fit, as ``calib fit S1 S2 ... --validate H1 ...`` would
do it: shared material parameters, per-session nuisances, held-out sessions predicted with the
fitted parameters. A group takes every option of ``calib fit`` (model, free, per_session,
params, set, start, method, max_nfev, seed, profile_ci, the emcee options, clean,
sensitivity); an option it does not give is the batch command line's. Sessions are named by
their path below ROOT; a session in no group's ``sessions`` is fitted on its own.

The file is checked before anything runs: an unknown key or session, a session in two groups,
a held-out session that is also fitted, an option that does not apply (emcee options without
``method: emcee``), parameter names the model does not know: one line naming the file and key.
The settings are built with the command line's own objects (ParameterChoices, FitOptions,
CleaningChoice), so a group is fitted by the same code as ``calib fit``.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import Field, ValidationError

from calib.cleaning_stage import CleaningChoice
from calib.config import per_session_nuisances, read_parameter_file
from calib.errors import CalibError, bad_input_errors
from calib.experiments import resolve_device
from calib.fit import METHODS, FitOptions
from calib.pipeline import STARTS, ParameterChoices, initial_parameters
from ingest.manifest import MANIFEST_NAME, load_manifest
from ingest.schema_base import Number, Schema, Text
from ingest.yaml_loader import describe_yaml_error, load_yaml

CAMPAIGN_NAME = "campaign.yaml"
EMCEE_KEYS = ("emcee_steps", "emcee_walkers", "emcee_burn", "workers")
GROUP_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")  # one folder name below OUT
SHOWN_SESSIONS = 5  # how many known sessions an "unknown session" error lists

Count = Annotated[int, Field(ge=1)]


class GroupSpec(Schema):
    """One joint fit: the sessions fitted together, those predicted, and its options."""

    sessions: Annotated[list[Text], Field(min_length=1)]
    held_out: list[Text] = Field(default=[], alias="validate")
    model: Text | None = None
    free: Annotated[list[Text], Field(min_length=1)] | None = None
    per_session: list[Text] | None = None
    params: Text | None = None
    set: dict[str, Number] = {}
    start: Literal[STARTS] | None = None  # type: ignore[valid-type]
    method: Literal[METHODS] | None = None  # type: ignore[valid-type]
    max_nfev: Count | None = None
    seed: int | None = None
    profile_ci: bool | None = None
    emcee_steps: Count | None = None
    emcee_walkers: Count | None = None
    emcee_burn: Annotated[int, Field(ge=0)] | None = None
    workers: Count | None = None
    clean: bool | None = None
    sensitivity: bool | None = None


class CampaignSpec(Schema):
    """The whole file: named groups."""

    description: str = ""
    groups: dict[str, GroupSpec] = {}


@dataclasses.dataclass(frozen=True, kw_only=True)
class Group:
    """A checked group: its name, fitted and held-out sessions (paths below ROOT), settings."""

    name: str
    sessions: tuple[str, ...]
    held_out: tuple[str, ...]
    model: str | None
    choices: ParameterChoices
    options: FitOptions
    cleaning: CleaningChoice


@dataclasses.dataclass(frozen=True)
class Campaign:
    """The groups of a campaign file (none without a file) and the file's path."""

    path: Path | None
    groups: tuple[Group, ...]

    def grouped(self) -> set[str]:
        """The sessions fitted by a group (and so not on their own)."""
        return {s for g in self.groups for s in g.sessions}


NO_CAMPAIGN = Campaign(None, ())


def load_campaign(
    root: Path,
    sessions: Sequence[str],
    *,
    model: str | None,
    choices: ParameterChoices,
    options: FitOptions,
    cleaning: CleaningChoice,
) -> Campaign:
    """ROOT/campaign.yaml checked against the sessions found below ROOT (paths below it),
    each group's settings built on the command line's; NO_CAMPAIGN without a file."""
    path = root / CAMPAIGN_NAME
    if not path.is_file():
        return NO_CAMPAIGN
    spec = _read(path)
    known = set(sessions)
    owner: dict[str, str] = {}
    groups = []
    for name, group in spec.groups.items():
        where = f"groups.{name}"
        if not GROUP_NAME.fullmatch(name) or name in known:
            problem = (
                "is also a session's path; a group's outputs go to OUT/<group name>"
                if name in known
                else "expected a folder name (letters, digits, '.', '_', '-')"
            )
            raise CalibError(f"{path}: {where}: {problem}")
        for key, listed in (("sessions", group.sessions), ("validate", group.held_out)):
            for i, session in enumerate(listed):
                if session.strip("/") not in known:
                    raise CalibError(
                        f"{path}: {where}.{key}[{i}]: unknown session '{session}'; "
                        f"expected a folder below {root} holding a {MANIFEST_NAME}, "
                        f"e.g. {', '.join(sorted(known)[:SHOWN_SESSIONS])}"
                    )
        fitted = tuple(s.strip("/") for s in group.sessions)
        held_out = tuple(s.strip("/") for s in group.held_out)
        for key, listed in (("sessions", fitted), ("validate", held_out)):
            twice = sorted({s for s in listed if listed.count(s) > 1})
            if twice:
                raise CalibError(f"{path}: {where}.{key}: '{twice[0]}' is listed twice")
        for session in fitted:
            if session in owner:
                raise CalibError(
                    f"{path}: {where}.sessions: '{session}' is already in group "
                    f"'{owner[session]}'; a session is fitted by one group"
                )
            owner[session] = name
        both = sorted(set(fitted) & set(held_out))
        if both:
            raise CalibError(
                f"{path}: {where}.validate: '{both[0]}' is also fitted by this group; "
                "a held-out session is only predicted"
            )
        groups.append(
            _group(
                path,
                where,
                name,
                group,
                fitted=fitted,
                held_out=held_out,
                root=root,
                base=(model, choices, options, cleaning),
            )
        )
    return Campaign(path, tuple(groups))


def _read(path: Path) -> CampaignSpec:
    try:
        data = load_yaml(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise CalibError(f"{path}: cannot read as UTF-8 text: {error}") from None
    except yaml.YAMLError as error:
        raise CalibError(f"{path}: {describe_yaml_error(error)}") from None
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise CalibError(f"{path}: expected a mapping with the key groups")
    try:
        return CampaignSpec.model_validate(data)
    except ValidationError as error:
        first = error.errors(include_url=False)[0]
        key = ".".join(str(p) for p in first["loc"])
        if first["type"] == "extra_forbidden":
            parent = GroupSpec if len(first["loc"]) == 3 else CampaignSpec
            allowed = [f.alias or n for n, f in parent.model_fields.items()]
            problem = f"unknown key; expected one of: {', '.join(allowed)}"
        else:
            problem = str(first["msg"]).removeprefix("Input should be ").lower()
            problem = f"expected {problem}, found {first.get('input')!r}"
        raise CalibError(f"{path}: {key}: {problem}") from None


def _group(
    path: Path,
    where: str,
    name: str,
    group: GroupSpec,
    *,
    fitted: tuple[str, ...],
    held_out: tuple[str, ...],
    root: Path,
    base: tuple[str | None, ParameterChoices, FitOptions, CleaningChoice],
) -> Group:
    """The group's settings: the command line's, with what the group gives in their place."""
    model, choices, options, cleaning = base
    method = group.method or options.method
    given_emcee = [k for k in EMCEE_KEYS if getattr(group, k) is not None]
    if given_emcee and method != "emcee":
        raise CalibError(
            f"{path}: {where}.{given_emcee[0]}: applies only to method emcee "
            f"(this group's method is {method})"
        )
    params_file = choices.params_file
    if group.params is not None:
        params_file = (path.parent / group.params).resolve()
        if not params_file.is_file():
            raise CalibError(f"{path}: {where}.params: file not found: {params_file}")
    try:
        group_choices = ParameterChoices(
            params_file=params_file,
            set_items=(*choices.set_items, *(f"{n}={v!r}" for n, v in group.set.items())),
            free=tuple(group.free) if group.free is not None else choices.free,
            per_session=(
                tuple(group.per_session) if group.per_session is not None else choices.per_session
            ),
            start=group.start or choices.start,
        )
        group_options = dataclasses.replace(
            options,
            method=method,
            **{
                k: getattr(group, k)
                for k in ("max_nfev", "seed", "profile_ci", *EMCEE_KEYS)
                if getattr(group, k) is not None
            },
        )
    except CalibError as error:
        raise CalibError(f"{path}: {where}: {error}") from None
    group_cleaning = CleaningChoice(
        cleaning.enabled if group.clean is None else group.clean,
        cleaning.sensitivity if group.sensitivity is None else group.sensitivity,
    )
    group_model = group.model or model
    _check_parameters(path, where, group, group_model, group_choices, root / fitted[0])
    return Group(
        name=name,
        sessions=fitted,
        held_out=held_out,
        model=group_model,
        choices=group_choices,
        options=group_options,
        cleaning=group_cleaning,
    )


def _check_parameters(
    path: Path,
    where: str,
    group: GroupSpec,
    model: str | None,
    choices: ParameterChoices,
    first_session: Path,
) -> None:
    """The group's model, parameter names and per-session names, checked with its device
    (the first session's unless ``model``); a session that does not load is left to its fit."""
    try:
        device_name = model or load_manifest(first_session / MANIFEST_NAME).device
    except bad_input_errors():
        return
    key = "model" if group.model else "sessions[0]"
    try:
        device = resolve_device(device_name)
    except CalibError as error:
        raise CalibError(f"{path}: {where}.{key}: {error}") from None
    for key, check in (
        ("free", lambda: initial_parameters(device, free=choices.free)),
        ("set", lambda: initial_parameters(device, set_items=choices.set_items)),
        ("params", lambda: initial_parameters(device, params_file=choices.params_file)),
        (
            "per_session",
            lambda: per_session_nuisances(
                device, read_parameter_file(choices.params_file), choices.per_session
            ),
        ),
    ):
        try:
            check()
        except bad_input_errors() as error:
            raise CalibError(f"{path}: {where}.{key}: {error}") from None
