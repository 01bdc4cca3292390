"""Headless Chromium for the report: load a page and read it, print it to PDF.

Chromium is driven over its DevTools protocol on a pipe (``--remote-debugging-pipe``):
it reads JSON commands, each ended by a NUL byte, on its file descriptor 3 and
writes the answers and events the same way on 4. This needs the standard library
only, no port and no websocket; the browser is Debian's ``chromium`` package (or
any Chromium or Chrome), found on PATH or named by ``ROPEWAY_CHROMIUM``.

It runs with ``--no-sandbox``: CI and containers run as root, where Chromium
refuses its sandbox, and the pages loaded here are the project's own files.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import json
import os
import select
import shutil
import signal
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ropeway_spec.errors import OutputError, ScenarioError

#: Environment variable naming the browser executable (instead of a search of PATH).
CHROMIUM_ENV = "ROPEWAY_CHROMIUM"
#: Executable names searched on PATH, in this order.
NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")
#: Longest wait for the browser's start, one answer or a page's load, s (a report is 2-10 MB of inline PNGs).
TIMEOUT_S = 120.0
#: Wait for the browser to quit after Browser.close before it is killed, s.
QUIT_S = 10.0
#: A4 in inches, the protocol's paper unit (210 mm x 297 mm), used when a page sets no @page size.
A4_IN = (210.0 / 25.4, 297.0 / 25.4)
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--hide-scrollbars",
    "--disable-dev-shm-usage",
    "--disable-extensions",
    "--disable-background-networking",
    "--no-first-run",
    "--no-default-browser-check",
    "--remote-debugging-pipe",
)
#: Events that are errors on the page: console.error, uncaught exceptions, failed loads and other errors of the log.
CONSOLE_ERROR = "Runtime.consoleAPICalled"
EXCEPTION = "Runtime.exceptionThrown"
LOG_ENTRY = "Log.entryAdded"


def find_chromium() -> str | None:
    """The browser executable: ``$ROPEWAY_CHROMIUM`` if set (as given), else the first of NAMES on PATH."""
    named = os.environ.get(CHROMIUM_ENV)
    if named:
        return named
    return next((path for name in NAMES if (path := shutil.which(name))), None)


def require_chromium(what: str = "--pdf") -> str:
    """The browser executable, or a one-line ScenarioError (exit 2) saying how to get one."""
    path = find_chromium()
    if path is None:
        raise ScenarioError(
            f"{what}: no Chromium found (looked for {', '.join(NAMES)} on PATH); "
            f"install Debian's chromium package or set {CHROMIUM_ENV} to a Chromium or Chrome executable"
        )
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise ScenarioError(f"{what}: {CHROMIUM_ENV}={path} is not an executable file")
    return path


@dataclass
class Browser:
    """A running headless Chromium and its pipes; use through ``launch``."""

    pid: int
    commands: int
    """Our end of the browser's fd 3 (we write)."""
    answers: int
    """Our end of the browser's fd 4 (we read)."""
    timeout_s: float = TIMEOUT_S
    events: list[dict[str, Any]] = field(default_factory=list)
    _buffer: bytes = b""
    _next_id: int = 0

    def call(self, method: str, params: dict[str, Any] | None = None, session: str | None = None) -> dict[str, Any]:
        """Send one command and return its result (events that arrive meanwhile are kept in ``events``)."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        try:
            _write_all(self.commands, json.dumps(message).encode() + b"\0")
        except BrokenPipeError:
            raise OutputError(f"Chromium ended unexpectedly (exit status {self.exit_status(QUIT_S)})") from None
        while True:
            reply = self._receive()
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise OutputError(f"Chromium: {method}: {reply['error'].get('message', reply['error'])}")
                result: dict[str, Any] = reply.get("result", {})
                return result
            self.events.append(reply)

    def wait_for(self, method: str, session: str) -> None:
        """Read events until ``method`` has arrived for ``session``."""
        seen = lambda: any(e.get("method") == method and e.get("sessionId") == session for e in self.events)  # noqa: E731
        while not seen():
            self.events.append(self._receive())

    def _receive(self) -> dict[str, Any]:
        deadline = time.monotonic() + self.timeout_s
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.answers], [], [], left)[0]:
                raise OutputError(f"Chromium did not answer within {self.timeout_s:.0f} s")
            chunk = os.read(self.answers, 1 << 20)
            if not chunk:
                raise OutputError(f"Chromium ended unexpectedly (exit status {self.exit_status(QUIT_S)})")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        reply: dict[str, Any] = json.loads(message)
        return reply

    def exit_status(self, timeout_s: float | None) -> int | None:
        """Wait up to ``timeout_s`` (None: for ever) for the browser to end; its exit status, None if still running."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            try:
                pid, status = os.waitpid(self.pid, 0 if deadline is None else os.WNOHANG)
            except ChildProcessError:  # already reaped
                return -1
            if pid:
                return os.waitstatus_to_exitcode(status)
            if deadline is not None and time.monotonic() > deadline:
                return None
            time.sleep(0.05)

    def open(self, page: Path) -> str:
        """Load a local file in a new tab; returns the tab's session id once the page's load event has fired."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session: str = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=session)
        navigated = self.call("Page.navigate", {"url": Path(page).resolve().as_uri()}, session)
        if navigated.get("errorText"):
            raise OutputError(f"Chromium could not open {page}: {navigated['errorText']}")
        self.wait_for("Page.loadEventFired", session)
        return session

    def evaluate(self, session: str, expression: str) -> Any:
        """The JSON value of a JavaScript expression on the page (a thrown error is an OutputError)."""
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session)
        if "exceptionDetails" in result:
            raise OutputError(f"Chromium: script failed: {result['exceptionDetails'].get('text', '')}")
        return result["result"].get("value")

    def errors(self, session: str) -> list[str]:
        """The page's console errors, uncaught exceptions and failed loads so far, one sentence each."""
        return [text for e in self.events if e.get("sessionId") == session and (text := _error_text(e))]

    def pdf(self, session: str) -> bytes:
        """The page printed as the print dialogue would (print CSS, @page size; A4 where it sets none)."""
        width, height = A4_IN
        params = {"preferCSSPageSize": True, "printBackground": True, "paperWidth": width, "paperHeight": height}
        return base64.b64decode(self.call("Page.printToPDF", params, session)["data"])


