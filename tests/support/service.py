"""A real ``calib serve`` on loopback for the tests: a subprocess on a free port, users made
with ``calib serve add-user``, the example sessions zipped as a rig would send them.

``ServiceProcess.start()`` waits until /healthz answers; ``kill()`` sends SIGKILL (the
restart test), ``stop()`` SIGTERM then SIGKILL. The server's stderr goes to ROOT/../serve.err
so a failing test can show it.
"""

from __future__ import annotations

import io
import os
import signal
import socket
import subprocess
import sys
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
START_TIMEOUT_S = (
    120.0  # the first start imports numpy, scipy, matplotlib, numba on a loaded machine
)
JOB_TIMEOUT_S = 300.0  # an example fit takes ~10 s alone; several share 2 cores in the tests


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def calib(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "calib", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        timeout=START_TIMEOUT_S,
    )


def add_user(root: Path, name: str, role: str) -> str:
    """A user's token, from ``calib serve add-user`` (its stdout is the token alone)."""
    done = calib("serve", "add-user", name, "--role", role, "--root", str(root))
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def session_zip(name: str = "wire-blocked", *, top_folder: bool = True) -> bytes:
    """An example session folder as a zip, the way a file manager zips a folder."""
    folder = EXAMPLES / name
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                inside = path.relative_to(folder).as_posix()
                archive.write(path, f"{name}/{inside}" if top_folder else inside)
    return buffer.getvalue()


@dataclass
class ServiceProcess:
    """One ``calib serve --root ROOT`` on 127.0.0.1."""

    root: Path
    workers: int = 1
    extra: tuple[str, ...] = ()  # more options of calib serve
    port: int = field(default_factory=free_port)
    process: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def stderr_path(self) -> Path:
        return self.root.parent / f"{self.root.name}-serve.err"

    def start(self) -> ServiceProcess:
        stderr = open(self.stderr_path, "ab")  # noqa: SIM115 (the server's, closed with it)
        self.process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "calib",
                "serve",
                "--root",
                str(self.root),
                "--port",
                str(self.port),
                "--workers",
                str(self.workers),
                *self.extra,
            ],
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            cwd=REPO,
            env=os.environ | {"PYTHONUNBUFFERED": "1"},
        )
        stderr.close()
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"calib serve exited: {self.log()}")
            try:
                if httpx.get(f"{self.url}/healthz", timeout=2).status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.2)
        raise RuntimeError(f"calib serve did not answer within {START_TIMEOUT_S} s: {self.log()}")

    def log(self) -> str:
        return (
            self.stderr_path.read_text(errors="replace")[-4000:]
            if self.stderr_path.exists()
            else ""
        )

    def kill(self) -> None:
        """SIGKILL: no clean-up at all, as a power cut or the OOM killer would do."""
        assert self.process is not None
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=30)

    def stop(self) -> None:
        if self.process is None or self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def client(service: ServiceProcess, token: str | None) -> httpx.Client:
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    return httpx.Client(base_url=service.url, headers=headers, timeout=60)


def wait_for_job(http: httpx.Client, job_id: int, timeout: float = JOB_TIMEOUT_S) -> dict:
    """Poll a job until it is done, failed or cancelled; its last state."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        job = http.get(f"/api/v1/jobs/{job_id}").json()
        if job["state"] in ("done", "failed", "cancelled"):
            return job
        time.sleep(0.3)
    raise AssertionError(f"job {job_id} still {job['state']} after {timeout} s")
