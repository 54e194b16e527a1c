"""docker/compose.yaml run under podman-compose, unmodified, with the committed haproxy.cfg.

docker/image-ci.sh runs this after building the image (tagged as compose.yaml's image) and a local
stand-in for haproxy:3.0 (docker/standins/haproxy.Containerfile): $PODMAN_COMPOSE is the
podman-compose to use. The stack's host ports come from GRASPD_LB_PORT and GRASPD_STATS_PORT (free
ones here). What it shows: HAProxy finds the three replicas through the network's DNS server read
from /etc/resolv.conf (`parse-resolv-conf`: Podman's aardvark-dns here, Docker's 127.0.0.11
there), spreads requests over them, demands the keys, keeps answering while one replica is
stopped with SIGTERM and takes it back when it starts again. Without $PODMAN_COMPOSE the module is
skipped, unless IMAGE_REQUIRED=1 makes that a failure.
"""

from __future__ import annotations

import json
import os
import subprocess
import time
import urllib.error
from http.client import HTTPException

import pytest

from test_deploy import ANALYZE_BODY, DOCKER, free_port, haproxy_states, http

PODMAN = os.environ.get("PODMAN", "podman")
COMPOSE = os.environ.get("PODMAN_COMPOSE", "")
PROJECT = "graspd-ci"

if not COMPOSE:
    if os.environ.get("IMAGE_REQUIRED") == "1":
        raise RuntimeError("IMAGE_REQUIRED=1 but no PODMAN_COMPOSE to run")
    pytest.skip("no PODMAN_COMPOSE (docker/image-ci.sh installs one and runs this)", allow_module_level=True)

KEY = "compose-ci-" + os.urandom(8).hex()
NAMES = ["graspd1", "graspd2", "graspd3"]


