"""The HTTP API under /api/v1: sessions, jobs, fits, trends. Every route needs a bearer token;
uploading and starting or cancelling jobs need the ``upload`` role."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Depends, File, Form, HTTPException, Query, Request, UploadFile
from fastapi.responses import FileResponse, HTMLResponse, Response

from calib.errors import UploadError
from calib.service.database import JOB_STATES, User
from calib.service.jobs import job_sessions
from calib.service.schemas import (
    FitOut,
    FitSummary,
    JobOut,
    JobRequest,
    Me,
    Problem,
    SessionOut,
    TrendOut,
    TrendPoint,
    UploadOut,
)
from calib.service.sessions import Accepted, accept_session
from calib.service.state import ServiceState, current_user, service, uploader
from calib.service.trends import trend_points, trend_svg
from calib.service.uploads import UploadedFile, check_files, files_from_zip

ERRORS: dict[int | str, dict[str, Any]] = {
    401: {"model": Problem, "description": "no token, or an unknown one"},
    404: {"model": Problem, "description": "no such item"},
    422: {"model": Problem, "description": "the request is not valid: one line, file and key"},
}
WRITE_ERRORS = ERRORS | {403: {"model": Problem, "description": "the token may only read"}}
# the body cannot be parsed (not JSON, not multipart): answered before the route runs
BAD_BODY = {400: {"model": Problem, "description": "the body cannot be parsed"}}
DATE = r"^\d{4}-\d{2}-\d{2}$"

router = APIRouter(prefix="/api/v1", responses=ERRORS)
Reader = Annotated[User, Depends(current_user)]
Uploader = Annotated[User, Depends(uploader)]
State = Annotated[ServiceState, Depends(service)]


def _not_found(what: str) -> HTTPException:
    return HTTPException(status_code=404, detail=f"{what} not found")


@router.get("/me", response_model=Me, summary="the token's user and role")
def me(user: Reader) -> Me:
    return Me(name=user.name, role=user.role)  # type: ignore[arg-type]


def read_upload(
    state: ServiceState, archive: UploadFile | None, files: list[UploadFile] | None
) -> list[UploadedFile]:
    """The upload's files, checked for names, links, sizes and a top-level session.yaml."""
    limits = state.limits
    if archive is not None and files:
        raise UploadError("send either an archive or files, not both", key="archive")
    if archive is not None:
        try:
            return files_from_zip(archive.file, limits, archive=archive.filename or "upload.zip")
        except UploadError as error:
            error.key = error.key or "archive"
            raise
    if not files:
        raise UploadError(
            "expected a zip as the form field 'archive', or the session's files (session.yaml "
            "among them) as fields 'files'",
            key="archive",
        )
    read = []
    total = 0
    for part in files:
        data = part.file.read(limits.max_file_bytes + 1)
        total += len(data)
        if len(data) > limits.max_file_bytes or total > limits.max_total_bytes:
            raise UploadError(
                f"{part.filename}: the upload is larger than {limits.max_total_bytes} bytes",
                file=part.filename,
                key="files",
            )
        read.append(UploadedFile(name=part.filename or "", data=data))
    try:
        return check_files(read, limits)
    except UploadError as error:
        error.key = error.key or "files"
        raise


@router.post(
    "/sessions",
    response_model=UploadOut,
    status_code=201,
    responses=WRITE_ERRORS
    | BAD_BODY
    | {
        200: {"model": UploadOut, "description": "uploaded before"},
        413: {"model": Problem, "description": "too large"},
    },  # fmt: skip
    summary="upload a session: a zip, or its files with session.yaml",
)
async def upload_session(
    request: Request,
    response: Response,
    user: Uploader,
    state: State,
    archive: Annotated[UploadFile | None, File(description="the session folder as a zip")] = None,
    files: Annotated[list[UploadFile] | None, File(description="the session's files")] = None,
    specimen: Annotated[str, Form(max_length=80, description="specimen name")] = "",
) -> UploadOut:

    def store() -> Accepted:
        uploaded = read_upload(state, archive, files)
        return accept_session(state.layout, state.db, uploaded, uploader=user.name,
                              specimen=specimen)  # fmt: skip

    accepted = await state.in_upload_thread(store)
    if not accepted.created:
        response.status_code = 200
    return UploadOut(**accepted.record.public(), created=accepted.created)


@router.get("/sessions", response_model=list[SessionOut], summary="uploaded sessions")
def list_sessions(
    user: Reader,
    state: State,
    device: Annotated[str | None, Query(max_length=100)] = None,
    specimen: Annotated[str | None, Query(max_length=80)] = None,
    q: Annotated[str | None, Query(max_length=100, description="text in name/description")] = None,
    since: Annotated[str | None, Query(pattern=DATE)] = None,
    until: Annotated[str | None, Query(pattern=DATE)] = None,
) -> list[SessionOut]:
    found = state.db.uploads(device=device, specimen=specimen, text=q, since=since, until=until)
    return [SessionOut(**r.public()) for r in found]


@router.get("/sessions/{session_id}", response_model=SessionOut, summary="one session")
def get_session(session_id: str, user: Reader, state: State) -> SessionOut:
    record = state.db.upload(session_id)
    if record is None:
        raise _not_found(f"session {session_id}")
    return SessionOut(**record.public())


@router.post(
    "/jobs",
    response_model=JobOut,
    status_code=202,
    responses=WRITE_ERRORS | BAD_BODY,
    summary="fit sessions (queued; poll GET /jobs/{job_id})",
)
def submit_job(request: JobRequest, user: Uploader, state: State) -> JobOut:
    return JobOut(**state.submit(request.spec(), user).public())


