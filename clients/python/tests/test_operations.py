"""Operating against real servers: probes, metrics and the OpenAPI document; API keys; retries on a
server that sheds load (and none on 4xx or on 503 without Retry-After); timeouts and refused
connections as transport errors. Every wait is bounded in count and time."""

from __future__ import annotations

import asyncio
import json
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest
from drive import KINDS, AsyncDriven, open_client
from imaging import SLOW_PLAN_PARAMS, slow_png
from support import KEY_A, KEY_B, REPO, SPOON_PNG, Server, free_port, metric_value

from graspd_client import (
    AsyncClient,
    Client,
    GraspdConnectionError,
    GraspdError,
    GraspdTimeoutError,
    GraspdTransportError,
    Health,
    ServiceUnavailableError,
    UnauthorizedError,
)

SLOW = slow_png()


@pytest.fixture(params=KINDS)
def kind(request: pytest.FixtureRequest) -> str:
    """The client the test runs with: Client or AsyncClient."""
    return str(request.param)


def test_health_and_readiness_are_typed(url: str, kind: str) -> None:
    with open_client(kind, url) as client:
        health = client.healthz()
        ready = client.readyz(request_id="probe-1")
    assert isinstance(health, Health) and health.status == "ok"
    assert ready.status == "ready" and ready.request_id == "probe-1"
    assert health.plan_slots >= 1 and health.plans_running >= 0 and health.plans_queued >= 0
    assert health.version


def test_metrics_count_the_plans_this_client_made(url: str, kind: str) -> None:
    with open_client(kind, url) as client:
        before = metric_value(client.metrics(), "graspd_http_requests_total", route="/v1/plan", status="200")
        for _ in range(2):
            client.plan(SPOON_PNG, best=1)
        text = client.metrics()
    after = metric_value(text, "graspd_http_requests_total", route="/v1/plan", status="200")
    assert after - before == 2
    assert "graspd_plan_stage_duration_seconds" in text


def test_the_served_openapi_document_is_the_committed_contract(url: str, kind: str) -> None:
    with open_client(kind, url) as client:
        served = client.openapi()
    committed = json.loads((REPO / "openapi" / "openapi.json").read_text())
    assert served["openapi"].startswith("3.1")
    assert served["paths"].keys() == committed["paths"].keys()
    assert served["components"]["schemas"].keys() == committed["components"]["schemas"].keys()


def test_the_context_manager_closes_its_http_client(url: str, kind: str) -> None:
    with open_client(kind, url) as client:
        client.healthz()
    assert (client.client if isinstance(client, AsyncDriven) else client)._http.is_closed


# --- API keys ---


def test_without_a_key_a_keyed_server_answers_401_and_the_probes_stay_open(
    keyed_server: Server, kind: str
) -> None:
    with open_client(kind, keyed_server.url) as client:
        with pytest.raises(GraspdError) as info:
            client.plan(SPOON_PNG)
        assert (info.value.status, info.value.code) == (401, "unauthorized")
        assert isinstance(info.value, UnauthorizedError)
        with pytest.raises(GraspdError) as info:
            client.analyze([((-1, 0), (1, 0)), ((1, 0), (-1, 0)), ((0, 1), (0, -1))], mu=0.5, com=(0, 0))
        assert info.value.code == "unauthorized"
        assert client.healthz().status == "ok"
        assert "graspd_http_requests_total" in client.metrics()


def test_a_wrong_key_is_401_and_the_401_is_not_retried(keyed_server: Server, kind: str) -> None:
    with open_client(kind, keyed_server.url, api_key="key-of-cell-a-0123456788", retries=5) as client:
        before = metric_value(client.metrics(), "graspd_http_requests_total", status="401")
        with pytest.raises(GraspdError) as info:
            client.plan(SPOON_PNG)
        after = metric_value(client.metrics(), "graspd_http_requests_total", status="401")
    assert info.value.code == "unauthorized"
    assert after - before == 1


