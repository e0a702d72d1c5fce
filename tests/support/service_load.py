"""A bounded load on a running ``calib serve``: concurrent uploads of distinct sessions while
pollers send status requests, every request timed. Used by the load test and bench_serve.py.

The sessions are the bundled example with one line changed (its ``description:``), so each
upload is a new session (its own listing, so its own id) and its stored description tells
which upload it was. All requests go to the one server given (127.0.0.1 in the tests); every
request has a timeout and the whole load a deadline, so a stuck server fails the run instead of
hanging it.
"""

from __future__ import annotations

import asyncio
import io
import math
import re
import time
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass

import httpx

from support.service import EXAMPLES

REQUEST_TIMEOUT_S = 120.0  # one request, on a loaded 2-core machine behind 50 uploads
LOAD_DEADLINE_S = 600.0  # the whole load
DESCRIPTION = re.compile(r"^description:.*(\n  .*)*", re.MULTILINE)  # a folded YAML scalar too
STATUS_KINDS = ("job", "sessions", "healthz")


def varied_session(i: int, name: str = "wire-blocked") -> tuple[str, bytes]:
    """The example session as a zip whose session.yaml says ``description: load upload I``;
    returns (that description, the zip)."""
    folder = EXAMPLES / name
    description = f"load upload {i}"
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(folder.rglob("*")):
            if not path.is_file():
                continue
            data = path.read_bytes()
            if path.name == "session.yaml":
                text, count = DESCRIPTION.subn(f"description: {description}", data.decode())
                assert count == 1, f"{path}: expected one description: line"
                data = text.encode()
            archive.writestr(f"{name}/{path.relative_to(folder).as_posix()}", data)
    return description, buffer.getvalue()


@dataclass(frozen=True)
class Timed:
    """One request: what it was, its status code (0: no answer), its seconds, its JSON."""

    kind: str
    status: int
    seconds: float
    body: object = None
    error: str = ""


@dataclass(frozen=True)
class LoadResult:
    uploads: list[Timed]
    status: list[Timed]
    upload_wall_s: float  # from the first upload sent to the last answered
    wall_s: float


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0-100), nearest rank: a value that was measured."""
    ordered = sorted(values)
    if not ordered:
        return math.nan
    rank = max(1, math.ceil(q / 100 * len(ordered)))
    return ordered[rank - 1]


async def _timed(kind: str, send) -> Timed:  # type: ignore[no-untyped-def]
    started = time.perf_counter()
    try:
        response = await send()
    except httpx.HTTPError as error:
        return Timed(
            kind, 0, time.perf_counter() - started, error=f"{type(error).__name__}: {error}"
        )
    seconds = time.perf_counter() - started
    try:
        body = response.json()
    except ValueError:
        body = response.text[:200]
    return Timed(kind, response.status_code, seconds, body)


async def _load(
    url: str, token: str, zips: Sequence[bytes], status_requests: int, job_id: int, pollers: int
) -> LoadResult:
    headers = {"Authorization": f"Bearer {token}"}
    limits = httpx.Limits(max_connections=len(zips) + pollers, max_keepalive_connections=None)
    async with httpx.AsyncClient(base_url=url, headers=headers, timeout=REQUEST_TIMEOUT_S,
                                 limits=limits) as http:  # fmt: skip
        paths = {"job": f"/api/v1/jobs/{job_id}", "sessions": "/api/v1/sessions",
                 "healthz": "/healthz"}  # fmt: skip

        async def upload(i: int, data: bytes) -> Timed:
            files = {"archive": (f"upload-{i}.zip", data, "application/zip")}
            return await _timed("upload", lambda: http.post("/api/v1/sessions", files=files))

        async def poller(first: int) -> list[Timed]:
            done = []
            for n in range(first, status_requests, pollers):
                kind = STATUS_KINDS[n % len(STATUS_KINDS)]
                done.append(await _timed(kind, lambda k=kind: http.get(paths[k])))
            return done

        started = time.perf_counter()

        async def uploads() -> tuple[list[Timed], float]:
            answered = await asyncio.gather(*(upload(i, z) for i, z in enumerate(zips)))
            return list(answered), time.perf_counter() - started

        (uploaded, upload_wall_s), *polled = await asyncio.gather(
            uploads(), *(poller(p) for p in range(pollers))
        )
        wall_s = time.perf_counter() - started
    return LoadResult(uploaded, [t for p in polled for t in p], upload_wall_s, wall_s)


def run_load(
    url: str,
    token: str,
    zips: Sequence[bytes],
    *,
    status_requests: int,
    job_id: int,
    pollers: int = 10,
) -> LoadResult:
    """All ``zips`` uploaded at once while ``pollers`` clients send ``status_requests`` status
    requests in all (GET /api/v1/jobs/{job_id}, /api/v1/sessions and /healthz in turn), each
    poller one request after the other; bounded by LOAD_DEADLINE_S."""

    async def bounded() -> LoadResult:
        return await asyncio.wait_for(
            _load(url, token, zips, status_requests, job_id, pollers), LOAD_DEADLINE_S
        )

    return asyncio.run(bounded())
