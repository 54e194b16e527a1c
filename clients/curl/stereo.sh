#!/usr/bin/env bash
# POST /v1/plan/stereo: a rectified pair, its calibration and params (README: "Stereo").
#
# By default the pair is the project's rendered stereo table (tests/data/stereo_scenes/table, made
# by `cargo run --example test_rgbd_scenes`) with its JSON calibration: every part standing on the
# table found by the disparity's depth and lifted (the scene part, a top plane, 3-D contacts). The
# Middlebury pairs are optional data, read in place. With STEREO_DIR set to a Middlebury folder
# (im0.png, im1.png, calib.txt), e.g. ../shared/data/stereo_middeval3_q/Adirondack, it sends that
# real pair with its calib.txt and requires a support plane, an object and 3-D contacts.
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

if [ -n "${STEREO_DIR:-}" ]; then
  for f in im0.png im1.png calib.txt; do
    [ -f "$STEREO_DIR/$f" ] || fail "STEREO_DIR=$STEREO_DIR has no $f"
  done
  call POST /v1/plan/stereo \
    -F "left=@$STEREO_DIR/im0.png" -F "right=@$STEREO_DIR/im1.png" \
    -F "calibration=@$STEREO_DIR/calib.txt" \
    -F 'params={"num_disparities": 80, "finger_radius_m": 0.008}'
  pair="$(basename "$STEREO_DIR")"
  depth='len(d["objects"]) >= 1 and d["scene"]["support_plane"] is not None and d["counts"]["valid"] > 0
         and "point_m" in d["best"][0]["contacts"][0]
         and "point_m" in d["objects"][0]["grasps"]["best"][0]["contacts"][0]'
else
  PAIR="$REPO/tests/data/stereo_scenes/table"
  call POST /v1/plan/stereo \
    -F "left=@$PAIR/left.png" -F "right=@$PAIR/right.png" \
    -F "calibration=@$PAIR/calibration.json" \
    -F 'params={"num_disparities": 128, "max_valid": 0, "best": 3}'
  pair="the rendered stereo table"
  depth='len(d["objects"]) >= 4 and d["stereo"]["plane"] is not None and d["stereo"]["coverage"] > 0.5
         and len(d["scene"]["objects"]) == len(d["objects"]) and d["scene"]["support_plane"] is not None
         and len(d["best"]) == 3 and all("point_m" in c for b in d["best"] for c in b["contacts"])'
fi
expect_status 200
expect_type application/json
expect_request_id
# Stereo plans every object standing on the support plane, with the scene and stereo parts.
expect_json 'api_version request_id image params objects best counts timings_ms warnings scene stereo' \
  "d['api_version'] == '2' and d['stereo']['coverage'] >= 0 and 'disparity_roi' in d['stereo'] and 'plane' in d['stereo'] and ($depth)"
ok "$LABEL ($pair): 200 application/json, $(json_value 'len(d["objects"])') objects, coverage $(json_value 'round(d["stereo"]["coverage"], 3)'), depth_m $(json_value 'd["stereo"]["depth_m"] and round(d["stereo"]["depth_m"], 3)')"
