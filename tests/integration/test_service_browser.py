"""``calib serve`` in a real browser: a person logs in with a token, uploads the example session,
watches its job finish and reads its report; a wrong token, a read-only user and a zip without
session.yaml get what they should; the trends page shows the fitted parameter.

One server for the module (a subprocess on 127.0.0.1, tests/support/service.py), driven by
Playwright for Python on Debian's ``chromium`` (``.ci/run`` installs it; Playwright downloads
nothing: the browser is given by its path). Every page is checked for console errors, requests
that leave 127.0.0.1, and the security headers, and screenshot at 1280 and 400 px into
``SCREENSHOTS`` (or $SMACAL_SERVE_SHOTS) to be looked at. Without chromium the test fails and
says how to install it; SMACAL_NO_BROWSER=1 skips it instead, as in test_report_browser.py.
"""

from __future__ import annotations

import os
import re
import shutil
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from http import HTTPStatus
from pathlib import Path
from urllib.parse import urlparse

import pytest
from playwright import sync_api as playwright_api
from support.service import JOB_TIMEOUT_S, ServiceProcess, add_user, session_zip

from calib.service.app import SECURITY_HEADERS

#: The flags that work on the machines the tests run on (headless, no sandbox in containers, no
#: background traffic of the browser's own, which the request check would otherwise see).
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)

#: The viewport widths [CSS px] the pages are looked at: a laptop, and a phone held upright.
WIDTHS = (1280, 400)

#: Viewport height [CSS px]; the screenshots cover the whole page whatever it is.
HEIGHT = 900

#: Where the screenshots go, to be looked at after the run.
SCREENSHOTS = Path(os.environ.get("SMACAL_SERVE_SHOTS", "/tmp/serve-shots"))

#: Milliseconds a page may take to answer on a loaded machine (a page, not a fit).
PAGE_TIMEOUT_MS = 60_000

#: Milliseconds the job page may refresh itself until the fit ends: the support module's job
#: timeout (an example fit takes ~10 s alone; the machine is shared).
JOB_TIMEOUT_MS = int(JOB_TIMEOUT_S * 1000)

#: The hosts a page may load anything from: the server itself.
LOOPBACK = "127.0.0.1"

#: What every page must come with whatever app.py's list says: nothing loads from anywhere but
#: the page itself, no sniffing of types, no framing.
REQUIRED_HEADERS = {
    "content-security-policy": "default-src 'none';",
    "x-content-type-options": "nosniff",
    "x-frame-options": "DENY",
}

#: The states a job ends in.
FINAL = re.compile(r"^(done|failed|cancelled)$")


@pytest.fixture(scope="module")
def chromium() -> str:
    if os.environ.get("SMACAL_NO_BROWSER") == "1":
        pytest.skip("SMACAL_NO_BROWSER=1: the browser test is switched off")
    path = shutil.which("chromium")
    if path is None:
        pytest.fail(
            "Chromium not found on PATH: install Debian's package (apt-get install -y chromium; "
            ".ci/run does) or set SMACAL_NO_BROWSER=1 to skip the browser test"
        )
    return path


@dataclass
class Served:
    """The server and its users' tokens."""

    service: ServiceProcess
    uploader: str
    reader: str


