"""Retry and error paths of both clients through ``httpx.MockTransport`` (the real-server tests
cover the same paths where a real server can produce them): what is retried, how long each wait
is, what is not retried, which class each status becomes, and the client options (environment
fallbacks, ``http_client=``, ``transport=``). Every case runs with Client and AsyncClient."""

from __future__ import annotations

import asyncio
import inspect
import pickle
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import httpx
import pytest
from drive import KINDS, open_client

from graspd_client import (
    AsyncClient,
    Client,
    GraspdConnectionError,
    GraspdError,
    GraspdResponseError,
    GraspdStatusError,
    GraspdTimeoutError,
    GraspdTransportError,
    ServiceUnavailableError,
)
from graspd_client.errors import STATUS_ERRORS

URL = "http://graspd.test:8080"
HEALTH = {"status": "ok", "version": "9.9.9", "plans_running": 0, "plans_queued": 0, "plan_slots": 2}


def problem(status: int, code: str, headers: dict[str, str] | None = None) -> httpx.Response:
    body = {
        "type": f"https://graspd.dev/problems/{code}",
        "title": f"title of {code}",
        "status": status,
        "code": code,
        "detail": f"detail of {code}",
        "request_id": "req-1",
        "limit": 3,  # an extension member: kept in .problem
    }
    return httpx.Response(
        status, json=body, headers={"Content-Type": "application/problem+json", **(headers or {})}
    )


@dataclass
class Server:
    """A scripted server: answers (responses, or httpx exceptions to raise) in order, the last one
    repeated; every request seen, with the time it arrived."""

    script: list[httpx.Response | Exception]
    requests: list[httpx.Request] = field(default_factory=list)
    times: list[float] = field(default_factory=list)

    def __call__(self, request: httpx.Request) -> httpx.Response:
        self.requests.append(request)
        self.times.append(time.monotonic())
        answer = self.script[min(len(self.requests), len(self.script)) - 1]
        if isinstance(answer, Exception):
            raise answer
        return answer

    def gaps(self) -> list[float]:
        return [b - a for a, b in zip(self.times, self.times[1:], strict=False)]


