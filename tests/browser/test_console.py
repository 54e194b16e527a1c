"""The console in a real headless Chromium against the release server: the page and its policy,
a plan drawn (DOM and screenshot structure), hover and pin, lists and why a triplet was rejected,
a parameter changed and planned again, copy as curl run with real curl, downloads, keys, the
RGB-D and stereo modes, the status panel.

``GRASPD_CONSOLE_SCREENSHOTS=DIR`` also saves the README's screenshots there
(console-silhouette.png, console-scene.png).
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import urllib.request
from pathlib import Path
from typing import Any

import pytest
from conftest import KEY, REPO, Server
from PIL import Image
from playwright.sync_api import Page, expect

IMAGES = REPO / "tests" / "data" / "images"
WRENCH = IMAGES / "wrench.png"
SCENE = REPO / "tests" / "data" / "scenes" / "ten_objects" / "rgb.png"
RGBD = REPO / "tests" / "data" / "rgbd_scenes" / "table"
STEREO = REPO / "tests" / "data" / "stereo_scenes" / "table"


def open_console(page: Page, url: str) -> None:
    page.goto(url + "/console")
    expect(page.locator("body")).to_have_attribute("data-state", "ready")


def plan(page: Page, state: str = "done") -> None:
    page.evaluate("document.body.dataset.state = 'asked'")
    page.click("#plan-button")
    expect(page.locator("body")).to_have_attribute("data-state", state, timeout=30_000)


def plan_wrench(page: Page, url: str) -> dict[str, Any]:
    """Open the console, plan the wrench with the default parameters, and return its database."""
    open_console(page, url)
    page.set_input_files("#part-image", str(WRENCH))
    plan(page)
    return downloaded_json(page)


def set_param(page: Page, name: str, value: str) -> None:
    """Type or choose a parameter's value, whichever field the document made for it."""
    field = page.locator(f"#param-{name}")
    if field.evaluate("f => f.tagName") == "SELECT":
        field.select_option(value)
    else:
        field.fill(value)


def downloaded_json(page: Page) -> dict[str, Any]:
    with page.expect_download() as d:
        page.click("#download-json")
    return json.loads(Path(d.value.path()).read_text())


def without_run(value: Any) -> Any:
    """A database without what changes from run to run: request ids and timings, at any depth."""
    if isinstance(value, dict):
        return {k: without_run(v) for k, v in value.items() if k not in ("request_id", "timings_ms")}
    if isinstance(value, list):
        return [without_run(v) for v in value]
    return value


def test_page_and_its_files_are_served_with_a_strict_policy(server: Server) -> None:
    for path in ["/", "/console", "/console/main.js", "/console/console.css"]:
        with urllib.request.urlopen(server.url + path) as r:
            policy = r.headers["Content-Security-Policy"]
            assert r.status == 200
            assert "default-src 'self'" in policy and "connect-src 'self'" in policy, policy
            assert r.headers["X-Content-Type-Options"] == "nosniff"
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(server.url + "/console/secrets.js")
    assert e.value.code == 404


def test_parameters_form_is_the_openapi_document(page: Page, server: Server) -> None:
    with urllib.request.urlopen(server.url + "/openapi.json") as r:
        doc = json.load(r)
    open_console(page, server.url)
    for mode, path in [("plan", "/v1/plan"), ("rgbd", "/v1/plan/rgbd"), ("stereo", "/v1/plan/stereo")]:
        page.click(f"#modes [data-mode={mode}]")
        documented = [p for p in doc["paths"][path]["post"]["parameters"] if "x-graspd-value" in p]
        names = page.eval_on_selector_all("#params [name]", "fields => fields.map(f => f.name)")
        assert names == [p["name"] for p in documented]
        for p in documented:
            value = p["x-graspd-value"]
            field = page.locator(f"#param-{p['name']}")
            assert field.get_attribute("title") == p["description"]
            if "enum" in value:
                options = field.locator("option").evaluate_all("os => os.map(o => o.value)")
                assert options == [""] + [str(v) for v in value["enum"]]
            elif value["type"] in ("number", "integer"):
                assert float(field.get_attribute("min") or "nan") == value["minimum"]
                assert float(field.get_attribute("max") or "nan") == value["maximum"]
                assert field.get_attribute("placeholder") == value.get("default", value.get("unset"))


