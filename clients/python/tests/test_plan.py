"""/v1/plan through the client against the real server: real MPEG-7 silhouettes as PNG and JPEG, the
raw body with query parameters and the multipart form with mask and params, the overlay picture."""

from __future__ import annotations

import asyncio
import io
import json
import math
import re
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import pytest
from checks import check_database
from imaging import rectangle_png
from drive import AsyncDriven, client_fixture
from support import HAMMER_PNG, IMAGES, REPO, SPOON_JPG, SPOON_PNG

from graspd_client import Client, Counts, PlanParams, SceneCounts, SceneGrasp, png_size


client = client_fixture(timeout=60.0)


def test_a_png_silhouette_plans_into_a_typed_database_of_force_closure_grasps(client: Client) -> None:
    db = client.plan(SPOON_PNG)
    assert (db.image.width, db.image.height) == (256, 256)
    assert [o.id for o in db.objects] == [0] and db.counts.objects_found == 1
    spoon = db.objects[0]
    assert spoon.area_px > 1000 and spoon.label is None
    assert db.counts.valid > 0 and len(db.best) == 5 and len(spoon.grasps.best) == 5
    assert all(g.object == 0 for g in db.best)
    assert db.request_id is not None and re.fullmatch(r"[0-9a-f]{32}", db.request_id)
    assert db.timings_ms.total >= db.timings_ms.planning >= 0.0
    assert db.timings_ms.lift is None  # a picture alone: no 3-D stage
    check_database(db)


def test_the_same_silhouette_as_jpeg_gives_the_same_object_within_jpeg_noise(client: Client) -> None:
    png = client.plan(SPOON_PNG)
    jpeg = client.plan(SPOON_JPG)
    assert (jpeg.image.width, jpeg.image.height) == (png.image.width, png.image.height)
    assert len(png.objects) == len(jpeg.objects) == 1
    p, j = png.objects[0], jpeg.objects[0]
    # Blur + Otsu absorb the compression noise: the area agrees to 2 %, the centroid to 1 px.
    assert abs(j.area_px - p.area_px) <= 0.02 * p.area_px
    assert math.dist(j.centroid, p.centroid) < 1.0
    assert jpeg.counts.valid > 0
    check_database(jpeg)


def test_query_parameters_reach_the_planner_and_come_back_in_the_params_echo(client: Client) -> None:
    db = client.plan(HAMMER_PNG, friction=0.4, best=3, rank_by="robustness", finger_radius_px=5)
    assert db.params.friction == 0.4
    assert db.params.best == 3 and len(db.best) == 3
    assert db.params.rank_by == "robustness"
    assert db.params.finger_radius_px == 5.0
    for grasp in db.objects[0].grasps.valid:
        assert grasp.quality is not None
        assert grasp.quality.score == grasp.quality.min_independent_range_px
    check_database(db)


def test_multipart_with_a_mask_plans_the_mask_not_the_image(client: Client) -> None:
    # The mask (a 100 x 60 rectangle) replaces the segmentation of the spoon picture: the object
    # is exactly the rectangle, and the params part is applied.
    mask = rectangle_png(256, 256, (50, 80, 150, 140))
    db = client.plan(SPOON_PNG, mask=mask, friction=0.3, best=2, max_rejected=0)
    assert len(db.objects) == 1
    rectangle = db.objects[0]
    assert rectangle.area_px == 6000.0
    assert rectangle.bbox == (50, 80, 150, 140)
    # A binary mask is one object; its label is the mask's value.
    assert rectangle.label == 255
    assert rectangle.counts.segments == 4
    assert db.params.friction == 0.3 and db.params.best == 2 and db.params.max_rejected == 0
    assert rectangle.grasps.rejected == () and rectangle.counts.rejected_listed == 0
    check_database(db)


