#!/usr/bin/env bash
# POST /v1/plan as multipart/form-data: the image, a mask of the same size (a label image: each
# distinct non-zero value one object; this binary one is one object) and a
# params part in JSON (README: "Multipart: image, optional mask, optional params").
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

# The hammer with its ideal mask (tests/data/masks, drawn with it by examples/test_images): the plan
# takes the mask's object rather than segmenting the image.
call POST /v1/plan \
  -F "image=@$IMAGES/hammer.png" \
  -F "mask=@$IMAGES/../masks/hammer.png" \
  -F 'params={"friction": 0.3, "finger_radius_px": 5, "rank_by": "robustness"}'
expect_status 200
expect_type application/json
expect_request_id
expect_json 'api_version request_id image params objects best counts timings_ms warnings' \
  'd["params"]["friction"] == 0.3 and d["params"]["finger_radius_px"] == 5
   and d["params"]["rank_by"] == "robustness" and len(d["objects"]) == 1 and d["objects"][0]["area_px"] > 0
   and d["objects"][0]["label"] > 0 and d["counts"]["valid"] > 0'
ok "$LABEL (image, mask, params): 200 application/json, $(json_value 'd["counts"]["valid"]') valid grasps"