def _error_text(event: dict[str, Any]) -> str | None:
    params = event.get("params", {})
    method = event.get("method")
    if method == CONSOLE_ERROR and params.get("type") in ("error", "assert"):
        return "console: " + " ".join(str(a.get("value", a.get("description", ""))) for a in params.get("args", []))
    if method == EXCEPTION:
        details = params.get("exceptionDetails", {})
        return "exception: " + str(details.get("exception", {}).get("description", details.get("text", "")))
    if method == LOG_ENTRY and params.get("entry", {}).get("level") == "error":
        entry = params["entry"]
        return f"{entry.get('source', 'log')}: {entry.get('text', '')} {entry.get('url', '')}".strip()
    return None


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _high_fd(fd: int) -> int:
    """A close-on-exec copy of ``fd`` numbered 10 or more (so that moving it to 3 or 4 cannot clash), and close ``fd``."""
    high = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10)
    os.close(fd)
    return high


@contextlib.contextmanager
def launch(executable: str | None = None, timeout_s: float = TIMEOUT_S) -> Iterator[Browser]:
    """Start headless Chromium (``require_chromium`` when no executable is given); closed and removed on exit."""
    executable = shutil.which(executable or require_chromium()) or str(executable)
    to_browser_r, to_browser_w = (_high_fd(fd) for fd in os.pipe())
    from_browser_r, from_browser_w = (_high_fd(fd) for fd in os.pipe())
    profile = tempfile.mkdtemp(prefix="ropeway-chromium-")
    argv = [executable, *FLAGS, f"--user-data-dir={profile}", "about:blank"]
    actions = [  # the child's fd 3 and 4 are the pipe ends (dup2 clears close-on-exec); no console output
        (os.POSIX_SPAWN_DUP2, to_browser_r, 3),
        (os.POSIX_SPAWN_DUP2, from_browser_w, 4),
        *((os.POSIX_SPAWN_OPEN, fd, os.devnull, os.O_RDWR, 0) for fd in (0, 1, 2)),
    ]
    try:
        pid = os.posix_spawn(executable, argv, os.environ, file_actions=actions)
    except OSError as exc:
        for fd in (to_browser_w, from_browser_r):
            os.close(fd)
        shutil.rmtree(profile, ignore_errors=True)
        raise OutputError(f"Chromium {executable} could not be started: {exc}") from exc
    finally:  # the child's ends: the child holds them now
        os.close(to_browser_r)
        os.close(from_browser_w)
    browser = Browser(pid, to_browser_w, from_browser_r, timeout_s)
    try:
        yield browser
    finally:
        _close(browser)
        shutil.rmtree(profile, ignore_errors=True)


def _close(browser: Browser) -> None:
    """Ask the browser to quit, wait a little, then kill it; close our pipe ends."""
    with contextlib.suppress(OSError):
        _write_all(browser.commands, json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
    for fd in (browser.commands, browser.answers):
        with contextlib.suppress(OSError):
            os.close(fd)
    if browser.exit_status(QUIT_S) is None:
        with contextlib.suppress(ProcessLookupError):
            os.kill(browser.pid, signal.SIGKILL)
        browser.exit_status(None)


#: Opens every folded <details> (the PDF carries every table; the print CSS does the same for a browser's print).
OPEN_DETAILS = "document.querySelectorAll('details').forEach(d => { d.open = true; }); true"


def write_pdf(html_file: Path, pdf_file: Path, executable: str | None = None) -> None:
    """Print ``html_file`` to ``pdf_file`` (A4 from the page's @page rule) with headless Chromium.

    A page with console errors, a browser that fails, or output that is no PDF
    raises OutputError naming the cause; ``pdf_file`` is then not written.
    """
    with launch(executable) as browser:
        session = browser.open(html_file)
        browser.evaluate(session, OPEN_DETAILS)
        data = browser.pdf(session)
        errors = browser.errors(session)
    if errors:
        raise OutputError(f"{html_file.name}: the page has errors in Chromium: {'; '.join(errors)}")
    if not data.startswith(b"%PDF-"):
        raise OutputError(f"{pdf_file.name}: Chromium returned no PDF")
    pdf_file.write_bytes(data)