def test_multipart_without_a_mask_plans_exactly_as_the_raw_body(client: Client) -> None:
    params = {"friction": 0.35, "best": 4, "roi": (0, 0, 200, 256), "max_rejected": 10}
    raw = client.plan(SPOON_PNG, params=params)
    form = client.plan(SPOON_PNG, multipart=True, params=params)
    assert raw.params == form.params
    assert raw.params.roi == (0, 0, 200, 256)
    assert raw.objects == form.objects and raw.best == form.best
    assert raw.request_id != form.request_id


def test_bytes_paths_and_file_objects_are_the_same_image(client: Client) -> None:
    data = SPOON_PNG.read_bytes()
    by_path = client.plan(SPOON_PNG, best=1)
    by_str = client.plan(str(SPOON_PNG), best=1)
    by_bytes = client.plan(data, best=1)
    with SPOON_PNG.open("rb") as f:
        by_file = client.plan(f, best=1)
    by_buffer = client.plan(io.BytesIO(data), best=1, multipart=True)
    for db in (by_str, by_bytes, by_file, by_buffer):
        assert db.objects == by_path.objects
        assert db.best == by_path.best


def test_a_parameter_set_to_none_is_not_sent_and_keeps_the_servers_default(client: Client) -> None:
    db = client.plan(SPOON_PNG, params={"max_hand_span_px": None, "friction": 0.45}, best=None)
    assert db.params.max_hand_span_px is None
    assert db.params.best == 5 and db.params.friction == 0.45


def test_a_request_id_is_sent_and_comes_back_in_the_database(client: Client) -> None:
    db = client.plan(SPOON_PNG, best=1, request_id="cell-7:frame-0042")
    assert db.request_id == "cell-7:frame-0042"


def test_an_image_without_an_object_is_an_empty_database_with_a_warning(client: Client) -> None:
    black = rectangle_png(64, 64, (0, 0, 0, 0))
    db = client.plan(black)
    assert db.objects == () and db.best == ()
    assert db.counts.objects_found == 0 and db.counts.valid == 0
    assert "no_object_found" in db.warning_codes


def test_the_overlay_is_a_png_of_the_image_with_the_legend_beside_it(client: Client) -> None:
    for path in (SPOON_PNG, HAMMER_PNG):
        width, height = png_size(path.read_bytes())
        overlay = client.plan_overlay(path, friction=0.4)
        assert bytes(overlay[:8]) == b"\x89PNG\r\n\x1a\n"
        # The image at its size, the legend panel to its right.
        overlay_width, overlay_height = png_size(overlay)
        assert overlay_width > width and overlay_height >= height
        assert (overlay.width, overlay.height) == (overlay_width, overlay_height)
        assert overlay.request_id is not None


def test_the_overlay_of_a_masked_multipart_plan_holds_the_image(client: Client) -> None:
    mask = rectangle_png(256, 256, (30, 40, 200, 120))
    overlay = client.plan_overlay(SPOON_PNG, mask=mask, best=1, request_id="overlay-1")
    width, height = png_size(overlay)
    assert width > 256 and height >= 256
    assert overlay.request_id == "overlay-1"


def test_the_jpeg_overlay_holds_the_jpeg_at_its_size(client: Client) -> None:
    overlay = client.plan_overlay(SPOON_JPG)
    assert overlay.width > 256 and overlay.height >= 256


@pytest.mark.parametrize("name", ["hammer", "spoon", "wrench", "bracket_notch", "ring", "l_bracket"])
def test_the_typed_database_matches_the_repositorys_reviewed_golden_file(client: Client, name: str) -> None:
    golden = json.loads((REPO / "tests" / "data" / "golden" / f"{name}.json").read_text())
    db = client.plan(IMAGES / f"{name}.png")
    assert db.counts == SceneCounts.from_dict(golden["counts"])
    assert [o.counts for o in db.objects] == [Counts.from_dict(o["counts"]) for o in golden["objects"]]
    assert db.params == PlanParams.from_dict(golden["params"])
    assert db.warning_codes == tuple(w["code"] for w in golden["warnings"])
    # Golden numbers hold to 1e-6 absolute (tests/pipeline/golden.rs).
    expected = [SceneGrasp.from_dict(g) for g in golden["best"]]
    assert [(g.object, g.id) for g in db.best] == [(g.object, g.id) for g in expected]
    for got, want in zip(db.best, expected, strict=True):
        assert got.quality is not None and want.quality is not None
        assert abs(got.quality.epsilon_l1 - want.quality.epsilon_l1) < 1e-6
        for a, b in zip(got.contacts, want.contacts, strict=True):
            assert a.region == b.region
            assert math.dist(a.point, b.point) < 1e-6


