#!/usr/bin/env bash
# POST /v1/plan with a raw PNG body and parameters in the query string (README: "Raw PNG body").
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

call POST '/v1/plan?friction=0.4&best=3' \
  -H 'Content-Type: image/png' --data-binary "@$IMAGES/spoon.png"
expect_status 200
expect_type application/json
expect_request_id
# The query parameters must reach the plan: they come back in the `params` echo.
expect_json 'api_version request_id image params objects best counts timings_ms warnings' \
  'd["api_version"] == "2" and d["params"]["friction"] == 0.4 and d["params"]["best"] == 3
   and d["counts"]["valid"] > 0 and 0 < len(d["best"]) <= 3 and len(d["objects"]) == 1
   and {"id", "area_px", "contour", "segments", "regions", "grasps", "counts"} <= set(d["objects"][0])'
ok "$LABEL: 200 application/json, $(json_value 'd["counts"]["valid"]') valid grasps"
