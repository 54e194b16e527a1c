"""/v1/plan/stereo and /v1/disparity through the client: a rendered pair with a known answer (always
available), and a real Middlebury pair when the shared data is present (skipped with the reason
otherwise; under CI=true a missing pair fails instead)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
from imaging import CAL, HEIGHT, WIDTH, Scene, distance, middlebury_text
from drive import client_fixture
from support import REPO

from graspd_client import Calibration, Client, StereoDatabase, decode_gray, png_size

MIDDLEBURY = Path(
    os.environ.get("GRASPD_STEREO_DATA", REPO.parent / "shared" / "data" / "stereo_middeval3_q")
)


client = client_fixture(timeout=60.0)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


@pytest.fixture(scope="module")
def pair(scene: Scene) -> tuple[bytes, bytes]:
    return scene.render(0.0), scene.render(CAL["baseline_m"])


def check_3d(db: StereoDatabase, scene: Scene) -> None:
    # Stereo plans one object (the largest): the rectangle.
    assert db.api_version == "2" and len(db.objects) == 1 and db.stereo.depth_m is not None
    obj = db.objects[0]
    truth = scene.true_point(*obj.centroid)
    assert abs(db.stereo.depth_m - truth[2]) < 0.01 * truth[2], (db.stereo.depth_m, truth)
    assert db.stereo.plane is not None
    assert db.best and obj.grasps.best
    assert all(g.object == obj.id for g in db.best)
    for grasp in (*db.best, *obj.grasps.best):
        assert grasp.approach is not None
        assert abs(math.hypot(*grasp.approach) - 1.0) < 1e-9
        for contact in grasp.contacts:
            assert contact.point_m is not None and contact.normal is not None
            error_m = distance(contact.point_m, scene.true_point(*contact.point))
            assert error_m < 0.002, f"contact {contact.point} is {error_m} m off (tolerance 2 mm)"


def test_a_rendered_pair_plans_contacts_within_2_mm_of_the_truth(
    client: Client, scene: Scene, pair: tuple[bytes, bytes]
) -> None:
    left, right = pair
    db = client.plan_stereo(
        left, right, Calibration.from_dict(CAL), num_disparities=96, request_id="stereo-1"
    )
    assert isinstance(db, StereoDatabase)
    assert db.request_id == "stereo-1"
    assert db.stereo.calibration == Calibration.from_dict(CAL)
    assert db.stereo.params.disparity.num_disparities == 96
    assert db.stereo.coverage > 0.9
    check_3d(db, scene)


def test_the_middlebury_text_calibration_gives_the_same_plan_as_the_json_one(
    client: Client, pair: tuple[bytes, bytes]
) -> None:
    left, right = pair
    as_json = client.plan_stereo(left, right, CAL, num_disparities=96)
    as_text = client.plan_stereo(left, right, middlebury_text(), num_disparities=96)
    assert as_text.stereo.calibration == as_json.stereo.calibration
    assert as_text.stereo.plane == as_json.stereo.plane
    assert as_text.objects == as_json.objects and as_text.best == as_json.best


def test_a_metric_finger_radius_is_converted_at_the_objects_depth(
    client: Client, pair: tuple[bytes, bytes]
) -> None:
    left, right = pair
    db = client.plan_stereo(left, right, CAL, num_disparities=96, finger_radius_m=0.008, best=2)
    assert db.stereo.params.finger_radius_m == 0.008
    # The depth parameters and the lift stage's time come through typed, not in extra.
    params = db.stereo.params
    assert 0.0 <= params.min_height_m < params.max_height_m and params.max_opening_m is None
    assert db.timings_ms.lift is not None and db.timings_ms.lift >= 0.0
    assert "lift" not in db.timings_ms.extra and "min_height_m" not in params.extra
    assert db.stereo.metres_per_px is not None
    assert abs(db.stereo.finger_radius_px - 0.008 / db.stereo.metres_per_px) < 1e-6
    assert db.params.best == 2 and len(db.best) == 2


def test_the_stereo_overlay_holds_the_left_image_at_its_size(
    client: Client, pair: tuple[bytes, bytes]
) -> None:
    left, right = pair
    overlay = client.plan_stereo_overlay(left, right, CAL, num_disparities=96)
    width, height = png_size(overlay)
    assert width > WIDTH and height >= HEIGHT


def test_the_disparity_map_has_the_left_images_size_and_the_scenes_disparities(
    client: Client, pair: tuple[bytes, bytes]
) -> None:
    left, right = pair
    disparity = client.disparity_map(left, right, num_disparities=96)
    assert (disparity.width, disparity.height) == (WIDTH, HEIGHT)
    # The optical axis meets the rectangle at its centre, 0.7 m away; the corner sees the
    # background at 1.0 m: d = fx B / Z, to a pixel.
    centre = disparity.disparity(160, 120)
    corner = disparity.disparity(5, 5)
    assert centre is not None and abs(centre - 500.0 * 0.1 / 0.7) < 1.0
    assert corner is not None and abs(corner - 500.0 * 0.1 / 1.0) < 1.0


def test_the_colour_disparity_picture_is_as_wide_as_the_image_with_a_scale_bar_below(
    client: Client, pair: tuple[bytes, bytes]
) -> None:
    left, right = pair
    colour = client.disparity(left, right, color=True, num_disparities=96)
    width, height = png_size(colour)
    assert width == WIDTH and height > HEIGHT


def middlebury(name: str) -> Path:
    folder = MIDDLEBURY / name
    if not (folder / "im0.png").is_file():
        reason = f"the Middlebury pair {folder} is absent (set GRASPD_STEREO_DATA)"
        if os.environ.get("CI") == "true":
            pytest.fail(f"{reason}; with CI=true the real-image tests run instead of being skipped")
        pytest.skip(reason)
    return folder


def test_a_middlebury_pair_keeps_its_bad_2_under_the_committed_threshold(client: Client) -> None:
    folder = middlebury("ArtL")
    disparity = client.disparity_map(folder / "im0.png", folder / "im1.png", num_disparities=64)
    gt = decode_gray((folder / "disp0GT_x256.png").read_bytes())
    nonocc = decode_gray((folder / "mask0nocc.png").read_bytes())
    assert (disparity.width, disparity.height) == (gt.width, gt.height) == (347, 277)
    total = bad = 0
    for i, (g, m) in enumerate(zip(gt.pixels, nonocc.pixels, strict=True)):
        if m != 255 or g == 0:
            continue
        total += 1
        d = disparity.values_x256[i]
        if d == 0 or abs(d - g) / 256.0 > 2.0:
            bad += 1
    bad_pct = 100.0 * bad / total
    # tests/stereo/middlebury.rs commits 11.6 % for ArtL (10.59 % measured).
    assert bad_pct <= 11.6, f"bad-2.0 {bad_pct:.2f} %"


def test_a_middlebury_calib_txt_file_is_read_and_parsed_by_the_server(client: Client) -> None:
    folder = middlebury("ArtL")
    db = client.plan_stereo(folder / "im0.png", folder / "im1.png", folder / "calib.txt", num_disparities=64)
    assert db.stereo.calibration.fx == 935.0
    assert db.stereo.calibration.baseline_m == pytest.approx(0.160, abs=1e-12)
    assert db.stereo.calibration.doffs_px == 50.0
    assert (db.image.width, db.image.height) == (347, 277)
