"""Paths, keys, small readers and the server starter shared by the tests (standard library and
pytest only: tests/browser/conftest.py starts its servers with it too)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
TESTS = Path(__file__).resolve().parent
IMAGES = REPO / "tests" / "data" / "images"
SPOON_PNG = IMAGES / "spoon.png"
HAMMER_PNG = IMAGES / "hammer.png"
SPOON_JPG = TESTS / "data" / "spoon.jpg"
#: The rendered RGB-D scenes (cargo run --example test_rgbd_scenes): rgb.png, depth.png (16-bit,
#: millimetres), labels.png (0 = background, k = part k) and camera.json in each.
RGBD_SCENES = REPO / "tests" / "data" / "rgbd_scenes"

#: How long a started server may take to answer /healthz, s.
STARTUP_TIMEOUT_S = 15.0

#: Two cells with their keys (keys are at least 16 printable characters).
KEY_A = "key-of-cell-a-0123456789"
KEY_B = "key-of-cell-b-9876543210"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@dataclass
class Server:
    url: str
    process: subprocess.Popen[bytes]
    log_path: Path

    def log_tail(self, lines: int = 30) -> str:
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError:
            return "(no log)"
        return "\n".join(text.splitlines()[-lines:])

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)


def graspd_binary() -> Path:
    """The release binary: ``GRASPD_BIN``, else ``<repo>/target/release/graspd``."""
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
    """Start the binary with ``settings`` (keys without the GRASPD_ prefix) on a free loopback port
    and wait until ``/healthz`` answers (bounded). A port taken between choosing and binding it is
    retried (3 times). Every other ``GRASPD_*`` variable of the test process is removed from the
    server's environment: the server refuses to start on one it does not know."""
    binary = graspd_binary()
    env = {k: v for k, v in os.environ.items() if not k.startswith("GRASPD_")}
    env.update({f"GRASPD_{k.upper()}": v for k, v in settings.items()})
    env.setdefault("GRASPD_LOG_FILTER", "warn")
    last_error = ""
    for attempt in range(3):
        port = free_port()
        log_path = log_dir / f"{name}-{attempt}.log"
        with log_path.open("wb") as log:
            process = subprocess.Popen(
                [str(binary), "serve", "--bind", f"127.0.0.1:{port}"],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
            )
        server = Server(url=f"http://127.0.0.1:{port}", process=process, log_path=log_path)
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while time.monotonic() < deadline and process.poll() is None:
            try:
                with urllib.request.urlopen(f"{server.url}/healthz", timeout=1) as r:
                    if r.status == 200:
                        return server
            except OSError:
                pass
            time.sleep(0.05)
        server.stop()
        last_error = server.log_tail()
    raise RuntimeError(f"graspd ({name}) did not start; its log ends with:\n{last_error}")


def metric_value(text: str, name: str, **labels: str) -> float:
    """The sum of the samples of ``name`` whose labels include ``labels`` (0 when there is none)."""
    total = 0.0
    for line in text.splitlines():
        if line.startswith("#") or not line.startswith(name):
            continue
        head, _, value = line.rpartition(" ")
        if head != name and not head.startswith(name + "{"):
            continue
        if all(f'{k}="{v}"' in head for k, v in labels.items()):
            total += float(value)
    return total
