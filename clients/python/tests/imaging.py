"""Pictures the tests draw themselves, as PNG bytes, without an imaging library: rectangles (known
areas and boxes), a large regular polygon (the slow plan of the load and timeout tests), and a
rendered rectified stereo pair with a known answer (the scene of the Rust tests in
tests/stereo/scene.rs: a textured tilted rectangle in front of a textured background plane).
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Sequence

Vec3 = tuple[float, float, float]


def png_gray8(width: int, height: int, rows: Sequence[bytes | bytearray], level: int = 6) -> bytes:
    """An 8-bit greyscale PNG (filter type 0 on every row), deflated at zlib ``level`` (0: stored,
    for a body as large as its pixels)."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    raw = b"".join(b"\x00" + bytes(row) for row in rows)
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, level))
        + chunk(b"IEND", b"")
    )


def png_gray16(width: int, height: int, value: int) -> bytes:
    """A 16-bit greyscale PNG of one value (a depth image of ``value`` units everywhere)."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    row = b"\x00" + struct.pack(">H", value) * width
    header = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(row * height, 6))
        + chunk(b"IEND", b"")
    )


def rectangle_png(width: int, height: int, box: tuple[int, int, int, int], value: int = 255) -> bytes:
    """Black image with the pixels x0 <= x < x1, y0 <= y < y1 set to ``value``."""
    x0, y0, x1, y1 = box
    rows = []
    for y in range(height):
        row = bytearray(width)
        if y0 <= y < y1:
            row[x0:x1] = bytes([value]) * (x1 - x0)
        rows.append(row)
    return png_gray8(width, height, rows)


def boxes_png(width: int, height: int, boxes: Sequence[tuple[tuple[int, int, int, int], int]]) -> bytes:
    """Black image with each box ``(x0, y0, x1, y1)`` (pixels x0 <= x < x1, y0 <= y < y1) set to its
    value, later boxes over earlier ones: separated rectangles are a scene of several objects, and
    with distinct values a label image."""
    rows = [bytearray(width) for _ in range(height)]
    for (x0, y0, x1, y1), value in boxes:
        for y in range(y0, y1):
            rows[y][x0:x1] = bytes([value]) * (x1 - x0)
    return png_gray8(width, height, rows)


#: Three separated white rectangles of different sizes on black, 240 x 160 px: objects 0 (the
#: largest, left), 1 (right) and 2 (the smallest, bottom middle) once numbered by area.
THREE_BOXES: tuple[tuple[int, int, int, int], ...] = (
    (20, 20, 100, 80),
    (150, 30, 210, 70),
    (100, 110, 140, 140),
)


def three_boxes_png() -> bytes:
    return boxes_png(240, 160, [(box, 255) for box in THREE_BOXES])


def regular_polygon_png(n: int, side: int, level: int = 6) -> bytes:
    """A regular n-gon, white on black, ``side`` x ``side`` px: a pixel is object when its centre is
    inside (each row of a convex polygon is one interval, found from the edges it crosses)."""
    c = side / 2.0
    r = 0.9 * c
    vertices = [
        (c + r * math.cos(2 * math.pi * k / n), c - r * math.sin(2 * math.pi * k / n)) for k in range(n)
    ]
    rows = []
    for y in range(side):
        yc = y + 0.5
        crossings = []
        for k in range(n):
            (xa, ya), (xb, yb) = vertices[k], vertices[(k + 1) % n]
            if (ya <= yc) != (yb <= yc):
                crossings.append(xa + (yc - ya) * (xb - xa) / (yb - ya))
        row = bytearray(side)
        if len(crossings) >= 2:
            lo, hi = min(crossings), max(crossings)
            first = max(0, math.ceil(lo - 0.5))
            last = min(side - 1, math.floor(hi - 0.5))
            if last >= first:
                row[first : last + 1] = b"\xff" * (last - first + 1)
        rows.append(row)
    return png_gray8(side, side, rows, level)


#: The slow plan: a 120-gon of 2000 x 2000 px with fine polygon fitting has thousands of regions'
#: triplets (about 2 s on two cores in release); the overlay keeps the answer small.
SLOW_PLAN_PARAMS: dict[str, object] = {"merge_angle_deg": 1, "fit_tolerance_px": 1, "max_rejected": 0}


def slow_png() -> bytes:
    return regular_polygon_png(120, 2000)


# --- the stereo scene (same geometry and texture as tests/stereo/scene.rs) ---

CAL = {"fx": 500.0, "fy": 500.0, "cx": 160.0, "cy": 120.0, "baseline_m": 0.1, "doffs_px": 0.0}
WIDTH, HEIGHT = 320, 240
_MASK64 = (1 << 64) - 1


def _hash(i: int, j: int, salt: int) -> int:
    h = ((i & _MASK64) * 0x9E3779B97F4A7C15) & _MASK64
    h ^= ((j & _MASK64) * 0xC2B2AE3D27D4EB4F) & _MASK64
    h ^= salt
    h ^= h >> 29
    h = (h * 0xBF58476D1CE4E5B9) & _MASK64
    h ^= h >> 32
    return h & 0xFF


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _scale(a: Vec3, s: float) -> Vec3:
    return (a[0] * s, a[1] * s, a[2] * s)


def _minus(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _unit(a: Vec3) -> Vec3:
    return _scale(a, 1.0 / math.sqrt(_dot(a, a)))


def ray(u: float, v: float) -> Vec3:
    return ((u - CAL["cx"]) / CAL["fx"], (v - CAL["cy"]) / CAL["fy"], 1.0)


class Scene:
    """A 12 x 8 cm rectangle tilted by 15 degrees and spun by 20, centred 0.7 m in front of the left
    camera, in front of a background plane at 1.0 m; both carry a 3 mm random checker texture."""

    def __init__(self) -> None:
        tilt = math.radians(15.0)
        self.normal: Vec3 = (0.0, -math.sin(tilt), -math.cos(tilt))
        spin = math.radians(20.0)
        a: Vec3 = (1.0, 0.0, 0.0)
        b = _unit(_cross(self.normal, a))
        self.e1 = _minus(_scale(a, math.cos(spin)), _scale(b, -math.sin(spin)))
        self.e2 = _unit(_cross(self.normal, self.e1))
        self.centre: Vec3 = (0.0, 0.0, 0.7)
        self.half = (0.06, 0.04)
        self.background_z_m = 1.0
        self.offset = _dot(self.normal, self.centre)

    def _shade(self, origin: Vec3, d: Vec3) -> int:
        t = (self.offset - _dot(self.normal, origin)) / _dot(self.normal, d)
        p = (origin[0] + t * d[0], origin[1] + t * d[1], origin[2] + t * d[2])
        q = _minus(p, self.centre)
        s, r = _dot(q, self.e1), _dot(q, self.e2)
        cell = 0.003
        if abs(s) <= self.half[0] and abs(r) <= self.half[1]:
            return 150 + _hash(math.floor(s / cell), math.floor(r / cell), 1) % 100
        t = (self.background_z_m - origin[2]) / d[2]
        x, y = origin[0] + t * d[0], origin[1] + t * d[1]
        return _hash(math.floor(x / cell), math.floor(y / cell), 2) % 90

    def render(self, origin_x_m: float) -> bytes:
        """The view of a camera at (origin_x_m, 0, 0) with the left camera's intrinsics, as PNG."""
        origin: Vec3 = (origin_x_m, 0.0, 0.0)
        rows = []
        for y in range(HEIGHT):
            rows.append(bytearray(self._shade(origin, ray(x + 0.5, y + 0.5)) for x in range(WIDTH)))
        return png_gray8(WIDTH, HEIGHT, rows)

    def true_point(self, u: float, v: float) -> Vec3:
        """Where the left camera's ray through (u, v) meets the rectangle's plane, m."""
        d = ray(u, v)
        return _scale(d, self.offset / _dot(self.normal, d))


def middlebury_text() -> str:
    """The scene's calibration as a Middlebury calib.txt (baseline in millimetres)."""
    f, cx, cy, b = CAL["fx"], CAL["cx"], CAL["cy"], CAL["baseline_m"] * 1000.0
    return (
        f"cam0=[{f} 0 {cx}; 0 {f} {cy}; 0 0 1]\ncam1=[{f} 0 {cx}; 0 {f} {cy}; 0 0 1]\n"
        f"doffs=0\nbaseline={b}\nwidth={WIDTH}\nheight={HEIGHT}\nndisp=96\n"
    )


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b, strict=True)))
