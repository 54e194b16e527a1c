"""Checked by ``mypy --strict`` in ci.sh, never run: the two clients' methods are shared at run time
(one descriptor table), and this file holds that they still type as their own. A result is the
model on a Client and a coroutine of it on an AsyncClient; an ignore below marks an error mypy must
report (strict mode warns on an ignore that is no longer needed, so a lost error fails too)."""

from __future__ import annotations

import httpx

from graspd_client import (
    AnalyzeResult,
    AsyncClient,
    Client,
    DisparityMap,
    GraspDatabase,
    Health,
    PngImage,
    RgbdDatabase,
    StereoDatabase,
)


def blocking(client: Client) -> None:
    db: GraspDatabase = client.plan(b"", best=3)
    png: PngImage = client.plan_overlay(b"", mask=b"")
    stereo: StereoDatabase = client.plan_stereo(b"", b"", {"fx": 1.0})
    rgbd: RgbdDatabase = client.plan_rgbd(b"", b"", {"fx": 1.0}, background=b"")
    dmap: DisparityMap = client.disparity_map(b"", b"")
    analysis: AnalyzeResult = client.analyze([((0, 1), (0, -1))], 0.5, (0, 0))
    health: Health = client.healthz(timeout=1.0)
    text: str = client.metrics()
    client.healthz(bogus=1)  # type: ignore[call-arg]
    wrong: PngImage = client.plan(b"")  # type: ignore[assignment]
    del db, png, stereo, rgbd, dmap, analysis, health, text, wrong


async def asynchronous(client: AsyncClient) -> None:
    db: GraspDatabase = await client.plan(b"", best=3)
    png: PngImage = await client.plan_stereo_overlay(b"", b"", "calib text")
    health: Health = await client.readyz(request_id="r")
    not_awaited: GraspDatabase = client.plan(b"")  # type: ignore[assignment]
    del db, png, health, not_awaited


def construction() -> None:
    Client()
    Client("http://127.0.0.1:8080", api_key="k", http_client=httpx.Client())
    AsyncClient(transport=httpx.AsyncHTTPTransport(retries=1))
    AsyncClient(http_client=httpx.Client())  # type: ignore[arg-type]
    Client(transport=httpx.AsyncHTTPTransport())  # type: ignore[arg-type]
    Client("http://127.0.0.1:8080", "positional key")  # type: ignore[call-arg]
