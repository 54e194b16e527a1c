"""Both clients from the same test code: ``open_client("sync", url, ...)`` is a :class:`Client`,
``open_client("async", url, ...)`` an :class:`AsyncClient` whose coroutines are run to their end,
one call at a time, on one event loop kept for the client's life (an httpx.AsyncClient's
connections belong to the loop that opened them). Nothing of the client is replaced: the real
AsyncClient sends the real requests."""

from __future__ import annotations

import asyncio
from collections.abc import Coroutine, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

import pytest

from graspd_client import AsyncClient, Client

KINDS = ("sync", "async")
T = TypeVar("T")


class AsyncDriven:
    """An AsyncClient called like a Client: each method call awaits the coroutine it returns."""

    def __init__(self, client: AsyncClient, runner: asyncio.Runner) -> None:
        self.client = client
        self._runner = runner

    def run(self, coroutine: Coroutine[Any, Any, T]) -> T:
        """Run any coroutine on this client's loop (e.g. several calls gathered)."""
        return self._runner.run(coroutine)

    def __getattr__(self, name: str) -> Any:
        attribute = getattr(self.client, name)
        if not callable(attribute):
            return attribute

        def call(*args: Any, **kwargs: Any) -> Any:
            result = attribute(*args, **kwargs)
            assert asyncio.iscoroutine(result), f"AsyncClient.{name} must return a coroutine"
            return self._runner.run(result)

        return call


@contextmanager
def open_client(kind: str, url: str, **options: Any) -> Iterator[Any]:
    """A client of ``kind`` ("sync" or "async") with ``options``, closed at the end."""
    if kind == "sync":
        with Client(url, **options) as client:
            yield client
        return
    assert kind == "async", kind
    with asyncio.Runner() as runner:
        client = AsyncClient(url, **options)
        try:
            yield AsyncDriven(client, runner)
        finally:
            runner.run(client.aclose())


def client_fixture(scope: str = "module", **options: Any) -> Any:
    """A module's ``client`` fixture, parametrised over both kinds (``client = client_fixture(...)``)."""

    @pytest.fixture(scope=scope, params=KINDS, name="client")  # type: ignore[call-overload]
    def client(request: pytest.FixtureRequest, url: str) -> Iterator[Any]:
        with open_client(request.param, url, **options) as client:
            yield client

    return client
