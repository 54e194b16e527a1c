"""The PNG answers of the service, without an imaging library: the size from the IHDR header, and a
decoder for the one-channel images the service writes (the 16-bit disparity map: value =
round(disparity x 256), 0 = no disparity).

The decoder implements exactly what PNG requires for greyscale, non-interlaced images: the chunk
layout with CRC checks, zlib inflation of the concatenated IDAT chunks, and the five scanline
filters (None, Sub, Up, Average, Paeth) at 1 or 2 bytes per pixel.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    """``(width, height)`` from a PNG's IHDR chunk; ValueError if ``data`` is not a PNG."""
    if len(data) < 24 or data[:8] != PNG_SIGNATURE or data[12:16] != b"IHDR":
        raise ValueError("not a PNG (no signature and IHDR chunk)")
    width, height = struct.unpack(">II", data[16:24])
    return int(width), int(height)


class PngImage(bytes):
    """PNG bytes as the service sent them, with the response's request id and the picture's size."""

    request_id: str | None

    def __new__(cls, data: bytes, request_id: str | None = None) -> PngImage:
        png_size(data)
        obj = super().__new__(cls, data)
        obj.request_id = request_id
        return obj

    @property
    def width(self) -> int:
        return png_size(self)[0]

    @property
    def height(self) -> int:
        return png_size(self)[1]


@dataclass(frozen=True, kw_only=True)
class GrayImage:
    """A decoded one-channel PNG: ``pixels`` row by row, top row first."""

    width: int
    height: int
    bit_depth: int
    pixels: tuple[int, ...] = field(repr=False)

    def at(self, x: int, y: int) -> int:
        if not (0 <= x < self.width and 0 <= y < self.height):
            raise IndexError(f"pixel ({x}, {y}) outside {self.width}x{self.height}")
        return self.pixels[y * self.width + x]


@dataclass(frozen=True, kw_only=True)
class DisparityMap:
    """The decoded answer of ``/v1/disparity``: per left-image pixel, the disparity x 256 (0 = none)."""

    width: int
    height: int
    values_x256: tuple[int, ...] = field(repr=False)
    request_id: str | None = None

    @classmethod
    def from_png16(cls, data: bytes, request_id: str | None = None) -> DisparityMap:
        image = decode_gray(data)
        if image.bit_depth != 16:
            raise ValueError(f"a disparity map is a 16-bit PNG, this one has {image.bit_depth} bits")
        return cls(width=image.width, height=image.height, values_x256=image.pixels, request_id=request_id)

    def disparity(self, x: int, y: int) -> float | None:
        """The disparity at pixel (x, y) in px, None where there is none."""
        if not (0 <= x < self.width and 0 <= y < self.height):
            raise IndexError(f"pixel ({x}, {y}) outside {self.width}x{self.height}")
        v = self.values_x256[y * self.width + x]
        return None if v == 0 else v / 256.0


def _chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    if data[:8] != PNG_SIGNATURE:
        raise ValueError("not a PNG (no signature)")
    out: list[tuple[bytes, bytes]] = []
    pos = 8
    while pos + 12 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if len(body) != length or pos + 12 + length > len(data):
            raise ValueError(f"PNG chunk {kind!r} is truncated")
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        if zlib.crc32(kind + body) & 0xFFFFFFFF != crc:
            raise ValueError(f"PNG chunk {kind!r} has a bad CRC")
        out.append((kind, body))
        pos += 12 + length
        if kind == b"IEND":
            return out
    raise ValueError("PNG has no IEND chunk")


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def decode_gray(data: bytes) -> GrayImage:
    """Decode a greyscale (colour type 0), non-interlaced, 8- or 16-bit PNG."""
    chunks = _chunks(data)
    if not chunks or chunks[0][0] != b"IHDR" or len(chunks[0][1]) != 13:
        raise ValueError("PNG does not start with an IHDR chunk")
    width, height, depth, colour, _compression, _filter, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    if colour != 0 or depth not in (8, 16) or interlace != 0:
        raise ValueError(
            f"only non-interlaced 8/16-bit greyscale PNGs are decoded here "
            f"(colour type {colour}, depth {depth}, interlace {interlace})"
        )
    raw = zlib.decompress(b"".join(body for kind, body in chunks if kind == b"IDAT"))
    bpp = depth // 8
    stride = width * bpp
    if len(raw) != height * (stride + 1):
        raise ValueError(f"PNG data is {len(raw)} bytes, expected {height * (stride + 1)}")
    previous = bytearray(stride)
    pixels: list[int] = []
    for y in range(height):
        start = y * (stride + 1)
        kind = raw[start]
        line = bytearray(raw[start + 1 : start + 1 + stride])
        if kind == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 0xFF
        elif kind == 2:
            for i in range(stride):
                line[i] = (line[i] + previous[i]) & 0xFF
        elif kind == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + previous[i]) >> 1)) & 0xFF
        elif kind == 4:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                up_left = previous[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + _paeth(left, previous[i], up_left)) & 0xFF
        elif kind != 0:
            raise ValueError(f"PNG row {y} has unknown filter type {kind}")
        if bpp == 1:
            pixels.extend(line)
        else:
            pixels.extend(struct.unpack(f">{width}H", bytes(line)))
        previous = line
    return GrayImage(width=width, height=height, bit_depth=depth, pixels=tuple(pixels))
