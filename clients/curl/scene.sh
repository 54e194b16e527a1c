#!/usr/bin/env bash
# POST /v1/plan for scenes (README: "Scenes"): every object with the lean request of a cell that
# reads only `best` (`max_valid=0`), `at` on the background (200 with `no_object_at`) and outside the
# image (422 `at_outside_image`), and the `background` part (the empty scene: accepted at the
# image's size, 422 `background_size_mismatch` at another).
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

call POST '/v1/plan?objects=all&max_valid=0&max_rejected=0&rank_by=epsilon&best=3' \
  -H 'Content-Type: image/png' --data-binary "@$IMAGES/spoon.png"
expect_status 200
expect_type application/json
expect_request_id
# Each scene-level best grasp names a planned object; max_valid=0 lists no valid grasp but counts them.
expect_json 'api_version objects best counts warnings' \
  'd["api_version"] == "2" and d["counts"]["objects_planned"] == len(d["objects"]) >= 1
   and 0 < len(d["best"]) <= 3 and {g["object"] for g in d["best"]} <= {o["id"] for o in d["objects"]}
   and all(o["grasps"]["valid"] == [] and o["counts"]["valid"] > 0 for o in d["objects"])'
objects="$(json_value 'len(d["objects"])')"

call POST '/v1/plan?at=0,0' -H 'Content-Type: image/png' --data-binary "@$IMAGES/spoon.png"
expect_status 200
expect_json 'objects best warnings' \
  'd["objects"] == [] and d["best"] == [] and any(w["code"] == "no_object_at" for w in d["warnings"])'

call POST '/v1/plan?at=256,0' -H 'Content-Type: image/png' --data-binary "@$IMAGES/spoon.png"
expect_status 422
expect_type application/problem+json
expect_json 'code detail' 'd["code"] == "at_outside_image"'

call POST /v1/plan -F "image=@$IMAGES/spoon.png" -F "background=@$IMAGES/ring.png" -F 'params={"best": 1}'
expect_status 200
expect_type application/json
expect_json 'api_version objects best counts' 'd["params"]["best"] == 1'

call POST /v1/plan -F "image=@$IMAGES/hammer.png" -F "background=@$IMAGES/spoon.png"
expect_status 422
expect_json 'code detail' 'd["code"] == "background_size_mismatch"'
ok "POST /v1/plan (scenes): $objects object(s) planned lean, at on the background and outside, background part"
