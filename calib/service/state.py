"""What every request needs (the layout, the catalog, the dispatcher, the upload limits) and
who sends it: the bearer token's user, or the web page's cookie."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import Depends, Header, HTTPException, Request

from calib.service.auth import authenticate
from calib.service.database import JobRecord, ServiceDB, User
from calib.service.dispatcher import Dispatcher
from calib.service.jobs import check_job
from calib.service.layout import ServiceLayout
from calib.service.uploads import UploadLimits

COOKIE = "smacal_token"  # the web page's login: the token itself, HttpOnly, SameSite=Strict


@dataclass
class ServiceState:
    layout: ServiceLayout
    db: ServiceDB
    dispatcher: Dispatcher
    limits: UploadLimits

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
