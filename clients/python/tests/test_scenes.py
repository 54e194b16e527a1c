"""Scenes of several objects through the client against the real server (issue 14): the objects
list and the scene's best, ``objects=largest``, ``at``, ``max_objects``, ``border_objects``, label
masks and the ``background`` part, on pictures drawn here with known answers."""

from __future__ import annotations

import math

import pytest
from checks import check_database
from imaging import THREE_BOXES, boxes_png, rectangle_png, three_boxes_png
from drive import client_fixture
from support import SPOON_PNG

from graspd_client import Client, GraspdError


client = client_fixture(timeout=60.0, retries=0)


def box_area(box: tuple[int, int, int, int]) -> float:
    x0, y0, x1, y1 = box
    return float((x1 - x0) * (y1 - y0))


def test_three_separated_rectangles_are_three_objects_numbered_by_area(client: Client) -> None:
    db = client.plan(three_boxes_png(), best=4)
    check_database(db)
    assert db.counts.objects_found == db.counts.objects_planned == 3
    assert [o.id for o in db.objects] == [0, 1, 2]
    # Each object is its rectangle: box exact, area up to the corner pixels the low-pass rounds off
    # (at most 2 per corner), centre to 1e-9 px (the rounding is symmetric).
    for o, box in zip(db.objects, THREE_BOXES, strict=True):
        assert box_area(box) - 8.0 <= o.area_px <= box_area(box)
        assert o.bbox == box
        x0, y0, x1, y1 = box
        assert math.dist(o.centroid, ((x0 + x1) / 2, (y0 + y1) / 2)) < 1e-9
        assert o.counts.segments == 4 and o.counts.valid > 0
    assert len(db.best) == 4
    # The scene's best names the objects it grasps; every contact lies on that object's box edge
    # (to 0.5 px: the polygon's sides are fitted through the blurred boundary, whose corners round).
    for g in db.best:
        x0, y0, x1, y1 = THREE_BOXES[g.object]
        for c in g.contacts:
            px, py = c.point
            on_edge = min(abs(px - x0), abs(px - x1), abs(py - y0), abs(py - y1))
            assert x0 - 0.5 <= px <= x1 + 0.5 and y0 - 0.5 <= py <= y1 + 0.5
            assert on_edge < 0.5, f"contact {c.point} is not on the edge of object {g.object}"


def test_objects_largest_plans_only_object_0_with_the_same_id_and_grasps(client: Client) -> None:
    every = client.plan(three_boxes_png())
    largest = client.plan(three_boxes_png(), objects="largest")
    check_database(largest)
    assert largest.params.objects == "largest"
    assert [o.id for o in largest.objects] == [0]
    assert largest.counts.objects_found == 3 and largest.counts.objects_planned == 1
    assert largest.objects[0] == every.objects[0]
    assert all(g.object == 0 for g in largest.best)


def test_at_plans_the_object_under_the_pixel_keeping_its_scene_id(client: Client) -> None:
    every = client.plan(three_boxes_png())
    db = client.plan(three_boxes_png(), at=(120, 125))  # inside the smallest rectangle
    check_database(db)
    assert db.params.at == (120, 125)
    assert [o.id for o in db.objects] == [2]
    assert db.objects[0] == every.objects[2]
    assert db.best and all(g.object == 2 for g in db.best)
    # The multipart params part spells it as a JSON array: the same answer.
    form = client.plan(three_boxes_png(), multipart=True, params={"at": [120, 125]})
    assert form.objects == db.objects


def test_at_on_the_background_is_200_with_no_object_and_a_warning(client: Client) -> None:
    db = client.plan(three_boxes_png(), at=(5, 150))
    assert db.objects == () and db.best == ()
    assert db.counts.objects_found == 3 and db.counts.objects_planned == 0
    assert "no_object_at" in db.warning_codes


def test_at_outside_the_image_is_422_at_outside_image(client: Client) -> None:
    with pytest.raises(GraspdError) as info:
        client.plan(three_boxes_png(), at=(240, 10))
    assert (info.value.status, info.value.code) == (422, "at_outside_image")
    assert "240" in info.value.detail


