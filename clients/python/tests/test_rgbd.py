"""/v1/plan/rgbd through the client, on the rendered RGB-D scenes committed in
tests/data/rgbd_scenes (a table with boxes and cylinders, a touching group, a tote; sensor-like
depth noise and holes): the objects standing on the support plane planned, each scene-level best
grasp on a labelled part and lifted to 3-D, the scene part typed, the camera given in each accepted
form, and the RGB-D parameters sent."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from checks import check_database
from drive import client_fixture
from support import RGBD_SCENES

from graspd_client import CameraIntrinsics, Client, GrayImage, RgbdDatabase, decode_gray

SCENES = ("table", "touching", "tote")


client = client_fixture(timeout=60.0)


def frame(name: str) -> tuple[Path, Path, Path]:
    d = RGBD_SCENES / name
    return d / "rgb.png", d / "depth.png", d / "camera.json"


def labelled_near(labels: GrayImage, x: float, y: float, radius_px: int) -> bool:
    """Whether a labelled (part) pixel lies within ``radius_px`` of (x, y)."""
    cx, cy = int(x), int(y)
    return any(
        labels.at(i, j) != 0
        for j in range(max(0, cy - radius_px), min(labels.height, cy + radius_px + 1))
        for i in range(max(0, cx - radius_px), min(labels.width, cx + radius_px + 1))
    )


@pytest.mark.parametrize("name", SCENES)
def test_each_rendered_scene_plans_parts_and_every_best_grasp_lies_on_a_labelled_part(
    client: Client, name: str
) -> None:
    color, depth, camera = frame(name)
    db = client.plan_rgbd(color, depth, camera, best=3, max_valid=0, request_id=f"rgbd-{name}")
    assert isinstance(db, RgbdDatabase)
    assert db.request_id == f"rgbd-{name}"
    assert (db.image.width, db.image.height) == (640, 480)
    check_database(db)
    assert db.objects and db.best, db.warning_codes
    labels = decode_gray((RGBD_SCENES / name / "labels.png").read_bytes())
    for g in db.best:
        owner = db.object_by_id(g.object)
        assert owner is not None
        # On a part, not on the table or a tote's wall: its object's centre of mass, and each
        # contact within 2 px of a part's pixel (contacts sit on the outline).
        assert labels.at(int(owner.centroid[0]), int(owner.centroid[1])) != 0, (name, owner.id)
        for c in g.contacts:
            assert labelled_near(labels, c.point[0], c.point[1], 2), (name, g.object, c.point)
    # The scene part: the camera sent, the support plane facing the camera, every planned object
    # in 3-D in front of it and standing on the plane (its height at least min_height_m = 1 cm).
    scene = db.scene
    assert scene is not None
    assert scene.camera == CameraIntrinsics.from_dict(json.loads(camera.read_text()))
    assert scene.support_plane is not None and scene.support_plane.normal[2] < 0
    for o in db.objects:
        solid = scene.object_by_id(o.id)
        assert solid is not None and solid.centroid_m is not None, (name, o.id)
        assert solid.height_m is not None and solid.height_m >= 0.01, (name, o.id, solid.height_m)
        assert 0.3 < solid.centroid_m[2] < 1.5, (name, o.id, solid.centroid_m)
    # Lifted grasps: unit approach, 3-D contacts 0.3 to 1.5 m in front of the camera.
    for g in db.best:
        assert g.approach is not None and abs(math.hypot(*g.approach) - 1.0) < 1e-9
        for c in g.contacts:
            assert c.point_m is not None and c.normal is not None and 0.3 < c.point_m[2] < 1.5


def test_the_camera_as_intrinsics_mapping_text_path_or_camera_info_gives_the_same_plan(
    client: Client,
) -> None:
    color, depth, camera = frame("table")
    k = json.loads(camera.read_text())
    reference = client.plan_rgbd(color, depth, camera, max_valid=0)
    camera_info = {"K": [k["fx"], 0.0, k["cx"], 0.0, k["fy"], k["cy"], 0.0, 0.0, 1.0], "width": 640}
    for given in (CameraIntrinsics.from_dict(k), k, camera.read_text(), camera.read_bytes(), camera_info):
        db = client.plan_rgbd(color, depth, given, max_valid=0)
        assert db.objects == reference.objects and db.best == reference.best, type(given)


def test_the_depth_scale_is_sent_a_tenth_of_a_millimetre_flattens_the_parts_under_min_height(
    client: Client,
) -> None:
    color, depth, camera = frame("table")
    millimetres = client.plan_rgbd(color, depth, camera, max_valid=0)
    explicit = client.plan_rgbd(color, depth, camera, params={"depth_scale_m": 0.001}, max_valid=0)
    assert explicit.objects == millimetres.objects
    # Read as 0.1 mm units the parts (4 to 11 cm tall) stand 4 to 11 mm high: the 11 mm can and the
    # 9 mm box are the only ones left above min_height_m = 1 cm, or none at 2 cm.
    tenth = client.plan_rgbd(color, depth, camera, depth_scale_m=0.0001, max_valid=0)
    assert len(tenth.objects) < len(millimetres.objects)
    none = client.plan_rgbd(color, depth, camera, depth_scale_m=0.0001, min_height_m=0.02, max_valid=0)
    assert none.objects == () and none.best == ()


def test_the_empty_scenes_depth_takes_out_what_it_holds(client: Client) -> None:
    color, depth, camera = frame("table")
    alone = client.plan_rgbd(color, depth, camera, max_valid=0)
    assert alone.objects
    # Against itself as the empty scene nothing stands in front: every part is a fixture.
    against_itself = client.plan_rgbd(color, depth, camera, background=depth, max_valid=0)
    assert against_itself.objects == () and against_itself.best == ()
    # The support plane is still the table's.
    assert against_itself.scene is not None and against_itself.scene.support_plane is not None


def test_at_plans_only_the_object_under_the_pixel(client: Client) -> None:
    color, depth, camera = frame("table")
    scene = client.plan_rgbd(color, depth, camera, max_valid=0)
    target = scene.objects[-1]
    x, y = (int(v) for v in target.centroid)
    db = client.plan_rgbd(color, depth, camera, at=(x, y), max_valid=0)
    assert [o.id for o in db.objects] == [target.id]
    assert db.params.at == (x, y)
    assert all(g.object == target.id for g in db.best)


def test_the_overlay_is_a_png_of_the_colour_image_with_its_legend(client: Client) -> None:
    color, depth, camera = frame("tote")
    png = client.plan_rgbd_overlay(color, depth, camera, best=2, request_id="rgbd-overlay")
    assert png.request_id == "rgbd-overlay"
    assert png.width >= 640 and png.height >= 480


def test_two_finger_grasps_in_3d_carry_their_jaw_pose(client: Client) -> None:
    color, depth, camera = frame("table")
    db = client.plan_rgbd(color, depth, camera, fingers=2, max_opening_m=0.12, best=3, max_valid=0)
    assert db.counts.pairs > 0 and len(db.best) == 3
    for g in db.best:
        assert len(g.contacts) == 2 and g.jaws is not None
        pa, pb = (c.point_m for c in g.contacts)
        assert pa is not None and pb is not None
        # The pose is the contacts' (tolerance 1e-9 m): their midpoint, distance and direction.
        assert abs(g.jaws.opening_m - math.dist(pa, pb)) < 1e-9
        assert math.dist(g.jaws.center_m, tuple((x + y) / 2 for x, y in zip(pa, pb))) < 1e-9
        assert abs(math.hypot(*g.jaws.closing_axis) - 1.0) < 1e-9
    check_database(db)
