"""Real graspd servers for the tests: the release binary (``GRASPD_BIN``, else
``<repo>/target/release/graspd``) started once per session on a free loopback port per settings,
waited for on ``/healthz`` (bounded), and stopped with SIGTERM (then killed) at the end.

Settings go in as ``GRASPD_*`` environment variables (README, Settings). Every other ``GRASPD_*``
variable of the test process (``GRASPD_BIN`` itself included) is removed from the server's
environment: the server refuses to start on a ``GRASPD_*`` variable it does not know.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from support import KEY_A, KEY_B, Server, start_server

# The clients read these when no base_url or api_key is given; a user's shell must not change what
# the tests send (test_retries sets them itself where it tests the fallback).
for _name in ("GRASPD_URL", "GRASPD_API_KEY"):
    os.environ.pop(_name, None)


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
