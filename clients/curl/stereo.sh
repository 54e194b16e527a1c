#!/usr/bin/env bash
# POST /v1/plan/stereo: a rectified pair, its calibration and params (README: "Stereo").
#
# By default the pair is the spoon test image from tests/data as both views, with a JSON
# calibration: it exercises the route, the parts and the response shape, but identical views give
# no depth (a `no_top_plane` warning). The Middlebury pairs are optional data, read in place. With STEREO_DIR set to a Middlebury folder (im0.png, im1.png,
# calib.txt), e.g. ../shared/data/stereo_middeval3_q/Adirondack, it sends that real pair with its
# calib.txt, and also requires a fitted top plane, a depth and 3-D contacts.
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
  depth='d["stereo"]["plane"] is not None and d["stereo"]["depth_m"] > 0 and d["stereo"]["coverage"] > 0.5
         and d["counts"]["valid"] > 0 and "point_m" in d["best"][0]["contacts"][0]
         and "point_m" in d["objects"][0]["grasps"]["best"][0]["contacts"][0]'
else
  call POST /v1/plan/stereo \
    -F "left=@$IMAGES/spoon.png" -F "right=@$IMAGES/spoon.png" \
    -F 'calibration={"fx": 700, "fy": 700, "cx": 128, "cy": 128, "baseline_m": 0.09}' \
    -F 'params={"num_disparities": 16, "friction": 0.4}'
  pair="spoon as both views"
  depth='any(w["code"] == "no_top_plane" for w in d["warnings"])'
fi
expect_status 200
expect_type application/json
expect_request_id
# Stereo plans one object (the largest, or the one under `at`).
expect_json 'api_version request_id image params objects best counts timings_ms warnings stereo' \
  "d['api_version'] == '2' and len(d['objects']) <= 1 and d['stereo']['coverage'] >= 0 and 'disparity_roi' in d['stereo'] and 'plane' in d['stereo'] and ($depth)"
ok "$LABEL ($pair): 200 application/json, coverage $(json_value 'round(d["stereo"]["coverage"], 3)'), depth_m $(json_value 'd["stereo"]["depth_m"] and round(d["stereo"]["depth_m"], 3)')"
