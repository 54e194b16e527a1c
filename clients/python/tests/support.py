"""Paths, keys and small readers shared by the tests."""

from __future__ import annotations

import signal
import socket
import subprocess
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
TESTS = Path(__file__).resolve().parent
IMAGES = REPO / "tests" / "data" / "images"
SPOON_PNG = IMAGES / "spoon.png"
HAMMER_PNG = IMAGES / "hammer.png"
SPOON_JPG = TESTS / "data" / "spoon.jpg"
#: The rendered RGB-D scenes (cargo run --example test_rgbd_scenes): rgb.png, depth.png (16-bit,
#: millimetres), labels.png (0 = background, k = part k) and camera.json in each.
RGBD_SCENES = REPO / "tests" / "data" / "rgbd_scenes"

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