def test_each_cells_key_plans_and_its_cell_is_in_the_metrics(keyed_server: Server, kind: str) -> None:
    for cell, key in (("cell-a", KEY_A), ("cell-b", KEY_B)):
        with open_client(kind, keyed_server.url, api_key=key) as client:
            db = client.plan(SPOON_PNG, best=1)
            assert db.counts.valid > 0
            analysis = client.analyze(
                [((-1, 0), (1, 0)), ((1, 0), (-1, 0)), ((0, 1), (0, -1))], mu=0.5, com=(0, 0), rho=1
            )
            assert analysis.force_closure
            text = client.metrics()
        assert (
            metric_value(text, "graspd_http_requests_total", route="/v1/plan", status="200", cell=cell) >= 1
        )


# --- load shedding and retries ---


def wait_for_running(client: Client, running: int, limit_s: float = 10.0) -> None:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        if client.healthz().plans_running >= running:
            return
        time.sleep(0.01)
    raise AssertionError(f"no plan started within {limit_s} s")


def wait_until_idle(url: str, limit_s: float = 60.0) -> None:
    """A plan whose client gave up still runs to its end in its slot: let it finish, so that the
    tests after this one find the server's slots free."""
    deadline = time.monotonic() + limit_s
    with Client(url) as client:
        while time.monotonic() < deadline:
            health = client.healthz()
            if health.plans_running == 0 and health.plans_queued == 0:
                return
            time.sleep(0.05)
    raise AssertionError(f"the server still had plans running after {limit_s} s")


@contextmanager
def slot_taken(server: Server) -> Iterator[list[object]]:
    """A slow plan occupies the server's only slot while the block runs (joined afterwards)."""
    outcome: list[object] = []

    def blocker() -> None:
        with Client(server.url, timeout=60.0, retries=0) as client:
            try:
                outcome.append(client.plan_overlay(SLOW, params=SLOW_PLAN_PARAMS))
            except GraspdError as e:
                outcome.append(e)

    thread = threading.Thread(target=blocker, daemon=True)
    thread.start()
    with Client(server.url) as probe:
        wait_for_running(probe, 1)
    try:
        yield outcome
    finally:
        thread.join(timeout=60)
        assert not thread.is_alive(), "the slow plan did not finish within 60 s"


def test_a_shed_request_is_503_overloaded_with_retry_after_and_a_retrying_client_gets_through(
    shedding_server: Server,
    kind: str,
) -> None:
    with Client(shedding_server.url) as probe:
        shed_before = metric_value(
            probe.metrics(), "graspd_http_requests_total", route="/v1/plan", status="503"
        )
    with slot_taken(shedding_server) as blocker:
        started = time.monotonic()
        with open_client(kind, shedding_server.url, retries=0) as impatient:
            with pytest.raises(GraspdError) as info:
                impatient.plan(SPOON_PNG, best=1)
        assert time.monotonic() - started < 1.0, "a non-retrying client must not wait"
        e = info.value
        assert (e.status, e.code, e.retry_after) == (503, "overloaded", 1.0)
        assert isinstance(e, ServiceUnavailableError)
        assert not isinstance(e, GraspdTransportError)

        # Retry-After is 1 s; the cap makes each wait 0.1 s: two retries inside the slow plan.
        started = time.monotonic()
        with open_client(kind, shedding_server.url, retries=2, max_retry_wait=0.1) as capped:
            with pytest.raises(GraspdError) as info:
                capped.plan(SPOON_PNG, best=1)
        elapsed = time.monotonic() - started
        assert info.value.code == "overloaded"
        assert 0.2 <= elapsed < 0.9, f"two capped waits of 0.1 s took {elapsed:.2f} s"

        # Patient: waits the full second each time, and plans once the slot is free.
        with open_client(kind, shedding_server.url, retries=20, max_retry_wait=2.0) as patient:
            db = patient.plan(SPOON_PNG, best=1, request_id="patient-1")
        assert db.counts.valid > 0 and db.request_id == "patient-1"
    assert len(blocker) == 1 and not isinstance(blocker[0], GraspdError), blocker
    with Client(shedding_server.url) as probe:
        shed_after = metric_value(
            probe.metrics(), "graspd_http_requests_total", route="/v1/plan", status="503"
        )
    # 1 (impatient) + 3 (capped) + at least 1 (patient, while the slow plan ran).
    assert shed_after - shed_before >= 5


