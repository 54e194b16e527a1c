#!/usr/bin/env bash
# Two fingers (README: "Two fingers: parallel-jaw grippers"): POST /v1/plan with `fingers=2` on the
# notched bracket (every pair of regions searched, the best pinched across its opposite sides, the
# reasons of the others), its overlay with the jaws drawn, and /v1/analyze on two facing contacts.
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

call POST '/v1/plan?fingers=2&max_valid=0&best=3' \
  -H 'Content-Type: image/png' --data-binary "@$IMAGES/bracket_notch.png"
expect_status 200
expect_type application/json
expect_request_id
expect_json 'objects best counts' \
  'd["counts"]["pairs"] > 0 and d["counts"]["triplets"] == 0 and len(d["best"]) == 3
   and all(len(g["contacts"]) == 2 and len(g["regions"]) == 2 and g["quality"]["epsilon_l1"] > 0 for g in d["best"])
   and set(d["objects"][0]["counts"]["rejected_by_reason"]) <= {"not_antipodal", "no_force_closure", "opening_exceeded", "fingers_too_close", "jaw_collision"}'
pairs="$(json_value 'd["counts"]["pairs"]')"
valid="$(json_value 'd["counts"]["valid"]')"

call POST '/v1/plan?fingers=2&best=3&format=png' -F "image=@$IMAGES/bracket_notch.png"
expect_status 200
expect_type image/png
expect_png

call POST /v1/analyze -H 'Content-Type: application/json' \
  --data '{"contacts": [{"point": [0, -1], "inward_normal": [0, 1]}, {"point": [0, 1], "inward_normal": [0, -1]}], "mu": 0.3, "com": [0, 0]}'
expect_status 200
expect_json 'force_closure epsilon_l1 focus min_friction reason' \
  'd["force_closure"] is True and d["focus"] == [0.0, 0.0] and d["reason"] is None'
ok "POST /v1/plan?fingers=2 (the notched bracket): $pairs pairs, $valid valid; its overlay; /v1/analyze on two contacts"
