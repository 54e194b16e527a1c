"""Smoke checks of the built image, run as containers over loopback (docker/image-ci.sh runs this).

The image is $GRASPD_IMAGE (built by docker/image-ci.sh from docker/Dockerfile's runtime stage),
run with $PODMAN (default `podman`, its configuration from CONTAINERS_CONF and friends);
$GRASPD_IMAGE_BINARY is the binary the image should hold. Every container publishes its port on
127.0.0.1 only and is removed afterwards. Without $GRASPD_IMAGE the module is skipped, unless
IMAGE_REQUIRED=1 (docker/image-ci.sh sets it) makes that a failure.

Podman runs no health checks on its own where there is no systemd (its timers are systemd's), so
the health check is run by `podman healthcheck run`, which runs the image's HEALTHCHECK command and
records the result in the container's state exactly as the timer would.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import subprocess
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

PODMAN = os.environ.get("PODMAN", "podman")
IMAGE = os.environ.get("GRASPD_IMAGE", "")
BINARY = os.environ.get("GRASPD_IMAGE_BINARY", "")
REPO = Path(__file__).resolve().parents[2]

if not IMAGE:
    if os.environ.get("IMAGE_REQUIRED") == "1":
        raise RuntimeError("IMAGE_REQUIRED=1 but no GRASPD_IMAGE to test")
    pytest.skip("no GRASPD_IMAGE (docker/image-ci.sh builds one and runs this)", allow_module_level=True)

KEY = "image-smoke-" + os.urandom(8).hex()
AUTH = {"Authorization": f"Bearer {KEY}", "Content-Type": "application/json"}
ANALYZE_BODY = json.dumps(
    {
        "contacts": [
            {"point": [-1, 0], "inward_normal": [1, 0]},
            {"point": [1, 0], "inward_normal": [-1, 0]},
            {"point": [0, 1], "inward_normal": [0, -1]},
        ],
        "mu": 0.5,
        "com": [0, 0],
        "rho": 1,
    }
).encode()


def podman(*args: str, check: bool = True, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    done = subprocess.run([PODMAN, *args], capture_output=True, text=True, timeout=timeout)
    if check and done.returncode != 0:
        raise AssertionError(f"podman {' '.join(args)}: exit {done.returncode}: {done.stderr.strip()}")
    return done


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def http(url: str, body: bytes | None = None, headers: dict[str, str] | None = None) -> tuple[int, bytes]:
    request = urllib.request.Request(url, data=body, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def image_inspect() -> dict:
    return json.loads(podman("image", "inspect", IMAGE).stdout)[0]


def image_config() -> dict:
    return image_inspect()["Config"]


class Container:
    """One container of the image, its port 8080 published on 127.0.0.1, removed by stop()."""

    def __init__(self, *run_args: str, env: dict[str, str] | None = None, port: int = 8080, wait: bool = True):
        self.host_port = free_port()
        env = {"GRASPD_API_KEYS": f"cell-a:{KEY}"} if env is None else env
        flags = [f"--env={k}={v}" for k, v in env.items()]
        self.id = podman(
            "run", "-d", f"--publish=127.0.0.1:{self.host_port}:{port}", *flags, *run_args, IMAGE
        ).stdout.strip()
        self.url = f"http://127.0.0.1:{self.host_port}"
        if wait:
            self.wait_ready()

    def wait_ready(self, seconds: float = 15) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            try:
                if http(self.url + "/readyz")[0] == 200:
                    return
            except (urllib.error.URLError, ConnectionError, OSError):
                pass
            if self.state()["Status"] not in ("running", "created", "configured"):
                break
            time.sleep(0.1)
        pytest.fail(f"container not ready: {self.state()}; logs: {self.logs()}")

    def state(self) -> dict:
        return json.loads(podman("inspect", self.id).stdout)[0]["State"]

    def logs(self) -> str:
        done = podman("logs", self.id, check=False)
        return done.stdout + done.stderr

    def exec(self, *args: str) -> subprocess.CompletedProcess[str]:
        return podman("exec", self.id, *args, check=False)

    def stop(self) -> None:
        podman("rm", "-f", "-t", "0", self.id, check=False)


@pytest.fixture
def served():
    container = Container()
    yield container
    container.stop()


def run_to_exit(*run_args: str, env: dict[str, str]) -> tuple[int, str, str, float]:
    """A container run in the foreground to its end: exit code, stdout, stderr, and how long its
    process ran (from the container's start and finish times: Podman's own set-up and removal,
    slow on a busy machine, are not the server's)."""
    flags = [f"--env={k}={v}" for k, v in env.items()]
    name = "graspd-smoke-" + os.urandom(4).hex()
    done = podman("run", f"--name={name}", *flags, *run_args, IMAGE, check=False, timeout=60)
    try:
        times = podman("inspect", "--format", "{{.State.StartedAt.UnixNano}} {{.State.FinishedAt.UnixNano}}", name)
        started, finished = (int(n) for n in times.stdout.split())
    finally:
        podman("rm", "-f", name, check=False)
    return done.returncode, done.stdout, done.stderr, (finished - started) / 1e9


# ---------------------------------------------------------------------------------------------
# The image as built


def test_image_runs_as_the_numeric_non_root_user_10001():
    assert image_config()["User"] == "10001:10001"


def test_image_keeps_the_dockerfile_healthcheck_in_docker_format():
    # Podman shows it beside Config (Docker inside it); either way it is in the image's config.
    inspected = image_inspect()
    check = inspected.get("Healthcheck") or inspected["Config"].get("Healthcheck")
    assert check, "no Healthcheck in the image (built without --format docker?)"
    assert check["Test"] == ["CMD", "/usr/local/bin/graspd-healthcheck"], check
    assert check["Interval"] == 10_000_000_000 and check["Timeout"] == 3_000_000_000, check


def test_image_serves_the_copied_settings_and_stops_on_sigterm():
    config = image_config()
    assert config["Entrypoint"] == ["/usr/local/bin/graspd"], config["Entrypoint"]
    assert config["Cmd"] == ["serve", "--config", "/etc/graspd/graspd.toml"], config["Cmd"]
    assert config.get("StopSignal") in ("SIGTERM", "15"), config.get("StopSignal")
    assert "8080/tcp" in config.get("ExposedPorts", {}), config.get("ExposedPorts")


def test_image_holds_ci_binary_stripped_with_a_debug_link(tmp_path):
    holder = podman("create", IMAGE).stdout.strip()
    try:
        podman("cp", f"{holder}:/usr/local/bin/graspd", str(tmp_path / "graspd"))
    finally:
        podman("rm", holder, check=False)
    shipped = (tmp_path / "graspd").read_bytes()
    if BINARY:
        expected = Path(BINARY).read_bytes()
        assert hashlib.sha256(shipped).hexdigest() == hashlib.sha256(expected).hexdigest(), (
            "the image's binary is not the one docker/split-debug.sh made of CI's build"
        )
    sections = subprocess.run(
        ["readelf", "-S", "-W", str(tmp_path / "graspd")], capture_output=True, text=True, check=True
    ).stdout
    assert ".debug_line" not in sections and ".debug_info" not in sections, "line tables in the image"
    assert ".gnu_debuglink" in sections and ".symtab" in sections, sections
    assert len(shipped) < 25_000_000, f"binary {len(shipped)} bytes"


def test_image_is_small():
    size = image_inspect()["Size"]
    print(f"image {IMAGE}: {size / 1e6:.1f} MB")
    # debian:bookworm-slim (~77 MB) plus the stripped binary (~16 MB).
    assert size < 130_000_000, f"image {size / 1e6:.1f} MB"


# ---------------------------------------------------------------------------------------------
# Keys


@pytest.mark.parametrize("env", [{}, {"GRASPD_API_KEYS": ""}], ids=["no keys", "empty keys"])
def test_without_keys_the_container_exits_at_once_naming_the_setting(env):
    code, out, err, seconds = run_to_exit(env=env)
    assert code != 0, (out, err)
    lines = [line for line in (out + err).splitlines() if line.strip() and "systemd" not in line]
    assert len(lines) == 1 and "require_api_keys" in lines[0] and "GRASPD_API_KEYS" in lines[0], lines
    assert seconds < 2, f"the server ran {seconds:.1f} s before giving up"


def test_keys_are_required_when_configured_and_the_key_is_accepted(served):
    assert http(served.url + "/v1/analyze", ANALYZE_BODY, {"Content-Type": "application/json"})[0] == 401
    wrong = {**AUTH, "Authorization": "Bearer not-the-key-0123456789"}
    assert http(served.url + "/v1/analyze", ANALYZE_BODY, wrong)[0] == 401
    status, body = http(served.url + "/v1/analyze", ANALYZE_BODY, AUTH)
    assert status == 200 and json.loads(body)["force_closure"] is True, body


def test_serving_openly_takes_an_explicit_setting():
    container = Container(env={"GRASPD_REQUIRE_API_KEYS": "false"})
    try:
        status, body = http(container.url + "/v1/analyze", ANALYZE_BODY, {"Content-Type": "application/json"})
        assert status == 200, body
    finally:
        container.stop()


# ---------------------------------------------------------------------------------------------
# The running container


def test_the_server_process_runs_as_uid_10001(served):
    ids = served.exec("sh", "-c", "id -u; id -g; grep '^Uid:' /proc/1/status")
    assert ids.returncode == 0, ids.stderr
    uid, gid, status = ids.stdout.splitlines()
    assert (uid, gid) == ("10001", "10001"), ids.stdout
    assert status.split()[1:] == ["10001"] * 4, status


def test_the_health_check_finds_the_server_healthy(served):
    done = podman("healthcheck", "run", served.id, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert served.state()["Health"]["Status"] == "healthy", served.state().get("Health")


def test_the_health_check_reports_a_closed_port_in_one_line(served):
    done = served.exec("/usr/local/bin/graspd-healthcheck", "9")
    assert done.returncode == 1
    assert done.stderr.splitlines() == ["unhealthy: nothing listens on 127.0.0.1:9"], done.stderr
    missing = served.exec("/usr/local/bin/graspd-healthcheck", "8080", "/nope")
    assert missing.returncode == 1 and "404" in missing.stderr and len(missing.stderr.splitlines()) == 1


def test_the_health_check_follows_graspd_bind():
    container = Container(env={"GRASPD_API_KEYS": f"cell-a:{KEY}", "GRASPD_BIND": "0.0.0.0:9090"}, port=9090)
    try:
        done = podman("healthcheck", "run", container.id, check=False)
        assert done.returncode == 0, done.stdout + done.stderr
    finally:
        container.stop()


def test_the_server_logs_json_lines(served):
    http(served.url + "/healthz")
    lines = [line for line in served.logs().splitlines() if line.startswith("{")]
    assert lines, served.logs()
    first = json.loads(lines[0])
    assert first["level"] == "INFO" and "listening on http://0.0.0.0:8080" in first["message"], first


@pytest.mark.parametrize("cpus", ["1", "2"])
def test_cpus_limit_gives_as_many_plan_slots(cpus):
    container = Container(f"--cpus={cpus}")
    try:
        status, body = http(container.url + "/healthz")
        assert status == 200 and json.loads(body)["plan_slots"] == int(cpus), body
    finally:
        container.stop()


def test_read_only_root_without_capabilities_serves(tmp_path):
    container = Container("--read-only", "--cap-drop=ALL", "--security-opt=no-new-privileges")
    try:
        status, body = http(container.url + "/v1/analyze", ANALYZE_BODY, AUTH)
        assert status == 200, body
        assert http(container.url + "/metrics")[0] == 200
        write = container.exec("sh", "-c", "echo x > /etc/graspd/x")
        assert write.returncode != 0 and "Read-only file system" in write.stderr, write
    finally:
        container.stop()


def test_sigterm_drains_an_in_flight_request_then_exits_0():
    container = Container()
    try:
        # A request in flight: headers and half the body sent, the rest after the stop begins.
        conn = socket.create_connection(("127.0.0.1", container.host_port), timeout=30)
        half = len(ANALYZE_BODY) // 2
        conn.sendall(
            b"POST /v1/analyze HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            + f"Authorization: Bearer {KEY}\r\nContent-Length: {len(ANALYZE_BODY)}\r\n\r\n".encode()
            + ANALYZE_BODY[:half]
        )
        time.sleep(0.3)
        stopped: dict[str, object] = {}

        def stop() -> None:
            started = time.monotonic()
            stopped["done"] = podman("stop", "--time", "35", container.id, check=False)
            stopped["seconds"] = time.monotonic() - started

        stopper = threading.Thread(target=stop)
        stopper.start()
        # Draining: the server takes no new request (a new connection is refused, or readiness
        # answers 503) while the one in flight still waits for the rest of its body.
        deadline = time.monotonic() + 10
        refused = ""
        while time.monotonic() < deadline and not refused:
            try:
                status, _ = http(container.url + "/readyz")
                if status == 503:
                    refused = "readiness 503"
            except (urllib.error.URLError, ConnectionError, OSError) as e:
                refused = f"new connection refused ({e})"
            time.sleep(0.05)
        assert refused, "the server still took new requests 10 s after SIGTERM"
        print("while draining:", refused)
        conn.sendall(ANALYZE_BODY[half:])
        answer = b""
        while b"\r\n\r\n" not in answer or not answer.rstrip().endswith(b"}"):
            chunk = conn.recv(65536)
            if not chunk:
                break
            answer += chunk
        conn.close()
        assert answer.startswith(b"HTTP/1.1 200"), answer[:200]
        assert b'"force_closure":true' in answer, answer
        stopper.join(timeout=40)
        assert not stopper.is_alive()
        state = container.state()
        assert state["Status"] == "exited" and state["ExitCode"] == 0, (state, container.logs())
        assert float(stopped["seconds"]) < 30, stopped  # drained, not killed at the grace's end
    finally:
        container.stop()
