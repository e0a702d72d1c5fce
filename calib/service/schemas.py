"""The HTTP API's bodies (pydantic), which are also its OpenAPI document.

A job request takes the options of ``calib fit`` under the campaign file's keys
(calib.campaign_file.GroupSpec), sessions named by their ``session_id``; ``params`` is the
parameter file's content inline ({NAME: VALUE} or {NAME: {value, min, max, vary}}).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from calib.fit import METHODS
from calib.pipeline import STARTS

SessionId = Annotated[str, Field(pattern=r"^[0-9a-f]{64}$", description="sha256 of the listing")]
Count = Annotated[int, Field(ge=1, le=10_000_000)]


class Problem(BaseModel):
    """A refused request: one line saying what was wrong, and the file and key it concerns."""

    detail: str
    file: str | None = None
    key: str | None = None


class Health(BaseModel):
    status: Literal["ok"]
    version: str
    jobs: dict[str, int]


class Me(BaseModel):
    name: str
    role: Literal["read", "upload"]


class SessionOut(BaseModel):
    session_id: str
    name: str = Field(description="the manifest's session: field")
    device: str
    specimen: str
    description: str
    files: int
    bytes: int
    uploaded: str
    uploader: str
    listing: dict[str, str] = Field(description="file name -> sha256 of its content")


class UploadOut(SessionOut):
    created: bool = Field(description="false when the same files were uploaded before")


class JobRequest(BaseModel):
    """Fit sessions jointly (one session: an ordinary fit), predicting the held-out ones."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    sessions: Annotated[list[SessionId], Field(min_length=1, max_length=200)]
    validate_: Annotated[list[SessionId], Field(max_length=200)] = Field(
        default=[], alias="validate"
    )
    model: Annotated[str, Field(min_length=1, max_length=100)] | None = None
    free: Annotated[list[Annotated[str, Field(min_length=1, max_length=100)]],
                    Field(min_length=1, max_length=100)] | None = None  # fmt: skip
    per_session: Annotated[list[Annotated[str, Field(min_length=1, max_length=100)]],
                           Field(max_length=100)] | None = None  # fmt: skip
    params: dict[str, float | dict[str, Any]] | None = None
    set: dict[str, float] | None = None
    start: Literal[STARTS] | None = None  # type: ignore[valid-type]
    method: Literal[METHODS] | None = None  # type: ignore[valid-type]
    max_nfev: Count | None = None
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] | None = None
    profile_ci: bool | None = None
    emcee_steps: Count | None = None
    emcee_walkers: Count | None = None
    emcee_burn: Annotated[int, Field(ge=0, le=10_000_000)] | None = None
    clean: bool | None = None
    sensitivity: bool | None = None

    def spec(self) -> dict[str, Any]:
        """The campaign group's keys, unset options left out."""
        spec = self.model_dump(by_alias=True, exclude_none=True)
        if not spec.get("validate"):
            spec.pop("validate", None)
        return spec


class JobOut(BaseModel):
    job_id: int
    name: str
    state: Literal["queued", "running", "done", "failed", "cancelled"]
    sessions: list[str]
    validate_: list[str] = Field(alias="validate")
    options: dict[str, Any]
    attempt: int
    nfev: int = Field(description="model evaluations so far")
    progress: str
    message: str = Field(description="the fit's message, or the one-line error of a failed job")
    fit_id: int | None
    fit_status: str | None = Field(description="converged, failed, not_identified or error")
    submitter: str
    submitted: str
    started: str | None
    finished: str | None

    model_config = ConfigDict(populate_by_name=True)


class ParameterOut(BaseModel):
    name: str
    unit: str
    value: float
    stderr: float | None
    vary: bool


class FitOut(BaseModel):
    fit_id: int
    job_id: int | None
    run_id: int
    session: str
    status: str
    message: str
    model: str | None
    redchi: float | None
    nfev: int | None
    wall_s: float
    finished: str
    label: str
    kind: str
    parameters: list[ParameterOut]


class FitSummary(BaseModel):
    job_id: int
    fit_id: int
    sessions: list[str]
    session: str | None = Field(description="the first session's session: field")
    specimen: str | None
    status: str
    model: str | None
    redchi: float | None
    nfev: int | None
    finished: str
    message: str


class TrendPoint(BaseModel):
    job_id: int
    fit_id: int
    session_id: str
    session: str | None
    specimen: str | None
    uploaded: str | None
    finished: str
    status: str
    value: float
    stderr: float | None


class TrendOut(BaseModel):
    parameter: str
    unit: str
    device: str | None
    points: list[TrendPoint]
