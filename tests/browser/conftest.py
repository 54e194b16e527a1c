"""Real graspd servers and a real headless Chromium for the console's tests.

The servers are the release binary (``GRASPD_BIN``, else ``<repo>/target/release/graspd``) on a free
loopback port, one without keys and one with keys, started by the Python client tests' own
``support.start_server``.
The browser is the system's Chromium (``CHROMIUM``, default /usr/bin/chromium) driven by Playwright,
never a browser Playwright downloads, with a fresh profile and no background networking. Every page
routes every request through a guard: a request to anything but 127.0.0.1 is recorded and aborted,
and the test fails if one was seen.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import BrowserContext, Page, Route, sync_playwright

REPO = Path(__file__).resolve().parents[2]
# The Python client's test support: the server handle and the starter.
sys.path.insert(0, str(REPO / "clients" / "python" / "tests"))
from support import Server, start_server  # noqa: E402
KEY = "key-of-the-console-cell-0123"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="session")
def log_dir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="graspd-console-tests-") as d:
        yield Path(d)


@pytest.fixture(scope="session")
def server(log_dir: Path) -> Iterator[Server]:
    s = start_server({}, log_dir, "default")
    yield s
    s.stop()


@pytest.fixture(scope="session")
def keyed_server(log_dir: Path) -> Iterator[Server]:
    s = start_server({"api_keys": f"console-cell:{KEY}"}, log_dir, "keyed")
    yield s
    s.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[BrowserContext]:
    executable = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    if not Path(executable).is_file():
        pytest.fail(f"no Chromium at {executable} (apt-get install chromium)", pytrace=False)
    with tempfile.TemporaryDirectory(prefix="graspd-console-chromium-") as profile:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                profile,
                executable_path=executable,
                headless=True,
                args=CHROMIUM_FLAGS,
                viewport={"width": 1500, "height": 1000},
                accept_downloads=True,
            )
            yield context
            context.close()


@pytest.fixture
def page(browser: BrowserContext) -> Iterator[Page]:
    """A fresh page whose requests may go to 127.0.0.1 only; JavaScript errors fail the test too."""
    off_origin: list[str] = []
    errors: list[str] = []

    def guard(route: Route) -> None:
        if urlsplit(route.request.url).hostname == "127.0.0.1":
            route.continue_()
        else:
            off_origin.append(route.request.url)
            route.abort()

    page = browser.new_page()
    page.route("**/*", guard)
    page.on("pageerror", lambda e: errors.append(str(e)))
    # Chromium logs every 4xx answer as a console error: the key prompt's 401 and a refused
    # parameter's 422 are answers the page handles; any other (a missing file's 404) is not.
    expected = ("status of 401", "status of 422")
    page.on(
        "console",
        lambda m: m.type == "error" and not any(e in m.text for e in expected) and errors.append(m.text),
    )
    yield page
    page.close()
    assert off_origin == [], f"requests left loopback: {off_origin}"
    assert errors == [], f"errors in the page: {errors}"
