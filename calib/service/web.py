"""The web pages at /: log in with a token, upload a session, follow its job, read its report,
browse sessions and fits, and see a parameter's trend. Server-rendered with jinja2 (the
reports' style sheet and autoescaping), no script and no external asset.

The login keeps the token in an HttpOnly, SameSite=Strict cookie; every form that changes
something carries a CSRF field derived from the token, checked on arrival.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
from typing import Annotated, Any

import jinja2
from fastapi import APIRouter, Form, HTTPException, Request, UploadFile
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse, Response
from starlette.concurrency import run_in_threadpool

from calib import __version__
from calib.errors import CalibError
from calib.service.auth import authenticate
from calib.service.database import JOB_STATES, User
from calib.service.jobs import job_sessions
from calib.service.sessions import Accepted, accept_session
from calib.service.state import COOKIE, ServiceState, request_user, service
from calib.service.trends import trend_points, trend_svg
from calib.service.uploads import files_from_zip
from reports.units import pretty_unit

router = APIRouter(include_in_schema=False)
DATE_LENGTH = 10


@functools.cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.ChoiceLoader(
            [
                jinja2.PackageLoader("calib.service", "templates"),
                jinja2.PackageLoader("reports", "templates"),
            ]
        ),  # fmt: skip
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def csrf_token(token: str) -> str:
    return hmac.new(token.encode(), b"smacal-csrf", hashlib.sha256).hexdigest()[:32]


class LoginRequired(Exception):
    """No valid cookie (or token): the page redirects to the login form (app.py's handler)."""


def _user(request: Request) -> User:
    user = request_user(
        request, request.cookies.get(COOKIE) or request.headers.get("authorization")
    )
    if user is None:
        raise LoginRequired
    return user


def _writer(request: Request, csrf: str) -> User:
    """The user of a form that changes something: logged in, the form's own, role upload."""
    user = _user(request)
    _check_csrf(request, csrf)
    if not user.may_upload:
        raise HTTPException(403, detail=f"user '{user.name}' may only read (role read)")
    return user


def _check_csrf(request: Request, csrf: str) -> None:
    token = request.cookies.get(COOKIE, "")
    if not token or not hmac.compare_digest(csrf, csrf_token(token)):
        raise HTTPException(403, detail="the form is stale or not from this site (reload it)")


def page(request: Request, template: str, status: int = 200, **context: Any) -> HTMLResponse:
    user = getattr(request.state, "user", None)
    token = request.cookies.get(COOKIE, "")
    html = (
        _environment()
        .get_template(template)
        .render(
            user=user,
            role=context.pop("role", None),
            csrf=csrf_token(token) if token else "",
            version=__version__,
            unit=pretty_unit,
            **context,
        )
    )
    return HTMLResponse(html, status_code=status)


async def login_redirect(_request: Request, _error: Exception) -> RedirectResponse:
    return RedirectResponse("/login", status_code=303)


@router.get("/login", response_class=HTMLResponse)
def login_form(request: Request) -> HTMLResponse:
    return page(request, "login.html", error="")


@router.post("/login")
def login(request: Request, token: Annotated[str, Form(max_length=256)]) -> Response:
    user = authenticate(service(request).db, token.strip())
    if user is None:
        refused = page(request, "login.html", status=401, error="Unknown token.")
        refused.headers["WWW-Authenticate"] = "Bearer"
        return refused
    response = RedirectResponse("/", status_code=303)
    response.set_cookie(COOKIE, token.strip(), httponly=True, samesite="strict",
                        secure=request.url.scheme == "https", max_age=30 * 24 * 3600)  # fmt: skip
    request.state.user = user.name
    return response


@router.post("/logout")
def logout(request: Request) -> Response:
    response = RedirectResponse("/login", status_code=303)
    response.delete_cookie(COOKIE)
    return response


def _home(request: Request, user: User, *, error: str = "", status: int = 200) -> HTMLResponse:
    state: ServiceState = service(request)
    params = request.query_params
    filters = {k: params.get(k, "").strip()[:100] for k in ("device", "specimen", "q")}
    sessions = state.db.uploads(device=filters["device"] or None,
                                specimen=filters["specimen"] or None, text=filters["q"] or None)  # fmt: skip
    return page(request, "home.html", status=status, role=user.role, sessions=sessions,
                jobs=state.db.jobs(limit=20), filters=filters, error=error)  # fmt: skip


@router.get("/", response_class=HTMLResponse)
def home(request: Request) -> Response:
    user = _user(request)
    return _home(request, user)


@router.post("/upload")
async def upload(
    request: Request,
    archive: UploadFile,
    csrf: Annotated[str, Form(max_length=64)] = "",
    specimen: Annotated[str, Form(max_length=80)] = "",
    fit: Annotated[str, Form(max_length=8)] = "",
) -> Response:
    user = await run_in_threadpool(_writer, request, csrf)
    state: ServiceState = service(request)

    def store() -> Accepted:
        name = archive.filename or "upload.zip"
        files = files_from_zip(archive.file, state.limits, archive=name)
        return accept_session(state.layout, state.db, files, uploader=user.name,
                              specimen=specimen)  # fmt: skip

    try:
        accepted = await state.in_upload_thread(store)
        if not fit:
            return RedirectResponse(f"/sessions/{accepted.record.session_id}", status_code=303)
        spec = {"sessions": [accepted.record.session_id]}
        job = (await run_in_threadpool(state.submit, spec, user)).job_id
    except CalibError as error:
        return await run_in_threadpool(_home, request, user, error=str(error), status=422)
    return RedirectResponse(f"/jobs/{job}", status_code=303)


@router.get("/sessions/{session_id}", response_class=HTMLResponse)
def session_page(request: Request, session_id: str) -> Response:
    user = _user(request)
    state: ServiceState = service(request)
    record = state.db.upload(session_id)
    if record is None:
        raise HTTPException(404, detail=f"session {session_id} not found")
    return page(request, "session.html", role=user.role, session=record,
                jobs=state.db.jobs(session_id=session_id))  # fmt: skip


@router.post("/sessions/{session_id}/fit")
def fit_session(
    request: Request, session_id: str, csrf: Annotated[str, Form(max_length=64)] = ""
) -> Response:
    user = _writer(request, csrf)
    job = service(request).submit({"sessions": [session_id]}, user).job_id
    return RedirectResponse(f"/jobs/{job}", status_code=303)


@router.get("/jobs/{job_id}", response_class=HTMLResponse)
def job_page(request: Request, job_id: int) -> Response:
    user = _user(request)
    state: ServiceState = service(request)
    job = state.db.job(job_id)
    if job is None:
        raise HTTPException(404, detail=f"job {job_id} not found")
    fit = state.db.fit(job.fit_id) if job.fit_id is not None else None
    report = _results_href(state, fit.get("report")) if fit else None
    recordings = {
        name: f"/api/v1/jobs/{job_id}/recordings/{ident}.mcap"
        for name, ident in job_sessions(state.db, job.spec).items()
        if (state.layout.job_output(job.name) / name / "recording.mcap").is_file()
    }
    return page(request, "job.html", role=user.role, job=job, fit=fit, report=report,
                recordings=recordings, active=job.state in ("queued", "running"))  # fmt: skip


def _results_href(state: ServiceState, path: str | None) -> str | None:
    found = state.layout.result_file(path)
    return (
        None if found is None else "/results/" + found.relative_to(state.layout.results).as_posix()
    )


@router.post("/jobs/{job_id}/cancel")
def cancel(
    request: Request, job_id: int, csrf: Annotated[str, Form(max_length=64)] = ""
) -> Response:
    _writer(request, csrf)
    state: ServiceState = service(request)
    if state.db.cancel(job_id) is None:
        raise HTTPException(404, detail=f"job {job_id} not found")
    state.dispatcher.wake()
    return RedirectResponse(f"/jobs/{job_id}", status_code=303)


@router.get("/fits", response_class=HTMLResponse)
def fits_page(request: Request) -> Response:
    user = _user(request)
    params = request.query_params
    filters = {k: params.get(k, "").strip()[:100] for k in ("device", "status", "since", "until")}
    for key in ("since", "until"):
        if filters[key] and len(filters[key]) != DATE_LENGTH:
            filters[key] = ""
    state: ServiceState = service(request)
    fits = [
        f | {"href": _results_href(state, f["report"])}
        for f in state.db.job_fits(**{k: v or None for k, v in filters.items()})
    ]
    return page(request, "fits.html", role=user.role, fits=fits, filters=filters,
                states=JOB_STATES)  # fmt: skip


@router.get("/trends", response_class=HTMLResponse)
def trends_page(request: Request) -> Response:
    user = _user(request)
    state: ServiceState = service(request)
    names = state.db.parameter_names()
    parameter = request.query_params.get("parameter", "")[:100] or (names[0] if names else "")
    device = request.query_params.get("device", "").strip()[:100]
    unit, points = (
        trend_points(state.db, parameter, device=device or None) if parameter else ("", [])
    )
    figure = trend_svg(parameter, unit, points) if points else ""
    return page(request, "trends.html", role=user.role, names=names, parameter=parameter,
                device=device, unit_text=unit, points=points, figure=figure)  # fmt: skip


@router.get("/results/{path:path}")
def results_file(request: Request, path: str) -> Response:
    """A file the batch engine wrote for a job (report.html, fit.json, index.html), by its path
    below DIR/results; folders are not listed."""
    _user(request)
    target = service(request).layout.result_file(path)
    if target is None:
        raise HTTPException(404, detail=f"/results/{path} not found")
    return FileResponse(target)
