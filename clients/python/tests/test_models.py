"""The typed results on real bodies: unknown fields tolerated and kept, missing or mistyped required
fields named by path, immutability; the PNG reader; media-type sniffing and Retry-After parsing."""

from __future__ import annotations

import copy
import dataclasses
import struct
import zlib
from datetime import UTC, datetime, timedelta
from email.utils import format_datetime
from typing import Any

import httpx
import pytest
from imaging import png_gray8, rectangle_png
from support import RGBD_SCENES, SPOON_JPG, SPOON_PNG

from graspd_client import (
    CameraIntrinsics,
    GraspDatabase,
    Health,
    Plane,
    ResponseShapeError,
    RgbdDatabase,
    SceneInfo,
    SceneObject3D,
    decode_gray,
    png_size,
    sniff_media_type,
)
from graspd_client.client import _parse_retry_after


@pytest.fixture(scope="module")
def raw_database(url: str) -> dict[str, Any]:
    response = httpx.post(
        f"{url}/v1/plan?best=2&max_rejected=3",
        content=SPOON_PNG.read_bytes(),
        headers={"Content-Type": "image/png"},
        timeout=60.0,
    )
    assert response.status_code == 200
    body: dict[str, Any] = response.json()
    return body


def test_unknown_fields_at_any_depth_are_kept_in_extra_and_do_not_change_equality(
    raw_database: dict[str, Any],
) -> None:
    plain = GraspDatabase.from_dict(raw_database)
    newer = copy.deepcopy(raw_database)
    newer["gripper"] = {"model": "three-finger"}
    newer["counts"]["triplets_pruned"] = 7
    newer["objects"][0]["grasps"]["best"][0]["contacts"][0]["torque"] = 0.25
    newer["objects"][0]["grasps"]["best"][0]["future_score"] = 1.5
    newer["objects"][0]["mass_kg"] = 0.1
    newer["best"][0]["future_score"] = 2.5
    parsed = GraspDatabase.from_dict(newer)
    assert parsed == plain
    assert parsed.extra == {"gripper": {"model": "three-finger"}}
    assert parsed.counts.extra == {"triplets_pruned": 7}
    assert parsed.objects[0].extra == {"mass_kg": 0.1}
    assert parsed.objects[0].grasps.best[0].contacts[0].extra == {"torque": 0.25}
    assert parsed.objects[0].grasps.best[0].extra == {"future_score": 1.5}
    # The scene-level grasp keeps its own unknown fields, not its object's name.
    assert parsed.best[0].extra == {"future_score": 2.5}
    assert plain.extra == {}


def test_optional_fields_may_be_absent_or_null(raw_database: dict[str, Any]) -> None:
    trimmed = copy.deepcopy(raw_database)
    del trimmed["request_id"]
    trimmed["objects"][0].pop("label", None)
    for grasp in trimmed["objects"][0]["grasps"]["rejected"]:
        grasp.pop("focus", None)
        grasp.pop("quality", None)
    trimmed["warnings"] = [
        {"code": "roi_clipped", "message": "m"},
        {"code": "x", "message": "m", "object": 0},
    ]
    db = GraspDatabase.from_dict(trimmed, request_id="from-header")
    assert db.objects[0].label is None
    assert db.request_id == "from-header"
    assert all(g.focus is None and g.quality is None for g in db.objects[0].grasps.rejected)
    assert [w.object for w in db.warnings] == [None, 0]


def test_a_missing_required_field_is_named_by_its_path(raw_database: dict[str, Any]) -> None:
    broken = copy.deepcopy(raw_database)
    del broken["counts"]["valid"]
    with pytest.raises(ResponseShapeError, match=r"database\.counts\.valid"):
        GraspDatabase.from_dict(broken)
    broken = copy.deepcopy(raw_database)
    del broken["objects"][0]["grasps"]["best"][1]["contacts"][2]["cone"]
    with pytest.raises(
        ResponseShapeError, match=r"database\.objects\[0\]\.grasps\.best\[1\]\.contacts\[2\]\.cone"
    ):
        GraspDatabase.from_dict(broken)
    broken = copy.deepcopy(raw_database)
    del broken["best"][0]["object"]
    with pytest.raises(ResponseShapeError, match=r"database\.best\[0\]\.object"):
        GraspDatabase.from_dict(broken)