@router.get("/jobs", response_model=list[JobOut], summary="jobs, newest first")
def list_jobs(
    user: Reader,
    state: State,
    status: Annotated[str | None, Query(pattern="^(" + "|".join(JOB_STATES) + ")$")] = None,
    session: Annotated[str | None, Query(pattern=r"^[0-9a-f]{64}$")] = None,
) -> list[JobOut]:
    return [JobOut(**j.public()) for j in state.db.jobs(state=status, session_id=session)]


@router.get("/jobs/{job_id}", response_model=JobOut, summary="a job's state and progress")
def get_job(job_id: int, user: Reader, state: State) -> JobOut:
    job = state.db.job(job_id)
    if job is None:
        raise _not_found(f"job {job_id}")
    return JobOut(**job.public())


@router.post(
    "/jobs/{job_id}/cancel", response_model=JobOut, responses=WRITE_ERRORS, summary="cancel"
)
def cancel_job(job_id: int, user: Uploader, state: State) -> JobOut:
    if state.db.cancel(job_id) is None:
        raise _not_found(f"job {job_id}")
    state.dispatcher.wake()
    job = state.db.job(job_id)
    assert job is not None
    return JobOut(**job.public())


@router.get("/jobs/{job_id}/recordings/{session_id}.mcap", summary="a session's recording (MCAP)",
            response_class=FileResponse, responses={200: {"content": {"application/octet-stream": {}}}})  # fmt: skip
def job_recording(job_id: int, session_id: str, user: Reader, state: State) -> FileResponse:
    job = state.db.job(job_id)
    if job is None:
        raise _not_found(f"job {job_id}")
    folders = {ident: name for name, ident in job_sessions(state.db, job.spec).items()}
    if session_id not in folders:
        raise _not_found(f"session {session_id} of job {job_id}")
    path = state.layout.job_output(job.name) / folders[session_id] / "recording.mcap"
    if not path.is_file():
        raise _not_found(f"the recording of session {session_id} (the job has not written it)")
    return FileResponse(path, media_type="application/octet-stream",
                        filename=f"{folders[session_id]}.mcap")  # fmt: skip


@router.get("/fits", response_model=list[FitSummary], summary="the fits of finished jobs")
def list_fits(
    user: Reader,
    state: State,
    device: Annotated[str | None, Query(max_length=100)] = None,
    status: Annotated[str | None, Query(max_length=40)] = None,
    since: Annotated[str | None, Query(pattern=DATE)] = None,
    until: Annotated[str | None, Query(pattern=DATE)] = None,
) -> list[FitSummary]:
    rows = state.db.job_fits(device=device, status=status, since=since, until=until)
    return [FitSummary(**r, session=r["session_name"]) for r in rows]


def fit_or_404(state: ServiceState, fit_id: int) -> dict[str, Any]:
    fit = state.db.fit(fit_id)
    if fit is None:
        raise _not_found(f"fit {fit_id}")
    return fit


@router.get("/fits/{fit_id}", response_model=FitOut, summary="a fit and its parameters")
def get_fit(fit_id: int, user: Reader, state: State) -> FitOut:
    fit = fit_or_404(state, fit_id)
    return FitOut(**fit, job_id=state.db.job_of_fit(fit_id))


def fit_file(state: ServiceState, fit_id: int, column: str) -> Path:
    """fit.json or report.html of a fit, which must lie below the service's results."""
    found = state.layout.result_file(fit_or_404(state, fit_id).get(column))
    if found is None:
        raise _not_found(f"the {column} of fit {fit_id}")
    return found


@router.get("/fits/{fit_id}/fit.json", summary="the fit's fit.json",
            responses={200: {"content": {"application/json": {}}}})  # fmt: skip
def get_fit_json(fit_id: int, user: Reader, state: State) -> FileResponse:
    return FileResponse(fit_file(state, fit_id, "fit_json"), media_type="application/json")


# response_class=Response: a route's response class sets the media type of every documented
# response, so HTMLResponse documented its JSON errors (Problem) as text/html
@router.get("/fits/{fit_id}/report", summary="the HTML report", response_class=Response,
            responses={200: {"content": {"text/html": {"schema": {"type": "string"}}}}})  # fmt: skip
def get_report(fit_id: int, user: Reader, state: State) -> HTMLResponse:
    return HTMLResponse(fit_file(state, fit_id, "report").read_text(encoding="utf-8"))


@router.get("/trends", response_model=TrendOut, summary="a parameter across sessions")
def get_trend(
    user: Reader,
    state: State,
    parameter: Annotated[str, Query(min_length=1, max_length=100)],
    device: Annotated[str | None, Query(max_length=100)] = None,
) -> TrendOut:
    unit, points = trend_points(state.db, parameter, device=device)
    return TrendOut(parameter=parameter, unit=unit, device=device,
                    points=[TrendPoint(**p) for p in points])  # fmt: skip


@router.get("/trends.svg", summary="a parameter across sessions, as a figure",
            response_class=Response,  # else its 200 is documented as JSON too
            responses={200: {"content": {"image/svg+xml": {"schema": {"type": "string"}}}}})  # fmt: skip
def get_trend_figure(
    user: Reader,
    state: State,
    parameter: Annotated[str, Query(min_length=1, max_length=100)],
    device: Annotated[str | None, Query(max_length=100)] = None,
) -> Response:
    unit, points = trend_points(state.db, parameter, device=device)
    if not points:
        raise _not_found(f"a finished fit of parameter '{parameter}'")
    return Response(trend_svg(parameter, unit, points), media_type="image/svg+xml")