@pytest.fixture(scope="module")
def served(chromium: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    """The server, started only when there is a browser to test it with."""
    root = tmp_path_factory.mktemp("serve") / "root"
    uploader, reader = add_user(root, "ada", "upload"), add_user(root, "rob", "read")
    service = ServiceProcess(root, workers=1).start()
    try:
        yield Served(service, uploader, reader)
    finally:
        service.stop()
        print(service.log()[-2000:])


@pytest.fixture(scope="module")
def browser(chromium: str) -> Iterator[object]:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    with playwright_api.sync_playwright() as driver:
        launched = driver.chromium.launch(executable_path=chromium, headless=True, args=FLAGS)
        try:
            yield launched
        finally:
            launched.close()


@dataclass
class Watched:
    """A browser page and what it did: console errors, requests away from the server, and the
    documents that came without a security header."""

    page: object
    refusals: dict[str, int] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)
    outside: list[str] = field(default_factory=list)
    unprotected: list[str] = field(default_factory=list)
    documents: list[str] = field(default_factory=list)

    def expect_refusal(self, path: str, status: int) -> None:
        """The page at ``path`` is to be answered ``status`` (a refused login or upload): the
        browser's own console line for a document with an error status is then expected."""
        self.refusals[path] = status

    def expected(self, text: str, url: str) -> bool:
        status = self.refusals.get(urlparse(url).path)
        return status is not None and text == (
            f"Failed to load resource: the server responded with a status of {status} "
            f"({HTTPStatus(status).phrase})"
        )

    def problems(self) -> list[str]:
        return (
            [f"console: {e}" for e in self.errors]
            + [f"request outside {LOOPBACK}: {u}" for u in self.outside]
            + self.unprotected
        )


def _missing_headers(headers: dict[str, str]) -> list[str]:
    """The security headers a response lacks or has other than app.py sets them (the names
    Playwright gives are lower case)."""
    wrong = [
        f"{name}: {headers.get(name.lower())!r} (expected {value!r})"
        for name, value in SECURITY_HEADERS.items()
        if headers.get(name.lower()) != value
    ]
    return wrong + [
        f"{name}: {headers.get(name)!r} (expected it to start {start!r})"
        for name, start in REQUIRED_HEADERS.items()
        if not headers.get(name, "").startswith(start)
    ]


@pytest.fixture
def watched(browser: object) -> Iterator[Watched]:
    """A fresh browser context (no cookie) and page, watched; its problems fail the test."""
    context = browser.new_context(viewport={"width": WIDTHS[0], "height": HEIGHT})
    context.set_default_timeout(PAGE_TIMEOUT_MS)
    page = context.new_page()
    seen = Watched(page)

    def console(message: object) -> None:
        where = message.location.get("url", "")
        if message.type in ("error", "assert") and not seen.expected(message.text, where):
            seen.errors.append(f"{message.text} ({where})")

    def request(req: object) -> None:
        url = urlparse(req.url)
        if url.scheme != "data" and url.hostname != LOOPBACK:
            seen.outside.append(req.url[:200])

    def response(res: object) -> None:
        if res.request.resource_type == "document":
            seen.documents.append(res.url)
            missing = _missing_headers(res.headers)
            if missing:
                seen.unprotected.append(f"{res.url} ({res.status}): " + "; ".join(missing))

    page.on("console", console)
    page.on("pageerror", lambda error: seen.errors.append(f"uncaught: {error}"))
    page.on("request", request)
    page.on("response", response)
    try:
        yield seen
    finally:
        context.close()
    assert seen.documents, "no page was loaded"
    assert not seen.problems(), seen.problems()


def shoot(page: object, name: str) -> list[str]:
    """Full-page screenshots at each width; what sticks out sideways at each (the page must not
    scroll sideways: tables and figures scroll in their own box)."""
    too_wide = []
    for width in WIDTHS:
        page.set_viewport_size({"width": width, "height": HEIGHT})
        page.screenshot(path=SCREENSHOTS / f"{name}-{width}.png", full_page=True)
        scroll, view = page.evaluate(
            "[document.documentElement.scrollWidth, document.documentElement.clientWidth]"
        )
        if scroll > view:
            too_wide.append(f"{name} at {width} px scrolls sideways: {scroll} > {view} px")
    page.set_viewport_size({"width": WIDTHS[0], "height": HEIGHT})
    return too_wide


def log_in(page: object, served: Served, token: str) -> None:
    page.goto(served.service.url + "/")
    assert urlparse(page.url).path == "/login"  # no cookie: the pages send one to the login
    page.fill("#token", token)
    page.click("button[type=submit]")


def stored(root: Path) -> tuple[set[str], set[str]]:
    """The blobs and the session folders below the server's root."""
    blobs = {p.name for p in (root / "blobs").rglob("*") if p.is_file()}
    return blobs, {p.name for p in (root / "sessions").iterdir()}