def test_a_mistyped_field_is_named_by_its_path(raw_database: dict[str, Any]) -> None:
    cases: list[tuple[str, Any, str]] = [
        ("api_version", 1, r"database\.api_version: expected a string"),
        ("objects", "none", r"database\.objects: expected an array"),
    ]
    for key, value, message in cases:
        broken = copy.deepcopy(raw_database)
        broken[key] = value
        with pytest.raises(ResponseShapeError, match=message):
            GraspDatabase.from_dict(broken)
    broken = copy.deepcopy(raw_database)
    broken["objects"][0]["grasps"]["valid"][0]["force_closure"] = 1
    with pytest.raises(ResponseShapeError, match=r"valid\[0\]\.force_closure: expected a boolean"):
        GraspDatabase.from_dict(broken)
    broken = copy.deepcopy(raw_database)
    broken["objects"][0]["segments"][0]["start"] = [1.0, 2.0, 3.0]
    with pytest.raises(
        ResponseShapeError, match=r"objects\[0\]\.segments\[0\]\.start: expected an array of 2"
    ):
        GraspDatabase.from_dict(broken)
    with pytest.raises(ResponseShapeError, match=r"health\.plan_slots: expected an integer"):
        Health.from_dict(
            {"status": "ok", "version": "1", "plans_running": 0, "plans_queued": 0, "plan_slots": True}
        )


def test_results_are_frozen_and_hashable(raw_database: dict[str, Any]) -> None:
    db = GraspDatabase.from_dict(raw_database)
    with pytest.raises(dataclasses.FrozenInstanceError):
        db.api_version = "2"  # type: ignore[misc]
    grasp = db.best[0]
    assert {grasp: "ok"}[grasp] == "ok"
    assert isinstance(db.objects, tuple) and isinstance(db.objects[0].segments, tuple)
    assert isinstance(grasp.contacts, tuple)


@pytest.fixture(scope="module")
def raw_rgbd(url: str) -> dict[str, Any]:
    table = RGBD_SCENES / "table"
    files = {
        "color": ("rgb.png", (table / "rgb.png").read_bytes(), "image/png"),
        "depth": ("depth.png", (table / "depth.png").read_bytes(), "image/png"),
        "camera": (None, (table / "camera.json").read_bytes(), "application/json"),
        "params": (None, b'{"max_valid": 0}', "application/json"),
    }
    response = httpx.post(f"{url}/v1/plan/rgbd", files=files, timeout=60.0)
    assert response.status_code == 200, response.text
    body: dict[str, Any] = response.json()
    return body


SCENE_PART = {
    "camera": {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5},
    "support_plane": {"normal": [0.0, -0.77, -0.64], "offset_m": -0.58, "rms_m": 0.002, "inliers": 90000},
    "objects": [
        {
            "id": 0,
            "centroid_m": [0.01, 0.02, 0.85],
            "height_m": 0.06,
            "top_plane": None,
            "depth_m": 0.84,
            "metres_per_px": 0.0016,
            "major_axis_m": 0.1,
            "minor_axis_m": 0.07,
            "finger_radius_px": 5.0,
            "pixels": 3689,
            "depth_pixels": 3500,
            "coverage": 0.95,
            "grip": "soft",
        },
        {"id": 1, "centroid_m": None, "finger_radius_px": 4.0, "pixels": 12, "depth_pixels": 0},
    ],
}


def test_the_rgbd_answer_reads_its_scene_part_with_every_field_optional(raw_rgbd: dict[str, Any]) -> None:
    plain = RgbdDatabase.from_dict(raw_rgbd)
    assert isinstance(plain, GraspDatabase) and plain.objects
    with_scene = RgbdDatabase.from_dict({**raw_rgbd, "scene": SCENE_PART})
    scene = with_scene.scene
    assert isinstance(scene, SceneInfo)
    assert scene.camera == CameraIntrinsics(fx=525.0, fy=525.0, cx=319.5, cy=239.5)
    plane = Plane(normal=(0.0, -0.77, -0.64), offset_m=-0.58, rms_m=0.002, inliers=90000)
    assert scene.support_plane == plane
    first = scene.object_by_id(0)
    assert first is not None and first.centroid_m == (0.01, 0.02, 0.85) and first.top_plane is None
    assert first.extra == {"grip": "soft"} and first.coverage == 0.95
    assert scene.objects[1] == SceneObject3D(id=1, finger_radius_px=4.0, pixels=12, depth_pixels=0)
    assert scene.object_by_id(7) is None
    # The planar part is the same with or without the scene part; the scene part may be empty.
    assert with_scene.objects == plain.objects and with_scene.best == plain.best
    assert RgbdDatabase.from_dict({**raw_rgbd, "scene": {}}).scene == SceneInfo()
    assert RgbdDatabase.from_dict({**raw_rgbd, "scene": None}).scene is None
    hash(with_scene)


