"""What every request needs (the layout, the catalog, the dispatcher, the upload limits) and
who sends it: the bearer token's user, or the web page's cookie."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Annotated, Any, TypeVar

import anyio
import anyio.to_thread
from fastapi import Depends, Header, HTTPException, Request

from calib.service.auth import authenticate
from calib.service.database import JobRecord, ServiceDB, User
from calib.service.dispatcher import Dispatcher
from calib.service.jobs import check_job
from calib.service.layout import ServiceLayout
from calib.service.uploads import UploadLimits

T = TypeVar("T")
COOKIE = "smacal_token"  # the web page's login: the token itself, HttpOnly, SameSite=Strict


# uploads read and checked at once: the work is CPU-bound (unzip, sha256, reading the session),
# so more than one per core only queues for the interpreter against the status requests
UPLOAD_CHECKS_AT_ONCE = os.cpu_count() or 1


@dataclass
class ServiceState:
    layout: ServiceLayout
    db: ServiceDB
    dispatcher: Dispatcher
    limits: UploadLimits
    _upload_limiter: Any = field(default=None, repr=False)

    async def in_upload_thread(self, work: Callable[[], T]) -> T:
        """Run an upload's reading and checks in a thread of their own pool, at most
        UPLOAD_CHECKS_AT_ONCE at a time, so many uploads at once take neither every thread of
        the request pool nor the interpreter from the other requests."""
        if self._upload_limiter is None:  # made in the event loop, where anyio needs it
            self._upload_limiter = anyio.CapacityLimiter(UPLOAD_CHECKS_AT_ONCE)
        return await anyio.to_thread.run_sync(work, limiter=self._upload_limiter)

    def submit(self, spec: dict[str, Any], user: User) -> JobRecord:
        """Check a job request as ``calib batch`` checks a group, queue it, wake the dispatcher."""
        check_job(self.layout, self.db, spec)
        job = self.db.submit(spec, [*spec["sessions"], *spec.get("validate", [])], user.name)
        self.dispatcher.wake()
        return job


def service(request: Request) -> ServiceState:
    return request.app.state.service


def request_user(request: Request, header: str | None) -> User | None:
    """The user of a request's token, remembered on the request for the access log."""
    user = authenticate(service(request).db, header)
    request.state.user = user.name if user else None
    return user


def current_user(
    request: Request,
    authorization: Annotated[str | None, Header(description="Bearer TOKEN")] = None,
) -> User:
    user = request_user(request, authorization)
    if user is None:
        detail = "a token is required (Authorization: Bearer TOKEN)" if not authorization else (
            "unknown token")  # fmt: skip
        raise HTTPException(401, detail=detail, headers={"WWW-Authenticate": "Bearer"})
    return user


def uploader(user: Annotated[User, Depends(current_user)]) -> User:
    if not user.may_upload:
        raise HTTPException(403, detail=f"user '{user.name}' may only read (role read)")
    return user