def test_plan_draws_outline_grasps_legend_and_lists(page: Page, server: Server) -> None:
    db = plan_wrench(page, server.url)
    assert len(db["objects"]) == 1 and len(db["best"]) == 5
    expect(page.locator("#view .polygon")).to_have_count(1)
    obj = db["objects"][0]
    expect(page.locator("#view .region")).to_have_count(len(obj["regions"]))
    expect(page.locator("#view .segment-id")).to_have_count(len(obj["segments"]))
    expect(page.locator("#view .excluded")).to_have_count(len(obj["excluded_segments"]))
    expect(page.locator("#best .grasp")).to_have_count(5)
    expect(page.locator("#best .grasp.top .cone")).to_have_count(3)
    expect(page.locator("#best .grasp.top .range")).to_have_count(3)
    expect(page.locator("#best .grasp.top .focus")).to_have_count(1)
    legend = page.inner_text("#legend")
    assert "objects: 1" in legend and "best grasps: 5" in legend
    assert f"valid {db['counts']['valid']}" in legend
    expect(page.locator("#valid-list li")).to_have_count(len(obj["grasps"]["valid"]))
    expect(page.locator("#rejected-list li")).to_have_count(len(obj["grasps"]["rejected"]))
    bars = page.locator("#timings .bar")
    expect(bars).to_have_count(len([k for k in db["timings_ms"] if k != "total"]))

    # The screenshot, by structure: the outline's sky blue and the regions' green are drawn inside
    # the object's box on screen, and hardly anywhere else in the drawing.
    view = page.locator("#viewer")
    origin = view.bounding_box()
    box = page.locator("#view .polygon").bounding_box()
    assert origin is not None and box is not None
    # The margin: segment numbers stand beside their segments, outside the polygon.
    x0, y0 = box["x"] - origin["x"] - 24, box["y"] - origin["y"] - 24
    x1, y1 = x0 + box["width"] + 48, y0 + box["height"] + 48
    shot = Image.open(io.BytesIO(view.screenshot())).convert("RGB")
    inside = outside = green = 0
    for y in range(0, shot.height, 2):
        for x in range(0, shot.width, 2):
            r, g, b = shot.getpixel((x, y))
            in_box = x0 <= x <= x1 and y0 <= y <= y1
            if abs(r - 0x56) < 30 and abs(g - 0xB4) < 30 and abs(b - 0xE9) < 30:
                inside += in_box
                outside += not in_box
            if r < 40 and abs(g - 0x9E) < 30 and abs(b - 0x73) < 30 and in_box:
                green += 1
    assert inside > 100, inside
    assert green > 100, green
    assert outside < inside / 10, (inside, outside)


def save_screenshot(page: Page, name: str) -> None:
    folder = os.environ.get("GRASPD_CONSOLE_SCREENSHOTS")
    if folder:
        # A 256-colour palette: the page's flat colours survive it, at a third of the bytes.
        shot = Image.open(io.BytesIO(page.screenshot())).convert("RGB")
        shot.quantize(256).save(Path(folder) / name, optimize=True)


def test_hover_shows_a_grasps_numbers_and_click_pins_it(page: Page, server: Server) -> None:
    db = plan_wrench(page, server.url)
    top = page.locator("#best .grasp.top")
    top.locator(".contact").first.hover()
    info = page.inner_text("#grasp-info")
    assert "best 1" in info and f"{db['best'][0]['quality']['epsilon_l1']:.3f}" in info
    top.locator(".contact").first.click()
    expect(page.locator("#best .grasp.pinned")).to_have_count(1)
    page.mouse.move(5, 5)
    expect(page.locator("#grasp-info")).to_be_empty()
    assert "pinned: best 1" in page.inner_text("#pinned")
    save_screenshot(page, "console-silhouette.png")
    top.locator(".contact").first.click()
    expect(page.locator("#best .grasp.pinned")).to_have_count(0)