def test_a_mistyped_scene_field_is_named_by_its_path(raw_rgbd: dict[str, Any]) -> None:
    bad = copy.deepcopy(SCENE_PART)
    bad["objects"][0]["centroid_m"] = [0.1, 0.2]  # type: ignore[index]
    with pytest.raises(ResponseShapeError, match=r"database\.scene\.objects\[0\]\.centroid_m"):
        RgbdDatabase.from_dict({**raw_rgbd, "scene": bad})
    with pytest.raises(ResponseShapeError, match=r"database\.scene\.objects\[1\]\.id"):
        RgbdDatabase.from_dict({**raw_rgbd, "scene": {"objects": [{"id": 0}, {"pixels": 3}]}})


def test_the_png_reader_gives_the_size_and_the_pixels_of_a_grey_png() -> None:
    png = rectangle_png(7, 5, (2, 1, 5, 4), value=200)
    assert png_size(png) == (7, 5)
    image = decode_gray(png)
    assert (image.width, image.height, image.bit_depth) == (7, 5, 8)
    assert image.at(2, 1) == 200 and image.at(4, 3) == 200
    assert image.at(1, 1) == 0 and image.at(5, 3) == 0 and image.at(2, 4) == 0
    assert sum(1 for p in image.pixels if p == 200) == 9


def test_the_png_reader_undoes_every_scanline_filter() -> None:
    # Rows filtered by hand with types 1..4 (Sub, Up, Average, Paeth) must read back as written.
    rows = [bytes((17 * x + 31 * y) % 256 for x in range(6)) for y in range(5)]

    def paeth(a: int, b: int, c: int) -> int:
        p = a + b - c
        pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
        return a if pa <= pb and pa <= pc else (b if pb <= pc else c)

    filtered = b""
    previous = bytes(6)
    for y, row in enumerate(rows):
        kind = 1 + y % 4
        out = bytearray()
        for x, value in enumerate(row):
            left = row[x - 1] if x else 0
            up = previous[x]
            up_left = previous[x - 1] if x else 0
            predictor = {1: left, 2: up, 3: (left + up) // 2, 4: paeth(left, up, up_left)}[kind]
            out.append((value - predictor) % 256)
        filtered += bytes([kind]) + bytes(out)
        previous = row

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", 6, 5, 8, 0, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(filtered))
        + chunk(b"IEND", b"")
    )
    assert decode_gray(png).pixels == tuple(b for row in rows for b in row)


def test_the_png_reader_refuses_what_is_not_a_sound_grey_png() -> None:
    good = png_gray8(3, 2, [b"\x01\x02\x03", b"\x04\x05\x06"])
    with pytest.raises(ValueError, match="not a PNG"):
        png_size(b"GIF89a" + bytes(30))
    corrupted = bytearray(good)
    corrupted[20] ^= 0xFF  # inside IHDR: its CRC no longer matches
    with pytest.raises(ValueError, match="CRC"):
        decode_gray(bytes(corrupted))
    with pytest.raises(ValueError):
        decode_gray(good[: len(good) - 12])  # no IEND


def test_media_types_are_sniffed_from_the_magic_numbers() -> None:
    assert sniff_media_type(SPOON_PNG.read_bytes()) == "image/png"
    assert sniff_media_type(SPOON_JPG.read_bytes()) == "image/jpeg"
    assert sniff_media_type(b"BM" + bytes(60)) == "image/bmp"
    assert sniff_media_type(b"II*\x00" + bytes(8)) == "image/tiff"
    assert sniff_media_type(b"MM\x00*" + bytes(8)) == "image/tiff"
    assert sniff_media_type(b"P5\n2 2\n255\n" + bytes(4)) == "image/x-portable-anymap"
    assert sniff_media_type(b"hello") == "application/octet-stream"


def test_retry_after_reads_seconds_and_http_dates() -> None:
    assert _parse_retry_after("2") == 2.0
    assert _parse_retry_after(" 0 ") == 0.0
    assert _parse_retry_after(None) is None
    assert _parse_retry_after("soon") is None
    later = format_datetime(datetime.now(UTC) + timedelta(seconds=30), usegmt=True)
    seconds = _parse_retry_after(later)
    # The date has whole seconds: 30 s ahead, minus up to one second of truncation and the test.
    assert seconds is not None and 28.0 <= seconds <= 30.0
    past = format_datetime(datetime.now(UTC) - timedelta(seconds=30), usegmt=True)
    assert _parse_retry_after(past) == 0.0
