#!/usr/bin/env bash
# API keys (README: "With API keys configured"): against a server with keys, run with GRASPD_API_KEY
# set to one of them. A /v1/ request without a key, or with a wrong one, gets 401 problem+json
# `unauthorized` with `WWW-Authenticate: Bearer`; with the key it is served.
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

[ -n "${GRASPD_API_KEY:-}" ] || fail "needs GRASPD_API_KEY (one of the server's keys)"
key_header=("${AUTH[@]}")

AUTH=()
call POST /v1/plan -H 'Content-Type: image/png' --data-binary "@$IMAGES/spoon.png"
expect_status 401
expect_type application/problem+json
expect_request_id
expect_json 'type title status detail code request_id' 'd["code"] == "unauthorized" and d["status"] == 401'
tr -d '\r' <"$HEADERS" | grep -qi '^www-authenticate: bearer' || fail "$LABEL (no key): no 'WWW-Authenticate: Bearer'"

printf 'Authorization: Bearer %s\n' "not-the-key-$GRASPD_API_KEY" >"$WORK/wrong-header"
AUTH=(-H "@$WORK/wrong-header")
call POST /v1/analyze -H 'Content-Type: application/json' \
  -d '{"contacts": [{"point": [-1, 0], "inward_normal": [1, 0]}, {"point": [1, 0], "inward_normal": [-1, 0]},
       {"point": [0, 1], "inward_normal": [0, -1]}], "mu": 0.5, "com": [0, 0], "rho": 1}'
expect_status 401
expect_type application/problem+json
expect_json 'code' 'd["code"] == "unauthorized"'

AUTH=("${key_header[@]}")
call POST /v1/plan -H 'Content-Type: image/png' --data-binary "@$IMAGES/spoon.png"
expect_status 200
expect_type application/json
ok "POST /v1/plan, /v1/analyze: 401 unauthorized without a key and with a wrong one, 200 with the key"