@pytest.fixture(params=KINDS)
def kind(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def serve(kind: str) -> Iterator[Callable[..., Any]]:
    """``serve(script, **options)``: a client of ``kind`` whose transport is the scripted server
    (found afterwards as ``client.server``)."""
    opened: list[Any] = []

    def make(script: list[httpx.Response | Exception], **options: Any) -> Any:
        server = Server(script)
        manager = open_client(kind, URL, transport=httpx.MockTransport(server), **options)
        client = manager.__enter__()
        opened.append(manager)
        client.server = server
        return client

    yield make
    for manager in opened:
        manager.__exit__(None, None, None)


def test_a_503_with_retry_after_is_retried_after_that_long_then_succeeds(serve: Any) -> None:
    overloaded = problem(503, "overloaded", {"Retry-After": "0.15"})
    client = serve([overloaded, overloaded, httpx.Response(200, json=HEALTH)], retries=2)
    health = client.healthz(request_id="r-7")
    assert health.version == "9.9.9"
    assert len(client.server.requests) == 3
    assert all(0.15 <= gap < 1.0 for gap in client.server.gaps()), client.server.gaps()
    # Every attempt is the same request, the request id included.
    assert {r.headers["x-request-id"] for r in client.server.requests} == {"r-7"}


def test_a_503_with_retry_after_gives_up_after_retries_with_the_servers_problem(serve: Any) -> None:
    client = serve([problem(503, "overloaded", {"Retry-After": "30"})], retries=2, max_retry_wait=0.05)
    started = time.monotonic()
    with pytest.raises(ServiceUnavailableError) as info:
        client.healthz()
    assert time.monotonic() - started < 1.0, "max_retry_wait caps each wait"
    e = info.value
    assert (e.status, e.code, e.retry_after, e.request_id) == (503, "overloaded", 30.0, "req-1")
    assert e.problem["limit"] == 3
    assert len(client.server.requests) == 3


def test_a_503_without_retry_after_is_not_retried(serve: Any) -> None:
    client = serve([problem(503, "plan_timeout"), httpx.Response(200, json=HEALTH)], retries=3)
    with pytest.raises(ServiceUnavailableError) as info:
        client.healthz()
    assert (info.value.code, info.value.retry_after) == ("plan_timeout", None)
    assert len(client.server.requests) == 1


def test_connection_errors_are_retried_with_a_doubling_backoff_then_succeed(serve: Any) -> None:
    refused = httpx.ConnectError("connection refused")
    client = serve([refused, refused, httpx.Response(200, json=HEALTH)], retries=2, backoff=0.1)
    assert client.healthz().status == "ok"
    first, second = client.server.gaps()
    assert 0.1 <= first < 0.5 and 0.2 <= second < 0.7, (first, second)


def test_connection_errors_past_the_retries_are_a_connection_error_caused_by_httpxs(serve: Any) -> None:
    client = serve([httpx.RemoteProtocolError("closed without an answer")], retries=1, backoff=0.01)
    with pytest.raises(GraspdConnectionError) as info:
        client.plan(b"\x89PNG\r\n\x1a\n", request_id="c-1")
    e = info.value
    assert isinstance(e, GraspdTransportError) and isinstance(e, GraspdError)
    assert (e.status, e.code, e.request_id) == (None, "transport", "c-1")
    assert isinstance(e.__cause__, httpx.RemoteProtocolError)
    assert URL in e.detail and "/v1/plan" in e.detail
    assert len(client.server.requests) == 2


def test_a_read_timeout_is_not_retried_and_a_connect_timeout_is(serve: Any) -> None:
    client = serve([httpx.ReadTimeout("slow")], retries=3, backoff=0.01)
    with pytest.raises(GraspdTimeoutError) as info:
        client.healthz(timeout=1.5)
    assert (info.value.code, info.value.status) == ("timeout", None)
    assert "1.5 s" in info.value.detail
    assert len(client.server.requests) == 1

    client = serve([httpx.ConnectTimeout("slow"), httpx.Response(200, json=HEALTH)], retries=1, backoff=0.01)
    assert client.healthz().status == "ok"
    assert len(client.server.requests) == 2


@pytest.mark.parametrize("status", [*STATUS_ERRORS, 409, 429, 500])
def test_each_status_becomes_its_class_carries_the_problem_and_is_not_retried(
    serve: Any, status: int
) -> None:
    client = serve([problem(status, f"code_{status}")], retries=3)
    with pytest.raises(GraspdStatusError) as info:
        client.healthz()
    e = info.value
    assert type(e) is STATUS_ERRORS.get(status, GraspdStatusError)
    code = f"code_{status}"
    assert (e.status, e.code, e.title, e.detail) == (status, code, f"title of {code}", f"detail of {code}")
    assert e.request_id == "req-1" and e.problem["limit"] == 3 and e.retry_after is None
    assert len(client.server.requests) == 1
    # Pickles as itself (errors cross process pools).
    copy = pickle.loads(pickle.dumps(e))
    assert type(copy) is type(e) and (copy.status, copy.code, copy.problem) == (e.status, e.code, e.problem)


def test_an_error_status_without_a_problem_body_is_http_error_of_its_class(serve: Any) -> None:
    page = httpx.Response(404, text="<html>not here</html>", headers={"X-Request-Id": "proxy-9"})
    client = serve([page])
    with pytest.raises(STATUS_ERRORS[404]) as info:
        client.healthz()
    assert (info.value.code, info.value.request_id, info.value.problem) == ("http_error", "proxy-9", {})
    assert "not here" in info.value.detail


def test_a_success_that_breaks_the_contract_is_a_response_error(serve: Any) -> None:
    client = serve([httpx.Response(200, text="<html>hello</html>", headers={"Content-Type": "text/html"})])
    with pytest.raises(GraspdResponseError) as info:
        client.healthz()
    assert info.value.code == "invalid_response" and "text/html" in info.value.detail
    client = serve([httpx.Response(200, json={"status": "ok"})])
    with pytest.raises(GraspdResponseError, match="health.version"):
        client.healthz()


# --- options ---


def test_base_url_and_api_key_fall_back_to_the_environment(serve: Any, monkeypatch: Any) -> None:
    monkeypatch.setenv("GRASPD_URL", "http://from-env:9/")
    monkeypatch.setenv("GRASPD_API_KEY", "key-from-the-environment")
    for cls in (Client, AsyncClient):
        from_env = cls(transport=httpx.MockTransport(Server([])))  # type: ignore[arg-type]
        assert from_env.base_url == "http://from-env:9"
    client = serve([httpx.Response(200, json=HEALTH)])  # base_url given: URL, not the environment
    client.healthz()
    request = client.server.requests[0]
    assert str(request.url) == f"{URL}/healthz"
    assert request.headers["authorization"] == "Bearer key-from-the-environment"
    assert request.headers["user-agent"].startswith("graspd-client/")
    given = serve([httpx.Response(200, json=HEALTH)], api_key="explicit-key-0123456789")
    given.healthz()
    assert given.server.requests[0].headers["authorization"] == "Bearer explicit-key-0123456789"


def test_options_are_keyword_only_and_http_client_excludes_transport() -> None:
    with pytest.raises(TypeError):
        Client(URL, "a-key-given-positionally")  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="not both"):
        Client(URL, http_client=httpx.Client(), transport=httpx.MockTransport(Server([])))


