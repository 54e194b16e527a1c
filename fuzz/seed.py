#!/usr/bin/env python3
"""Seed inputs for the fuzz targets (needs Pillow): writes fuzz/seeds/<target>/.

plan_bytes: the silhouettes of tests/data/images scaled to fit 32-80 px, in every format graspd
decodes (PNG grey, grey+alpha, RGB, 16-bit; JPEG; BMP; TIFF; PGM/PPM), each prefixed with the
options byte that fuzz/harness.rs reads (segmentation, polarity, self-mask, blur), plus a few
truncated files. params: query strings and `params` objects, valid and not.

The fuzzers start from these; the corpora they grow are minimised into fuzz/corpus/<target>/.
"""

import io
import pathlib

from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "fuzz" / "seeds"

FORMATS = [
    ("png", lambda im: im.convert("L"), "PNG"),
    ("la.png", lambda im: im.convert("LA"), "PNG"),
    ("rgb.png", lambda im: im.convert("RGB"), "PNG"),
    ("16.png", lambda im: im.convert("I;16"), "PNG"),
    ("jpg", lambda im: im.convert("L"), "JPEG"),
    ("bmp", lambda im: im.convert("L"), "BMP"),
    ("tiff", lambda im: im.convert("L"), "TIFF"),
    ("pgm", lambda im: im.convert("L"), "PPM"),
    ("ppm", lambda im: im.convert("RGB"), "PPM"),
]


def encode(image, fmt):
    out = io.BytesIO()
    image.save(out, format=fmt)
    return out.getvalue()


def plan_bytes_seeds():
    target = OUT / "plan_bytes"
    target.mkdir(parents=True, exist_ok=True)
    images = sorted((ROOT / "tests" / "data" / "images").glob("*.png"))
    n = 0
    for k, path in enumerate(images):
        source = Image.open(path)
        side = 32 + 16 * (k % 4)
        source.thumbnail((side, side))
        for ext, convert, fmt in FORMATS:
            options = n % 32
            data = bytes([options]) + encode(convert(source), fmt)
            (target / f"{path.stem}_{side}.{ext}").write_bytes(data)
            if n % 7 == 0:
                (target / f"{path.stem}_{side}_cut.{ext}").write_bytes(data[: len(data) // 2])
            n += 1


PARAMS = [
    b"",
    b"format=png",
    b"format=json&finger_radius_px=8",
    b"finger_radius_px=6&blur_sigma=1.4&segmentation=canny&polarity=dark_object",
    b"fit_tolerance_px=1.5&merge_angle_deg=3&min_area_px=10&roi=1,2,30,40",
    b"friction=0.3&best=3&max_hand_span_px=120&cone_length_px=15&max_rejected=0",
    b"rank_by=robustness&max_triplets=1000",
    b"polarity=light_object&rank_by=epsilon",
    b"finger_radius_px=NaN",
    b"blur_sigma=inf&roi=5,5,5,9",
    b"best=2.5&best=3",
    b"fingers=3",
    b"format=gif",
    b"max_triplets=100000000",
    b"roi=%31,2,3,4",
    b'\n{"finger_radius_px": 4, "blur_sigma": "2.5", "roi": [0, 0, 10, 10]}',
    b'friction=0.4\n{"segmentation": "otsu", "max_hand_span_px": 1e6}',
    b'friction=0.4\n{"friction": 0.4}',
    b'\n{"polarity": 3}',
    b"\n[1, 2]",
    b"\nnot json",
    b'\n{"max_triplets": 1000001}',
    b'\n{"min_area_px": 1e12, "merge_angle_deg": 89.999, "fit_tolerance_px": 0.1}',
]


def params_seeds():
    target = OUT / "params"
    target.mkdir(parents=True, exist_ok=True)
    for k, data in enumerate(PARAMS):
        (target / f"seed_{k:02}").write_bytes(data)


if __name__ == "__main__":
    plan_bytes_seeds()
    params_seeds()
