#!/usr/bin/env bash
# POST /v1/disparity: the left image's disparity as a 16-bit grey PNG (value = round(d x 256)), and
# with ?format=color a false-colour RGB picture with a scale bar (README: "Stereo").
# The pair: the spoon test image as both views, or the Middlebury pair in STEREO_DIR (see stereo.sh).
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

if [ -n "${STEREO_DIR:-}" ]; then
  left="$STEREO_DIR/im0.png" right="$STEREO_DIR/im1.png" params='{"num_disparities": 80}'
else
  left="$IMAGES/spoon.png" right="$IMAGES/spoon.png" params='{"num_disparities": 16}'
fi
if [ ! -f "$left" ] || [ ! -f "$right" ]; then
  fail "no stereo pair at $left, $right"
fi

call POST /v1/disparity -F "left=@$left" -F "right=@$right" -F "params=$params"
expect_status 200
expect_type image/png
expect_request_id
expect_png 16 0
grey_bytes="$(wc -c <"$BODY")"

call POST '/v1/disparity?format=color' -F "left=@$left" -F "right=@$right"
expect_status 200
expect_type image/png
expect_png 8 2
ok "POST /v1/disparity (16-bit grey, ?format=color RGB): 200 image/png, $grey_bytes bytes"
