"""Real graspd servers for the tests: the release binary (``GRASPD_BIN``, else
``<repo>/target/release/graspd``) started once per session on a free loopback port per settings,
waited for on ``/healthz`` (bounded), and stopped with SIGTERM (then killed) at the end.

Settings go in as ``GRASPD_*`` environment variables (README, Settings). Every other ``GRASPD_*``
variable of the test process (``GRASPD_BIN`` itself included) is removed from the server's
environment: the server refuses to start on a ``GRASPD_*`` variable it does not know.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from support import KEY_A, KEY_B, REPO, Server, free_port

STARTUP_TIMEOUT_S = 15.0

# The clients read these when no base_url or api_key is given; a user's shell must not change what
# the tests send (test_retries sets them itself where it tests the fallback).
for _name in ("GRASPD_URL", "GRASPD_API_KEY"):
    os.environ.pop(_name, None)


def graspd_binary() -> Path:
    given = os.environ.get("GRASPD_BIN")
    path = Path(given) if given else REPO / "target" / "release" / "graspd"
    if not path.is_file():
        pytest.fail(
            f"no graspd binary at {path}: run `cargo build --release` at the repository root "
            "or set GRASPD_BIN",
            pytrace=False,
        )
    return path


def start_server(settings: dict[str, str], log_dir: Path, name: str) -> Server:
    """Start the binary with ``settings`` (keys without the GRASPD_ prefix) and wait until
    ``/healthz`` answers. A port taken between choosing and binding it is retried (3 times)."""
    binary = graspd_binary()
    env = {k: v for k, v in os.environ.items() if not k.startswith("GRASPD_")}
    env.update({f"GRASPD_{k.upper()}": v for k, v in settings.items()})
    env.setdefault("GRASPD_LOG_FILTER", "warn")
    last_error = ""
    for attempt in range(3):
        port = free_port()
        log_path = log_dir / f"{name}-{attempt}.log"
        log = log_path.open("wb")
        process = subprocess.Popen(
            [str(binary), "serve", "--bind", f"127.0.0.1:{port}"],
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
        )
        log.close()
        server = Server(url=f"http://127.0.0.1:{port}", process=process, log_path=log_path)
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while time.monotonic() < deadline and process.poll() is None:
            try:
                if httpx.get(f"{server.url}/healthz", timeout=1.0).status_code == 200:
                    return server
            except httpx.HTTPError:
                pass
            time.sleep(0.05)
        server.stop()
        last_error = server.log_tail()
    raise RuntimeError(f"graspd ({name}) did not start; its log ends with:\n{last_error}")


@pytest.fixture(scope="session")
def log_dir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="graspd-client-tests-") as d:
        yield Path(d)


def _serve(settings: dict[str, str], log_dir: Path, name: str) -> Iterator[Server]:
    server = start_server(settings, log_dir, name)
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="session")
def server(log_dir: Path) -> Iterator[Server]:
    """Default settings."""
    yield from _serve({}, log_dir, "default")


@pytest.fixture(scope="session")
def url(server: Server) -> str:
    return server.url


@pytest.fixture(scope="session")
def keyed_server(log_dir: Path) -> Iterator[Server]:
    """API keys for two cells (README: GRASPD_API_KEYS="cell-a:KEY,cell-b:KEY")."""
    yield from _serve({"api_keys": f"cell-a:{KEY_A},cell-b:{KEY_B}"}, log_dir, "keyed")


@pytest.fixture(scope="session")
def shedding_server(log_dir: Path) -> Iterator[Server]:
    """One plan at a time and no queue: a second concurrent plan is shed at once with 503
    ``overloaded`` and ``Retry-After: 1``."""
    settings = {"max_concurrent_plans": "1", "max_queued_plans": "0", "retry_after_s": "1"}
    yield from _serve(settings, log_dir, "shedding")


@pytest.fixture(scope="session")
def limited_server(log_dir: Path) -> Iterator[Server]:
    """Small limits: 1 MiB bodies and 300 ms per plan (then 503 ``plan_timeout``, no Retry-After)."""
    settings = {"max_body_bytes": "1048576", "request_timeout_ms": "300"}
    yield from _serve(settings, log_dir, "limited")