def test_a_wrong_token_is_refused_on_the_login_page(served: Served, watched: Watched) -> None:
    page = watched.page
    watched.expect_refusal("/login", 401)
    log_in(page, served, "not-a-token-" + "x" * 20)
    alert = page.locator("p.problem[role=alert]")
    assert alert.text_content() == "Unknown token."
    assert urlparse(page.url).path == "/login"
    too_wide = shoot(page, "login-refused")
    page.goto(served.service.url + "/")  # still logged out: sent back to the login
    assert urlparse(page.url).path == "/login"
    assert page.locator("nav").count() == 0
    assert page.context.cookies() == []
    assert not too_wide, too_wide


def test_a_read_only_user_sees_no_upload_form_and_logs_out(
    served: Served, watched: Watched
) -> None:
    page = watched.page
    log_in(page, served, served.reader)
    assert urlparse(page.url).path == "/"
    assert page.locator("nav #user").text_content() == "rob (read)"
    assert page.locator("form[action='/upload']").count() == 0
    assert page.locator("input[type=file]").count() == 0
    assert "role upload" in page.locator("#read-only").text_content()  # and is told why
    assert page.locator("h1").text_content() == "Sessions"
    too_wide = shoot(page, "home-read-only")
    page.click("nav button[type=submit]")  # log out: the cookie goes, the pages need a login
    assert urlparse(page.url).path == "/login"
    assert page.context.cookies() == []
    page.goto(served.service.url + "/fits")
    assert urlparse(page.url).path == "/login"
    assert not too_wide, too_wide


def test_a_zip_without_session_yaml_is_refused_on_the_page(
    served: Served, watched: Watched, tmp_path: Path
) -> None:
    page = watched.page
    upload = tmp_path / "no-manifest.zip"
    with zipfile.ZipFile(upload, "w") as archive:
        archive.writestr("wire/loadcell.tsv", "time_ms\tforce_n\n0\t2.0\n")
    watched.expect_refusal("/upload", 422)
    log_in(page, served, served.uploader)
    before = stored(served.service.root)
    page.set_input_files("input[name=archive]", str(upload))
    with page.expect_response(lambda r: urlparse(r.url).path == "/upload") as answer:
        page.click("form[action='/upload'] button[type=submit]")
    assert answer.value.status == 422
    alert = page.locator("p.problem[role=alert]")
    message = alert.text_content()
    assert "session.yaml" in message and "\n" not in message, message
    assert "no-manifest.zip" in message, message  # names the archive it refused
    assert stored(served.service.root) == before  # nothing kept
    assert page.locator("form[action='/upload']").count() == 1  # the form, to try again
    too_wide = shoot(page, "home-refused-upload")
    assert not too_wide, too_wide


