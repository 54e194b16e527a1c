#!/usr/bin/env bash
# POST /v1/analyze: force closure of given contacts. The square of docs/method.md section 5 with
# contacts at the left, right and bottom midpoints, mu 0.5, rho 1: force-closure with epsilon 1/3
# (README's example).
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

call POST /v1/analyze -H 'Content-Type: application/json' -d '{
  "contacts": [{"point": [-1, 0], "inward_normal": [1, 0]},
               {"point": [1, 0], "inward_normal": [-1, 0]},
               {"point": [0, 1], "inward_normal": [0, -1]}],
  "mu": 0.5, "com": [0, 0], "rho": 1}'
expect_status 200
expect_type application/json
expect_request_id
expect_json 'force_closure epsilon_l1 focus min_friction reason' \
  'd["force_closure"] is True and abs(d["epsilon_l1"] - 1/3) < 1e-6 and d["reason"] is None'
ok "$LABEL: 200 application/json, force closure, epsilon_l1 $(json_value 'round(d["epsilon_l1"], 6)')"