def test_a_plan_over_the_servers_time_limit_is_503_without_retry_after_and_not_retried(
    limited_server: Server,
    kind: str,
) -> None:
    with open_client(kind, limited_server.url, retries=3, max_retry_wait=0.1) as client:
        before = metric_value(client.metrics(), "graspd_http_requests_total", route="/v1/plan", status="503")
        with pytest.raises(GraspdError) as info:
            client.plan_overlay(SLOW, params=SLOW_PLAN_PARAMS)
        after = metric_value(client.metrics(), "graspd_http_requests_total", route="/v1/plan", status="503")
    assert (info.value.status, info.value.code, info.value.retry_after) == (503, "plan_timeout", None)
    assert after - before == 1


def test_async_plans_gathered_on_a_one_slot_server_all_get_through_by_retrying(
    shedding_server: Server,
) -> None:
    """asyncio end to end, no driver: a slow plan holds the only slot while three quick ones are
    gathered on the same AsyncClient; they are shed (503 overloaded, Retry-After 1 s, each wait
    capped at 0.2 s), wait without blocking the loop and all plan once the slot is free."""
    with Client(shedding_server.url) as probe:
        shed_before = metric_value(probe.metrics(), "graspd_http_requests_total", status="503")

    async def main() -> list[Any]:
        async with AsyncClient(shedding_server.url, timeout=60.0, retries=50, max_retry_wait=0.2) as client:
            overlay = client.plan_overlay(SLOW, params=SLOW_PLAN_PARAMS, request_id="slow")
            slow = asyncio.ensure_future(overlay)
            while (await client.healthz()).plans_running < 1:
                await asyncio.sleep(0.01)
            quick = [client.plan(SPOON_PNG, best=1, request_id=f"quick-{i}") for i in range(3)]
            return list(await asyncio.gather(slow, *quick))

    slow, *quick = asyncio.run(asyncio.wait_for(main(), timeout=60.0))
    assert slow.request_id == "slow" and slow.width > 0
    assert [db.request_id for db in quick] == ["quick-0", "quick-1", "quick-2"]
    assert all(db.counts.valid > 0 for db in quick)
    with Client(shedding_server.url) as probe:
        shed_after = metric_value(probe.metrics(), "graspd_http_requests_total", status="503")
    assert shed_after - shed_before >= 3, "each quick plan was shed at least once"


# --- transport failures ---


def test_a_tiny_client_timeout_is_a_transport_error_with_code_timeout(url: str, kind: str) -> None:
    started = time.monotonic()
    with open_client(kind, url, timeout=0.05, retries=3) as client:
        with pytest.raises(GraspdTransportError) as info:
            client.plan_overlay(SLOW, params=SLOW_PLAN_PARAMS)
    e = info.value
    assert isinstance(e, GraspdError)
    assert (e.status, e.code) == (None, "timeout")
    assert isinstance(e, GraspdTimeoutError)
    # A read timeout is not retried: one wait of about 50 ms, not four.
    assert time.monotonic() - started < 1.0
    wait_until_idle(url)


def test_a_per_request_timeout_overrides_the_clients(url: str, kind: str) -> None:
    with open_client(kind, url, timeout=60.0, retries=0) as client:
        with pytest.raises(GraspdTransportError) as info:
            client.plan_overlay(SLOW, timeout=0.05, params=SLOW_PLAN_PARAMS)
        assert info.value.code == "timeout"
        assert client.healthz(timeout=5.0).status == "ok"
    wait_until_idle(url)


def test_a_refused_connection_is_retried_with_backoff_then_a_transport_error(kind: str) -> None:
    port = free_port()  # nothing listens there
    started = time.monotonic()
    with open_client(kind, f"http://127.0.0.1:{port}", retries=2, backoff=0.1) as client:
        with pytest.raises(GraspdTransportError) as info:
            client.healthz()
    elapsed = time.monotonic() - started
    assert (info.value.status, info.value.code) == (None, "transport")
    assert isinstance(info.value, GraspdConnectionError)
    assert "127.0.0.1" in info.value.detail
    # Waits of 0.1 and 0.2 s between the three attempts.
    assert 0.3 <= elapsed < 5.0, elapsed
