#!/usr/bin/env bash
# GET /healthz (liveness) and GET /readyz (readiness): open without a key even when keys are set.
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

# The probes are what load balancers and kubelets call: they must not need the key, so send none.
AUTH=()
call GET /healthz
expect_status 200
expect_type application/json
expect_request_id
expect_json 'status version plans_running plans_queued plan_slots' \
  'd["status"] == "ok" and d["plan_slots"] >= 1'
slots="$(json_value 'd["plan_slots"]')"

call GET /readyz
expect_status 200
expect_type application/json
expect_json 'status version plans_running plans_queued plan_slots' 'd["status"] == "ready"'
ok "GET /healthz, GET /readyz: 200 ok, ready, $slots plan slots"