class Stack:
    def __init__(self) -> None:
        self.lb_port, self.stats_port = free_port(), free_port()
        self.env = {
            **os.environ,
            "GRASPD_API_KEYS": f"cell-a:{KEY}",
            "GRASPD_LB_PORT": str(self.lb_port),
            "GRASPD_STATS_PORT": str(self.stats_port),
        }
        self.url = f"http://127.0.0.1:{self.lb_port}"
        self.stats = f"http://127.0.0.1:{self.stats_port}"

    def compose(self, *args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        command = [COMPOSE, "-f", str(DOCKER / "compose.yaml"), "-p", PROJECT, *args]
        return subprocess.run(command, env=self.env, capture_output=True, text=True, timeout=timeout)

    def states(self) -> dict[str, str]:
        try:
            return haproxy_states(self.stats)
        except (urllib.error.URLError, ConnectionError, OSError):
            return {}

    def lb_log(self, chars: int = 3000) -> str:
        """HAProxy's request lines that did not end in 200 (their status and termination state say
        where each was lost), then the log's tail."""
        logs = subprocess.run([PODMAN, "logs", f"{PROJECT}_lb_1"], capture_output=True, text=True)
        text = logs.stdout + logs.stderr
        failed = [line for line in text.splitlines() if " graspd_in " in line and " 200 " not in line]
        return "not 200:\n" + "\n".join(failed) + "\ntail:\n" + text[-chars:]

    def wait_for(self, want: dict[str, str], seconds: float) -> dict[str, str]:
        deadline = time.monotonic() + seconds
        states: dict[str, str] = {}
        while time.monotonic() < deadline:
            states = self.states()
            if all(states.get(name, "").startswith(state) for name, state in want.items()):
                return states
            time.sleep(0.25)
        logs = subprocess.run([PODMAN, "logs", f"{PROJECT}_lb_1"], capture_output=True, text=True)
        pytest.fail(f"HAProxy states {states}, waited {seconds} s for {want}; lb log: {logs.stderr[-2000:]}")


@pytest.fixture(scope="module")
def stack():
    s = Stack()
    up = s.compose("up", "-d", "--no-build")
    assert up.returncode == 0, up.stdout + up.stderr
    try:
        yield s
    finally:
        down = s.compose("down", "-t", "2")
        print(down.stdout[-500:], down.stderr[-500:])


def analyze(url: str, key: str | None = KEY) -> int:
    headers = {"Content-Type": "application/json"}
    if key:
        headers["Authorization"] = f"Bearer {key}"
    return http(url + "/v1/analyze", ANALYZE_BODY, headers)[0]


def sessions(stack: Stack) -> dict[str, int]:
    status, body = http(stack.stats + "/;csv")
    assert status == 200
    lines = body.decode().lstrip("# ").splitlines()
    header = lines[0].split(",")
    rows = [dict(zip(header, line.split(","))) for line in lines[1:] if line]
    return {r["svname"]: int(r["stot"] or 0) for r in rows if r["svname"] in NAMES}


def test_the_stack_runs_three_replicas_of_the_image_and_publishes_only_the_load_balancer(stack):
    listed = subprocess.run(
        [PODMAN, "ps", "--filter", f"label=io.podman.compose.project={PROJECT}", "--format", "json"],
        capture_output=True, text=True, check=True,
    )
    containers = json.loads(listed.stdout)
    by_service: dict[str, list[dict]] = {}
    for c in containers:
        by_service.setdefault(c["Labels"]["com.docker.compose.service"], []).append(c)
    assert len(by_service.get("graspd", [])) == 3, [c["Names"] for c in containers]
    assert len(by_service.get("lb", [])) == 1, [c["Names"] for c in containers]
    for c in by_service["graspd"]:
        assert c["Image"].endswith("graspd:0.1.0") and not c.get("Ports"), c
    published = {p["host_port"] for p in by_service["lb"][0]["Ports"]}
    assert published == {stack.lb_port, stack.stats_port}, by_service["lb"][0]["Ports"]


def test_haproxy_finds_every_replica_through_the_resolver_of_resolv_conf(stack):
    # parse-resolv-conf: under Podman the nameserver is aardvark-dns at the network's gateway; the
    # old `nameserver dns 127.0.0.11:53` left every slot in MAINT (resolution) here.
    states = stack.wait_for({n: "UP" for n in NAMES}, 30)
    print("HAProxy:", states)


def test_requests_through_the_load_balancer_need_the_key_and_spread_over_all_replicas(stack):
    stack.wait_for({n: "UP" for n in NAMES}, 30)
    assert analyze(stack.url, key=None) == 401
    before = sessions(stack)
    statuses = [analyze(stack.url) for _ in range(30)]
    assert statuses == [200] * 30, statuses
    after = sessions(stack)
    spread = {n: after[n] - before[n] for n in NAMES}
    print("requests per replica:", spread)
    assert all(v >= 5 for v in spread.values()), spread


def test_a_replica_stopped_with_sigterm_loses_no_request_and_comes_back(stack):
    stack.wait_for({n: "UP" for n in NAMES}, 30)
    victim = f"{PROJECT}_graspd_2"
    # compose.yaml's stop_grace_period: the replica serves 5 s more (shutdown_delay_ms), then drains.
    stop = subprocess.Popen([PODMAN, "stop", "-t", "40", victim], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    statuses: list[int | str] = []
    started = time.monotonic()
    deadline = started + 20
    while time.monotonic() < deadline:
        try:
            statuses.append(analyze(stack.url))
        except (HTTPException, ConnectionError) as e:
            # A request lost without an answer is this test's failure; the time since the stop
            # and HAProxy's log lines below say where it was lost.
            statuses.append(f"{type(e).__name__} {time.monotonic() - started:.2f} s after the stop")
        states = stack.states()
        if stop.poll() is not None and sum(1 for n in NAMES if states.get(n, "").startswith("UP")) == 2:
            break
    assert stop.wait(timeout=40) == 0, stop.stderr.read() if stop.stderr else ""
    print(f"while {victim} stopped: {len(statuses)} requests, statuses {sorted(set(map(str, statuses)))}, HAProxy {states}")
    assert statuses and set(statuses) == {200}, f"{statuses}; HAProxy's log:\n{stack.lb_log()}"
    assert sum(1 for n in NAMES if states.get(n, "").startswith("UP")) == 2, states
    exited = json.loads(subprocess.run([PODMAN, "inspect", victim], capture_output=True, text=True).stdout)[0]
    assert exited["State"]["ExitCode"] == 0, exited["State"]
    started = subprocess.run([PODMAN, "start", victim], capture_output=True, text=True)
    assert started.returncode == 0, started.stderr
    stack.wait_for({n: "UP" for n in NAMES}, 30)
    assert [analyze(stack.url) for _ in range(10)] == [200] * 10