def test_wheel_zooms_drag_pans_and_double_click_fits(page: Page, server: Server) -> None:
    db = plan_wrench(page, server.url)
    view = page.locator("#view")
    fit = [0.0, 0.0, float(db["image"]["width"]), float(db["image"]["height"])]

    def box_of() -> list[float]:
        return [float(v) for v in (view.get_attribute("viewBox") or "").split()]

    assert box_of() == fit
    area = view.bounding_box()
    assert area is not None
    cx, cy = area["x"] + area["width"] / 2, area["y"] + area["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.wheel(0, -300)
    zoomed = box_of()
    assert zoomed[2] < fit[2] and zoomed[3] < fit[3], zoomed
    page.mouse.move(cx, cy)
    page.mouse.down()
    page.mouse.move(cx + 100, cy + 50, steps=5)
    page.mouse.up()
    panned = box_of()
    # Dragging right and down shows what was left of and above the view: its origin moves back.
    assert panned[0] < zoomed[0] and panned[1] < zoomed[1] and panned[2:] == zoomed[2:], panned
    view.dblclick()
    assert box_of() == fit


def test_a_rejected_entry_says_why_and_is_highlighted(page: Page, server: Server) -> None:
    db = plan_wrench(page, server.url)
    reasons = db["objects"][0]["counts"]["rejected_by_reason"]
    reason = max(reasons, key=lambda r: reasons[r])
    page.select_option("#filter-reason", reason)
    listed = [g for g in db["objects"][0]["grasps"]["rejected"] if g["reason"] == reason]
    expect(page.locator("#rejected-list li")).to_have_count(len(listed))
    assert f"of {reasons[reason]}" in page.inner_text("#rejected-count")
    page.locator("#rejected-list button").first.click()
    why = page.inner_text("#why")
    assert f"rejected: {reason}" in why and f"grasp {listed[0]['id']}" in why
    assert "contact distances" in why
    expect(page.locator("#highlight .grasp.rejected")).to_have_count(1)
    expect(page.locator("#highlight .grasp.rejected .cone")).to_have_count(3)


def test_a_changed_parameter_plans_again(page: Page, server: Server) -> None:
    before = plan_wrench(page, server.url)
    page.fill("#param-friction", "0.2")
    page.fill("#param-fingers", "2")
    plan(page)
    after = downloaded_json(page)
    assert after["params"]["friction"] == 0.2 and after["params"]["fingers"] == 2
    assert after["counts"]["valid"] != before["counts"]["valid"]
    assert f"valid {after['counts']['valid']}" in page.inner_text("#legend")
    expect(page.locator("#best .grasp.top .jaw")).to_have_count(2)
    page.fill("#param-friction", "-1")
    plan(page, state="error")
    assert "422" in page.inner_text("#problem") and "friction" in page.inner_text("#problem")


def run_curl(command: str, cwd: Path, key: str | None = None) -> dict[str, Any]:
    env = {k: v for k, v in os.environ.items() if k != "GRASPD_API_KEY"}
    if key:
        env["GRASPD_API_KEY"] = key
    out = subprocess.run(["bash", "-c", command], cwd=cwd, env=env, capture_output=True, check=True, timeout=60)
    result: dict[str, Any] = json.loads(out.stdout)
    return result


def test_copy_as_curl_gives_the_same_database(page: Page, server: Server) -> None:
    page.context.grant_permissions(["clipboard-read", "clipboard-write"], origin=server.url)
    open_console(page, server.url)
    page.set_input_files("#part-image", str(WRENCH))
    page.fill("#param-best", "3")
    page.select_option("#param-rank_by", "robustness")
    plan(page)
    page.click("#copy-curl")
    command = page.evaluate("navigator.clipboard.readText()")
    assert command == page.input_value("#curl")
    assert "wrench.png" in command and '"best":3' in command and "GRASPD_API_KEY" not in command
    assert without_run(run_curl(command, IMAGES)) == without_run(downloaded_json(page))


def test_overlay_png_download(page: Page, server: Server) -> None:
    plan_wrench(page, server.url)
    with page.expect_download() as d:
        page.click("#download-png")
    overlay = Image.open(d.value.path())
    # The overlay keeps the image in its top-left corner and adds the legend to its right.
    assert overlay.format == "PNG" and overlay.width > 320 and overlay.height >= 240


def test_keys_are_asked_for_kept_in_the_tab_and_in_curl(page: Page, keyed_server: Server) -> None:
    open_console(page, keyed_server.url)
    page.set_input_files("#part-image", str(WRENCH))
    page.evaluate("document.body.dataset.state = 'asked'")
    page.click("#plan-button")
    expect(page.locator("#key-form")).to_be_visible()
    page.fill("#key-input", "not-the-key-of-any-cell")
    page.click("#key-form button")
    expect(page.locator("#key-form")).to_be_visible()
    assert "not one of this server's cell keys" in page.inner_text("#key-why")
    page.fill("#key-input", KEY)
    page.click("#key-form button")
    expect(page.locator("body")).to_have_attribute("data-state", "done", timeout=30_000)
    assert page.evaluate("sessionStorage.getItem('graspd.key')") == KEY
    assert page.evaluate("localStorage.length") == 0
    command = page.input_value("#curl")
    assert '"Authorization: Bearer $GRASPD_API_KEY"' in command and KEY not in command
    assert without_run(run_curl(command, IMAGES, KEY)) == without_run(downloaded_json(page))
    # The key stays for the next plan in this tab, without asking again.
    plan(page)
    expect(page.locator("#key-form")).to_be_hidden()


def test_rgbd_and_stereo_modes_plan(page: Page, server: Server) -> None:
    open_console(page, server.url)
    page.click("#modes [data-mode=rgbd]")
    page.set_input_files("#part-color", str(RGBD / "rgb.png"))
    page.set_input_files("#part-depth", str(RGBD / "depth.png"))
    page.fill("#text-camera", (RGBD / "camera.json").read_text())
    plan(page)
    rgbd = downloaded_json(page)
    assert rgbd["objects"], rgbd["warnings"]
    expect(page.locator("#view .polygon")).to_have_count(len(rgbd["objects"]))
    command = page.input_value("#curl")
    assert "--form-string 'camera=" in command
    assert without_run(run_curl(command, RGBD)) == without_run(rgbd)

    page.click("#modes [data-mode=stereo]")
    page.set_input_files("#part-left", str(STEREO / "left.png"))
    page.set_input_files("#part-right", str(STEREO / "right.png"))
    page.set_input_files("#part-calibration", str(STEREO / "calibration.json"))
    set_param(page, "num_disparities", "128")
    set_param(page, "max_valid", "0")
    plan(page)
    stereo = downloaded_json(page)
    assert stereo["objects"] and "stereo" in stereo
    expect(page.locator("#view .polygon")).to_have_count(len(stereo["objects"]))
    assert without_run(run_curl(page.input_value("#curl"), STEREO)) == without_run(stereo)


def test_a_scene_and_the_status_panel(page: Page, server: Server) -> None:
    open_console(page, server.url)
    page.set_input_files("#part-image", str(SCENE))
    page.fill("#param-max_valid", "0")
    page.fill("#param-best", "3")
    plan(page)
    db = downloaded_json(page)
    assert len(db["objects"]) >= 5
    expect(page.locator("#view .polygon")).to_have_count(len(db["objects"]))
    expect(page.locator("#view .object-id")).to_have_count(len(db["objects"]))
    expect(page.locator("#filter-object option")).to_have_count(len(db["objects"]) + 1)
    chosen = next(o for o in db["objects"][1:] if o["grasps"]["rejected"])
    page.select_option("#filter-object", str(chosen["id"]))
    texts = page.locator("#rejected-list button").all_inner_texts()
    assert len(texts) == len(chosen["grasps"]["rejected"])
    assert all(t.startswith(f"#{chosen['id']} ") for t in texts)
    # The panel refreshes every 3 s: this cell's plans appear with their latency percentiles.
    expect(page.locator("#status-cells")).to_contain_text("anonymous", timeout=10_000)
    expect(page.locator("#status-plans")).to_contain_text("slots")
    row = page.locator("#status-cells tr", has_text="anonymous").all_inner_texts()[0].split()
    assert row[0] == "anonymous" and float(row[2]) > 0
    expect(page.locator("#status-chart polyline")).not_to_have_count(0)
    save_screenshot(page, "console-scene.png")


def test_warnings_are_shown(page: Page, server: Server, tmp_path: Path) -> None:
    blank = tmp_path / "blank.png"
    Image.new("L", (80, 60), 128).save(blank)
    open_console(page, server.url)
    page.set_input_files("#part-image", str(blank))
    plan(page)
    db = downloaded_json(page)
    assert db["warnings"] and not db["objects"]
    shown = page.locator("#warnings li").all_inner_texts()
    assert shown == [f"{w['code']}: {w['message']}" for w in db["warnings"]]
    expect(page.locator("#view .polygon")).to_have_count(0)