def test_max_objects_keeps_the_largest_with_a_warning(client: Client) -> None:
    db = client.plan(three_boxes_png(), max_objects=2)
    check_database(db)
    assert db.params.max_objects == 2
    assert [o.id for o in db.objects] == [0, 1]
    assert db.counts.objects_found == 3
    assert "max_objects_reached" in db.warning_codes


def test_the_surface_scale_and_the_split_are_echoed_in_params(client: Client) -> None:
    db = client.plan(three_boxes_png())
    assert (db.params.split_touching, db.params.surface_scale_px) == ("on", None)
    chosen = client.plan(three_boxes_png(), split_touching="off", surface_scale_px=90)
    check_database(chosen)
    assert (chosen.params.split_touching, chosen.params.surface_scale_px) == ("off", 90.0)
    assert "split_touching" not in chosen.params.extra


def test_a_segmented_object_touching_the_border_is_background_unless_kept(client: Client) -> None:
    # A rectangle cut by the left edge and one well inside.
    png = boxes_png(200, 120, [((0, 20, 50, 70), 255), ((100, 30, 160, 90), 255)])
    dropped = client.plan(png)
    check_database(dropped)
    assert dropped.params.border_objects == "drop"
    assert dropped.counts.border_dropped == 1
    assert [o.bbox for o in dropped.objects] == [(100, 30, 160, 90)]
    kept = client.plan(png, border_objects="keep")
    check_database(kept)
    assert kept.counts.border_dropped == 0
    assert sorted(o.bbox for o in kept.objects) == [(0, 20, 50, 70), (100, 30, 160, 90)]
    assert any(w.code == "object_touches_border" and w.object is not None for w in kept.warnings)


def test_a_label_mask_makes_one_object_per_value_with_its_label(client: Client) -> None:
    # Two touching rectangles, told apart only by their labels (a cell's own instance detector).
    mask = boxes_png(256, 256, [((40, 60, 120, 160), 7), ((120, 60, 170, 160), 9)])
    db = client.plan(SPOON_PNG, mask=mask, best=2)
    check_database(db)
    by_label = {o.label: o for o in db.objects}
    assert set(by_label) == {7, 9}
    assert by_label[7].area_px == 8000.0 and by_label[7].bbox == (40, 60, 120, 160)
    assert by_label[9].area_px == 5000.0 and by_label[9].bbox == (120, 60, 170, 160)
    # Numbered by area: the larger label is object 0.
    assert by_label[7].id == 0 and by_label[9].id == 1


def test_a_label_in_two_pieces_keeps_its_largest_with_a_warning(client: Client) -> None:
    mask = boxes_png(128, 128, [((10, 10, 60, 60), 3), ((80, 80, 100, 100), 3)])
    db = client.plan(rectangle_png(128, 128, (0, 0, 0, 0)), mask=mask)
    assert [(o.label, o.bbox) for o in db.objects] == [(3, (10, 10, 60, 60))]
    assert "label_split" in db.warning_codes


def test_a_background_part_is_sent_and_checked_for_size(client: Client) -> None:
    empty = rectangle_png(240, 160, (0, 0, 0, 0))
    db = client.plan(three_boxes_png(), background=empty)
    check_database(db)
    assert db.counts.objects_found == 3
    with pytest.raises(GraspdError) as info:
        client.plan(three_boxes_png(), background=rectangle_png(200, 160, (0, 0, 0, 0)))
    assert (info.value.status, info.value.code) == (422, "background_size_mismatch")
    assert "200" in info.value.detail and "240" in info.value.detail


def test_the_overlay_of_a_scene_takes_the_background_and_at_too(client: Client) -> None:
    empty = rectangle_png(240, 160, (0, 0, 0, 0))
    overlay = client.plan_overlay(three_boxes_png(), background=empty, at=(60, 50))
    assert overlay.width > 240 and overlay.height >= 160
