"""Open a page in headless Chromium and inspect it through the DevTools protocol (CDP).

The browser is driven over ``--remote-debugging-pipe`` (NUL-separated JSON on file descriptors
3 and 4, as Playwright and Puppeteer do): no port is opened and nothing beyond the standard
library is needed. One ``Chromium`` runs with a fresh ``--user-data-dir`` and no background
networking; ``inspect`` loads a page at a given viewport width, records console errors, uncaught
exceptions and every network request, runs ``PAGE_CHECK`` in the page, and takes a full-page
screenshot. Used by tests/integration/test_report_browser.py.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: The flags every run uses (the issue's list), plus the pipe that carries the protocol.
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--remote-debugging-pipe",
    "--hide-scrollbars",
    "--mute-audio",
)

#: Where Debian's package puts the browser (`apt-get install chromium`).
CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome")

#: Seconds a page may take to load, and a protocol reply to come back.
LOAD_TIMEOUT_S, REPLY_TIMEOUT_S = 60.0, 60.0

#: Seconds to wait after the load event for late console messages or requests.
SETTLE_S = 0.3

#: JavaScript run in the page: the images and inline SVGs and whether they decoded, the
#: elements that stick out of the viewport outside a scrolling container, the page's scroll
#: width, and the ids of the landmark elements present.
PAGE_CHECK = r"""
(async () => {
  const vw = document.documentElement.clientWidth;
  const scrolls = (el) => {
    for (let a = el.parentElement; a; a = a.parentElement) {
      const o = getComputedStyle(a).overflowX;
      if (o === "auto" || o === "scroll" || o === "hidden") return true;
    }
    return false;
  };
  const wide = [];
  for (const el of document.body.querySelectorAll("*")) {
    const r = el.getBoundingClientRect();
    if (r.width === 0 && r.height === 0) continue;
    if ((r.right > vw + 1 || r.left < -1) && !scrolls(el)) {
      wide.push(el.tagName.toLowerCase() + (el.id ? "#" + el.id : "") +
                (el.className && typeof el.className === "string" ? "." + el.className : "") +
                " " + Math.round(r.width) + " px");
    }
  }
  // every raster image, in <img> or inside an inline SVG, decoded again from its source
  const sources = [...[...document.images].map((i) => i.currentSrc || i.src),
                   ...[...document.querySelectorAll("svg image")].map(
                     (i) => i.getAttribute("href") || i.getAttribute("xlink:href") || "")];
  const decoded = await Promise.all(sources.map((src) => {
    const img = new Image(); img.src = src;
    return img.decode().then(() => img.naturalWidth, () => 0);
  }));
  return {
    viewport: vw,
    scrollWidth: document.documentElement.scrollWidth,
    wide: wide.slice(0, 20),
    images: sources.length,
    undecoded: sources.filter((src, k) => !(decoded[k] > 0)).map((src) => src.slice(0, 40)),
    svgs: document.querySelectorAll("svg").length,
    ids: [...document.querySelectorAll("[id]")].map((e) => e.id),
    classes: [...document.querySelectorAll("table")].map((t) => t.className),
    title: document.title,
    h1: (document.querySelector("h1") || {}).textContent || "",
  };
})()
"""


def find_chromium() -> str | None:
    """The path of a Chromium on PATH, or None."""
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class PageReport:
    """What one page load showed: console errors, requests, the page check, the screenshot."""

    url: str
    width: int
    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)
    check: dict[str, Any] = field(default_factory=dict)
    screenshot: Path | None = None


def _onto_3_and_4(read_end: int, write_end: int):
    """A preexec_fn that puts the two pipe ends on fds 3 and 4 of the child, whatever their
    numbers (moved above 9 first, so neither overwrites the other)."""

    def move() -> None:
        high_read = fcntl.fcntl(read_end, fcntl.F_DUPFD, 10)
        high_write = fcntl.fcntl(write_end, fcntl.F_DUPFD, 10)
        os.dup2(high_read, 3)
        os.dup2(high_write, 4)

    return move


class ProtocolError(RuntimeError):
    """The browser answered a command with an error, or not at all."""


class Chromium:
    """A headless Chromium driven over the DevTools pipe; use as a context manager."""

    def __init__(self, executable: str) -> None:
        self.executable = executable
        self._profile = tempfile.TemporaryDirectory(prefix="smacal-chromium-")
        self._next_id = 0
        self._buffer = b""
        self.events: list[dict[str, Any]] = []

    def __enter__(self) -> Chromium:
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # the browser reads commands on fd 3 and writes replies on fd 4
        self.process = subprocess.Popen(
            [self.executable, *FLAGS, f"--user-data-dir={self._profile.name}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            # 3 and 4 are kept open (close_fds runs after preexec_fn), and filled there
            pass_fds=(3, 4, to_browser_r, from_browser_w),
            preexec_fn=_onto_3_and_4(to_browser_r, from_browser_w),
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self.send("Browser.close")
        except (ProtocolError, OSError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)
        self._profile.cleanup()

    def _read_message(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            if time.monotonic() > deadline:
                raise ProtocolError("no reply from Chromium in time")
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise ProtocolError("Chromium closed the DevTools pipe")
            self._buffer += chunk
        message, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(message)

    def send(self, method: str, session: str | None = None, **params: Any) -> dict[str, Any]:
        """Send one command and return its result; events that arrive meanwhile are kept."""
        self._next_id += 1
        command: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if session:
            command["sessionId"] = session
        os.write(self._to_browser, json.dumps(command).encode() + b"\0")
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        while True:
            message = self._read_message(deadline)
            if message.get("id") == self._next_id:
                if "error" in message:
                    raise ProtocolError(f"{method}: {message['error']}")
                return message.get("result", {})
            self.events.append(message)

    def wait_for(self, method: str, deadline: float) -> None:
        """Read events until ``method`` arrives (it is kept in ``events`` too)."""
        if any(e.get("method") == method for e in self.events):
            return
        while True:
            message = self._read_message(deadline)
            self.events.append(message)
            if message.get("method") == method:
                return

    def inspect(self, url: str, *, width: int, height: int, screenshot: Path) -> PageReport:
        """Load ``url`` in a new tab of ``width`` x ``height`` CSS px and report on it."""
        report = PageReport(url=url, width=width)
        target = self.send("Target.createTarget", url="about:blank")["targetId"]
        session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.send(f"{domain}.enable", session)
        self.send(
            "Emulation.setDeviceMetricsOverride",
            session,
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=width < 600,
        )
        self.events.clear()
        self.send("Page.navigate", session, url=url)
        self.wait_for("Page.loadEventFired", time.monotonic() + LOAD_TIMEOUT_S)
        time.sleep(SETTLE_S)
        report.check = self.send(
            "Runtime.evaluate",
            session,
            expression=PAGE_CHECK,
            returnByValue=True,
            awaitPromise=True,
        )["result"]["value"]
        metrics = self.send("Page.getLayoutMetrics", session)["cssContentSize"]
        shot = self.send(
            "Page.captureScreenshot",
            session,
            format="png",
            captureBeyondViewport=True,
            clip={"x": 0, "y": 0, "width": width, "height": metrics["height"], "scale": 1},
        )
        screenshot.write_bytes(base64.b64decode(shot["data"]))
        report.screenshot = screenshot
        for event in self.events:
            if event.get("sessionId") != session:
                continue
            method, params = event.get("method"), event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                report.errors.append(
                    "console: " + " ".join(str(a.get("value", a)) for a in params["args"])
                )
            elif method == "Runtime.exceptionThrown":
                report.errors.append("exception: " + params["exceptionDetails"].get("text", ""))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                report.errors.append("log: " + params["entry"].get("text", ""))
            elif method == "Network.requestWillBeSent":
                request = params["request"]["url"]
                if not request.startswith("data:") and request != url:  # inline, or the page
                    report.requests.append(request[:200])
        self.send("Target.closeTarget", targetId=target)
        return report
