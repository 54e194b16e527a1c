#!/usr/bin/env bash
# GET /metrics: the Prometheus text format, open without a key (scrapers carry none).
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

AUTH=()
call GET /metrics
expect_status 200
expect_type text/plain
expect_request_id
for family in graspd_http_requests_total graspd_plan_slots graspd_plans_in_flight graspd_plans_queued; do
  grep -q "^# TYPE $family " "$BODY" || fail "$LABEL: no '# TYPE $family' line"
done
ok "$LABEL: 200 text/plain, $(grep -c '^# TYPE ' "$BODY") metric families"
