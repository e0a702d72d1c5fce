"""``calib serve`` and ``calib serve add-user``: the command line of the service."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from calib.errors import CalibError

DEFAULT_ROOT = Path("smacal-service")
DEFAULT_JOB_TIMEOUT_S = 86_400.0  # a day: longer than any sampler run of the examples by far
LOCK_NAME = "serve.lock"  # held while a server runs on the folder: one server per folder


def add_parser(sub: argparse._SubParsersAction) -> None:
    serve = sub.add_parser(
        "serve", help="the calibration service: HTTP API and web pages for uploads, fits, reports"
    )
    serve.add_argument("--root", type=Path, default=DEFAULT_ROOT,
                       help=f"the service's folder: catalog, uploads, results (default {DEFAULT_ROOT})")  # fmt: skip
    serve.add_argument(
        "--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)"
    )
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                       help="jobs run at once, each in its own process (default: one per core)")  # fmt: skip
    serve.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="run the fits on this Dask cluster")  # fmt: skip
    serve.add_argument("--max-upload-mb", type=float, default=256.0,
                       help="largest upload, all files together [MB] (default 256)")  # fmt: skip
    serve.add_argument("--job-timeout", type=float, default=DEFAULT_JOB_TIMEOUT_S, metavar="S",
                       help="stop a job running longer than this and fail it [s] "
                       f"(default {DEFAULT_JOB_TIMEOUT_S:g}; 0: never)")  # fmt: skip
    serve.add_argument("--max-files", type=int, default=1000,
                       help="most files in one upload (default 1000)")  # fmt: skip
    tasks = serve.add_subparsers(dest="serve_command", metavar="add-user")
    add_user = tasks.add_parser("add-user", help="add a user and print its token (shown once)")
    add_user.add_argument("name", metavar="NAME")
    add_user.add_argument("--role", choices=["read", "upload"], default="read",
                          help="read: browse; upload: also upload and start jobs (default read)")  # fmt: skip
    add_user.add_argument("--root", type=Path, default=argparse.SUPPRESS,
                          help=f"the service's folder (default {DEFAULT_ROOT})")  # fmt: skip


def serve_command(args: argparse.Namespace, _command: str) -> bool:
    from calib.service.layout import ServiceLayout

    layout = ServiceLayout.create(args.root)
    if args.serve_command == "add-user":
        return _add_user(layout, args.name, args.role)
    if args.workers < 1:
        raise CalibError(f"--workers must be at least 1, found {args.workers}")
    if not args.max_upload_mb > 0 or args.max_files < 1:
        raise CalibError(
            f"--max-upload-mb {args.max_upload_mb} / --max-files {args.max_files}: expected a "
            "size above 0 and at least 1 file"
        )
    if not 0 < args.port < 65536:
        raise CalibError(f"--port {args.port}: expected 1-65535")
    return _serve(layout, args)


def _add_user(layout, name: str, role: str) -> bool:  # type: ignore[no-untyped-def]
    from calib.service.auth import new_user
    from calib.service.database import ServiceDB

    token = new_user(ServiceDB(layout.catalog), name, role)
    print(f"user {name} ({role}) added to {layout.catalog}; the token (shown only now):",
          file=sys.stderr)  # fmt: skip
    print(token)
    return True


def _configure_logging(layout) -> None:  # type: ignore[no-untyped-def]
    log = logging.getLogger("smacal.serve")
    log.setLevel(logging.INFO)
    formatter = logging.Formatter("%(asctime)s %(levelname)s %(message)s")
    for handler in (logging.StreamHandler(sys.stderr),
                    logging.FileHandler(layout.logs / "serve.log", encoding="utf-8")):  # fmt: skip
        handler.setFormatter(formatter)
        log.addHandler(handler)


def _serve(layout, args: argparse.Namespace) -> bool:  # type: ignore[no-untyped-def]
    import uvicorn

    from calib.service.app import create_app

    if args.scheduler:
        from calib.executors import connect_dask

        connect_dask(args.scheduler).close()  # an unreachable cluster is refused at start
    _configure_logging(layout)
    from calib.service.uploads import UploadLimits

    size = int(args.max_upload_mb * 1e6)
    limits = UploadLimits(max_files=args.max_files, max_file_bytes=size, max_total_bytes=size)
    if args.job_timeout < 0:
        raise CalibError(f"--job-timeout {args.job_timeout:g}: expected seconds >= 0 (0: never)")
    lock = _lock(layout)
    app = create_app(layout, slots=args.workers, scheduler=args.scheduler, limits=limits,
                     job_timeout_s=args.job_timeout or None)  # fmt: skip
    print(f"calib serve: http://{args.host}:{args.port}/ (root {layout.root}); Ctrl-C stops",
          file=sys.stderr)  # fmt: skip
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning", access_log=False,
                server_header=False)  # fmt: skip
    lock.close()
    return True


def _lock(layout):  # type: ignore[no-untyped-def]
    """DIR/serve.lock, locked for as long as this process lives (the kernel drops the lock of
    a killed process): a second server on the same folder would run its jobs twice."""
    import fcntl

    handle = open(layout.root / LOCK_NAME, "a+")  # noqa: SIM115 (held until the server ends)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise CalibError(
            f"--root {layout.root}: another calib serve runs on this folder (one server per folder)"
        ) from None
    return handle