def test_one_client_shared_by_four_threads_or_eight_tasks_gets_the_same_answers(client: Client) -> None:
    expected = client.plan(HAMMER_PNG, best=2)
    if isinstance(client, AsyncDriven):
        shared = client.client

        async def eight_at_once() -> list[Any]:
            calls = (shared.plan(HAMMER_PNG, best=2, request_id=f"t-{i}") for i in range(8))
            return list(await asyncio.gather(*calls))

        results = client.run(eight_at_once())
    else:
        with ThreadPoolExecutor(max_workers=4) as pool:
            results = list(pool.map(lambda i: client.plan(HAMMER_PNG, best=2, request_id=f"t-{i}"), range(8)))
    assert [db.request_id for db in results] == [f"t-{i}" for i in range(8)]
    assert all(db.objects == expected.objects and db.best == expected.best for db in results)


def test_max_valid_lists_the_first_valid_grasps_and_counts_them_all(client: Client) -> None:
    full = client.plan(SPOON_PNG)
    few = client.plan(SPOON_PNG, max_valid=2)
    assert few.params.max_valid == 2 and full.params.max_valid is None
    f, w = few.objects[0], full.objects[0]
    assert f.counts.valid == w.counts.valid and f.counts.valid_listed == 2
    assert f.grasps.valid == w.grasps.valid[:2]
    assert f.grasps.best == w.grasps.best and few.best == full.best
    check_database(few)


def test_max_valid_0_with_epsilon_ranking_lists_only_the_best_with_their_ranges(client: Client) -> None:
    # What a cell that reads only `best` asks for (the agent's request): counts stay exact, and the
    # listed grasps keep their independent ranges.
    full = client.plan(HAMMER_PNG, rank_by="epsilon")
    lean = client.plan(HAMMER_PNG, rank_by="epsilon", max_valid=0, max_rejected=0)
    assert lean.counts == full.counts
    assert lean.objects[0].grasps.valid == () and lean.objects[0].grasps.rejected == ()
    assert [g.id for g in lean.best] == [g.id for g in full.best]
    for got, want in zip(lean.best, full.best, strict=True):
        assert got.quality is not None and want.quality is not None
        assert abs(got.quality.epsilon_l1 - want.quality.epsilon_l1) < 1e-9
        for a, b in zip(got.contacts, want.contacts, strict=True):
            assert a.independent_range_px is not None and b.independent_range_px is not None
            assert math.dist(a.independent_range_px, b.independent_range_px) < 1e-9
    check_database(lean)


def test_two_fingers_plan_pairs_of_regions_with_two_contacts_each(client: Client) -> None:
    db = client.plan(IMAGES / "bracket_notch.png", fingers=2, max_rejected=1000)
    assert db.params.fingers == 2
    assert db.counts.pairs > 0 and db.counts.triplets == 0
    bracket = db.objects[0]
    assert bracket.counts.pairs == len(bracket.regions) * (len(bracket.regions) - 1) // 2
    assert set(bracket.counts.rejected_by_reason) <= {
        "not_antipodal",
        "no_force_closure",
        "opening_exceeded",
        "fingers_too_close",
        "jaw_collision",
    }
    for g in bracket.grasps.valid:
        a, b = g.contacts
        # The focus of a pair is its contacts' midpoint (tolerance 1e-9 px).
        assert g.focus is not None
        assert math.dist(g.focus, ((a.point[0] + b.point[0]) / 2, (a.point[1] + b.point[1]) / 2)) < 1e-9
    check_database(db)
