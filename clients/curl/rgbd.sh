#!/usr/bin/env bash
# POST /v1/plan/rgbd: a colour image, its registered 16-bit depth (millimetres), the camera's
# intrinsics and params (README: "RGB-D"). The frame is the project's rendered table
# (tests/data/rgbd_scenes/table, made by `cargo run --example test_rgbd_scenes`): every part
# standing on the table found and lifted (the scene part, the support plane, 3-D contacts).
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

FRAME="$REPO/tests/data/rgbd_scenes/table"
call POST /v1/plan/rgbd \
  -F "color=@$FRAME/rgb.png" -F "depth=@$FRAME/depth.png" -F "camera=@$FRAME/camera.json" \
  -F 'params={"max_valid": 0, "best": 3}'
expect_status 200
expect_type application/json
expect_request_id
expect_json 'api_version request_id image params objects best counts timings_ms warnings scene' \
  'len(d["objects"]) >= 5 and len(d["scene"]["objects"]) == len(d["objects"])
   and d["scene"]["support_plane"] is not None and all(o["height_m"] > 0.03 for o in d["scene"]["objects"])
   and len(d["best"]) == 3 and all("point_m" in c for b in d["best"] for c in b["contacts"])
   and d["timings_ms"]["lift"] >= 0'
ok "$LABEL (the rendered table): 200 application/json, $(json_value 'len(d["objects"])') objects, heights $(json_value '[round(o["height_m"], 3) for o in d["scene"]["objects"]]') m"
