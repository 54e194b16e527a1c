#!/usr/bin/env bash
# GET /openapi.json (the OpenAPI 3.1 document) and GET /docs (Swagger UI, served from the binary).
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

AUTH=()
call GET /openapi.json
expect_status 200
expect_type application/json
expect_request_id
expect_json 'openapi info paths components' \
  'd["openapi"].startswith("3.1") and {"/v1/plan", "/v1/plan/stereo", "/v1/disparity", "/v1/analyze",
   "/healthz", "/readyz", "/metrics"} <= set(d["paths"])'
paths="$(json_value 'len(d["paths"])')"

# /docs redirects to /docs/; follow it.
call GET /docs -L
expect_status 200
expect_type text/html
grep -qi 'swagger' "$BODY" || fail "$LABEL: the page does not mention Swagger UI"
ok "GET /openapi.json, GET /docs: 200, OpenAPI $paths paths, Swagger UI page"