def test_a_person_uploads_the_example_fits_it_and_reads_its_report(
    served: Served, watched: Watched, tmp_path: Path
) -> None:
    page = watched.page
    upload = tmp_path / "wire-blocked.zip"
    upload.write_bytes(session_zip("wire-blocked"))
    too_wide = []

    log_in(page, served, "  " + served.uploader + " ")  # pasted with blanks around it
    assert urlparse(page.url).path == "/"
    assert page.locator("nav #user").text_content() == "ada (upload)"
    too_wide += shoot(page, "home-upload")
    page.set_input_files("input[name=archive]", str(upload))
    page.fill("input[name=specimen]", "W-7")
    page.check("input[name=fit]")
    page.click("form[action='/upload'] button[type=submit]")
    assert re.fullmatch(r"/jobs/\d+", urlparse(page.url).path), page.url
    job_url = page.url
    state = page.locator("#state")
    assert state.text_content() in ("queued", "running", "done")
    if state.text_content() != "done":
        too_wide += shoot(page, "job-active")
        assert page.locator("meta[http-equiv=refresh]").count() == 1  # it refreshes itself

    # the job page refreshes itself every 2 s until the fit ends
    playwright_api.expect(state).to_have_text(FINAL, timeout=JOB_TIMEOUT_MS)
    assert state.text_content() == "done", page.locator("main").inner_text()
    assert page.locator("meta[http-equiv=refresh]").count() == 0  # and stops when it has
    assert page.locator("h2").first.text_content() == "Fit: converged"
    evaluations = re.fullmatch(r"done \((\d+) model evaluations\)", page.inner_text("#progress"))
    assert evaluations, page.inner_text("#progress")
    parameters = page.locator("main table").nth(1).locator("tbody tr")
    assert parameters.count() >= 1
    too_wide += shoot(page, "job-done")

    page.click("a#report")
    assert urlparse(page.url).path.startswith("/results/")
    verdict = page.locator("section#verdict")
    assert verdict.locator("h2").text_content() == "Verdict"
    assert verdict.locator("#fit-status").text_content().startswith("Fit converged")
    # the example is simulated within its noise: the verdict says the model reproduces it
    headline = verdict.locator(".banner.headline").text_content()
    assert headline.startswith("The model reproduces the measurements"), headline
    figures = page.locator("figure svg")
    assert figures.count() >= 1, "the report shows no figure"
    drawn = page.evaluate(
        "[...document.querySelectorAll('figure svg')].map(s => s.getBoundingClientRect().height)"
    )
    assert min(drawn) > 50, drawn  # drawn at a readable size, not collapsed
    rasters = page.evaluate(
        """Promise.all([...document.querySelectorAll('svg image')].map(i => {
             const img = new Image();
             img.src = i.getAttribute('href') || i.getAttribute('xlink:href');
             return img.decode().then(() => img.naturalWidth, () => 0); }))"""
    )
    assert rasters and min(rasters) > 0, rasters  # the measured points decode (data: PNGs)
    assert page.locator("table.parameters tbody tr").count() >= 1
    too_wide += shoot(page, "report")
    with page.expect_navigation():
        page.click("p.back a")  # the report's link to its batch index, a page of the job too
    assert urlparse(page.url).path.endswith("/index.html"), page.url
    assert page.locator("table.parameters").count() == 1

    # the session page, the fits list, and the trend of a fitted parameter with its figure
    page.goto(job_url)
    page.locator("main table").first.locator("a").first.click()
    assert urlparse(page.url).path.startswith("/sessions/")
    session_url = page.url
    assert page.locator("main form[action$='/fit']").count() == 1  # the uploader may refit
    assert page.locator("h1").text_content() == "Session wire-blocked"
    too_wide += shoot(page, "session")
    page.click("nav a[href='/fits']")
    cells = page.locator("tbody tr td")
    assert cells.nth(1).text_content() == "wire-blockedW-7"  # the session and its specimen
    assert cells.nth(3).text_content() == "converged"
    assert cells.nth(5).text_content() == evaluations[1]  # the fit's own
    assert cells.nth(7).locator("a").get_attribute("href").endswith("/report.html")
    too_wide += shoot(page, "fits")
    page.click("nav a[href='/trends']")
    assert page.locator("figure svg").count() == 1, "no trend figure after the fit"
    rows = page.locator("tbody tr")
    assert rows.count() == 1
    assert rows.first.locator("td").nth(2).text_content() == "W-7"
    parameter = page.locator("select[name=parameter] option[selected]").text_content()
    assert parameter in page.locator("figure figcaption").text_content()
    too_wide += shoot(page, "trends")
    page.click("nav a[href='/']")
    session_row = page.locator("main table").first.locator("tbody tr").first
    assert session_row.locator("a").text_content() == "wire-blocked"
    assert session_row.locator("td").nth(2).text_content() == "W-7"
    too_wide += shoot(page, "home-after-fit")

    # a reader sees the session and its job, without their buttons
    page.click("nav button[type=submit]")
    log_in(page, served, served.reader)
    page.goto(session_url)
    assert page.locator("h1").text_content() == "Session wire-blocked"
    assert page.locator("main form").count() == 0  # no "Fit this session"
    too_wide += shoot(page, "session-read-only")
    assert not too_wide, too_wide
