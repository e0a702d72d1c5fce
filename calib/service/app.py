"""The ASGI application of ``calib serve``: the API, the web pages, /healthz, the security
headers, the access log, the error bodies, and the dispatcher's life with the server's.

Errors are one body everywhere (``Problem``: detail, file, key): bad input as 422 with the
command line's one-line message, 401 without a valid token, 403 for a read-only token writing,
404, 413 for an upload beyond the limits. Every request is logged once: method, path, status,
user (or -), duration.
"""

from __future__ import annotations

import logging
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, HTTPException, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException

from calib import __version__
from calib.errors import UploadError, bad_input_errors
from calib.service import api, web
from calib.service.database import ServiceDB
from calib.service.dispatcher import Dispatcher
from calib.service.layout import ServiceLayout
from calib.service.schemas import Health
from calib.service.state import ServiceState
from calib.service.uploads import UploadLimits

log = logging.getLogger("smacal.serve")
SECURITY_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    "Cross-Origin-Opener-Policy": "same-origin",
    "Cross-Origin-Resource-Policy": "same-origin",
    "Permissions-Policy": "camera=(), microphone=(), geolocation=()",
    # the pages and reports inline their style and figures (SVG, data: PNG); nothing else loads
    "Content-Security-Policy": "default-src 'none'; style-src 'unsafe-inline'; img-src data:; "
    "form-action 'self'; frame-ancestors 'none'; base-uri 'none'",
}
DEFAULT_LIMITS = UploadLimits()
MAX_BODY_SLACK = 1 << 20  # multipart framing and form fields beyond the files' own bytes


def problem(status: int, detail: str, *, file: str | None = None, key: str | None = None,
            headers: dict[str, str] | None = None) -> JSONResponse:  # fmt: skip
    body = {"detail": detail, "file": file, "key": key}
    return JSONResponse(body, status_code=status, headers=headers)


def _validation_detail(error: RequestValidationError) -> tuple[str, str | None]:
    first = error.errors()[0]
    where = [str(p) for p in first.get("loc", ()) if p not in ("body", "query", "path", "form")]
    key = ".".join(where) or None
    message = str(first.get("msg", "invalid")).removeprefix("Value error, ")
    return (f"{key}: {message}" if key else message), key


def create_app(
    layout: ServiceLayout,
    *,
    slots: int = 1,
    scheduler: str | None = None,
    limits: UploadLimits = DEFAULT_LIMITS,
    job_timeout_s: float | None = None,
) -> FastAPI:
    db = ServiceDB(layout.catalog)
    dispatcher = Dispatcher(layout, db, slots=slots, scheduler=scheduler, timeout_s=job_timeout_s)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        dispatcher.start()
        log.info("serving %s with %d job slot(s)%s", layout.root, slots,
                 f" on the Dask cluster {scheduler}" if scheduler else "")  # fmt: skip
        try:
            yield
        finally:
            dispatcher.stop()

    app = FastAPI(
        title="smacal calibration service",
        version=__version__,
        description="Upload SMA rig sessions, fit them on the batch engine, browse fits, "
        "reports and parameter trends. Authenticate with `Authorization: Bearer TOKEN`.",
        docs_url=None,  # the interactive docs load scripts from a CDN: /openapi.json only
        redoc_url=None,
        lifespan=lifespan,
    )
    app.state.service = ServiceState(layout=layout, db=db, dispatcher=dispatcher, limits=limits)
    app.include_router(api.router)
    app.include_router(web.router)

    @app.get("/healthz", response_model=Health, summary="liveness, without a token")
    def healthz() -> Health:
        return Health(status="ok", version=__version__, jobs=db.count_jobs())

    @app.middleware("http")
    async def headers_and_log(request: Request, call_next):  # type: ignore[no-untyped-def]
        started = time.perf_counter()
        request.state.user = None
        response: Response = await call_next(request)
        for name, value in SECURITY_HEADERS.items():
            response.headers.setdefault(name, value)
        if request.url.path.startswith("/api/"):
            response.headers.setdefault("Cache-Control", "no-store")
        log.info("%s %s %d user=%s %.1f ms", request.method, request.url.path,
                 response.status_code, request.state.user or "-",
                 1000 * (time.perf_counter() - started))  # fmt: skip
        return response

    app.add_exception_handler(web.LoginRequired, web.login_redirect)

    @app.exception_handler(UploadError)
    async def refused_upload(_request: Request, error: UploadError) -> JSONResponse:
        return problem(422, str(error), file=error.file, key=error.key)

    async def bad_input(_request: Request, error: Exception) -> JSONResponse:
        return problem(422, str(error))

    for kind in bad_input_errors():
        if kind not in (UploadError,):
            app.add_exception_handler(kind, bad_input)

    @app.exception_handler(RequestValidationError)
    async def invalid(_request: Request, error: RequestValidationError) -> JSONResponse:
        detail, key = _validation_detail(error)
        return problem(422, detail, key=key)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(_request: Request, error: StarletteHTTPException) -> JSONResponse:
        return problem(error.status_code, str(error.detail), headers=error.headers)

    app.add_middleware(BodyLimit, limit=limits.max_total_bytes + MAX_BODY_SLACK)
    return app


class BodyLimit:
    """Refuse a request body beyond ``limit`` bytes with 413: at once when its Content-Length
    says so, else while it arrives (a chunked upload), before the form parser stores more."""

    def __init__(self, app: Any, limit: int) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length = dict(scope.get("headers", [])).get(b"content-length", b"")
        if length.isdigit() and int(length) > self.limit:
            too_large = problem(
                413, f"the request is {int(length)} bytes; the limit is {self.limit}"
            )
            await too_large(scope, receive, send)
            return
        received = 0

        async def limited() -> dict:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.limit:
                    raise HTTPException(
                        413, detail=f"the request is larger than {self.limit} bytes"
                    )
            return message

        await self.app(scope, limited, send)