def test_a_users_http_client_sends_with_its_own_headers_and_hooks_and_stays_open() -> None:
    server = Server([httpx.Response(200, json=HEALTH)])
    seen: list[str] = []
    own = httpx.Client(
        transport=httpx.MockTransport(server),
        headers={"X-Trace": "span-1"},
        event_hooks={"request": [lambda r: seen.append(str(r.url))]},
    )
    with Client(URL, http_client=own, api_key="k" * 16) as client:
        client.healthz()
    assert seen == [f"{URL}/healthz"]
    assert server.requests[0].headers["x-trace"] == "span-1"
    assert server.requests[0].headers["authorization"] == "Bearer " + "k" * 16
    assert not own.is_closed, "closing our client leaves the caller's open"
    own.close()


def test_a_users_async_http_client_is_used_and_stays_open() -> None:
    server = Server([httpx.Response(200, json=HEALTH)])

    async def main() -> httpx.AsyncClient:
        own = httpx.AsyncClient(transport=httpx.MockTransport(server), headers={"X-Trace": "span-2"})
        async with AsyncClient(URL, http_client=own) as client:
            assert (await client.healthz()).status == "ok"
        assert not own.is_closed
        await own.aclose()
        return own

    asyncio.run(main())
    assert server.requests[0].headers["x-trace"] == "span-2"


def test_a_cancelled_async_call_stops_waiting_for_its_retry_at_once() -> None:
    server = Server([problem(503, "overloaded", {"Retry-After": "5"})])

    async def main() -> None:
        async with AsyncClient(URL, transport=httpx.MockTransport(server), retries=3) as client:
            await asyncio.wait_for(client.healthz(), timeout=0.2)

    started = time.monotonic()
    with pytest.raises(TimeoutError):
        asyncio.run(main())
    assert time.monotonic() - started < 1.0
    assert len(server.requests) == 1


def test_both_clients_send_the_same_request_for_each_method() -> None:
    """One request builder: the sync and the async client put the same bytes on the wire (the
    multipart boundary aside)."""
    png = b"\x89PNG\r\n\x1a\n" + bytes(16)
    calls: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = [
        ("plan", (png,), {"best": 2, "friction": 0.4}),
        ("plan_overlay", (png, png), {"params": {"at": (3, 4)}}),
        ("plan_stereo", (png, png, {"fx": 1.0}), {"num_disparities": 64}),
        ("plan_rgbd_overlay", (png, png, {"fx": 1.0}), {"background": png}),
        ("disparity", (png, png), {"color": True}),
        ("analyze", ([((0, 1), (0, -1)), ((0, -1), (0, 1))], 0.5, (0, 0)), {"rho": 1.0}),
        ("metrics", (), {}),
    ]

    def wire(request: httpx.Request) -> tuple[str, str, dict[str, str], bytes]:
        body = request.read()
        headers = dict(request.headers)
        boundary = headers.get("content-type", "").partition("boundary=")[2]
        if boundary:
            body = body.replace(boundary.encode(), b"BOUNDARY")
            headers["content-type"] = headers["content-type"].replace(boundary, "BOUNDARY")
        return request.method, str(request.url), headers, body

    sync_server, async_server = Server([httpx.Response(500)]), Server([httpx.Response(500)])
    with Client(URL, transport=httpx.MockTransport(sync_server), retries=0) as client:
        for name, args, kwargs in calls:
            with pytest.raises(GraspdStatusError):
                getattr(client, name)(*args, **kwargs)

    async def main() -> None:
        async with AsyncClient(URL, transport=httpx.MockTransport(async_server), retries=0) as client:
            for name, args, kwargs in calls:
                with pytest.raises(GraspdStatusError):
                    await getattr(client, name)(*args, **kwargs)

    asyncio.run(main())
    assert len(sync_server.requests) == len(async_server.requests) == len(calls)
    for a, b in zip(sync_server.requests, async_server.requests, strict=True):
        assert wire(a) == wire(b)


def test_the_methods_introspect_as_methods_of_their_client() -> None:
    """help() and IDEs: each method's name, doc and signature, returning what it returns."""
    sync_plan, async_plan = Client(URL).plan_overlay, AsyncClient(URL).plan_overlay
    assert sync_plan.__qualname__ == "Client.plan_overlay" and "overlay" in (sync_plan.__doc__ or "")
    assert inspect.signature(sync_plan).return_annotation == "PngImage"
    assert inspect.signature(async_plan).return_annotation == "Coroutine[Any, Any, PngImage]"
    assert inspect.iscoroutinefunction(AsyncClient._run)
    assert list(inspect.signature(Client.plan).parameters)[:2] == ["image", "mask"]
    with Client(URL, transport=httpx.MockTransport(Server([httpx.Response(200, json=HEALTH)]))) as client:
        assert Client.healthz(client).status == "ok"  # called on the class, like a plain method
